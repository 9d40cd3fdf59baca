//! `flexlink bench ampc`'s step by phase: the Jacobian, the ZOH, the horizon sums and
//! the move, each timed on the states of the beam model's own closed loop, with the
//! floating-point operations the algorithm does in it.

use std::hint::black_box;
use std::time::Instant;

use serde::Serialize;

use super::ampc::{beam_scenario, timed_loop};
use super::median;

/// One phase of the AMPC step: its median time and the floating-point operations the
/// code does in it (counted from the algorithm; none for the Jacobian).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PhaseCost {
    /// Median time (ns).
    pub ns: f64,
    /// Floating-point operations (a multiply-add counts 2).
    pub flops: Option<u64>,
}

/// The AMPC step by phase (Np = 2000, Nc = 2, along the beam model's closed loop).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepPhases {
    /// Linearization `f`, `g` and their Jacobians at the measured state.
    pub jacobian: PhaseCost,
    /// Zero-order-hold discretization (balancing, series, squarings).
    pub zoh: PhaseCost,
    /// The horizon sums, Hessian and gradient (`assemble_incremental`).
    pub horizon: PhaseCost,
    /// The move: Cholesky solve of the `Nc x Nc` problem.
    pub solve: PhaseCost,
    /// Median of the whole step (ns), measured in the closed loop.
    pub step_ns: f64,
    /// `(zoh + horizon + solve)` flops over their median times (GFLOP/s).
    pub gflops: f64,
}

/// Median ns of `f` run `REPEATS` times in a row, per run, over `states`.
fn phase_ns(states: usize, mut f: impl FnMut(usize)) -> f64 {
    const REPEATS: usize = 16;
    let times = (0..states)
        .map(|k| {
            let t0 = Instant::now();
            for _ in 0..REPEATS {
                f(k);
            }
            t0.elapsed().as_secs_f64() * 1e9 / REPEATS as f64
        })
        .collect();
    median(times)
}

/// [`StepPhases`] of the `NX`-state beam model (`NA = NX + 2`).
pub(super) fn step_phases<const NX: usize, const NA: usize>(
    modes: usize,
    max_steps: usize,
) -> StepPhases {
    use flexlink::control::incremental_model;
    use flexlink::control::{FastHorizon, incremental_flops, solve_flops, solve_spd_in_place};
    use flexlink::numerics::{Discretization, ZohPlan, discretize_balanced};
    use nalgebra::{SMatrix, SVector};

    let scenario = beam_scenario(modes);
    let cfg = scenario.ampc.clone();
    let (step_us, traj) = timed_loop(&scenario, cfg.clone(), max_steps);
    let model = &scenario.model;
    let t = cfg.sample_time_s;
    let n = traj.len();
    // What the AMPC sees at sample k: the state, the previous torque and state.
    let state = |k: usize| SVector::<f64, NX>::from_column_slice(traj.state(k));
    let u_prev = |k: usize| if k == 0 { 0.0 } else { traj.u_nom[k - 1] };
    let jacobian = |k: usize| {
        let (mut a, mut b) = (
            [0.0; flexlink::model::MAX_STATES * flexlink::model::MAX_STATES],
            [0.0; flexlink::model::MAX_STATES],
        );
        model
            .jacobian(traj.state(k), u_prev(k), &mut a, &mut b)
            .expect("bench state");
        (
            SMatrix::<f64, NX, NX>::from_row_slice(&a[..NX * NX]),
            SVector::<f64, NX>::from_column_slice(&b[..NX]),
        )
    };
    let linear: Vec<_> = (0..n).map(jacobian).collect();
    let balancing = flexlink::control::linear::at_rest_balancing::<NX>(model);
    let sampled: Vec<_> = linear
        .iter()
        .map(|(a, b)| {
            discretize_balanced(a, b, t, Discretization::Zoh, &balancing).expect("bench model")
        })
        .collect();
    let mut c = SMatrix::<f64, 2, NX>::zeros();
    c[(0, 0)] = 1.0;
    c[(1, 1)] = 1.0;
    let mut w = SMatrix::<f64, NA, NA>::zeros();
    w[(NX, NX)] = cfg.q_weights[0];
    w[(NX + 1, NX + 1)] = cfg.q_weights[1];
    let r = vec![cfg.r_weights[0]; cfg.nc];
    let problems: Vec<_> = (0..n)
        .map(|k| {
            let (aa, ba) = incremental_model::<NX, NA, f64>(&sampled[k].0, &sampled[k].1, &c);
            let dx = if k == 0 {
                SVector::zeros()
            } else {
                state(k) - state(k - 1)
            };
            let mut xa = SVector::<f64, NA>::zeros();
            xa.fixed_rows_mut::<NX>(0).copy_from(&dx);
            xa[NX] = traj.state(k)[0] - cfg.reference[0];
            xa[NX + 1] = traj.state(k)[1] - cfg.reference[1];
            (aa, ba, xa)
        })
        .collect();
    let mut horizon = FastHorizon::<NA>::new(cfg.nc);
    let jac_ns = phase_ns(n, |k| {
        black_box(jacobian(black_box(k)));
    });
    // As the AMPC does it: with the scaling found once on the model at rest.
    let zoh_ns = phase_ns(n, |k| {
        let (a, b) = &linear[k];
        black_box(discretize_balanced(black_box(a), b, t, Discretization::Zoh, &balancing).ok());
    });
    let horizon_ns = phase_ns(n, |k| {
        let (aa, ba, xa) = &problems[k];
        horizon.assemble_incremental::<NX>(black_box(aa), ba, &w, &r, xa, cfg.np);
    });
    let (mut h, mut g) = (vec![0.0; cfg.nc * cfg.nc], vec![0.0; cfg.nc]);
    let solve_ns = {
        let (aa, ba, xa) = &problems[n / 2];
        horizon.assemble_incremental::<NX>(aa, ba, &w, &r, xa, cfg.np);
        phase_ns(n, |_| {
            h.copy_from_slice(&horizon.hessian);
            g.copy_from_slice(&horizon.gradient);
            black_box(solve_spd_in_place(black_box(&mut h), &mut g, cfg.nc).ok());
        })
    };
    let zoh_flops = {
        let mut f: Vec<u64> = linear
            .iter()
            .map(|(a, _)| ZohPlan::of(a, t).map_or(0, |p| p.flops(NX)))
            .collect();
        f.sort_unstable();
        f[f.len() / 2]
    };
    let horizon_flops = incremental_flops(NX, cfg.nc, cfg.np);
    let solve = solve_flops(cfg.nc);
    let counted = (zoh_flops + horizon_flops + solve) as f64;
    StepPhases {
        jacobian: PhaseCost {
            ns: jac_ns,
            flops: None,
        },
        zoh: PhaseCost {
            ns: zoh_ns,
            flops: Some(zoh_flops),
        },
        horizon: PhaseCost {
            ns: horizon_ns,
            flops: Some(horizon_flops),
        },
        solve: PhaseCost {
            ns: solve_ns,
            flops: Some(solve),
        },
        step_ns: median(step_us.iter().map(|v| v * 1e3).collect()),
        gflops: (counted / (zoh_ns + horizon_ns + solve_ns) * 1e3).round() / 1e3,
    }
}
