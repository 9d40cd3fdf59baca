//! The measurements a firmware replays: the time and the model's full state, read from
//! a `flexlink run`'s `trajectory.csv` (its columns named as the model's states).

use std::path::Path;

/// Most samples a firmware replays (100 s at 1 kHz: 4 MB of flash holds 1 mode's).
pub const MAX_REPLAY_SAMPLES: usize = 100_000;

/// Largest trajectory file read (a 100 000-row run with every column is ~40 MB).
const MAX_REPLAY_BYTES: u64 = 256 << 20;

/// A run's time and states, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// The states, `n_states` per sample.
    pub states: Vec<f64>,
    /// Entries per state.
    pub n_states: usize,
}

impl Replay {
    /// The state of sample `k`.
    pub fn state(&self, k: usize) -> &[f64] {
        &self.states[k * self.n_states..(k + 1) * self.n_states]
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Read the columns `t` and `state_names` of the CSV at `path`; errors name the file,
/// the row and the column.
pub fn read_replay(path: &Path, state_names: &[String]) -> Result<Replay, String> {
    let shown = crate::output::shown_path(path);
    let text = crate::scenario::read_text_file(path, MAX_REPLAY_BYTES)
        .map_err(|e| format!("{shown}: {e}"))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| format!("{shown}: {e}"))?
        .clone();
    let column = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{shown}: no column `{name}` (a `flexlink run` trajectory of the scenario has it; found {})",
                header.iter().collect::<Vec<_>>().join(",")
            )
        })
    };
    // A run of a model with more modes has all of these columns too, and more.
    let modes = (state_names.len() / 2).saturating_sub(1);
    let next_mode = format!("q{}", modes + 1);
    if header.iter().any(|h| h == next_mode) {
        return Err(format!(
            "{shown}: has a column `{next_mode}`: a run of a model with more modes than the \
             scenario's {modes} (replay a `flexlink run` of the same scenario)"
        ));
    }
    let t_column = column("t")?;
    let columns = state_names
        .iter()
        .map(|n| column(n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut replay = Replay {
        t: Vec::new(),
        states: Vec::new(),
        n_states: columns.len(),
    };
    for (k, record) in reader.records().enumerate() {
        let row = k + 2; // the header is row 1
        if k >= MAX_REPLAY_SAMPLES {
            return Err(format!("{shown}: more than {MAX_REPLAY_SAMPLES} samples"));
        }
        let record = record.map_err(|e| format!("{shown}: row {row}: {e}"))?;
        let value = |i: usize| -> Result<f64, String> {
            let name = &header[i];
            let field = record.get(i).unwrap_or("");
            match field.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "{shown}: row {row}, column `{name}`: `{field}` is not a finite number"
                )),
            }
        };
        let t = value(t_column)?;
        if replay.t.last().is_some_and(|last| t <= *last) {
            return Err(format!(
                "{shown}: row {row}, column `t`: time must increase"
            ));
        }
        replay.t.push(t);
        for i in &columns {
            replay.states.push(value(*i)?);
        }
    }
    if replay.is_empty() {
        return Err(format!("{shown}: no samples"));
    }
    Ok(replay)
}
