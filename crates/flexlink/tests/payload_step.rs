//! `[[disturbance]] kind = "payload-step"`: the true plant's tip mass changes at `t_s`
//! and the controller's model does not. Checked against the linear analysis of each
//! plant (the free vibration rings at the eigenfrequency of whichever plant is in force)
//! and against the scenario's own rules (refusals by name, the model untouched).

use flexlink::control::OpenLoop;
use flexlink::model::{BeamParameters, FlexibleLink, MAX_STATES};
use flexlink::numerics::eigenvalues;
use flexlink::scenario::Scenario;
use flexlink::sim::{DisturbanceSignal, PlantChange, SimSettings, Trajectory, simulate_into};
use nalgebra::DMatrix;

/// Quanser's link with one mode and a tip mass, undamped and frictionless so that a
/// free vibration rings on around zero (its angular momentum has nowhere to go).
fn quanser(tip_mass_kg: f64) -> FlexibleLink {
    let beam = BeamParameters {
        modes: 1,
        tip_mass_kg,
        damping_ratio: 0.0,
        viscous_friction: 0.0,
        ..BeamParameters::quanser_rfl()
    };
    FlexibleLink::new(beam.coefficients().unwrap()).unwrap()
}

/// The flexible mode's damped frequency (Hz) from the plant linearized at rest.
fn ringing_hz(plant: &FlexibleLink) -> f64 {
    let n = plant.n_states();
    let (mut a, mut b) = ([0.0; MAX_STATES * MAX_STATES], [0.0; MAX_STATES]);
    plant.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b).unwrap();
    let m = DMatrix::from_row_slice(n, n, &a[..n * n]);
    let e = eigenvalues(&m).unwrap();
    e.iter().map(|z| z.im.abs()).fold(0.0, f64::max) / (2.0 * std::f64::consts::PI)
}

/// The mean frequency (Hz) of `q`'s oscillation over `t` in `[from, to)`, from its
/// upward zero crossings (linearly interpolated).
fn crossing_hz(traj: &Trajectory, from: f64, to: f64) -> f64 {
    let q: Vec<f64> = (0..traj.len()).map(|k| traj.state(k)[1]).collect();
    let mut ups = Vec::new();
    for k in 1..q.len() {
        let (t0, t1) = (traj.t[k - 1], traj.t[k]);
        if t0 >= from && t1 < to && q[k - 1] < 0.0 && q[k] >= 0.0 {
            ups.push(t0 + (t1 - t0) * q[k - 1] / (q[k - 1] - q[k]));
        }
    }
    assert!(
        ups.len() >= 4,
        "too few crossings in [{from}, {to}): {}",
        ups.len()
    );
    (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0])
}

#[test]
fn the_free_vibration_rings_at_each_plants_frequency_either_side_of_the_step() {
    let (bare, loaded) = (quanser(0.0), quanser(0.05));
    let (f_bare, f_loaded) = (ringing_hz(&bare), ringing_hz(&loaded));
    // The payload lowers the mode by about a fifth: far beyond the tolerance below.
    assert!(f_loaded < 0.9 * f_bare, "{f_bare} Hz -> {f_loaded} Hz");
    let settings = SimSettings {
        step_s: 1e-3,
        duration_s: 6.0,
        divergence_bound: 1e3,
    };
    let mut disturbance =
        DisturbanceSignal::new(&[], settings.step_s).with_plant_changes(&[PlantChange {
            t_s: 3.0,
            plant: loaded.clone(),
        }]);
    // A small initial deflection, no input: the nonlinear terms are of its square.
    let mut x0 = vec![0.0; bare.n_states()];
    x0[1] = 1e-4;
    let mut traj = Trajectory::default();
    simulate_into(
        &bare,
        &mut OpenLoop(|_| 0.0),
        &mut disturbance,
        &x0,
        &settings,
        &mut |_| {},
        &mut traj,
    )
    .unwrap();
    // Interpolated crossings at 1 kHz of a ~5 Hz ringing are good to ~(dt/T)^2 ~ 1e-5,
    // the amplitude's nonlinearity to ~1e-8: 0.2 % is far above both and far below the
    // payload's shift.
    let before = crossing_hz(&traj, 0.5, 3.0);
    let after = crossing_hz(&traj, 3.5, 6.0);
    assert!(
        (before / f_bare - 1.0).abs() < 2e-3,
        "{before} Hz vs {f_bare} Hz"
    );
    assert!(
        (after / f_loaded - 1.0).abs() < 2e-3,
        "{after} Hz vs {f_loaded} Hz"
    );
}

const QUANSER: &str = include_str!("../../../scenarios/quanser_rfl.toml");

fn with_payload_step(extra: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(&format!(
        "{QUANSER}\n[[disturbance]]\nkind = \"payload-step\"\n{extra}"
    ))
    .map_err(|e| e.to_string())
}

#[test]
fn the_plant_changes_and_the_controllers_model_does_not() {
    let s = with_payload_step("t_s = 2.0\ntip_mass_kg = 0.05\n").unwrap();
    assert_eq!(s.plant_changes.len(), 1);
    assert_eq!(s.plant_changes[0].t_s, 2.0);
    assert_eq!(
        s.plant_changes[0].plant.coefficients().payload.mass_kg,
        0.05
    );
    assert_eq!(s.model.coefficients().payload.mass_kg, 0.0);
    assert!(s.disturbances.is_empty());
    // The run differs from the unchanged scenario from the first step integrated on the
    // new plant: the one after the sample at t_s.
    let plain = Scenario::from_toml_str(QUANSER).unwrap();
    let (a, b) = (plain.run(&mut |_| {}).unwrap(), s.run(&mut |_| {}).unwrap());
    let n = a.n_states;
    let first = a.states.iter().zip(&b.states).position(|(x, y)| x != y);
    let k_step = (2.0 / s.settings.step_s).round() as usize;
    assert_eq!(first.map(|i| i / n), Some(k_step + 1));
}

#[test]
fn a_bad_payload_step_is_refused_by_name() {
    for (extra, field) in [
        ("t_s = -1.0\ntip_mass_kg = 0.05\n", "disturbance[0].t_s"),
        (
            "t_s = 1.0\ntip_mass_kg = -0.05\n",
            "disturbance[0].tip_mass_kg",
        ),
        (
            "t_s = 1.0\ntip_mass_kg = nan\n",
            "disturbance[0].tip_mass_kg",
        ),
        ("t_s = 1.0\n", "tip_mass_kg"),
        ("t_s = 1.0\ntip_mass_kg = 0.05\nmass = 1\n", "mass"),
    ] {
        let e = with_payload_step(extra).unwrap_err();
        assert!(e.contains(field), "{extra:?}: {e}");
    }
}
