//! The paper's study as data and runs: Table 3 as printed, the shipped scenarios of the
//! horizon and robustness studies, and running them in parallel. The write-up (tables,
//! figures) is `flexlink-report`'s.

use rayon::prelude::*;

use crate::metrics::Metrics;
use crate::scenario::{PAPER_SCENARIOS, RunError, Scenario, ScenarioError};
use crate::sim::Trajectory;

/// One row of the paper's Table 3, as printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    /// Prediction horizon.
    pub np: usize,
    /// Overshoot in the paper's convention, `(max theta - theta_ref) / (2 pi)` (%).
    pub overshoot_pct: f64,
    /// `None` where the paper prints `>> 10 s`.
    pub settling_time_s: Option<f64>,
    /// `max |q|`.
    pub max_abs_q: f64,
    /// As printed. Case 1's 0.0580 exceeds its own maximum 0.0086, so it cannot be an
    /// RMSE; 0.0058 was probably meant (see [`PaperRow::rmse_q_corrected`]).
    pub rmse_q: f64,
}

impl PaperRow {
    /// The printed RMSE, with case 1's slip corrected to the only self-consistent value.
    pub fn rmse_q_corrected(&self) -> f64 {
        if self.rmse_q > self.max_abs_q {
            self.rmse_q / 10.0
        } else {
            self.rmse_q
        }
    }
}

/// The paper's Table 3.
pub const TABLE3: [PaperRow; 3] = [
    PaperRow {
        np: 100,
        overshoot_pct: 23.97,
        settling_time_s: None,
        max_abs_q: 0.0086,
        rmse_q: 0.0580,
    },
    PaperRow {
        np: 500,
        overshoot_pct: 9.54,
        settling_time_s: Some(4.1390),
        max_abs_q: 0.0399,
        rmse_q: 0.0139,
    },
    PaperRow {
        np: 2000,
        overshoot_pct: 0.0,
        settling_time_s: Some(2.2189),
        max_abs_q: 0.0342,
        rmse_q: 0.0081,
    },
];

/// Why a run of the paper's study failed.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A shipped (or edited) scenario did not validate.
    #[error("shipped scenario `{file}`: {source}")]
    Scenario {
        /// The scenario's file name (or the flag that edited it).
        file: String,
        /// Why.
        source: ScenarioError,
    },
    /// A run failed.
    #[error("{name}: {source}")]
    Run {
        /// The scenario's name.
        name: String,
        /// Why.
        source: RunError,
    },
}

/// One simulated case of the study.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The scenario run.
    pub scenario: Scenario,
    /// Its closed loop.
    pub trajectory: Trajectory,
    /// Its metrics.
    pub metrics: Metrics,
}

/// Load the shipped Table 2 scenarios.
pub fn paper_scenarios() -> Result<Vec<Scenario>, PaperError> {
    PAPER_SCENARIOS
        .iter()
        .map(|(file, text)| load(file, text))
        .collect()
}

/// Run scenarios in parallel; `tick` is called with the number of new steps done.
pub fn run_all(
    scenarios: Vec<Scenario>,
    tick: &(dyn Fn(u64) + Sync),
) -> Result<Vec<CaseResult>, PaperError> {
    scenarios
        .into_par_iter()
        .map(|scenario| {
            let mut done = 0usize;
            let trajectory = scenario
                .run(&mut |k| {
                    tick((k - done) as u64);
                    done = k;
                })
                .map_err(|source| PaperError::Run {
                    name: scenario.name.clone(),
                    source,
                })?;
            let metrics = scenario.metrics_of(&trajectory);
            Ok(CaseResult {
                scenario,
                trajectory,
                metrics,
            })
        })
        .collect()
}

/// Total number of integration steps of `scenarios`, for progress bars.
pub fn total_steps(scenarios: &[Scenario]) -> u64 {
    scenarios.iter().map(|s| s.settings.n_steps() as u64).sum()
}

/// The shipped STISMC scenario whose gains meet the rate condition (Eq. 34 form).
pub const ROBUST_STISMC_SCENARIO: &str =
    include_str!("../../../../scenarios/robust_stismc_eq34.toml");

/// The robustness study's shipped scenarios, in table order (after the nominal case).
pub const ROBUST_SCENARIOS: [(&str, &str); 6] = [
    (
        "robust_disturbed.toml",
        include_str!("../../../../scenarios/robust_disturbed.toml"),
    ),
    ("robust_stismc_eq34.toml", ROBUST_STISMC_SCENARIO),
    (
        "robust_stismc_eq35.toml",
        include_str!("../../../../scenarios/robust_stismc_eq35.toml"),
    ),
    (
        "robust_sign.toml",
        include_str!("../../../../scenarios/robust_sign.toml"),
    ),
    (
        "robust_mismatch_none.toml",
        include_str!("../../../../scenarios/robust_mismatch_none.toml"),
    ),
    (
        "robust_mismatch_stismc.toml",
        include_str!("../../../../scenarios/robust_mismatch_stismc.toml"),
    ),
];

/// All scenarios of the study, for progress bars: Table 3, then the robustness runs
/// (the proposed-gains run is built later, from the nominal run).
pub fn total_study_steps() -> Result<u64, PaperError> {
    let table = paper_scenarios()?;
    let per_run = table[2].settings.n_steps() as u64;
    Ok(total_steps(&table) + per_run * (ROBUST_SCENARIOS.len() as u64 + 1))
}

/// A shipped scenario from its file name and text (the name goes into the error).
pub fn load(file: &str, text: &str) -> Result<Scenario, PaperError> {
    Scenario::from_toml_str(text).map_err(|source| PaperError::Scenario {
        file: file.to_string(),
        source,
    })
}
