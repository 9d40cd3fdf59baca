//! Metrics and tuning rules of moves that do not start at 0, and of regulation.

use flexlink::metrics::Metrics;
use flexlink::scenario::{ControllerKind, Scenario};
use flexlink::sim::Trajectory;

/// A one-mode trajectory whose hub angle is `theta` (everything else 0), 1 ms apart.
fn hub_path(theta: &[f64]) -> Trajectory {
    let n = theta.len();
    let mut states = vec![0.0; 4 * n];
    for (k, th) in theta.iter().enumerate() {
        states[4 * k] = *th;
    }
    Trajectory {
        n_states: 4,
        t: (0..n).map(|k| k as f64 * 1e-3).collect(),
        states,
        u_nom: vec![0.0; n],
        u_ism: vec![0.0; n],
        u: vec![0.0; n],
        disturbance: vec![0.0; n],
        s: vec![0.0; n],
        tip_deflection: vec![0.0; n],
        energy: vec![0.0; n],
        slack: vec![0.0; n],
        constraint_active: vec![false; n],
        estimates: Vec::new(),
        n_estimate: 0,
        ..Default::default()
    }
}

#[test]
fn overshoot_is_measured_in_the_direction_of_the_move() {
    // From 1.0 down to 0.5, never below it: no overshoot (it once read 100 %).
    let down: Vec<f64> = (0..=100).map(|k| 1.0 - 0.5 * (k as f64 / 100.0)).collect();
    assert_eq!(Metrics::of(&hub_path(&down), 0.5).overshoot_pct, Some(0.0));
    // Down to 0.45, then back to 0.5: 0.05 past a 0.5 rad move, 10 %.
    let mut past = down.clone();
    past.extend([0.45, 0.47, 0.5]);
    let m = Metrics::of(&hub_path(&past), 0.5);
    assert!((m.overshoot_pct.unwrap() - 10.0).abs() < 1e-9, "{m:?}");
    assert!((m.paper_overshoot_pct - 100.0 * 0.05 / std::f64::consts::TAU).abs() < 1e-9);
    // Up from -1.0 to -0.5 and beyond to -0.4: 0.1 past a 0.5 rad move, 20 %.
    let up: Vec<f64> = vec![-1.0, -0.7, -0.4, -0.5];
    let m = Metrics::of(&hub_path(&up), -0.5);
    assert!((m.overshoot_pct.unwrap() - 20.0).abs() < 1e-9, "{m:?}");
    // No move at all: no overshoot to speak of.
    assert_eq!(
        Metrics::of(&hub_path(&[0.3, 0.31, 0.3]), 0.3).overshoot_pct,
        None
    );
}

#[test]
fn a_move_back_towards_zero_with_the_lqr_does_not_overshoot() {
    let s = Scenario::from_toml_str(
        "name = \"back\"\nduration_s = 10.0\ninitial_state = [1.0, 0.0, 0.0, 0.0]\n\
         [reference]\ntheta_rad = 0.5\n[controller]\nkind = \"lqr\"\n",
    )
    .unwrap();
    let traj = s.run(&mut |_| {}).unwrap();
    let theta = traj.theta();
    let m = Metrics::of(&traj, s.reference.theta_rad);
    let lowest = theta.iter().copied().fold(f64::INFINITY, f64::min);
    // The metric agrees with the trajectory itself: past 0.5 by what it went below it.
    let expected = 100.0 * (0.5 - lowest).max(0.0) / 0.5;
    assert!((m.overshoot_pct.unwrap() - expected).abs() < 1e-9, "{m:?}");
    assert!(m.overshoot_pct.unwrap() < 50.0, "{m:?}");
}

#[test]
fn the_pd_rule_tunes_a_regulation_on_a_unit_step() {
    // theta_rad = 0 has no step for the rise-time rule: it once gave kp = inf.
    let s = Scenario::from_toml_str(
        "name = \"regulate\"\nduration_s = 2.0\ninitial_state = [0.2, 0.0, 0.0, 0.0]\n\
         [reference]\ntheta_rad = 0.0\n[controller]\nkind = \"pd\"\n",
    )
    .unwrap();
    let ControllerKind::Pd(pd) = &s.controller_choice.kind else {
        panic!("a PD");
    };
    assert!(pd.kp.is_finite() && pd.kp > 0.0, "{pd:?}");
    assert!(
        s.controller_choice
            .tuning
            .iter()
            .any(|l| l.contains("1 rad step")),
        "{:?}",
        s.controller_choice.tuning
    );
    // The same gains as the rule gives for a 1 rad move.
    let unit = Scenario::from_toml_str(
        "name = \"unit\"\nduration_s = 2.0\n[reference]\ntheta_rad = 1.0\n[controller]\nkind = \"pd\"\n",
    )
    .unwrap();
    let ControllerKind::Pd(unit_pd) = &unit.controller_choice.kind else {
        panic!("a PD");
    };
    assert_eq!(pd.kp, unit_pd.kp);
    // And the regulation converges towards 0.
    let traj = s.run(&mut |_| {}).unwrap();
    let last = traj.theta().last().copied().unwrap();
    assert!(last.abs() < 0.2, "{last}");
}
