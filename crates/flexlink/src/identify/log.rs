//! An experiment's log as identification reads it: time `t`, the plant's input `u`, and
//! the measured channels, named as the scenario's channels (`encoder`, `strain`, ...) or
//! mapped from the log's own names (`--columns encoder=theta,strain=alpha`).

use super::{Field, IdentifyError};
use crate::sim::MAX_PROFILE_ROWS;

/// A log: strictly increasing times, the input held over each interval, one measured
/// value per channel per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentLog {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// The plant's input at each sample, held to the next (N m or V).
    pub u: Vec<f64>,
    /// The channels' names, in the scenario's order.
    pub names: Vec<String>,
    /// Per channel, its samples.
    pub channels: Vec<Vec<f64>>,
}

impl ExperimentLog {
    /// This log with its input delayed by `d` samples: what the plant received at
    /// `t_k` is the command logged at `t_{k-d}` (the first command before the log began).
    pub fn delayed(&self, d: usize) -> ExperimentLog {
        let first = self.u.first().copied().unwrap_or(0.0);
        let u = (0..self.u.len())
            .map(|k| if k >= d { self.u[k - d] } else { first })
            .collect();
        ExperimentLog { u, ..self.clone() }
    }
}

/// `name=column` pairs: which log column holds which of flexlink's names.
pub type ColumnMap = Vec<(String, String)>;

/// Parse `encoder=theta,strain=alpha`.
pub fn parse_column_map(text: &str) -> Result<ColumnMap, IdentifyError> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|pair| {
            let (name, column) = pair.split_once('=').ok_or_else(|| IdentifyError::Field {
                field: Field::Columns,
                reason: format!("`{pair}` is not NAME=COLUMN"),
            })?;
            Ok((name.trim().to_string(), column.trim().to_string()))
        })
        .collect()
}

impl ExperimentLog {
    /// Read `t`, `u` and `channels` from CSV text with a header; `map` renames: the
    /// value of `name` is read from column `column`.
    pub fn from_csv(
        text: &str,
        channels: &[&str],
        map: &[(String, String)],
    ) -> Result<Self, IdentifyError> {
        for (name, _) in map {
            if name != "t" && name != "u" && !channels.contains(&name.as_str()) {
                return Err(IdentifyError::Field {
                    field: Field::Columns,
                    reason: format!(
                        "maps `{name}`, which is neither t, u nor one of the scenario's \
                         channels ({})",
                        channels.join(", ")
                    ),
                });
            }
        }
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| IdentifyError::Log {
                reason: format!("the header: {e}"),
            })?
            .clone();
        let column_of = |name: &str| column_of(&header, map, name);
        let mut wanted = vec![column_of("t")?, column_of("u")?];
        for c in channels {
            wanted.push(column_of(c)?);
        }
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
        for (k, record) in reader.records().enumerate() {
            let row = k + 1;
            if row > MAX_PROFILE_ROWS {
                return Err(IdentifyError::Log {
                    reason: format!("more than {MAX_PROFILE_ROWS} rows"),
                });
            }
            let record = record.map_err(|e| IdentifyError::Log {
                reason: format!("row {row}: {e}"),
            })?;
            for (j, (i, name)) in wanted.iter().enumerate() {
                let last = if j == 0 {
                    values[0].last().copied()
                } else {
                    None
                };
                values[j].push(cell(&record, *i, name, row, last)?);
            }
        }
        if values[0].len() < 2 {
            return Err(IdentifyError::Log {
                reason: format!("{} data rows; a log needs at least 2", values[0].len()),
            });
        }
        let mut it = values.into_iter();
        let t = it.next().unwrap_or_default();
        let u = it.next().unwrap_or_default();
        Ok(ExperimentLog {
            t,
            u,
            names: channels.iter().map(|c| c.to_string()).collect(),
            channels: it.collect(),
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log is empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The rows `[first, last)` of the span `lo..hi` (s, inclusive), checked.
    pub fn rows_in(&self, lo: f64, hi: f64) -> Result<(usize, usize), IdentifyError> {
        let first = self.t.partition_point(|t| *t < lo);
        let last = self.t.partition_point(|t| *t <= hi);
        if last < first + 2 {
            return Err(IdentifyError::Log {
                reason: format!(
                    "the range {lo}..{hi} s holds {} samples of the log ({} .. {} s); it needs at least 2",
                    last.saturating_sub(first),
                    self.t[0],
                    self.t[self.t.len() - 1]
                ),
            });
        }
        Ok((first, last))
    }
}

/// Parse `LO..HI` (s).
pub fn parse_range(text: &str) -> Result<(f64, f64), IdentifyError> {
    let bad = || IdentifyError::Field {
        field: Field::Range,
        reason: format!("`{text}`: expected LO..HI in seconds, LO < HI"),
    };
    let (lo, hi) = text.split_once("..").ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// Where the column for `name` is in `header` (mapped by `map`, else its own name), and
/// its header; or the error naming what to map.
fn column_of(
    header: &csv::StringRecord,
    map: &[(String, String)],
    name: &str,
) -> Result<(usize, String), IdentifyError> {
    let col = map
        .iter()
        .find(|(n, _)| n == name)
        .map_or(name, |(_, c)| c.as_str());
    header
        .iter()
        .position(|h| h == col)
        .map(|i| (i, col.to_string()))
        .ok_or_else(|| IdentifyError::Log {
            reason: format!(
                "no column `{col}` (for `{name}`) in the header ({}); map another \
                 column to it ({name}=COLUMN)",
                header.iter().collect::<Vec<_>>().join(",")
            ),
        })
}

/// Cell `i` of `record` (row `row`, column `name`) as a finite number; a time (`last`:
/// the previous time) must increase.
fn cell(
    record: &csv::StringRecord,
    i: usize,
    name: &str,
    row: usize,
    last: Option<f64>,
) -> Result<f64, IdentifyError> {
    let bad = |reason: String| IdentifyError::Value {
        row,
        column: name.to_string(),
        reason,
    };
    let text = record
        .get(i)
        .ok_or_else(|| bad("the row is too short".to_string()))?;
    let v: f64 = text
        .parse()
        .map_err(|_| bad(format!("`{text}` is not a number")))?;
    if !v.is_finite() {
        return Err(bad(format!("{v} is not finite")));
    }
    if let Some(prev) = last
        && v <= prev
    {
        return Err(bad(format!("time must increase: {v} after {prev}")));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_reads_mapped_columns_and_names_bad_cells() {
        let map = parse_column_map("encoder=theta").unwrap();
        let log =
            ExperimentLog::from_csv("t,u,theta\n0,1,0.5\n0.1,2,0.6\n", &["encoder"], &map).unwrap();
        assert_eq!(log.channels, vec![vec![0.5, 0.6]]);
        let err = ExperimentLog::from_csv("t,u,theta\n0,1,0.5\n0.1,2,x\n", &["encoder"], &map)
            .unwrap_err()
            .to_string();
        assert!(err.contains("row 2") && err.contains("theta"), "{err}");
        let err = ExperimentLog::from_csv("t,u,theta\n0,1,0.5\n0,2,1\n", &["encoder"], &map)
            .unwrap_err()
            .to_string();
        assert!(err.contains("time must increase"), "{err}");
        let err = ExperimentLog::from_csv("t,u\n0,1\n1,2\n", &["encoder"], &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("no column `encoder`"), "{err}");
        let err = ExperimentLog::from_csv("t,u,encoder\n0,1,NaN\n1,2,3\n", &["encoder"], &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("row 1") && err.contains("not finite"), "{err}");
    }

    #[test]
    fn ranges_select_rows() {
        let log = ExperimentLog::from_csv("t,u\n0,0\n1,0\n2,0\n3,0\n", &[], &[]).unwrap();
        assert_eq!(log.rows_in(1.0, 2.0).unwrap(), (1, 3));
        assert!(log.rows_in(2.5, 2.9).is_err());
        assert_eq!(parse_range("0..40").unwrap(), (0.0, 40.0));
        assert!(parse_range("4..1").is_err());
    }
}
