//! `flexlink bench ampc`: the AMPC step's cost against the horizon, fast vs dense, by
//! mode count and by phase, with constraints, and the wall time of whole closed loops.

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

use serde::Serialize;

use flexlink::control::{
    Ampc, AmpcConfig, Command, ControlError, Controller, HorizonMethod, InputConstraints, Output,
    OutputConstraint,
};
use flexlink::numerics::kernel::{Kernel, peak_gflops};
use flexlink::scenario::{PAPER_SCENARIOS, Scenario};
use flexlink::sim::{DisturbanceSignal, SimSettings, Trajectory, simulate};

use super::{Effort, median};

/// The horizons the bench measures.
pub const HORIZONS: [usize; 4] = [100, 500, 2000, 20000];

#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepTimes {
    /// Median time of one full AMPC step with the fast horizon (µs).
    pub fast: f64,
    /// Median time of one full AMPC step with the dense baseline (µs).
    pub dense: f64,
}

/// The AMPC part's figures.
#[derive(Debug, Clone, Serialize)]
pub struct AmpcBench {
    /// Median time (ns) of one 12x12 product (the 5-mode ZOH's and doubling's unit of
    /// work) per kernel copy this CPU runs, keys `"portable"` and `"avx2+fma"`.
    pub kernel_product_12x12_ns: BTreeMap<String, f64>,
    /// The arithmetic peak of one core in each copy's instructions (GFLOP/s, median of
    /// 200 runs; see `kernel::peak_gflops`): what the phases' GFLOP/s are measured
    /// against.
    pub peak_gflops: BTreeMap<String, f64>,
    /// Per prediction horizon `Np` (with `Nc = 2`).
    pub ampc_step_us: BTreeMap<String, StepTimes>,
    /// 99th percentile and maximum of the fast step at `Np = 2000` over the 10 s loop
    /// (µs): what a real-time budget must cover. The maximum includes the machine's
    /// interruptions (this one is shared).
    pub ampc_step_np2000_p99_us: f64,
    /// See `ampc_step_np2000_p99_us`.
    pub ampc_step_np2000_max_us: f64,
    /// Median fast step at `Np = 2000` with torque and rate limits (±1 N m, 0.05 N m
    /// per sample), which adds a QP (µs).
    pub ampc_step_constrained_np2000_us: f64,
    /// Median AMPC step (µs) per mode count of a beam model (Np = 2000, Nc = 2), keys
    /// "1".."5".
    pub ampc_step_modes_us: BTreeMap<String, f64>,
    /// The same with the portable kernel (what a CPU without AVX2 + FMA gets).
    pub ampc_step_modes_portable_us: BTreeMap<String, f64>,
    /// The step by phase for 1 and 5 modes, keys "1" and "5".
    pub ampc_step_phases: BTreeMap<String, super::phases::StepPhases>,
    /// Median step (µs) with a soft tip bound |w(L)| <= 0.02 m at 20 instants, over the
    /// first second of the manoeuvre (binding in 84 % of its samples).
    pub ampc_step_output_constrained_np2000_us: f64,
    /// Median wall time of the paper's 10 s closed loop at `Np = 2000` (s).
    pub closed_loop_10s_np2000_s: f64,
    /// The same closed loop with the super-twisting layer and the sine disturbance (s).
    pub closed_loop_10s_np2000_stismc_s: f64,
}

/// Wraps the AMPC and records the wall time of every step.
struct Timed {
    ampc: Ampc,
    times_us: Vec<f64>,
}

impl Controller for Timed {
    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let t0 = Instant::now();
        let u_nom = black_box(self.ampc.step(black_box(x)))?;
        self.times_us.push(t0.elapsed().as_secs_f64() * 1e6);
        Ok(Command {
            u_nom,
            ..Command::default()
        })
    }
}

/// Median time (µs) of one full AMPC step, measured inside the paper's closed loop
/// (so that the controller sees the states its own torques produce), over at most
/// `max_steps` steps from the start of the manoeuvre.
fn time_step(method: HorizonMethod, np: usize, max_steps: usize) -> f64 {
    let times = step_times(method, np, max_steps, InputConstraints::default(), &[]);
    median(times)
}

/// The `q`-quantile of `times`, rounded like [`median`].
fn quantile(mut times: Vec<f64>, q: f64) -> f64 {
    times.sort_by(f64::total_cmp);
    let k = ((times.len() - 1) as f64 * q).round() as usize;
    (times[k] * 1e3).round() / 1e3
}

/// `scenario`'s closed loop under an AMPC configured by `cfg`, at most `max_steps`
/// steps: every step's wall time (µs) and the trajectory.
pub(super) fn timed_loop(
    scenario: &Scenario,
    cfg: AmpcConfig,
    max_steps: usize,
) -> (Vec<f64>, Trajectory) {
    let mut timed = Timed {
        ampc: Ampc::new(scenario.model.clone(), cfg).expect("valid config"),
        times_us: Vec::with_capacity(max_steps + 1),
    };
    let settings = SimSettings {
        duration_s: (max_steps as f64 * scenario.settings.step_s).min(scenario.settings.duration_s),
        ..scenario.settings
    };
    let traj = simulate(
        &scenario.plant,
        &mut timed,
        &mut DisturbanceSignal::none(),
        &scenario.initial_state,
        &settings,
        &mut |_| {},
    )
    .expect("bench closed loop runs");
    (timed.times_us, traj)
}

/// Every step's wall time (µs) in the closed loop, with input and output constraints.
fn step_times(
    method: HorizonMethod,
    np: usize,
    max_steps: usize,
    constraints: InputConstraints,
    output_constraints: &[OutputConstraint],
) -> Vec<f64> {
    let scenario = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).expect("shipped scenario");
    let cfg = AmpcConfig {
        np,
        horizon: method,
        constraints,
        output_constraints: output_constraints.to_vec(),
        ..scenario.ampc.clone()
    };
    timed_loop(&scenario, cfg, max_steps).0
}

/// A beam model of `modes` modes under the paper's tuning, 1 s.
pub(super) fn beam_scenario(modes: usize) -> Scenario {
    Scenario::from_toml_str(&format!(
        "duration_s = 1.0\n[plant]\npreset = \"beam\"\n[plant.beam]\nmodes = {modes}\n"
    ))
    .expect("beam scenario")
}

/// Median AMPC step (µs) of a `modes`-mode beam along its closed loop, and the loop.
pub(super) fn mode_step(modes: usize, max_steps: usize) -> (f64, Trajectory) {
    let scenario = beam_scenario(modes);
    let (ampc_us, traj) = timed_loop(&scenario, scenario.ampc.clone(), max_steps);
    (median(ampc_us), traj)
}

/// [`mode_step`] for 1..=5 modes in the active kernel, keys "1".."5".
fn per_mode(max_steps: usize) -> BTreeMap<String, f64> {
    (1..=5)
        .map(|m| (m.to_string(), mode_step(m, max_steps).0))
        .collect()
}

/// `f` with the portable kernel active (the active one restored after).
pub(super) fn with_portable<T>(f: impl FnOnce() -> T) -> T {
    let kernel = Kernel::active();
    Kernel::set_active(Kernel::Portable).expect("always supported");
    let out = f();
    Kernel::set_active(kernel).expect("was active");
    out
}

/// Run the AMPC part.
pub fn run(effort: Effort) -> AmpcBench {
    let ampc_step_us = horizon_steps(effort);
    let repeats = effort.pick(7, 1);
    let plain = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).expect("shipped scenario");
    let robust = Scenario::from_toml_str(flexlink::studies::paper::ROBUST_STISMC_SCENARIO)
        .expect("shipped scenario");
    let limits = InputConstraints {
        u_min_nm: Some(-1.0),
        u_max_nm: Some(1.0),
        du_max_nm: Some(0.05),
    };
    let loop_steps = effort.pick(10_000, 500);
    let tail = step_times(
        HorizonMethod::Fast,
        2000,
        loop_steps,
        InputConstraints::default(),
        &[],
    );
    let tip_bound = OutputConstraint::soft(Output::Tip, Some(-0.02), Some(0.02));
    let kernel = Kernel::active();
    let mut kernel_product_12x12_ns = BTreeMap::from([(kernel.name().to_string(), time_product())]);
    let peak_gflops = [Kernel::Portable, Kernel::Avx2Fma]
        .into_iter()
        .filter_map(|k| time_peak(k).map(|g| (k.name().to_string(), g)))
        .collect();
    let mode_steps = effort.pick(1000, 200);
    let ampc_step_modes_us = per_mode(mode_steps);
    let ampc_step_modes_portable_us = if kernel == Kernel::Portable {
        ampc_step_modes_us.clone()
    } else {
        with_portable(|| {
            kernel_product_12x12_ns.insert(Kernel::Portable.name().to_string(), time_product());
            per_mode(mode_steps)
        })
    };
    let phase_steps = effort.pick(1000, 200);
    AmpcBench {
        kernel_product_12x12_ns,
        peak_gflops,
        ampc_step_phases: BTreeMap::from([
            (
                "1".to_string(),
                super::phases::step_phases::<4, 6>(1, phase_steps),
            ),
            (
                "5".to_string(),
                super::phases::step_phases::<12, 14>(5, phase_steps),
            ),
        ]),
        ampc_step_modes_us,
        ampc_step_modes_portable_us,
        ampc_step_np2000_p99_us: quantile(tail.clone(), 0.99),
        ampc_step_np2000_max_us: quantile(tail, 1.0),
        ampc_step_constrained_np2000_us: median(step_times(
            HorizonMethod::Fast,
            2000,
            loop_steps,
            limits,
            &[],
        )),
        ampc_step_output_constrained_np2000_us: median(step_times(
            HorizonMethod::Fast,
            2000,
            effort.pick(1000, 500),
            InputConstraints::default(),
            &[tip_bound],
        )),
        ampc_step_us,
        closed_loop_10s_np2000_s: time_closed_loop(&plain, repeats),
        closed_loop_10s_np2000_stismc_s: time_closed_loop(&robust, repeats),
    }
}

/// The step at each of [`HORIZONS`], the fast and the dense construction; the dense
/// baseline gets a step budget that keeps it near a second per horizon.
fn horizon_steps(effort: Effort) -> BTreeMap<String, StepTimes> {
    let budget_s = effort.pick(1.0, 0.02);
    let mut ampc_step_us = BTreeMap::new();
    for np in HORIZONS {
        let fast = time_step(HorizonMethod::Fast, np, effort.pick(10_000, 500));
        let probe = time_step(HorizonMethod::Dense, np, 3);
        let dense_steps = ((budget_s * 1e6 / probe) as usize).clamp(15, 10_000);
        let dense = time_step(HorizonMethod::Dense, np, dense_steps);
        ampc_step_us.insert(np.to_string(), StepTimes { fast, dense });
    }
    ampc_step_us
}

/// Median ns of one 12x12 product in the active kernel (a chain of 1000, so that each
/// product waits for the last, as the squarings do).
fn time_product() -> f64 {
    use flexlink::numerics::kernel::mul_active;
    // A dense orthogonal matrix (a Householder reflection), so that the chain neither
    // grows nor decays into subnormal numbers, which would time something else.
    let v = nalgebra::SVector::<f64, 12>::from_fn(|i, _| 1.0 + i as f64);
    let a =
        nalgebra::SMatrix::<f64, 12, 12>::identity() - v * v.transpose() * (2.0 / v.norm_squared());
    let times = (0..200)
        .map(|_| {
            let mut p = a;
            let t0 = Instant::now();
            for _ in 0..1000 {
                p = black_box(mul_active(&p, &a));
            }
            black_box(p);
            t0.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    median(times)
}

/// Median of 200 [`peak_gflops`] runs for `kernel` (none if the CPU lacks it).
fn time_peak(kernel: Kernel) -> Option<f64> {
    let runs: Option<Vec<f64>> = (0..200).map(|_| peak_gflops(kernel)).collect();
    runs.map(median)
}

/// Median wall time (s) of a whole run.
fn time_closed_loop(scenario: &Scenario, repeats: usize) -> f64 {
    let times_ms = (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            black_box(scenario.run(&mut |_| {}).expect("bench scenario runs"));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    // Round in seconds too, so that the JSON shows 0.030325, not 0.030324999999999998.
    (median(times_ms) * 1e3).round() / 1e6
}
