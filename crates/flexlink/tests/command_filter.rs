//! `[controller] command_filter_hz`: a first-order filter between the AMPC's move and
//! the plant, which the AMPC's prediction includes (issue 34). Checked against the
//! dense horizon (the slow oracle), against the same filter left out of the prediction
//! (the naive design the option replaces), and on the shipped Quanser scenario's
//! quiet-command metrics.

use flexlink::control::{Ampc, AmpcConfig, Command, ControlError, Controller, HorizonMethod};
use flexlink::metrics::Metrics;
use flexlink::model::{FlexibleLink, PAPER_DAMPING_RATIO};
use flexlink::scenario::Scenario;
use flexlink::sim::{DisturbanceSignal, SimSettings, Trajectory, simulate};

const STEP_S: f64 = 0.001;

fn paper() -> FlexibleLink {
    FlexibleLink::paper(PAPER_DAMPING_RATIO).unwrap()
}

fn filtered(hz: f64) -> AmpcConfig {
    AmpcConfig {
        sample_time_s: STEP_S,
        command_filter_hz: Some(hz),
        ..AmpcConfig::default()
    }
}

/// The unfiltered AMPC with the filter put after it, outside its prediction.
struct FilterAfter {
    ampc: Ampc,
    pole: f64,
    u: f64,
}

impl Controller for FilterAfter {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let _ = t_s;
        let v = self.ampc.step(x)?;
        self.u = self.pole * self.u + (1.0 - self.pole) * v;
        Ok(Command {
            u_nom: self.u,
            ..Command::default()
        })
    }
}

fn run(controller: &mut dyn Controller) -> Result<Trajectory, flexlink::sim::SimError> {
    let plant = paper();
    let settings = SimSettings {
        step_s: STEP_S,
        duration_s: 10.0,
        divergence_bound: 1e6,
    };
    simulate(
        &plant,
        controller,
        &mut DisturbanceSignal::none(),
        &vec![0.0; plant.n_states()],
        &settings,
        &mut |_| {},
    )
}

#[test]
fn fast_and_dense_horizons_agree_with_the_filter_state() {
    // The fast horizon exploits the incremental model's block structure; with the
    // filter the predicted state grows by one and the structure must still hold. The
    // dense textbook construction is the slow oracle.
    let make = |horizon| {
        Ampc::new(
            paper(),
            AmpcConfig {
                np: 500,
                horizon,
                ..filtered(5.0)
            },
        )
        .unwrap()
    };
    let mut closed_loop = make(HorizonMethod::Fast);
    let traj = run(&mut closed_loop).unwrap();
    let (mut fast, mut dense) = (make(HorizonMethod::Fast), make(HorizonMethod::Dense));
    for k in 0..300 {
        let (uf, ud) = (
            fast.step(traj.state(k)).unwrap(),
            dense.step(traj.state(k)).unwrap(),
        );
        // As for the unfiltered AMPC (tests/ampc.rs): a 2x2 move whose condition
        // number reaches ~1e6 at Np = 500.
        assert!(
            (uf - ud).abs() < 1e-7 * (1.0 + ud.abs()),
            "k = {k}: {uf} vs {ud}"
        );
        assert!((uf - traj.u_nom[k]).abs() < 1e-12 * (1.0 + uf.abs()));
    }
}

#[test]
fn the_prediction_that_includes_the_filter_beats_the_filter_left_out() {
    // At a 1 Hz corner the filter's lag (160 ms) is as long as the link's first period:
    // left out of the prediction, the AMPC pushes for a response the filter delays and
    // overshoots; included, it plans with the lag and does not.
    let hz = 1.0;
    let mut inside = Ampc::new(paper(), filtered(hz)).unwrap();
    let mut after = FilterAfter {
        ampc: Ampc::new(
            paper(),
            AmpcConfig {
                sample_time_s: STEP_S,
                ..AmpcConfig::default()
            },
        )
        .unwrap(),
        pole: filtered(hz).command_filter_pole(),
        u: 0.0,
    };
    let theta_ref = AmpcConfig::default().reference[0];
    let with = Metrics::of(&run(&mut inside).unwrap(), theta_ref);
    let o_with = with.overshoot_pct.unwrap();
    assert!(
        o_with < 1.0,
        "overshoot with the filter predicted: {o_with} %"
    );
    // Left out, the AMPC linearizes at and integrates a command the plant never
    // receives: it overshoots far more, or its horizon problem breaks down.
    match run(&mut after) {
        Ok(traj) => {
            let o_without = Metrics::of(&traj, theta_ref).overshoot_pct.unwrap();
            assert!(
                o_without > 2.0 * o_with.max(0.5),
                "overshoot with the filter predicted {o_with} %, left out {o_without} %"
            );
        }
        Err(e) => assert!(e.to_string().contains("Hessian"), "{e}"),
    }
}

fn quanser(edit: &str) -> Metrics {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    // The scenario has no [controller] table: the AMPC by default.
    assert!(!text.contains("[controller]"));
    let text = format!("{text}\n[controller]\n{edit}\n");
    let scenario = Scenario::from_toml_str(&text).unwrap();
    let traj = scenario.run(&mut |_| {}).unwrap();
    Metrics::of(&traj, scenario.reference.theta_rad)
}

#[test]
fn a_command_filter_quiets_the_quanser_command_without_slowing_the_move() {
    let plain = quanser("");
    let quiet = quanser("command_filter_hz = 10.0");
    let (tv_plain, tv_quiet) = (
        plain.u_total_variation_after_settling.unwrap(),
        quiet.u_total_variation_after_settling.unwrap(),
    );
    // A 10 Hz corner passes the 1.4 s move and halves (at least) what the encoder's
    // counts leave in the command.
    assert!(tv_quiet < 0.5 * tv_plain, "{tv_quiet} vs {tv_plain} V/s");
    let (ts_plain, ts_quiet) = (
        plain.settling_time_s.unwrap(),
        quiet.settling_time_s.unwrap(),
    );
    assert!(ts_quiet <= 1.05 * ts_plain, "{ts_quiet} vs {ts_plain} s");
    assert!(quiet.overshoot_pct.unwrap() < 0.1);
}

fn refusal(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn a_command_filter_is_refused_where_it_cannot_work() {
    let above = refusal("step_s = 0.001\n[controller]\ncommand_filter_hz = 600.0\n");
    assert!(
        above.contains("controller.command_filter_hz") && above.contains("Nyquist"),
        "{above}"
    );
    let negative = refusal("[controller]\ncommand_filter_hz = -1.0\n");
    assert!(
        negative.contains("controller.command_filter_hz"),
        "{negative}"
    );
    let lqr = refusal("[controller]\nkind = \"lqr\"\ncommand_filter_hz = 5.0\n");
    assert!(
        lqr.contains("controller.command_filter_hz") && lqr.contains("does not apply"),
        "{lqr}"
    );
    let constrained = refusal(
        "[controller]\ncommand_filter_hz = 5.0\n\
         [[ampc.constraint]]\noutput = \"tip\"\nmax = 0.01\n",
    );
    assert!(
        constrained.contains("controller.command_filter_hz") && constrained.contains("constraint"),
        "{constrained}"
    );
}
