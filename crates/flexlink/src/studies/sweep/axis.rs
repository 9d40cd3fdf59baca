//! The axes of a study as given on the command line: `KEY=V1,V2,...` for a sweep,
//! `KEY=LO..HI` or `KEY=CENTER+-PCT%` for a Monte Carlo draw.

/// Most values one `--set` axis may list.
pub const MAX_AXIS_VALUES: usize = 10_000;

/// One swept key and its values, e.g. `plant.damping_ratio=0,0.02,0.045`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// Dotted path into the scenario's TOML tables.
    pub key: String,
    /// The values the key takes, in order.
    pub values: Vec<toml::Value>,
}

/// Split `KEY=REST`, checking that `KEY` is a dotted path; `form` names the expected
/// syntax for the error message.
fn split_key<'a>(s: &'a str, form: &str) -> Result<(&'a str, &'a str), String> {
    let (key, rest) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected {form}"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!(
            "`{s}`: the key must be a dotted path like plant.damping_ratio"
        ));
    }
    Ok((key, rest))
}

impl std::str::FromStr for SweepAxis {
    type Err = String;

    /// `KEY=V1,V2,...`; each value is a TOML scalar (number, boolean or quoted string).
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, values) = split_key(s, "KEY=V1,V2,...")?;
        let values = values
            .split(',')
            .map(|v| {
                let v = v.trim();
                toml::from_str::<toml::Table>(&format!("v = {v}"))
                    .ok()
                    .and_then(|mut t| t.remove("v"))
                    .ok_or_else(|| format!("`{key}`: `{}` is not a TOML value", super::clip(v)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if values.len() > MAX_AXIS_VALUES {
            return Err(format!(
                "`{key}`: {} values, more than the limit {MAX_AXIS_VALUES}",
                values.len()
            ));
        }
        Ok(SweepAxis {
            key: key.to_string(),
            values,
        })
    }
}

/// One uncertain key, drawn uniformly from `[lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomAxis {
    /// Dotted path into the scenario's TOML tables.
    pub key: String,
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range.
    pub hi: f64,
}

impl RandomAxis {
    /// The point a fraction `u` in `[0, 1]` along the range; `lo (1 - u) + hi u` never
    /// overflows, whatever the range.
    pub fn at(&self, u: f64) -> f64 {
        (self.lo * (1.0 - u) + self.hi * u).clamp(self.lo, self.hi)
    }
}

impl std::str::FromStr for RandomAxis {
    type Err = String;

    /// `KEY=LO..HI` or `KEY=CENTER+-PCT%` (also `±`).
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, range) = split_key(s, "KEY=LO..HI or KEY=CENTER+-PCT%")?;
        let number = |v: &str| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{key}`: `{}` is not a finite number", super::clip(v)))
        };
        let (lo, hi) = if let Some((lo, hi)) = range.split_once("..") {
            (number(lo)?, number(hi)?)
        } else if let Some((c, pct)) = range.split_once("+-").or_else(|| range.split_once('±')) {
            let c = number(c)?;
            let pct = pct.trim();
            let rel = match pct.strip_suffix('%') {
                Some(p) => number(p)? / 100.0,
                None => {
                    return Err(format!(
                        "`{key}`: write the spread as a percentage, e.g. 10%"
                    ));
                }
            };
            (c - c.abs() * rel, c + c.abs() * rel)
        } else {
            return Err(format!("`{s}`: expected KEY=LO..HI or KEY=CENTER+-PCT%"));
        };
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(format!("`{key}`: the range {lo:?}..{hi:?} is not finite"));
        }
        if lo > hi {
            return Err(format!("`{key}`: the range {lo:?}..{hi:?} is empty"));
        }
        Ok(RandomAxis {
            key: key.to_string(),
            lo,
            hi,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_toml_scalars() {
        let a: SweepAxis = "plant.damping_ratio=0, 0.045,1e-2".parse().unwrap();
        assert_eq!(a.key, "plant.damping_ratio");
        assert_eq!(a.values.len(), 3);
        let b: SweepAxis = "ampc.discretization=\"zoh\",\"euler\"".parse().unwrap();
        assert_eq!(b.values[1].as_str(), Some("euler"));
        assert!("nokey".parse::<SweepAxis>().is_err());
        assert!("a..b=1".parse::<SweepAxis>().is_err());
        assert!("a=zoh".parse::<SweepAxis>().is_err());
    }

    #[test]
    fn random_axes_parse_ranges_and_percentages() {
        let a: RandomAxis = "plant.rigid_inertia=0.117..0.143".parse().unwrap();
        assert_eq!((a.lo, a.hi), (0.117, 0.143));
        let b: RandomAxis = "plant.stiffness=20+-10%".parse().unwrap();
        assert!((b.lo - 18.0).abs() < 1e-12 && (b.hi - 22.0).abs() < 1e-12);
        let c: RandomAxis = "plant.stiffness=20±5%".parse().unwrap();
        assert!((c.hi - 21.0).abs() < 1e-12);
        assert!("k=1..0".parse::<RandomAxis>().is_err());
        assert!("k=20+-10".parse::<RandomAxis>().is_err());
        assert!("k=nan..1".parse::<RandomAxis>().is_err());
    }

    #[test]
    fn draws_never_overflow_the_range() {
        let a: RandomAxis = "k=-1e308..1e308".parse().unwrap();
        for u in [0.0, 0.25, 0.5, 1.0] {
            let v = a.at(u);
            assert!(v.is_finite() && (a.lo..=a.hi).contains(&v), "{v}");
        }
        assert!("k=1e308+-300%".parse::<RandomAxis>().is_err());
    }
}
