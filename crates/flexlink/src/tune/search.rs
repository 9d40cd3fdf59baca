//! The search: CMA-ES in the unit cube, a generation's candidates judged in parallel.

use std::sync::Mutex;

use rayon::prelude::*;

use super::error::{TuneError, spec_error};
use super::judge::run_condition;
use super::ledger::{Ledger, Tuned, population};
use super::problem::Problem;
use super::spec::MAX_BUDGET;

pub(super) fn check_budget(budget: usize) -> Result<(), TuneError> {
    if budget == 0 || budget > MAX_BUDGET {
        return Err(spec_error("budget", format!("must be 1 to {MAX_BUDGET}")));
    }
    Ok(())
}

/// The CMA-ES of a search: step 0.3 of the unit cube from `u0`.
pub(super) fn search<F: cmaes::ObjectiveFunction>(
    u0: &[f64],
    budget: usize,
    seed: u64,
    f: F,
) -> Result<cmaes::CMAES<F>, TuneError> {
    cmaes::CMAESOptions::new(u0.to_vec(), 0.3)
        .population_size(population(u0.len()))
        .max_function_evals(budget)
        .seed(seed)
        .build(f)
        .map_err(|e| spec_error("cma-es", format!("{e:?}")))
}

/// Search with CMA-ES for `budget` evaluations from `seed`, `tick` after each; a
/// generation's candidates run in parallel on the current rayon pool.
pub fn tune(
    problem: &Problem,
    budget: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuned, TuneError> {
    check_budget(budget)?;
    let u0 = problem.start()?;
    let start = problem
        .tables(&u0)
        .into_iter()
        .map(|t| t.and_then(|t| run_condition(&t)))
        .collect();
    let mut ledger = Ledger::new(problem, u0, start, budget)?;
    let f0 = ledger.f0;
    let generation = Mutex::new(Vec::new());
    let objective = |x: &cmaes::DVector<f64>| {
        let u = x.as_slice().to_vec();
        let j = problem.judge(&u, f0);
        tick();
        let f = j.evaluation.objective;
        if let Ok(mut g) = generation.lock() {
            g.push((u, j));
        }
        f
    };
    let mut cma = search(&ledger.u0, ledger.budget, seed, objective)?;
    // A generation judges at least one point, so `budget` generations are the most a
    // search can take even if the ledger stopped growing.
    for _ in 0..ledger.budget {
        let done = cma.next_parallel();
        let judged = generation
            .lock()
            .map(|mut g| std::mem::take(&mut *g))
            .unwrap_or_default();
        ledger.absorb(judged);
        if done.is_some() || ledger.history.len() >= ledger.budget {
            break;
        }
    }
    let nearby = ledger
        .nearby_points()
        .par_iter()
        .map(|u| problem.judge(u, f0))
        .collect();
    ledger.finish(problem, nearby)
}
