//! The `flexlink bench` measurements: AMPC step cost against the horizon, fast vs dense,
//! and the wall time of whole closed loops. Medians, all measured in the same run.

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

/// The horizons the bench measures.
pub const HORIZONS: [usize; 4] = [100, 500, 2000, 20000];

#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepTimes {
    /// Median time of one full AMPC step with the fast horizon (µs).
    pub fast: f64,
    /// Median time of one full AMPC step with the dense baseline (µs).
    pub dense: f64,
}

/// One phase of the AMPC step: its median time and the floating-point operations the
/// code does in it (counted from the algorithm; none for the Jacobian).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Phase {
    /// Median time (ns).
    pub ns: f64,
    /// Floating-point operations (a multiply-add counts 2).
    pub flops: Option<u64>,
}

/// The AMPC step by phase (Np = 2000, Nc = 2, along the beam model's closed loop).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepPhases {
    /// Linearization `f`, `g` and their Jacobians at the measured state.
    pub jacobian: Phase,
    /// Zero-order-hold discretization (balancing, series, squarings).
    pub zoh: Phase,
    /// The horizon sums, Hessian and gradient (`assemble_incremental`).
    pub horizon: Phase,
    /// The move: Cholesky solve of the `Nc x Nc` problem.
    pub solve: Phase,
    /// Median of the whole step (ns), measured in the closed loop.
    pub step_ns: f64,
    /// `(zoh + horizon + solve)` flops over their median times (GFLOP/s).
    pub gflops: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// The kernel copy every other figure was measured with (`"avx2+fma"` or
    /// `"portable"`, see `control::kernel`).
    pub kernel: &'static str,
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
    pub ampc_step_np2000_max_us: f64,
    /// Median fast step at `Np = 2000` with torque and rate limits (±1 N m, 0.05 N m
    /// per sample), which adds a QP (µs).
    pub ampc_step_constrained_np2000_us: f64,
    /// Median AMPC step (µs) per mode count of a beam model (Np = 2000, Nc = 2), keys
    /// "1".."5".
    pub ampc_step_modes_us: BTreeMap<String, f64>,
    /// Median EKF step (µs: predict + correct) per mode count, keys "1".."5".
    pub ekf_step_modes_us: BTreeMap<String, f64>,
    /// The same two with the portable kernel (what a CPU without AVX2 + FMA gets).
    pub ampc_step_modes_portable_us: BTreeMap<String, f64>,
    pub ekf_step_modes_portable_us: BTreeMap<String, f64>,
    /// The step by phase for 1 and 5 modes, keys "1" and "5".
    pub ampc_step_phases: BTreeMap<String, StepPhases>,
    /// Median step (µs) with a soft tip bound |w(L)| <= 0.02 m at 20 instants, over the
    /// first second of the manoeuvre (binding in 84 % of its samples).
    pub ampc_step_output_constrained_np2000_us: f64,
    /// Median wall time of the paper's 10 s closed loop at `Np = 2000` (s).
    pub closed_loop_10s_np2000_s: f64,
    /// The same closed loop with the super-twisting layer and the sine disturbance (s).
    pub closed_loop_10s_np2000_stismc_s: f64,
    /// The step a rig drives, from measurements (EKF on encoder + strain, then the AMPC
    /// at Np = 2000), against the step from the state, keys "1" and "5" (modes).
    pub controller_step_measured_us: BTreeMap<String, crate::bench_measured::MeasuredStep>,
    /// The C ABI's step minus the Rust step on the same controller and inputs (µs per
    /// call, difference of medians in the same run; 1 mode).
    pub c_api_step_overhead_us: f64,
    /// Median wall time of `flexlink compare`'s default matrix (6 controllers × 6
    /// conditions, 10 s each, in parallel on every core; tuning and runs, no files) (s).
    pub compare_default_matrix_s: f64,
    /// The grey-box fit of the paper preset's six coefficients from a 20 s log at 1 kHz
    /// (encoder + strain), from a start 30 % off: median wall time on one thread.
    pub identify_20s_6params_s: crate::bench_identify::IdentifyBench,
    /// The documented identification of the real Quanser link from record A (40 s at
    /// 1 kHz, 40 windows, 6 parameters), median wall time (s); null without the data.
    pub identify_quanser_record_a_s: Option<f64>,
    /// The same six keys from the same 40 s by the one-step prediction error (one
    /// window, through the EKF), median wall time (s); null without the data.
    pub identify_quanser_prediction_error_s: Option<f64>,
    /// `flexlink tune`: the paper's 10 s closed loop at Np = 2000 judged per second of
    /// wall time, a generation's candidates on every core (median of 3 searches).
    pub tune_evaluations_per_s: Option<f64>,
    /// The shipped `scenarios/tune/ampc_vs_baselines.toml` search at its documented
    /// budget (one generation with --quick): evaluations, closed loops, seconds.
    pub tune_ampc_vs_baselines: Option<crate::bench_tune::TuneRun>,
    /// `flexlink rig` against the paced emulator over loopback (paper case 3, 1 kHz),
    /// 60 s (3 s with --quick), keys "default" and "realtime" (what the system grants).
    pub rig_loopback: BTreeMap<String, Option<crate::bench_rig::RigLoopback>>,
}

/// The median, rounded to 3 decimals (the clock and the machine are not better).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let m = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (m * 1e3).round() / 1e3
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
fn timed_loop(scenario: &Scenario, cfg: AmpcConfig, max_steps: usize) -> (Vec<f64>, Trajectory) {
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
fn beam_scenario(modes: usize) -> Scenario {
    Scenario::from_toml_str(&format!(
        "duration_s = 1.0\n[plant]\npreset = \"beam\"\n[plant.beam]\nmodes = {modes}\n"
    ))
    .expect("beam scenario")
}

/// Median AMPC and EKF steps (µs) of a `modes`-mode beam along its closed loop.
fn mode_steps(modes: usize, max_steps: usize) -> (f64, f64) {
    use flexlink::control::Ekf;
    use flexlink::sensors::{MeasurementModel, SensorConfig, SensorSet};
    let scenario = beam_scenario(modes);
    let (ampc_us, traj) = timed_loop(&scenario, scenario.ampc.clone(), max_steps);
    let sensors_cfg = SensorConfig::encoder_and_tip(1e-4, 1e-3, 0);
    let channels = MeasurementModel::new(&sensors_cfg, &scenario.model);
    let mut ekf = Ekf::new(
        scenario.model.clone(),
        &channels,
        0.1,
        scenario.settings.step_s,
    )
    .expect("valid filter");
    let mut sensors = SensorSet::new(&sensors_cfg, &scenario.plant);
    let mut y = [0.0; 4];
    let mut ekf_us = Vec::with_capacity(traj.len());
    for k in 0..traj.len() {
        sensors.measure(traj.state(k), &mut y);
        let applied = (k > 0).then(|| traj.u[k - 1]);
        let t0 = Instant::now();
        black_box(ekf.step(black_box(&y[..2]), applied)).expect("filter step");
        ekf_us.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    (median(ampc_us), median(ekf_us))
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
fn step_phases<const NX: usize, const NA: usize>(modes: usize, max_steps: usize) -> StepPhases {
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
            let (aa, ba) = incremental_model::<NX, NA>(&sampled[k].0, &sampled[k].1, &c);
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
        jacobian: Phase {
            ns: jac_ns,
            flops: None,
        },
        zoh: Phase {
            ns: zoh_ns,
            flops: Some(zoh_flops),
        },
        horizon: Phase {
            ns: horizon_ns,
            flops: Some(horizon_flops),
        },
        solve: Phase {
            ns: solve_ns,
            flops: Some(solve),
        },
        step_ns: median(step_us.iter().map(|v| v * 1e3).collect()),
        gflops: (counted / (zoh_ns + horizon_ns + solve_ns) * 1e3).round() / 1e3,
    }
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

/// Median wall time (s) of the default comparison matrix.
fn time_compare(repeats: usize) -> f64 {
    let (controllers, conditions) = flexlink::studies::compare::defaults();
    let times_ms = (0..repeats)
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
    (median(times_ms) * 1e3).round() / 1e6
}

/// Run all measurements. `quick` shortens them (for smoke tests, not for figures).
pub fn run(quick: bool) -> BenchReport {
    // The dense baseline gets a step budget that keeps it near a second per horizon.
    let budget_s = if quick { 0.02 } else { 1.0 };
    let mut ampc_step_us = BTreeMap::new();
    for np in HORIZONS {
        let fast = time_step(HorizonMethod::Fast, np, if quick { 500 } else { 10_000 });
        let probe = time_step(HorizonMethod::Dense, np, 3);
        let dense_steps = ((budget_s * 1e6 / probe) as usize).clamp(15, 10_000);
        let dense = time_step(HorizonMethod::Dense, np, dense_steps);
        ampc_step_us.insert(np.to_string(), StepTimes { fast, dense });
    }
    let repeats = if quick { 1 } else { 7 };
    let plain = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).expect("shipped scenario");
    let robust = Scenario::from_toml_str(flexlink::studies::paper::ROBUST_STISMC_SCENARIO)
        .expect("shipped scenario");
    let limits = InputConstraints {
        u_min_nm: Some(-1.0),
        u_max_nm: Some(1.0),
        du_max_nm: Some(0.05),
    };
    let loop_steps = if quick { 500 } else { 10_000 };
    let tail = step_times(
        HorizonMethod::Fast,
        2000,
        loop_steps,
        InputConstraints::default(),
        &[],
    );
    let tip_bound = OutputConstraint::soft(Output::Tip, Some(-0.02), Some(0.02));
    let per_mode = || {
        let (mut ampc_us, mut ekf_us) = (BTreeMap::new(), BTreeMap::new());
        for modes in 1..=5 {
            let (ampc, ekf) = mode_steps(modes, if quick { 200 } else { 1000 });
            ampc_us.insert(modes.to_string(), ampc);
            ekf_us.insert(modes.to_string(), ekf);
        }
        (ampc_us, ekf_us)
    };
    let kernel = Kernel::active();
    let mut kernel_product_12x12_ns = BTreeMap::from([(kernel.name().to_string(), time_product())]);
    let peak_gflops = [Kernel::Portable, Kernel::Avx2Fma]
        .into_iter()
        .filter_map(|k| time_peak(k).map(|g| (k.name().to_string(), g)))
        .collect();
    let (ampc_step_modes_us, ekf_step_modes_us) = per_mode();
    let (ampc_step_modes_portable_us, ekf_step_modes_portable_us) = if kernel == Kernel::Portable {
        (ampc_step_modes_us.clone(), ekf_step_modes_us.clone())
    } else {
        Kernel::set_active(Kernel::Portable).expect("always supported");
        kernel_product_12x12_ns.insert(Kernel::Portable.name().to_string(), time_product());
        let portable = per_mode();
        Kernel::set_active(kernel).expect("was active");
        portable
    };
    let phase_steps = if quick { 200 } else { 1000 };
    let ampc_step_phases = BTreeMap::from([
        ("1".to_string(), step_phases::<4, 6>(1, phase_steps)),
        ("5".to_string(), step_phases::<12, 14>(5, phase_steps)),
    ]);
    BenchReport {
        kernel: kernel.name(),
        kernel_product_12x12_ns,
        peak_gflops,
        ampc_step_phases,
        ampc_step_modes_us,
        ekf_step_modes_us,
        ampc_step_modes_portable_us,
        ekf_step_modes_portable_us,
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
            if quick { 500 } else { 1000 },
            InputConstraints::default(),
            &[tip_bound],
        )),
        ampc_step_us,
        closed_loop_10s_np2000_s: time_closed_loop(&plain, repeats),
        closed_loop_10s_np2000_stismc_s: time_closed_loop(&robust, repeats),
        controller_step_measured_us: [1, 5]
            .into_iter()
            .map(|m| {
                let steps = if quick { 300 } else { 1000 };
                (
                    m.to_string(),
                    crate::bench_measured::measured_step(m, steps, median),
                )
            })
            .collect(),
        c_api_step_overhead_us: crate::bench_measured::c_api_overhead(
            if quick { 300 } else { 1000 },
            median,
        ),
        compare_default_matrix_s: time_compare(if quick { 1 } else { 3 }),
        identify_20s_6params_s: crate::bench_identify::identify_20s_6params(
            if quick { 1 } else { 3 },
            median,
        ),
        identify_quanser_record_a_s: crate::bench_identify::identify_quanser_record_a(
            if quick { 1 } else { 3 },
            median,
        ),
        identify_quanser_prediction_error_s:
            crate::bench_identify::identify_quanser_prediction_error(
                if quick { 1 } else { 3 },
                median,
            ),
        tune_evaluations_per_s: crate::bench_tune::tune_evaluations_per_s(
            if quick { 12 } else { 60 },
            if quick { 1 } else { 3 },
            median,
        ),
        tune_ampc_vs_baselines: crate::bench_tune::ampc_vs_baselines(if quick {
            9
        } else {
            crate::bench_tune::AMPC_VS_BASELINES_BUDGET
        }),
        rig_loopback: [("default", false), ("realtime", true)]
            .into_iter()
            .map(|(k, rt)| {
                let seconds = if quick { 3.0 } else { 60.0 };
                (k.to_string(), crate::bench_rig::rig_loopback(seconds, rt))
            })
            .collect(),
    }
}

impl BenchReport {
    /// A human-readable table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "kernel: {} (FLEXLINK_KERNEL=portable pins the portable one); one 12x12 product:",
            self.kernel
        );
        for (name, ns) in &self.kernel_product_12x12_ns {
            s.push_str(&format!(" {name} {ns:.0} ns"));
        }
        s.push('\n');
        s.push_str(
            "AMPC step (linearize + discretize + horizon + move), Nc = 2, median:\n\
             \x20     Np     fast (µs)    dense (µs)   dense/fast\n",
        );
        let mut rows: Vec<(usize, &StepTimes)> = self
            .ampc_step_us
            .iter()
            .map(|(k, v)| (k.parse().unwrap_or(0), v))
            .collect();
        rows.sort_by_key(|r| r.0);
        for (np, t) in &rows {
            s.push_str(&format!(
                "{np:>8} {:>13.2} {:>13.1} {:>12.0}\n",
                t.fast,
                t.dense,
                t.dense / t.fast
            ));
        }
        if let (Some(a), Some(b)) = (
            self.ampc_step_us.get("2000"),
            self.ampc_step_us.get("20000"),
        ) {
            s.push_str(&format!(
                "fast step, Np = 20000 vs Np = 2000: {:.2}x\n",
                b.fast / a.fast
            ));
        }
        s.push_str(&format!(
            "with torque and rate limits (exact active-set QP), Np = 2000: {:.2} µs\n\
             with a soft tip bound at 20 instants, Np = 2000: {:.2} µs\n",
            self.ampc_step_constrained_np2000_us, self.ampc_step_output_constrained_np2000_us
        ));
        s.push_str(&format!(
            "per mode count (beam model, Np = 2000), µs, kernel {} | portable:\n\
             \x20 modes      AMPC step      EKF step\n",
            self.kernel
        ));
        let at = |map: &BTreeMap<String, f64>, k: &str| map.get(k).copied().unwrap_or(f64::NAN);
        for (modes, ampc) in &self.ampc_step_modes_us {
            s.push_str(&format!(
                "{modes:>7} {ampc:>7.2} |{:>6.2} {:>6.2} |{:>6.2}\n",
                at(&self.ampc_step_modes_portable_us, modes),
                at(&self.ekf_step_modes_us, modes),
                at(&self.ekf_step_modes_portable_us, modes),
            ));
        }
        let peak = self
            .peak_gflops
            .get(self.kernel)
            .copied()
            .unwrap_or(f64::NAN);
        s.push_str(&format!(
            "AMPC step by phase (beam model, Np = 2000, Nc = 2), median ns and kflop; \
             this core's peak in the {} kernel's instructions: {peak:.1} GFLOP/s\n",
            self.kernel
        ));
        s.push_str(
            "  modes   jacobian        zoh              horizon           solve      step    GFLOP/s  of peak\n",
        );
        for (modes, p) in &self.ampc_step_phases {
            let kflop = |ph: &Phase| {
                ph.flops
                    .map_or("–".to_string(), |f| format!("{:.2}", f as f64 / 1e3))
            };
            s.push_str(&format!(
                "{modes:>7} {:>8.0}    {:>6.0} ({:>5})   {:>6.0} ({:>6})   {:>5.0} ({:>4}) {:>8.0} {:>8.2} {:>6.0} %\n",
                p.jacobian.ns,
                p.zoh.ns,
                kflop(&p.zoh),
                p.horizon.ns,
                kflop(&p.horizon),
                p.solve.ns,
                kflop(&p.solve),
                p.step_ns,
                p.gflops,
                100.0 * p.gflops / peak
            ));
        }
        if let Some(t) = self.ampc_step_us.get("2000") {
            s.push_str(&format!(
                "real-time load at Ts = 1 ms, Np = 2000: {:.2} % of one core (median), \
                 p99 {:.2} µs, max {:.1} µs\n",
                t.fast / 10.0,
                self.ampc_step_np2000_p99_us,
                self.ampc_step_np2000_max_us
            ));
        }
        s.push_str(&format!(
            "10 s closed loop, Np = 2000 (10 000 steps, RK4 plant): {:.3} s\n\
             same with STISMC layer and sine disturbance: {:.3} s ({:+.1} %)\n",
            self.closed_loop_10s_np2000_s,
            self.closed_loop_10s_np2000_stismc_s,
            100.0 * (self.closed_loop_10s_np2000_stismc_s / self.closed_loop_10s_np2000_s - 1.0)
        ));
        s.push_str(
            "the rig's door (beam model, Np = 2000): state-driven step | from encoder + strain \
             through the EKF, median µs\n",
        );
        for (modes, m) in &self.controller_step_measured_us {
            s.push_str(&format!(
                "{modes:>7} {:>8.2} | {:>8.2}   ratio {:.2}\n",
                m.state_us, m.measured_us, m.ratio
            ));
        }
        s.push_str(&format!(
            "C ABI call overhead against the Rust call (same controller, same run): {:.3} µs\n",
            self.c_api_step_overhead_us
        ));
        s.push_str(&format!(
            "compare, default matrix (6 controllers × 6 conditions, {} threads): {:.3} s\n",
            rayon::current_num_threads(),
            self.compare_default_matrix_s
        ));
        if let Some(s_a) = self.identify_quanser_record_a_s {
            s.push_str(&format!(
                "identify, the real Quanser record A (40 s at 1 kHz, 40 windows, 6 parameters): {s_a:.2} s\n"
            ));
        }
        if let Some(s_p) = self.identify_quanser_prediction_error_s {
            s.push_str(&format!(
                "identify, the same by one-step prediction error (one window, through the EKF): {s_p:.2} s\n"
            ));
        }
        if let Some(rate) = self.tune_evaluations_per_s {
            s.push_str(&format!(
                "tune, 10 s closed loops at Np = 2000 judged per second ({} threads): {rate:.0}\n",
                rayon::current_num_threads()
            ));
        }
        if let Some(r) = &self.tune_ampc_vs_baselines {
            s.push_str(&format!(
                "tune, scenarios/tune/ampc_vs_baselines.toml: {} candidates ({} closed loops) in {:.1} s\n",
                r.evaluations, r.closed_loops, r.seconds
            ));
        }
        for (k, r) in &self.rig_loopback {
            match r {
                Some(r) => s.push_str(&format!(
                    "rig over loopback ({k}: {}), {} samples at 1 kHz: compute p50 {:.1} µs, p99.9 {:.1} µs; round trip p50 {:.0} µs, p99 {:.0} µs; late {}\n",
                    r.sched,
                    r.samples,
                    r.compute_us_p50.unwrap_or(f64::NAN),
                    r.compute_us_p999.unwrap_or(f64::NAN),
                    r.round_trip_us_p50.unwrap_or(f64::NAN),
                    r.round_trip_us_p99.unwrap_or(f64::NAN),
                    r.late
                )),
                None => s.push_str(&format!("rig over loopback ({k}): could not run\n")),
            }
        }
        let id = &self.identify_20s_6params_s;
        s.push_str(&format!(
            "identify, paper preset, 6 parameters from a 20 s 1 kHz log (one thread): {:.3} s, {} iterations, {} simulations ({:.1}/s), worst relative error {:.1e}\n",
            id.seconds, id.iterations, id.simulations, id.simulations_per_s, id.worst_relative_error
        ));
        s
    }
}
