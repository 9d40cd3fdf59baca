//! The firmware's controller (the `no_std` core's AMPC, as `flexlink firmware` resolves
//! it) against flexlink's own: bit for bit in `f64` on paper case 3, within a stated
//! bound in `f32`, and the `f32` closed loop settling as the `f64` one; refusals name
//! the key; the vendored core is the whole core.

use flexlink::control::{Command, ControlError, Controller};
use flexlink::firmware::{Precision, Replay, Stepper, core_source_names, read_replay};
use flexlink::numerics::kernel::Kernel;
use flexlink::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    Scenario::from_path(format!("../../scenarios/{name}").as_ref()).unwrap()
}

/// The core's AMPC in `f32` as a controller of the simulated plant.
struct CoreInF32(Stepper<f32>);

impl Controller for CoreInF32 {
    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let x32: Vec<f32> = x.iter().map(|v| *v as f32).collect();
        let u = (self.0)(&x32).map_err(ControlError::from)?;
        Ok(Command {
            u_nom: u as f64,
            ..Command::default()
        })
    }
}

#[test]
fn the_core_in_f64_is_flexlinks_controller_bit_for_bit_on_paper_case_3() {
    let sc = scenario("paper_case3.toml");
    let run = sc.run(&mut |_| {}).unwrap();
    let core = sc.core_controller().unwrap();
    // The same rounding as the run's kernel (a fused multiply-add in the AVX2 copy).
    let fused = Kernel::active() == Kernel::Avx2Fma;
    let mut step = core.stepper::<f64>(fused).unwrap();
    for k in 0..run.len() {
        let u = step(run.state(k)).unwrap();
        assert_eq!(u.to_bits(), run.u_nom[k].to_bits(), "sample {k}");
    }
}

/// The condition number of the horizon's Hessian at the scenario's initial state (the
/// first move's), from flexlink's own f64 horizon on the AMPC's augmented model there.
fn first_hessian_condition(sc: &Scenario) -> f64 {
    use flexlink::control::{Ampc, FastHorizon};
    use nalgebra::{DMatrix, SMatrix, SVector};
    const NA: usize = 6;
    let ampc = Ampc::new(sc.model.clone(), sc.ampc.clone()).unwrap();
    let lf = ampc.linear_feedback(&sc.initial_state).unwrap();
    let aa = SMatrix::<f64, NA, NA>::from_column_slice(lf.a.as_slice());
    let ba = SVector::<f64, NA>::from_column_slice(lf.b.as_slice());
    let mut w = SMatrix::<f64, NA, NA>::zeros();
    w[(4, 4)] = sc.ampc.q_weights[0];
    w[(5, 5)] = sc.ampc.q_weights[1];
    let nc = sc.ampc.nc;
    let r = vec![sc.ampc.r_weights[0]; nc];
    let mut horizon = FastHorizon::<NA>::new(nc);
    horizon.assemble_incremental::<4>(&aa, &ba, &w, &r, &SVector::zeros(), sc.ampc.np);
    let sv = DMatrix::from_row_slice(nc, nc, &horizon.hessian).singular_values();
    sv.max() / sv.min()
}

/// In `f32` the first move (the same state for both) errs by the Hessian's condition
/// number times the data's rounding: the incremental model rounds at eps32, so the
/// move is within `4 kappa(H) eps32` relative (4: the few roundings per entry of the
/// model and the horizon sums; the horizon's own test bounds those). Later samples are
/// not comparable open loop: the incremental law integrates `y - r`, and in `f32` the
/// replayed hub angle near pi/2 rounds to within an ulp (1.2e-7 rad) of a setpoint that
/// rounds too, so the replayed commands drift apart by a bounded offset while the
/// loop's own would correct it. Closed loop, the `f32` controller settles within 2 %
/// of the `f64` time (the bound).
#[test]
fn the_core_in_f32_moves_first_within_its_conditioning_and_settles_alike() {
    let sc = scenario("paper_case3.toml");
    let run = sc.run(&mut |_| {}).unwrap();
    let core = sc.core_controller().unwrap();
    let x = run.state(0);
    let x32: Vec<f32> = x.iter().map(|v| *v as f32).collect();
    let u32 = core.stepper::<f32>(false).unwrap()(&x32).unwrap() as f64;
    let u64 = core.stepper::<f64>(false).unwrap()(x).unwrap();
    let kappa = first_hessian_condition(&sc);
    let first = ((u32 - u64) / u64).abs();
    let bound = 4.0 * kappa * f32::EPSILON as f64;
    println!(
        "first move: f32 vs f64 {first:.2e} relative; kappa(H) = {kappa:.3e}, bound {bound:.2e}"
    );
    assert!(first <= bound, "{first:e} > {bound:e}");

    let mut controller = CoreInF32(core.stepper::<f32>(false).unwrap());
    let closed = flexlink::sim::simulate(
        &sc.plant,
        &mut controller,
        &mut sc.disturbance_signal(),
        &sc.initial_state,
        &sc.settings,
        &mut |_| {},
    )
    .unwrap();
    let t64 = sc.metrics_of(&run).settling_time_s.unwrap();
    let t32 = sc.metrics_of(&closed).settling_time_s.unwrap();
    println!("settling: f64 {t64} s, f32 {t32} s");
    assert!((t32 - t64).abs() <= 0.02 * t64, "{t32} vs {t64}");
}

fn refusal(text: &str) -> String {
    let sc = Scenario::from_toml_str(text).unwrap();
    sc.core_controller().unwrap_err().to_string()
}

#[test]
fn what_the_core_has_no_step_for_is_refused_by_key() {
    let err = scenario("quanser_rfl.toml")
        .core_controller()
        .unwrap_err()
        .to_string();
    assert!(err.contains("`ism`"), "{err}");
    let base = "name = \"x\"\nduration_s = 1.0\n";
    let cases = [
        ("[controller]\nkind = \"lqr\"\n", "controller.kind"),
        ("[ampc]\nu_max_nm = 2.0\n", "ampc.u_min_nm"),
        ("[ampc]\nhorizon = \"dense\"\nnp = 100\n", "ampc.horizon"),
        ("[ampc]\nnc = 20\n", "ampc.nc"),
        ("[estimator]\nkind = \"ekf\"\n", "estimator"),
    ];
    for (table, key) in cases {
        let err = refusal(&format!("{base}{table}"));
        assert!(err.contains(key), "{table}: {err}");
    }
}

#[test]
fn the_vendored_core_is_every_source_of_the_core() {
    let mut on_disk: Vec<String> = std::fs::read_dir("../flexlink-core/src")
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    on_disk.sort();
    let mut vendored: Vec<String> = core_source_names().map(str::to_string).collect();
    vendored.sort();
    assert_eq!(vendored, on_disk);
}

#[test]
fn a_replay_names_the_column_or_row_it_cannot_read() {
    let dir = tempfile::tempdir().unwrap();
    let names: Vec<String> = ["theta", "q", "theta_dot", "q_dot"]
        .map(String::from)
        .to_vec();
    let write = |text: &str| {
        let path = dir.path().join("trajectory.csv");
        std::fs::write(&path, text).unwrap();
        path
    };
    let head = "t,theta,q,theta_dot,q_dot";
    let missing = read_replay(&write("t,theta,q\n0,1,2\n"), &names).unwrap_err();
    assert!(missing.contains("no column `theta_dot`"), "{missing}");
    let bad = read_replay(
        &write(&format!("{head}\n0,1,2,0,0\n0.1,nan,2,0,0\n")),
        &names,
    )
    .unwrap_err();
    assert!(bad.contains("row 3, column `theta`"), "{bad}");
    let back = read_replay(&write(&format!("{head}\n0,1,2,0,0\n0,1,2,0,0\n")), &names).unwrap_err();
    assert!(back.contains("time must increase"), "{back}");
    let more = read_replay(&write(&format!("{head},q2\n0,1,2,0,0,3\n")), &names).unwrap_err();
    assert!(more.contains("column `q2`"), "{more}");
    let ok: Replay = read_replay(
        &write(&format!("{head},u\n0,1,2,0,0,9\n0.1,3,4,5,6,9\n")),
        &names,
    )
    .unwrap();
    assert_eq!((ok.len(), ok.state(1)), (2, &[3.0, 4.0, 5.0, 6.0][..]));
    // The host's lines are one per sample.
    let sc = scenario("paper_case3.toml");
    let core = sc.core_controller().unwrap();
    let rest = Replay {
        t: vec![0.0, 0.001],
        states: vec![0.0; 8],
        n_states: 4,
    };
    let lines = core.host_lines(Precision::F32, &rest).unwrap();
    assert_eq!(lines.lines().count(), 2, "{lines}");
}
