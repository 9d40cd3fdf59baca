//! `flexlink bench compare`: the wall time of `flexlink compare`'s default matrix.

use std::hint::black_box;
use std::time::Instant;

use serde::Serialize;

use super::{Effort, median};

/// The compare part's figure.
#[derive(Debug, Clone, Serialize)]
pub struct CompareBench {
    /// Median wall time of `flexlink compare`'s default matrix (7 controllers × 6
    /// conditions, 10 s each, in parallel on every core; tuning and runs, no files) (s).
    pub compare_default_matrix_s: f64,
}

/// Run the compare part.
pub fn run(effort: Effort) -> CompareBench {
    let (controllers, conditions) = flexlink::studies::compare::defaults();
    let times_ms = (0..effort.pick(3, 1))
        .map(|_| {
            let t0 = Instant::now();
            black_box(
                flexlink::studies::compare::run(
                    flexlink::studies::compare::BASE,
                    &controllers,
                    &conditions,
                    &|| {},
                )
                .expect("the default matrix runs"),
            );
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    CompareBench {
        // Round in seconds too, so that the JSON shows 0.9, not 0.8999999999999999.
        compare_default_matrix_s: (median(times_ms) * 1e3).round() / 1e6,
    }
}
