//! The sliding-mode layer: exactness without disturbance, disturbance rejection,
//! chattering of the sign law, model mismatch, and bad input.

use flexlink::control::GainCheck;
use flexlink::control::{IsmLaw, SuperTwistingForm};
use flexlink::metrics::{Metrics, max_abs_deviation};
use flexlink::scenario::{PAPER_SCENARIOS, Scenario};
use flexlink::sim::Trajectory;
use flexlink::studies::paper::ROBUST_SCENARIOS;

fn shipped(file: &str) -> Scenario {
    let (_, text) = ROBUST_SCENARIOS
        .iter()
        .find(|(f, _)| *f == file)
        .expect("shipped scenario");
    Scenario::from_toml_str(text).unwrap()
}

fn nominal_run() -> Trajectory {
    let s = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).unwrap();
    s.run(&mut |_| {}).unwrap()
}

/// `(max |theta - theta_nom|, max |q - q_nom|)`.
fn deviation(run: &Trajectory, nominal: &Trajectory) -> (f64, f64) {
    (
        max_abs_deviation(&run.theta(), &nominal.theta()),
        max_abs_deviation(&run.q(), &nominal.q()),
    )
}

#[test]
fn without_disturbance_s_stays_at_rounding_level() {
    let mut s = shipped("robust_stismc_eq35.toml");
    s.disturbances.clear();
    let traj = s.run(&mut |_| {}).unwrap();
    let m = Metrics::of(&traj, s.reference.theta_rad);
    // s accumulates one-step prediction errors of the same RK4 on the same model:
    // only rounding, ~1e-16 per step over 1e4 steps.
    assert!(m.max_abs_s < 1e-11, "max |s| = {:e}", m.max_abs_s);
    let u_nom_peak = traj.u_nom.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let u_ism_peak = traj.u_ism.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(u_ism_peak < 1e-6 * u_nom_peak, "u_ism {u_ism_peak:e}");
    // And the run is the nominal one.
    let (dt, dq) = deviation(&traj, &nominal_run());
    assert!(dt < 1e-9 && dq < 1e-9);
}

fn with_gains(mut s: Scenario, form: SuperTwistingForm, alpha: f64, lambda: f64) -> Scenario {
    let mut cfg = s.ism.clone().unwrap();
    cfg.law = IsmLaw::SuperTwisting {
        form,
        alpha,
        lambda,
    };
    s.ism = Some(cfg);
    s
}

#[test]
fn stismc_rejects_the_sine_disturbance() {
    let nominal = nominal_run();
    let open = deviation(
        &shipped("robust_disturbed.toml").run(&mut |_| {}).unwrap(),
        &nominal,
    );

    // Eq. (34) with the paper's gains meets the rate condition (alpha = 5 > 2.51).
    let eq34 = shipped("robust_stismc_eq34.toml");
    let eq34_run = eq34.run(&mut |_| {}).unwrap();
    let d34 = deviation(&eq34_run, &nominal);

    // Eq. (35) with the gains the guidance proposes from the nominal run.
    let eq35 = shipped("robust_stismc_eq35.toml");
    let check = GainCheck::assess(
        &eq35.ism.as_ref().unwrap().law,
        eq35.perturbation_bounds(&nominal),
    );
    assert!(
        !check.necessary_condition_holds,
        "paper gains in Eq. (35) form should fail"
    );
    let p = check.proposed.unwrap();
    let proposed = with_gains(eq35.clone(), SuperTwistingForm::Eq35, p.alpha, p.lambda);
    let d35 = deviation(&proposed.run(&mut |_| {}).unwrap(), &nominal);

    // Measured: about 5000x (Eq. 34) and 3700x (Eq. 35, proposed) closer to nominal
    // than no compensation; the bound is the 100x.
    for (name, d) in [("eq34", d34), ("eq35 proposed", d35)] {
        assert!(
            open.0 > 100.0 * d.0,
            "{name}: theta {:e} vs open {:e}",
            d.0,
            open.0
        );
        assert!(
            open.1 > 100.0 * d.1,
            "{name}: q {:e} vs open {:e}",
            d.1,
            open.1
        );
    }

    // u_ism tracks -v after the first instants (0.1 s): within 10 % of the amplitude.
    let tracking = eq34_run
        .t
        .iter()
        .zip(eq34_run.u_ism.iter().zip(&eq34_run.disturbance))
        .filter(|(t, _)| **t > 0.1)
        .map(|(_, (u, v))| (u + v).abs())
        .fold(0.0, f64::max);
    assert!(tracking < 0.04, "max |u_ism + v| = {tracking}");

    // Eq. (35) with the paper's gains: alpha = 5 is below the rate C = 18 that s sees;
    // z cannot follow, s grows to ~0.9 and the deviation is that of no compensation.
    let weak = eq35.run(&mut |_| {}).unwrap();
    let d_weak = deviation(&weak, &nominal);
    assert!(d_weak.0 > 0.5 * open.0, "{:e} vs {:e}", d_weak.0, open.0);
    assert!(Metrics::of(&weak, eq35.reference.theta_rad).max_abs_s > 0.1);
}

#[test]
fn sign_law_chatters_an_order_of_magnitude_more() {
    let nominal = nominal_run();
    let open = deviation(
        &shipped("robust_disturbed.toml").run(&mut |_| {}).unwrap(),
        &nominal,
    );
    let st = shipped("robust_stismc_eq34.toml");
    let sign = shipped("robust_sign.toml");
    let (st_run, sign_run) = (st.run(&mut |_| {}).unwrap(), sign.run(&mut |_| {}).unwrap());
    // Comparable tracking: both at least 10x closer to nominal than no compensation.
    for run in [&st_run, &sign_run] {
        let d = deviation(run, &nominal);
        assert!(open.0 > 10.0 * d.0 && open.1 > 10.0 * d.1);
    }
    let tv = |r: &Trajectory| Metrics::of(r, st.reference.theta_rad).ism_total_variation_per_s;
    // Measured: about 570 vs 8.8 N m/s.
    assert!(
        tv(&sign_run) > 10.0 * tv(&st_run),
        "{} vs {}",
        tv(&sign_run),
        tv(&st_run)
    );
}

#[test]
fn inertia_mismatch_stays_close_to_nominal_with_stismc() {
    let nominal = nominal_run();
    let with = shipped("robust_mismatch_stismc.toml");
    assert!((with.plant.coefficients().rigid_inertia - 0.156).abs() < 1e-12);
    assert!((with.model.coefficients().rigid_inertia - 0.13).abs() < 1e-12);
    let d_with = deviation(&with.run(&mut |_| {}).unwrap(), &nominal);
    let d_without = deviation(
        &shipped("robust_mismatch_none.toml")
            .run(&mut |_| {})
            .unwrap(),
        &nominal,
    );
    // Measured: 7.4e-5 rad and 3.1e-5 with STISMC, 3.7e-4 and 1.3e-4 without. A J error
    // is matched, but its equivalent disturbance (~ -dJ theta_dd) jumps with the torque
    // at the start, faster than alpha = 5 lets z follow: the deviation is made in the
    // first 0.2 s, hence a factor ~5 over the run, not ~5000. Bound: 1e-3 rad, and
    // better than without.
    assert!(d_with.0 < 1e-3 && d_with.1 < 1e-3, "{d_with:?}");
    assert!(d_with.0 < 0.5 * d_without.0 && d_with.1 < 0.5 * d_without.1);
}

fn error_of(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn bad_sliding_mode_input_names_the_field() {
    let with_ism = |ism: &str| format!("[ism]\n{ism}\n");
    assert!(error_of(&with_ism("kind = \"twisting\"")).contains("kind"));
    assert!(error_of(&with_ism("kind = \"sign\"\nf = [0.0, 1.0, 1.0]")).contains("ism.f"));
    // F = [1, 0, 0, 0] sees only theta, whose row of g is zero: F g = 0.
    let singular = error_of(&with_ism(
        "kind = \"super-twisting\"\nf = [1.0, 0.0, 0.0, 0.0]",
    ));
    assert!(
        singular.contains("ism.f") && singular.contains("F g"),
        "{singular}"
    );
    assert!(error_of(&with_ism("kind = \"super-twisting\"\nalpha = -5.0")).contains("ism.alpha"));
    assert!(error_of(&with_ism("kind = \"super-twisting\"\nlambda = nan")).contains("ism.lambda"));
    assert!(error_of(&with_ism("kind = \"sign\"\nalpha = 5.0")).contains("ism.alpha"));
    assert!(error_of(&with_ism("kind = \"super-twisting\"\nform = \"eq36\"")).contains("form"));
    let sine = |amp: &str| {
        format!("[[disturbance]]\nkind = \"sine\"\namplitude_nm = {amp}\nfrequency_hz = 1.0\n")
    };
    assert!(error_of(&sine("inf")).contains("disturbance[0].amplitude_nm"));
    assert!(error_of("[[disturbance]]\nkind = \"chirp\"\n").contains("chirp"));
    assert!(
        error_of(&format!(
            "{}{}",
            sine("0.4"),
            "[[disturbance]]\nkind = \"noise\"\nstd_nm = 0.1\nbandwidth_hz = -1.0\n"
        ))
        .contains("disturbance[1].bandwidth_hz")
    );
}
