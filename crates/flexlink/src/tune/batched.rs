//! The search with every generation's runs handed to a runner in one batch (a cluster).

use std::cell::RefCell;
use std::collections::HashMap;

use super::error::TuneError;
use super::judge::Runner;
use super::ledger::{Ledger, Tuned};
use super::problem::Problem;
use super::search::{check_budget, search};

/// [`tune`](super::tune), with every generation's runs handed to `runner` in one batch (a cluster's
/// map): the same search, history and best as [`tune`](super::tune) for the same seed.
///
/// The `cmaes` crate asks for one point at a time, so a generation's points are found
/// ahead by a probe — a second CMA-ES from the same seed replayed through the objective
/// values already known — and the true search then reads them from a cache. The
/// replay costs the driver `O(generations^2)` CMA-ES updates (microseconds each).
pub fn tune_batched(
    problem: &Problem,
    budget: usize,
    seed: u64,
    runner: &Runner<'_>,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuned, TuneError> {
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
    check_budget(budget)?;
    let u0 = problem.start()?;
    let start = problem
        .runs_all(std::slice::from_ref(&u0), runner)?
        .pop()
        .unwrap_or_default();
    let mut ledger = Ledger::new(problem, u0, start, budget)?;
    let cache: RefCell<HashMap<Vec<u64>, f64>> = RefCell::new(HashMap::new());
    let mut cma = search(
        &ledger.u0,
        ledger.budget,
        seed,
        |x: &cmaes::DVector<f64>| {
            cache
                .borrow()
                .get(&bits(x.as_slice()))
                .copied()
                .unwrap_or(f64::NAN)
        },
    )?;
    // At most `budget` generations, as in `tune`.
    for generation in 0..ledger.budget {
        let points: RefCell<Vec<Vec<f64>>> = RefCell::new(Vec::new());
        {
            let mut probe = search(
                &ledger.u0,
                ledger.budget,
                seed,
                |x: &cmaes::DVector<f64>| match cache.borrow().get(&bits(x.as_slice())) {
                    Some(f) => *f,
                    None => {
                        points.borrow_mut().push(x.as_slice().to_vec());
                        0.0
                    }
                },
            )?;
            for _ in 0..=generation {
                let _ = probe.next();
            }
        }
        let points = points.into_inner();
        let judged = problem.judge_all(&points, ledger.f0, runner)?;
        for (u, j) in points.iter().zip(&judged) {
            cache.borrow_mut().insert(bits(u), j.evaluation.objective);
            tick();
        }
        let done = cma.next();
        ledger.absorb(points.into_iter().zip(judged).collect());
        if done.is_some() || ledger.history.len() >= ledger.budget {
            break;
        }
    }
    let nearby = problem.judge_all(&ledger.nearby_points(), ledger.f0, runner)?;
    ledger.finish(problem, nearby)
}
