//! Tuning to a specification (`flexlink tune`): CMA-ES (the `cmaes` crate) searches
//! numeric scenario keys — the AMPC's weights, the sliding-mode gains, a baseline's
//! gains — for the smallest weighted objective over a set of conditions, subject to
//! constraints every condition must meet.
//!
//! The search runs in the unit cube: parameter `i` is `lo + u (hi - lo)`, or
//! `lo (hi / lo)^u` with `scale = "log"`, rounded for an integer key. A candidate is
//! judged under every condition (the compare conditions, scenario fragments, Monte Carlo
//! draws of the plant with the controller's model held nominal). Constraints are handled
//! by a static penalty: `f + PENALTY (1 + |f_0|) v`, `v` the summed relative violation
//! (`(metric - max) / max(|max|, 1e-9)` where positive), `f_0` the starting point's
//! objective; a candidate outside the cube is clamped and pays the distance; a failed run
//! (divergence) or a missing metric (a settling time never reached) makes the candidate
//! infeasible at `FAILED`. A generation's candidates run in parallel (rayon); the result
//! depends on the seed only, not on the number of workers.

mod batched;
mod conditions;
mod error;
mod judge;
mod ledger;
mod problem;
mod search;
mod spec;

pub use batched::tune_batched;
pub use conditions::{Conditions, MAX_CONDITIONS, MonteCarlo};
pub use error::TuneError;
pub use judge::{Evaluation, FAILED, Judged, PENALTY, Run, Runner, run_condition};
pub use ledger::{NEARBY_POINTS, NEARBY_STEP, Nearby, Tuned};
pub use problem::Problem;
pub use search::tune;
pub use spec::{Constraint, MAX_BUDGET, MAX_PARAMS, Objective, Over, Param, Scale, TuneSpec};
