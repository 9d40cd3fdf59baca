//! A logged input profile (`t`, `u` columns of a CSV) as a zero-order-held signal: what
//! `flexlink simulate --input` drives the plant with to check a model against an
//! experiment.

use thiserror::Error;

/// Most rows a profile may have: as many as a run may take steps.
pub const MAX_PROFILE_ROWS: usize = super::MAX_STEPS as usize;

/// Why a profile cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProfileError {
    /// The CSV itself is malformed.
    #[error("input profile: {0}")]
    Csv(String),
    /// A column the profile needs is missing from the header.
    #[error("input profile: no column `{column}` in the header ({found})")]
    MissingColumn {
        /// The column asked for.
        column: String,
        /// The header as found.
        found: String,
    },
    /// A value is not a finite number, or time does not increase.
    #[error("input profile: row {row}, column `{column}`: {reason}")]
    Value {
        /// The 1-based data row (the header is row 0).
        row: usize,
        /// Its column.
        column: String,
        /// Why.
        reason: String,
    },
    /// Fewer than two rows, or more than [`MAX_PROFILE_ROWS`].
    #[error("input profile: {0}")]
    Size(String),
}

/// Samples `(t_k, u_k)` with strictly increasing times; `u(t) = u_k` for
/// `t_k <= t < t_{k+1}` (and the first or last value outside the log).
#[derive(Debug, Clone, PartialEq)]
pub struct InputProfile {
    t: Vec<f64>,
    u: Vec<f64>,
}

impl InputProfile {
    /// Read the columns `t` (s) and `input` from CSV text with a header row.
    pub fn from_csv(text: &str, input: &str) -> Result<Self, ProfileError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| ProfileError::Csv(e.to_string()))?
            .clone();
        let column = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| ProfileError::MissingColumn {
                    column: name.to_string(),
                    found: header.iter().collect::<Vec<_>>().join(","),
                })
        };
        let (it, iu) = (column("t")?, column(input)?);
        let (mut t, mut u) = (Vec::new(), Vec::new());
        for (k, record) in reader.records().enumerate() {
            let row = k + 1;
            if row > MAX_PROFILE_ROWS {
                return Err(ProfileError::Size(format!(
                    "more than {MAX_PROFILE_ROWS} rows"
                )));
            }
            let record = record.map_err(|e| ProfileError::Csv(e.to_string()))?;
            let value = |i: usize, name: &str| -> Result<f64, ProfileError> {
                let bad = |reason: String| ProfileError::Value {
                    row,
                    column: name.to_string(),
                    reason,
                };
                let field = record.get(i).ok_or_else(|| bad("missing".into()))?;
                let v: f64 = field
                    .parse()
                    .map_err(|_| bad(format!("`{field}` is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(format!("{v} is not finite")))
                }
            };
            let (tk, uk) = (value(it, "t")?, value(iu, input)?);
            if let Some(&last) = t.last()
                && tk <= last
            {
                return Err(ProfileError::Value {
                    row,
                    column: "t".into(),
                    reason: format!("time must increase ({tk} after {last})"),
                });
            }
            t.push(tk);
            u.push(uk);
        }
        if t.len() < 2 {
            return Err(ProfileError::Size(format!(
                "{} data rows; at least 2 are needed",
                t.len()
            )));
        }
        Ok(InputProfile { t, u })
    }

    /// Time of the first sample (s).
    pub fn start_s(&self) -> f64 {
        self.t[0]
    }

    /// Time from the first to the last sample (s).
    pub fn span_s(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the profile has no samples (never, once built).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The held input at time `t` (s, on the log's clock).
    pub fn at(&self, t: f64) -> f64 {
        // The last sample at or before t: a small tolerance so that a simulation grid
        // equal to the log's grid picks the sample of its own instant.
        let tol = 1e-9 * (1.0 + t.abs());
        let k = self.t.partition_point(|&tk| tk <= t + tol);
        self.u[k.saturating_sub(1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_between_samples_and_clamped_outside() {
        let p = InputProfile::from_csv("t,u\n0,1\n0.5,2\n1.0,3\n", "u").unwrap();
        assert_eq!(
            (p.at(-1.0), p.at(0.0), p.at(0.49), p.at(0.5)),
            (1.0, 1.0, 1.0, 2.0)
        );
        assert_eq!((p.at(0.999), p.at(1.0), p.at(7.0)), (2.0, 3.0, 3.0));
        assert_eq!((p.start_s(), p.span_s(), p.len()), (0.0, 1.0, 3));
    }

    #[test]
    fn bad_logs_name_the_row_and_column() {
        let e = InputProfile::from_csv("t,v\n0,1\n1,2\n", "u").unwrap_err();
        assert!(e.to_string().contains("no column `u`"), "{e}");
        let e = InputProfile::from_csv("t,u\n0,1\n0,2\n", "u").unwrap_err();
        assert!(e.to_string().contains("row 2, column `t`"), "{e}");
        let e = InputProfile::from_csv("t,u\n0,1\n1,nan\n", "u").unwrap_err();
        assert!(e.to_string().contains("row 2, column `u`"), "{e}");
        let e = InputProfile::from_csv("t,u\n0,x\n", "u").unwrap_err();
        assert!(e.to_string().contains("`x` is not a number"), "{e}");
        let e = InputProfile::from_csv("t,u\n0,1\n", "u").unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
    }
}
