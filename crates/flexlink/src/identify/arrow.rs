//! Levenberg–Marquardt for fits over many windows, each with its own estimated initial
//! state. Each window's residuals depend on the shared parameters and on its own
//! initial state only, so the normal matrix is a block arrow: a small dense block per
//! window, a border to the parameters. Eliminating the windows' blocks (the Schur
//! complement, as bundle adjustment does) solves a step in `O(windows n^3 + p^3)`
//! instead of a dense QR of the whole Jacobian (`O(rows (p + windows n)^2)`): for a 40 s
//! log at 1 kHz in 40 windows, 80 000 × 168 against 40 blocks of 4 × 4 and one of 8 × 8.
//!
//! The iteration is Marquardt's: the step solves `(J'J + lambda D) dz = -J'r` with `D`
//! the largest diagonal of `J'J` seen so far; a step that lowers the cost is taken and
//! `lambda` shrinks, one that does not is refused and `lambda` grows.

use nalgebra::{DMatrix, DVector};

use super::problem::{Block, Setup};
use super::{IdentifyError, Termination};

/// Relative tolerances on the cost reduction and the step, as MINPACK's defaults
/// (`sqrt(machine epsilon)`).
const TOLERANCE: f64 = 1.49012e-8;
/// Start and bounds of the damping.
const LAMBDA_START: f64 = 1e-3;
const LAMBDA_MAX: f64 = 1e16;

/// How the iteration ended.
pub struct ArrowReport {
    /// The unknowns at the end.
    pub z: Vec<f64>,
    /// Whether a convergence test was met.
    pub converged: bool,
    /// Which one, or why it stopped.
    pub termination: Termination,
    /// Accepted steps (Jacobian evaluations).
    pub iterations: usize,
    /// Residual evaluations.
    pub evaluations: usize,
    /// The windows' blocks at the end (for the covariance).
    pub blocks: Vec<Block>,
}

fn cost(blocks: &[Block]) -> f64 {
    0.5 * blocks.iter().map(|b| b.r.norm_squared()).sum::<f64>()
}

/// The residuals alone at `z` (the cost of a trial step), or `None` if the model
/// cannot be built or simulated there.
fn trial_cost(setup: &Setup, z: &[f64]) -> Option<f64> {
    let (theta, x0) = setup.unpack(z);
    let arm = setup.arm(&theta).ok()?;
    let y = setup.predict(&arm, &x0).ok()?;
    let r = setup.residuals_of(&y);
    let c = 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    c.is_finite().then_some(c)
}

/// Minimize from `z0` within `max_evaluations` residual evaluations.
pub fn minimize(
    setup: &Setup,
    z0: Vec<f64>,
    max_evaluations: usize,
) -> Result<ArrowReport, IdentifyError> {
    let p = setup.keys.len();
    let n = setup.n;
    let mut z = z0;
    let mut blocks = setup.blocks(&z)?;
    let mut current = cost(&blocks);
    let mut lambda = LAMBDA_START;
    let mut diag_max = vec![0.0; z.len()];
    let (mut iterations, mut evaluations) = (1, 1);
    loop {
        let normal = Normal::of(&blocks, p, n);
        // Marquardt's scaling: the largest diagonal of J'J so far (never shrinking, so
        // that a parameter that loses its influence does not get huge steps).
        for (d, v) in diag_max.iter_mut().zip(normal.diagonal()) {
            *d = f64::max(*d, v);
        }
        if normal.gradient_max() <= f64::EPSILON * current.max(f64::MIN_POSITIVE) {
            return Ok(report(
                z,
                // J'r = 0: the residuals are orthogonal to every column.
                Termination::Orthogonal,
                iterations,
                evaluations,
                blocks,
            ));
        }
        loop {
            if evaluations >= max_evaluations {
                return Ok(report(
                    z,
                    Termination::LostPatience,
                    iterations,
                    evaluations,
                    blocks,
                ));
            }
            let Some(step) = normal.step(lambda, &diag_max) else {
                lambda *= 10.0;
                if lambda > LAMBDA_MAX {
                    return Ok(report(
                        z,
                        Termination::Failed("Numerical: singular step".into()),
                        iterations,
                        evaluations,
                        blocks,
                    ));
                }
                continue;
            };
            let trial: Vec<f64> = z.iter().zip(&step).map(|(a, b)| a + b).collect();
            evaluations += 1;
            let tried = trial_cost(setup, &trial);
            let step_norm = step.iter().map(|v| v * v).sum::<f64>().sqrt();
            let z_norm = z.iter().map(|v| v * v).sum::<f64>().sqrt();
            match tried {
                Some(c) if c < current => {
                    let reduction = (current - c) / current;
                    z = trial;
                    current = c;
                    lambda = (lambda / 10.0).max(1e-12);
                    blocks = setup.blocks(&z)?;
                    iterations += 1;
                    if reduction <= TOLERANCE {
                        return Ok(report(
                            z,
                            Termination::Converged {
                                ftol: true,
                                xtol: false,
                            },
                            iterations,
                            evaluations,
                            blocks,
                        ));
                    }
                    if step_norm <= TOLERANCE * (z_norm + TOLERANCE) {
                        return Ok(report(
                            z,
                            Termination::Converged {
                                ftol: false,
                                xtol: true,
                            },
                            iterations,
                            evaluations,
                            blocks,
                        ));
                    }
                    break;
                }
                _ => {
                    if step_norm <= TOLERANCE * (z_norm + TOLERANCE) && iterations == 1 {
                        // Not one step from the start was taken: with a gradient this
                        // far from zero, every trial was refused (outside the scenario's
                        // bounds) or worse, which is not a minimum found.
                        return Ok(report(
                            z,
                            Termination::StalledAtStart,
                            iterations,
                            evaluations,
                            blocks,
                        ));
                    }
                    if step_norm <= TOLERANCE * (z_norm + TOLERANCE) {
                        // No smaller step can improve: at the minimum to the precision
                        // the cost is known.
                        return Ok(report(
                            z,
                            Termination::Converged {
                                ftol: false,
                                xtol: true,
                            },
                            iterations,
                            evaluations,
                            blocks,
                        ));
                    }
                    lambda *= 10.0;
                    if lambda > LAMBDA_MAX {
                        return Ok(report(
                            z,
                            Termination::NoImprovementPossible(None),
                            iterations,
                            evaluations,
                            blocks,
                        ));
                    }
                }
            }
        }
    }
}

fn report(
    z: Vec<f64>,
    why: Termination,
    iterations: usize,
    evaluations: usize,
    blocks: Vec<Block>,
) -> ArrowReport {
    ArrowReport {
        z,
        converged: why.converged(),
        termination: why,
        iterations,
        evaluations,
        blocks,
    }
}

/// The normal equations in block-arrow form.
pub struct Normal {
    /// `sum_w Jt_w' Jt_w` (p × p).
    pub c: DMatrix<f64>,
    /// `Jt' r` summed (p).
    pub gt: DVector<f64>,
    /// Per estimated window: `Jx' Jx` (n × n), `Jx' Jt` (n × p), `Jx' r` (n).
    pub windows: Vec<(DMatrix<f64>, DMatrix<f64>, DVector<f64>)>,
}

impl Normal {
    /// The normal equations of `blocks` (`p` parameters, `n` states).
    pub fn of(blocks: &[Block], p: usize, _n: usize) -> Normal {
        let mut c = DMatrix::zeros(p, p);
        let mut gt = DVector::zeros(p);
        let mut windows = Vec::new();
        for b in blocks {
            c += b.jt.tr_mul(&b.jt);
            gt += b.jt.tr_mul(&b.r);
            if let Some(jx) = &b.jx {
                windows.push((jx.tr_mul(jx), jx.tr_mul(&b.jt), jx.tr_mul(&b.r)));
            }
        }
        Normal { c, gt, windows }
    }

    /// The diagonal of `J'J`, parameters then each window's states.
    fn diagonal(&self) -> Vec<f64> {
        let mut d: Vec<f64> = self.c.diagonal().iter().copied().collect();
        for (a, _, _) in &self.windows {
            d.extend(a.diagonal().iter());
        }
        d
    }

    fn gradient_max(&self) -> f64 {
        let mut g = self.gt.amax();
        for (_, _, gx) in &self.windows {
            g = g.max(gx.amax());
        }
        g
    }

    /// The damped Gauss–Newton step, or `None` when a block is singular.
    fn step(&self, lambda: f64, diag: &[f64]) -> Option<Vec<f64>> {
        let p = self.c.nrows();
        let mut s = self.c.clone();
        for i in 0..p {
            s[(i, i)] += lambda * diag[i];
        }
        let mut rhs = -&self.gt;
        let mut at = p;
        let mut solved = Vec::with_capacity(self.windows.len());
        for (a, b, gx) in &self.windows {
            let n = a.nrows();
            let mut a = a.clone();
            for i in 0..n {
                a[(i, i)] += lambda * diag[at + i];
            }
            at += n;
            let chol = a.cholesky()?;
            // A^-1 B and A^-1 g, for the Schur complement and the back substitution.
            let ainv_b = chol.solve(b);
            let ainv_g = chol.solve(gx);
            s -= b.tr_mul(&ainv_b);
            rhs += b.tr_mul(&ainv_g);
            solved.push((ainv_b, ainv_g));
        }
        let dt = s.cholesky()?.solve(&rhs);
        let mut out: Vec<f64> = dt.iter().copied().collect();
        for (ainv_b, ainv_g) in solved {
            // dx = A^-1 (-g - B dt)
            let dx = -(ainv_g + ainv_b * &dt);
            out.extend(dx.iter());
        }
        Some(out)
    }

    /// The Schur complement `C - sum B' A^-1 B` (undamped): the normal matrix of the
    /// parameters once the initial states are eliminated; its inverse is the
    /// parameters' block of `(J'J)^-1`. `None` when an initial state is undetermined.
    pub fn schur(&self) -> Option<DMatrix<f64>> {
        let mut s = self.c.clone();
        for (a, b, _) in &self.windows {
            let chol = a.clone().cholesky()?;
            s -= b.tr_mul(&chol.solve(b));
        }
        Some(s)
    }
}
