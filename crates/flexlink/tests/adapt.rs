//! `[estimator] adapt`: the EKF estimates scenario keys while the loop runs, and the
//! controllers follow its model. Checked against the truth the simulation knows (the
//! payload the plant took on, the disturbance it was given), against the filter's own
//! claim about its error (NEES), and against the fixed-model controller.

use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;
use rayon::prelude::*;

/// The identified Quanser arm (encoder + strain, EKF, STISMC), in a simulation.
const IDENTIFIED: &str = include_str!("../../../scenarios/quanser_rfl_identified.toml");
const PAYLOAD: &str = include_str!("../../../scenarios/quanser_rfl_payload.toml");

/// The payload joins at this time, mid-move (the hub settles at 1.4 s).
const PAYLOAD_AT_S: f64 = 0.5;
/// An estimate is locked once it stays within 5 % of the truth this long (s): two
/// periods of the loaded arm's flexible mode (4.4 Hz with 50 g).
const LOCK_S: f64 = 0.5;

/// The encoder of the Monte Carlo: 2^22 counts per revolution (1.5 urad), so that its
/// quantization is the white noise of variance `Delta^2 / 12` the EKF assumes. With the
/// rig's 4096 counts it is not: at rest the rounding error is constant, and the tip-mass
/// estimate of a 70 g payload settles 5 % low, 8 of its standard deviations away.
const FINE_COUNTS: u64 = 4_194_304;

/// The identified arm (its encoder [`FINE_COUNTS`]), `seconds` long, with a payload of `payload_kg` from
/// [`PAYLOAD_AT_S`] (none if 0), noise seed `seed`, and `estimator` added to its
/// `[estimator]` table.
fn arm(seconds: f64, payload_kg: f64, seed: u64, estimator: &str) -> Scenario {
    let mut text = IDENTIFIED
        .replace("duration_s = 5.0", &format!("duration_s = {seconds}"))
        .replace("seed = 1", &format!("seed = {seed}"))
        .replace(
            "counts_per_rev = 4096",
            &format!("counts_per_rev = {FINE_COUNTS}"),
        )
        .replace(
            "torque_noise_nm = 0.0021",
            &format!("torque_noise_nm = 0.0021\n{estimator}"),
        );
    if payload_kg > 0.0 {
        text.push_str(&format!(
            "\n[[disturbance]]\nkind = \"payload-step\"\nt_s = {PAYLOAD_AT_S}\ntip_mass_kg = {payload_kg}\n"
        ));
    }
    Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

const TIP_MASS: &str = "adapt = [\"plant.tip_mass_kg\"]\n\
    adapt_std = { plant.tip_mass_kg = 0.05 }\n\
    adapt_noise = { plant.tip_mass_kg = 0.0005 }\n";

/// What one draw of the payload step shows: how long the estimate took to come within
/// 5 % of the truth and stay there to the end (s after the step; `None`: never), the
/// NEES `(p - p_true)^2 / sigma^2` at the end, and whether any estimate left its bounds.
struct Draw {
    settle_s: Option<f64>,
    final_nees: f64,
    out_of_bounds: bool,
}

fn draw(payload_kg: f64, seed: u64) -> Draw {
    let s = arm(4.0, payload_kg, seed, TIP_MASS);
    let traj = s.run(&mut |_| {}).unwrap();
    assert_eq!(traj.parameter_names, ["plant.tip_mass_kg"]);
    let (p, std) = traj.parameter_component(0);
    let bounds = s.estimator.as_ref().unwrap().adapt[0].bounds;
    let within = |v: f64| (v - payload_kg).abs() <= 0.05 * payload_kg;
    // Locked: within 5 % and staying there for the next LOCK_S.
    let hold = (LOCK_S / s.settings.step_s).round() as usize;
    let settle_s = (0..p.len().saturating_sub(hold))
        .filter(|&k| traj.t[k] >= PAYLOAD_AT_S)
        .find(|&k| p[k..=k + hold].iter().all(|v| within(*v)))
        .map(|k| traj.t[k] - PAYLOAD_AT_S);
    let end = p.len() - 1;
    Draw {
        settle_s,
        final_nees: ((p[end] - payload_kg) / std[end]).powi(2),
        out_of_bounds: p.iter().any(|v| *v < bounds.0 || *v > bounds.1),
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// 100 draws: payloads 20..80 g, a noise seed each. The estimate must come within 5 %
/// of the truth and stay there; its error must be as large as its covariance says (the
/// NEES of a consistent one-parameter filter is chi-square with 1 degree of freedom:
/// below 3.84 in 95 % of draws, a band of 90-99 % allowing the draws' own scatter, a
/// binomial standard deviation of 2.2 %); the projection keeps it inside its bounds.
#[test]
fn a_monte_carlo_of_payload_steps_finds_the_tip_mass() {
    let draws: Vec<(f64, Draw)> = (0..100u64)
        .into_par_iter()
        .map(|i| {
            let payload = 0.02 + 0.06 * (i as f64 + 0.5) / 100.0;
            (payload, draw(payload, 1000 + i))
        })
        .collect();
    let mut settle: Vec<f64> = draws
        .iter()
        .map(|(m, d)| {
            d.settle_s
                .unwrap_or_else(|| panic!("{m} kg: never locked within 5 %"))
        })
        .collect();
    settle.sort_by(f64::total_cmp);
    let (median, p95) = (percentile(&settle, 0.5), percentile(&settle, 0.95));
    let consistent = draws.iter().filter(|(_, d)| d.final_nees <= 3.84).count();
    eprintln!(
        "time to within 5 %: median {median:.3} s, p95 {p95:.3} s; NEES <= 3.84 in \
         {consistent} of 100 draws"
    );
    // Three periods of the loaded arm's slowest mode (4.4 Hz with 50 g: 0.23 s each)
    // for the median, a second for nearly all.
    assert!(median <= 0.7, "median {median} s");
    assert!(p95 <= 1.5, "p95 {p95} s");
    assert!((90..=99).contains(&consistent), "{consistent} of 100");
    assert!(draws.iter().all(|(_, d)| !d.out_of_bounds));
}

/// RMS of the tip deflection from `from_s` on (m).
fn tip_rms(traj: &Trajectory, from_s: f64) -> f64 {
    let tips: Vec<f64> = (0..traj.len())
        .filter(|&k| traj.t[k] >= from_s)
        .map(|k| traj.tip_deflection[k])
        .collect();
    (tips.iter().map(|v| v * v).sum::<f64>() / tips.len() as f64).sqrt()
}

/// With 80 g joining mid-move, the AMPC that follows the estimate rings less after the
/// change than the one that keeps the bare arm's model; with nothing changing, adapting
/// costs nothing (within 2 % of the fixed AMPC's tip RMS, the bound).
#[test]
fn the_self_calibrating_ampc_follows_a_payload_and_costs_nothing_without_one() {
    let run =
        |payload: f64, estimator: &str| arm(4.0, payload, 7, estimator).run(&mut |_| {}).unwrap();
    let (fixed, adapted) = (run(0.08, ""), run(0.08, TIP_MASS));
    let mut told = arm(4.0, 0.08, 7, "");
    told.oracle = true;
    let oracle = told.run(&mut |_| {}).unwrap();
    let after = |t: &Trajectory| tip_rms(t, PAYLOAD_AT_S);
    let (f, a, o) = (after(&fixed), after(&adapted), after(&oracle));
    eprintln!(
        "80 g at {PAYLOAD_AT_S} s: tip RMS after it {:.3} mm fixed, {:.3} mm adapted, \
         {:.3} mm oracle",
        1e3 * f,
        1e3 * a,
        1e3 * o
    );
    assert!(a < f, "adapted {a} m vs fixed {f} m");
    // The bound: within 1.2x of the controller told the payload when it joins.
    assert!(a <= 1.2 * o, "adapted {a} m vs oracle {o} m");
    let (fixed, adapted) = (run(0.0, ""), run(0.0, TIP_MASS));
    let (f, a) = (tip_rms(&fixed, 0.0), tip_rms(&adapted, 0.0));
    eprintln!(
        "no payload: tip RMS {:.4} mm fixed, {:.4} mm adapted",
        1e3 * f,
        1e3 * a
    );
    assert!((a / f - 1.0).abs() <= 0.02, "adapted {a} m vs fixed {f} m");
}

/// A constant torque on the hub is an input bias of `torque / k_u` volts: the adapted
/// `disturbance.input_bias` finds it (the arm without Coulomb friction, which at rest is
/// a second constant torque the bias would absorb), and the hub ends on its setpoint.
#[test]
fn the_input_bias_estimate_finds_a_constant_disturbance() {
    let text = IDENTIFIED
        .replace("duration_s = 5.0", "duration_s = 6.0")
        .replace(
            "coulomb_friction_nm = 0.013874989702926274",
            "coulomb_friction_nm = 0.0",
        )
        .replace(
            "torque_noise_nm = 0.0021",
            "torque_noise_nm = 0.0021\nadapt = [\"disturbance.input_bias\"]",
        )
        + "\n[[disturbance]]\nkind = \"step\"\ntime_s = 0.0\nsize_nm = 0.02\n";
    let s = Scenario::from_toml_str(&text).unwrap();
    let k_u = s.plant.coefficients().actuator.torque_per_input;
    let traj = s.run(&mut |_| {}).unwrap();
    let (bias, std) = traj.parameter_component(0);
    let end = bias.len() - 1;
    let truth = 0.02 / k_u;
    eprintln!(
        "input bias {:.5} +- {:.5} V, truth {truth:.5} V",
        bias[end], std[end]
    );
    // Three standard deviations of the filter's own claim, and 5 % of the truth.
    assert!(
        (bias[end] - truth).abs() <= (3.0 * std[end]).max(0.05 * truth),
        "{} vs {truth}",
        bias[end]
    );
    let theta = traj.state(end)[0];
    assert!(
        (theta - s.reference.theta_rad).abs() <= 1e-3,
        "hub ends at {theta}"
    );
}

fn refusal(estimator: &str, extra: &str) -> String {
    let text = IDENTIFIED.replace(
        "torque_noise_nm = 0.0021",
        &format!("torque_noise_nm = 0.0021\n{estimator}"),
    ) + extra;
    Scenario::from_toml_str(&text)
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn keys_the_filter_cannot_follow_are_refused_by_name() {
    for (estimator, extra, says) in [
        // A strain gain without a strain channel.
        (
            "adapt = [\"sensors.tip.gain\"]",
            "",
            "`sensors.tip.gain` is unobservable: the filter reads no \"tip\" channel",
        ),
        // The beam's length bends every coefficient.
        ("adapt = [\"plant.beam.length_m\"]", "", "nonlinearly"),
        // The sliding-mode gains are not in the filter's world.
        ("adapt = [\"ism.alpha\"]", "", "`ism.alpha` is unobservable"),
        (
            "adapt = [\"plant.tip_mass_kg\"]",
            "",
            "estimator.adapt_std.plant.tip_mass_kg",
        ),
        (
            "adapt = [\"disturbance.input_bias\"]\nadapt_noise = { plant.ei = 1.0 }",
            "",
            "estimator.adapt_noise.plant.ei",
        ),
        (
            "adapt = [\"disturbance.input_bias\"]\nadapt_bounds = { disturbance.input_bias = [1.0, 2.0] }",
            "",
            "does not hold the scenario's value",
        ),
        (
            "adapt = [\"disturbance.input_bias\", \"disturbance.input_bias\"]",
            "",
            "listed twice",
        ),
        (
            "adapt = [\"plant.tip_mass_kg\"]\n\
             adapt_std = { plant.tip_mass_kg = 0.05, \"plant.tip_mass_kg\" = 0.05 }",
            "",
            "estimator.adapt_std.plant.tip_mass_kg`: is given twice",
        ),
        (
            "adapt = [\"disturbance.input_bias\"]\nadapt_freeze = -1.0",
            "",
            "estimator.adapt_freeze",
        ),
        // A guard rail without keys to guard is a mistake, not a no-op.
        (
            "adapt_freeze = 0.1",
            "",
            "`estimator.adapt_freeze`: applies to adapted keys",
        ),
        (
            "adapt = []\nadapt_std = { plant.tip_mass_kg = 0.05 }",
            "",
            "`estimator.adapt_std`: applies to adapted keys",
        ),
    ] {
        let e = refusal(estimator, extra);
        assert!(e.contains(says), "{estimator}: {e}");
    }
    let text = IDENTIFIED
        .replace(
            "kind = \"ekf\"",
            "kind = \"differentiator\"\nadapt = [\"disturbance.input_bias\"]",
        )
        .replace("torque_noise_nm = 0.0021", "");
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("estimator.adapt") && e.contains("ekf"), "{e}");
}

/// Offset-free on the identified arm under its own Coulomb friction (0.0139 N m): with
/// the input bias adapted the hub ends within 1 mrad of its setpoint (the bound;
/// one count of its 4096-count encoder is 1.53 mrad).
#[test]
fn with_the_input_bias_adapted_the_identified_arm_ends_on_its_setpoint() {
    let s = Scenario::from_toml_str(&IDENTIFIED.replace(
        "torque_noise_nm = 0.0021",
        "torque_noise_nm = 0.0021\nadapt = [\"disturbance.input_bias\"]",
    ))
    .unwrap();
    let traj = s.run(&mut |_| {}).unwrap();
    let theta = traj.state(traj.len() - 1)[0];
    let error = theta - s.reference.theta_rad;
    eprintln!("final hub error {:.3} mrad", 1e3 * error);
    assert!(error.abs() <= 1e-3, "{error} rad");
}

/// A per-key table may quote the key or nest it (TOML's dotted key, what `--set` writes):
/// both resolve to the same adapted key.
#[test]
fn a_quoted_key_and_a_dotted_key_are_the_same_key() {
    let with = |table: &str| {
        arm(
            1.0,
            0.0,
            1,
            &format!("adapt = [\"plant.tip_mass_kg\"]\nadapt_std = {table}"),
        )
        .estimator
        .unwrap()
        .adapt
    };
    let (dotted, quoted) = (
        with("{ plant.tip_mass_kg = 0.03 }"),
        with("{ \"plant.tip_mass_kg\" = 0.03 }"),
    );
    assert_eq!(dotted, quoted);
    assert_eq!(dotted[0].initial_std, 0.03);
}

/// The identified arm's EI drifting 19 % softer over a second mid-move (its clamped mode
/// 10 % lower): the adapted `plant.beam.ei` follows it to within three of its standard
/// deviations (or 5 %) of the truth, `0.81 EI`.
#[test]
fn the_ei_estimate_follows_a_stiffness_drift() {
    let text = IDENTIFIED
        .replace("duration_s = 5.0", "duration_s = 6.0")
        .replace(
            "torque_noise_nm = 0.0021",
            "torque_noise_nm = 0.0021\nadapt = [\"plant.beam.ei\"]",
        )
        + "\n[[disturbance]]\nkind = \"stiffness-drift\"\nt_s = 0.5\nduration_s = 1.0\nfraction = -0.19\n";
    let s = Scenario::from_toml_str(&text).unwrap();
    let ei = s.estimator.as_ref().unwrap().adapt[0].nominal;
    let traj = s.run(&mut |_| {}).unwrap();
    let (p, std) = traj.parameter_component(0);
    let end = p.len() - 1;
    let truth = 0.81 * ei;
    eprintln!(
        "EI {:.5} +- {:.5}, truth {truth:.5} N m^2",
        p[end], std[end]
    );
    assert!(
        (p[end] - truth).abs() <= (3.0 * std[end]).max(0.05 * truth),
        "{} vs {truth}",
        p[end]
    );
}

/// `adapt_freeze`: with a walk fast enough to follow a change (0.005 kg/√s), the tip
/// mass wanders at rest, where nothing shows it (the rig's own scenario: 80 g settles
/// near 95 g by 8 s); frozen below 0.002 noise deviations of excitation it is held once
/// the arm rests, exactly, its standard deviation too, and stays within 5 % of the truth.
#[test]
fn a_frozen_estimate_holds_while_the_arm_rests() {
    let payload = include_str!("../../../scenarios/quanser_rfl_payload.toml")
        .replace("duration_s = 5.0", "duration_s = 8.0")
        .replace("plant.tip_mass_kg = 0.0005", "plant.tip_mass_kg = 0.005");
    let run = |freeze: &str| {
        let text = payload.replace(
            "adapt = [\"plant.tip_mass_kg\"]",
            &format!("adapt = [\"plant.tip_mass_kg\"]\nadapt_freeze = {freeze}"),
        );
        let s = Scenario::from_toml_str(&text).unwrap();
        let traj = s.run(&mut |_| {}).unwrap();
        let rest = traj.t.iter().position(|t| *t >= 3.0).unwrap();
        let (p, std) = traj.parameter_component(0);
        (p[rest..].to_vec(), std[rest..].to_vec())
    };
    let (wandering, _) = run("0.0");
    let (held, held_std) = run("0.002");
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    eprintln!(
        "at rest: the estimate spans {:.4} kg unfrozen, {:.4} kg frozen at {:.4} kg",
        spread(&wandering),
        spread(&held),
        held[0]
    );
    assert!(spread(&wandering) > 0.01, "{}", spread(&wandering));
    assert_eq!(spread(&held), 0.0);
    assert_eq!(spread(&held_std), 0.0);
    assert!((held[0] - 0.08).abs() <= 0.05 * 0.08, "{} kg", held[0]);
}

/// `adapt_reset_s`: at the scheduled sample the tip mass's std returns to its start
/// (0.05 kg; at rest the update barely informs, so it is read back to 1 %), the
/// estimate does not jump, and the run is the same bit for bit until then.
#[test]
fn a_scheduled_reset_returns_the_keys_covariance_to_its_start() {
    let base = Scenario::from_toml_str(PAYLOAD).unwrap();
    let text = PAYLOAD.replace(
        "adapt = [\"plant.tip_mass_kg\"]",
        "adapt = [\"plant.tip_mass_kg\"]\nadapt_reset_s = [3.0]",
    );
    let reset = Scenario::from_toml_str(&text).unwrap();
    let (a, b) = (
        base.run(&mut |_| {}).unwrap(),
        reset.run(&mut |_| {}).unwrap(),
    );
    let (pa, sa) = a.parameter_component(0);
    let (pb, sb) = b.parameter_component(0);
    let k = a.t.iter().position(|t| *t >= 3.0).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&pa[..k]), bits(&pb[..k]));
    assert_eq!(bits(&sa[..k]), bits(&sb[..k]));
    assert!(sa[k] < 0.005, "locked before the reset: {}", sa[k]);
    assert!(
        (sb[k] - 0.05).abs() <= 0.01 * 0.05,
        "std at the reset {}",
        sb[k]
    );
    assert!((pb[k] - pb[k - 1]).abs() < 1e-3, "the estimate jumped");
    for (estimator, says) in [
        ("adapt_reset_s = [2.0, 1.0]", "times must increase"),
        ("adapt_reset_s = [-1.0]", "estimator.adapt_reset_s"),
    ] {
        let text = PAYLOAD.replace(
            "adapt = [\"plant.tip_mass_kg\"]",
            &format!("adapt = [\"plant.tip_mass_kg\"]\n{estimator}"),
        );
        let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains(says), "{estimator}: {e}");
    }
}

/// The sliding-mode gain check reads `F g(x)` of the model the layer follows: at the
/// tip-mass estimate of each sample. At the last sample it equals `F g` of a scenario
/// built with that tip mass (to 1e-9 relative: the slopes are exact for an affine
/// key up to the affine test's own tolerance), and differs from the fixed model's.
#[test]
fn the_gain_check_reads_the_model_at_the_estimate() {
    let adapted = Scenario::from_toml_str(PAYLOAD).unwrap();
    let traj = adapted.run(&mut |_| {}).unwrap();
    let f = adapted.ism.as_ref().unwrap().f.clone();
    let fg = adapted.input_gains_along(&traj, &f);
    assert_eq!(fg.len(), traj.len());
    let end = traj.len() - 1;
    let mass = traj.parameter_component(0).0[end];
    assert!(mass > 0.05, "the estimate moved: {mass}");
    let plain: String = PAYLOAD
        .lines()
        .filter(|l| !l.starts_with("adapt"))
        .map(|l| {
            if l.starts_with("preset = \"quanser-rfl\"") {
                format!("{l}\ntip_mass_kg = {mass:?}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let at_estimate = Scenario::from_toml_str(&plain).unwrap();
    let want = at_estimate.input_gains_along(&traj, &f)[end];
    assert!(
        (fg[end] - want).abs() <= 1e-9 * want.abs(),
        "{} vs {want}",
        fg[end]
    );
    let fixed = Scenario::from_toml_str(
        &PAYLOAD
            .replace("adapt = [", "# adapt = [")
            .replace("adapt_std", "# adapt_std")
            .replace("adapt_noise", "# adapt_noise"),
    )
    .unwrap();
    let nominal = fixed.input_gains_along(&traj, &f)[end];
    assert!(
        (nominal - want).abs() > 0.01 * want.abs(),
        "the payload must matter: {nominal} vs {want}"
    );
}

/// The second Quanser rig (`scenarios/quanser_2dsfl_payload.toml`): 0.3 kg picked up by
/// the 2DSFL's inner stage at 0.5 s, announced by a covariance reset. The estimate is
/// within 5 % of the new 1.878 kg within 0.5 s (the lock time of the RFL's Monte Carlo
/// median) and inside its ±2σ band at the end; without the reset the filter, confident
/// after the first half second, stays more than 5 % off.
#[test]
fn the_2dsfl_stage_follows_an_announced_payload() {
    let text = include_str!("../../../scenarios/quanser_2dsfl_payload.toml");
    let s = Scenario::from_toml_str(text).unwrap();
    let traj = s.run(&mut |_| {}).unwrap();
    let (p, std) = traj.parameter_component(0);
    let truth = 1.878;
    let within = |v: f64| (v - truth).abs() <= 0.05 * truth;
    let lock = traj
        .t
        .iter()
        .zip(&p)
        .position(|(t, v)| *t >= 0.5 && within(*v))
        .map(|k| traj.t[k] - 0.5)
        .unwrap();
    assert!(lock <= 0.5, "locked {lock} s after the pick-up");
    let end = p.len() - 1;
    assert!(
        (p[end] - truth).abs() <= 2.0 * std[end],
        "{} ± {}",
        p[end],
        std[end]
    );
    let silent = Scenario::from_toml_str(&text.replace("adapt_reset_s = [0.5]", "")).unwrap();
    let (q, _) = silent.run(&mut |_| {}).unwrap().parameter_component(0);
    assert!(!within(q[end]), "without the reset: {}", q[end]);
}

/// The compare condition "payload change" (the paper's link, 50 g joining at 2 s, back
/// to 0 from 5 s with it): on the return move the self-calibrating AMPC's tip RMS is at
/// most 1.2x the oracle's and below the fixed model's (the bounds).
#[test]
fn the_return_move_with_the_payload_needs_the_estimate() {
    // The condition over compare's base, table by table (as `flexlink compare` merges).
    let mut table: toml::Table = include_str!("../../../scenarios/compare/base.toml")
        .parse()
        .unwrap();
    let condition: toml::Table =
        include_str!("../../../scenarios/compare/conditions/payload-change.toml")
            .parse()
            .unwrap();
    for (key, value) in condition {
        match (table.get_mut(&key), value) {
            (Some(toml::Value::Table(mine)), toml::Value::Table(theirs)) => mine.extend(theirs),
            (_, value) => {
                table.insert(key, value);
            }
        }
    }
    let base = toml::to_string(&table).unwrap();
    let ampc = "[ampc]\nnp = 2000\nnc = 2\nq_weights = [10.0, 5000.0]\nr_weight = 10.0\n";
    let tip_rms_after_return = |extra_estimator: &str, controller: &str| {
        let text = base.replace(
            "torque_noise_nm = 0.0024",
            &format!("torque_noise_nm = 0.0024\n{extra_estimator}"),
        ) + ampc
            + controller;
        let s = Scenario::from_toml_str(&text).unwrap();
        let traj = s.run(&mut |_| {}).unwrap();
        let tip: Vec<f64> = (traj.t.iter().zip(&traj.tip_deflection))
            .filter(|(t, _)| **t >= 5.0)
            .map(|(_, w)| *w)
            .collect();
        (tip.iter().map(|w| w * w).sum::<f64>() / tip.len() as f64).sqrt()
    };
    let fixed = tip_rms_after_return("", "");
    let adapted = tip_rms_after_return(
        "adapt = [\"plant.tip_mass_kg\"]\nadapt_std = { plant.tip_mass_kg = 0.05 }\n\
         adapt_noise = { plant.tip_mass_kg = 0.002 }",
        "",
    );
    let oracle = tip_rms_after_return("", "[controller]\nkind = \"ampc\"\noracle = true\n");
    println!("tip RMS after the return: fixed {fixed}, adapted {adapted}, oracle {oracle} m");
    assert!(adapted <= 1.2 * oracle, "{adapted} vs oracle {oracle}");
    assert!(adapted < fixed, "{adapted} vs fixed {fixed}");
}
