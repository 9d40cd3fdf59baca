//! Parameter sweeps and Monte Carlo studies: run scenarios with keys set to several
//! (or random) values, in parallel, and tabulate the metrics.

mod axis;
mod point;
mod study;
mod tables;

pub use axis::{MAX_AXIS_VALUES, RandomAxis, SweepAxis};
pub use point::SweepPoint;
pub use study::{MAX_STUDY_RUNS, StudyError, monte_carlo, monte_carlo_shard, run, sweep_runs};
pub use tables::{csv, markdown, summary_markdown};

/// Keep echoed input short: a 2 MB line in an error message helps nobody.
pub(crate) fn clip(s: &str) -> String {
    const MAX: usize = 120;
    match s.char_indices().nth(MAX) {
        None => s.to_string(),
        Some((cut, _)) => format!("{}… ({} bytes)", &s[..cut], s.len()),
    }
}
