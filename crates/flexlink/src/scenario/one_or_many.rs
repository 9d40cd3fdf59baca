//! A key that takes one number for all modes (or moves) or one per mode.

use serde::Deserialize;

/// A number, or an array of numbers (one per mode or per move).
#[derive(Debug, Clone)]
pub(super) enum OneOrMany {
    /// One value for all.
    One(f64),
    /// One value each.
    Many(Vec<f64>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<OneOrMany, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    if values.len() == MAX_ARRAY_LEN {
                        return Err(serde::de::Error::custom(format!(
                            "more than {MAX_ARRAY_LEN} values"
                        )));
                    }
                    values.push(v);
                }
                Ok(OneOrMany::Many(values))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Longest array a per-mode or per-move key accepts (more than any model has modes or
/// any controller moves).
pub(super) const MAX_ARRAY_LEN: usize = 1000;
