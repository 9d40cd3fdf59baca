//! `flexlink bench`'s tuning figures: closed-loop evaluations per second of wall time
//! (the paper's 10 s loop at Np = 2000, a generation's candidates on every core), and the
//! wall time of the shipped `ampc_vs_baselines` search.

use std::path::Path;
use std::time::Instant;

use flexlink::tune::{Problem, TuneSpec, tune};
use serde::Serialize;

/// The shipped search, in the checkout this binary was built from.
const AMPC_VS_BASELINES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/tune/ampc_vs_baselines.toml"
);

/// The budget its header documents (README, ampc-tuned.toml).
pub const AMPC_VS_BASELINES_BUDGET: usize = 900;

/// One timed search.
#[derive(Debug, Clone, Serialize)]
pub struct TuneRun {
    /// Candidates judged.
    pub evaluations: usize,
    /// Closed loops run: (candidates, the start and the points beside the best) ×
    /// conditions.
    pub closed_loops: usize,
    /// Wall time (s).
    pub seconds: f64,
}

fn timed(spec: TuneSpec, budget: usize) -> Option<TuneRun> {
    let problem = Problem::new(spec).ok()?;
    let started = Instant::now();
    let tuned = tune(&problem, budget, 1, &|| {}).ok()?;
    let seconds = started.elapsed().as_secs_f64();
    Some(TuneRun {
        evaluations: tuned.history.len(),
        closed_loops: (tuned.history.len() + 1 + tuned.nearby.points) * problem.n_conditions(),
        seconds,
    })
}

/// `tune_evaluations_per_s`: the paper's case 3 (10 s, Np = 2000) tuned on its nominal
/// condition, closed loops per second of wall time (median of `repeats` searches).
pub fn tune_evaluations_per_s(
    budget: usize,
    repeats: usize,
    median: fn(Vec<f64>) -> f64,
) -> Option<f64> {
    let path = Path::new(AMPC_VS_BASELINES).with_file_name("tip_deflection.toml");
    let rates: Option<Vec<f64>> = (0..repeats.max(1))
        .map(|_| {
            let mut spec = TuneSpec::read(&path).ok()?;
            spec.conditions.builtin = vec!["nominal".into()];
            let run = timed(spec, budget)?;
            Some(run.closed_loops as f64 / run.seconds)
        })
        .collect();
    Some(median(rates?))
}

/// `tune_ampc_vs_baselines`: the shipped search at `budget` candidates.
pub fn ampc_vs_baselines(budget: usize) -> Option<TuneRun> {
    timed(TuneSpec::read(Path::new(AMPC_VS_BASELINES)).ok()?, budget)
}

/// The tune part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct TuneBench {
    /// `flexlink tune`: the paper's 10 s closed loop at Np = 2000 judged per second of
    /// wall time, a generation's candidates on every core (median of 3 searches).
    pub tune_evaluations_per_s: Option<f64>,
    /// The shipped `scenarios/tune/ampc_vs_baselines.toml` search at its documented
    /// budget (one generation with --quick): evaluations, closed loops, seconds.
    pub tune_ampc_vs_baselines: Option<TuneRun>,
}

/// Run the tune part.
pub fn run(effort: super::Effort) -> TuneBench {
    TuneBench {
        tune_evaluations_per_s: tune_evaluations_per_s(
            effort.pick(60, 12),
            effort.pick(3, 1),
            super::median,
        ),
        // --quick: one generation (its population for the search's parameters).
        tune_ampc_vs_baselines: ampc_vs_baselines(effort.pick(AMPC_VS_BASELINES_BUDGET, 9)),
    }
}
