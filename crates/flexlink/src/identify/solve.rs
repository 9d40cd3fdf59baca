//! The solvers: MINPACK's Levenberg–Marquardt on the dense Jacobian, or the block-arrow
//! solver when several windows each estimate their initial state.

use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::{DMatrix, DVector};

use super::arrow;
use super::error::IdentifyError;
use super::problem::{DenseFit, Setup};
use super::spec::Solver;
use super::termination::Termination;

/// What a solver hands back.
pub(super) struct Solved {
    pub(super) z: Vec<f64>,
    pub(super) converged: bool,
    pub(super) termination: Termination,
    pub(super) iterations: usize,
    pub(super) simulations: usize,
    /// With the block-arrow solver: the parameters' Schur complement (`None` inside
    /// when an initial state is undetermined); `None` with the dense solver.
    pub(super) normal: Option<Option<DMatrix<f64>>>,
}

/// Minimize from `z0`: MINPACK's Levenberg–Marquardt (the `levenberg-marquardt` crate)
/// on the dense Jacobian for one window; the block-arrow solver when several windows
/// each estimate their initial state, whose dense Jacobian would be mostly zeros.
pub(super) fn solve(
    setup: &Setup,
    z0: Vec<f64>,
    max_evaluations: usize,
    solver: Solver,
) -> Result<Solved, IdentifyError> {
    let estimated = setup.segments.iter().filter(|s| s.estimated).count();
    let arrow = match solver {
        Solver::Auto => estimated > 1,
        Solver::Dense => false,
        Solver::Arrow => true,
    };
    if arrow {
        let report = arrow::minimize(setup, z0, max_evaluations)?;
        let normal = arrow::Normal::of(&report.blocks, setup.keys.len(), setup.n);
        return Ok(Solved {
            z: report.z,
            converged: report.converged,
            termination: report.termination,
            iterations: report.iterations,
            simulations: report.evaluations + report.iterations,
            normal: Some(normal.schur()),
        });
    }
    let problem = DenseFit {
        setup,
        z: DVector::from_vec(z0),
        jacobians: Default::default(),
        evaluations: Default::default(),
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(max_evaluations.max(1).div_ceil(setup.n_unknowns() + 1))
        .minimize(problem);
    let termination = Termination::of_lm(&report.termination);
    Ok(Solved {
        z: problem.z.as_slice().to_vec(),
        converged: termination.converged(),
        termination,
        iterations: problem.jacobians.get(),
        simulations: problem.evaluations.get() + problem.jacobians.get() + 1,
        normal: None,
    })
}
