//! Your own controller on flexlink's plant, through the `Controller` trait: a PD on the
//! hub angle with strain (tip) feedback, against the paper's AMPC on the same manoeuvre.
//!
//!     cargo run --release --example custom_controller

use flexlink::control::{Command, ControlError, Controller};
use flexlink::metrics::Metrics;
use flexlink::model::FlexibleLink;
use flexlink::scenario::Scenario;
use flexlink::sim::{DisturbanceSignal, simulate};

/// `u = kp (theta_ref - theta) - kd theta_dot - k_tip w(L)`: state in, torque out.
struct TipFeedbackPd {
    plant: FlexibleLink,
    theta_ref: f64,
    kp: f64,
    kd: f64,
    k_tip: f64,
}

impl Controller for TipFeedbackPd {
    fn control(&mut self, _t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let n = self.plant.n_coords();
        let (theta, theta_dot) = (x[0], x[n]);
        let tip = self.plant.tip_deflection(x);
        Ok(Command {
            u_nom: self.kp * (self.theta_ref - theta) - self.kd * theta_dot - self.k_tip * tip,
            ..Command::default()
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::from_toml_str(include_str!("../../../scenarios/paper_case3.toml"))?;
    let theta_ref = scenario.reference.theta_rad;
    let mut pd = TipFeedbackPd {
        plant: scenario.plant.clone(),
        theta_ref,
        kp: 0.6,
        kd: -0.35,
        k_tip: -5.0,
    };
    let mut no_disturbance = DisturbanceSignal::new(&[], scenario.settings.step_s);
    let mine = simulate(
        &scenario.plant,
        &mut pd,
        &mut no_disturbance,
        &scenario.initial_state,
        &scenario.settings,
        &mut |_| {},
    )?;
    let ampc = scenario.run(&mut |_| {})?;
    for (name, traj) in [("tip-feedback PD", &mine), ("paper's AMPC", &ampc)] {
        let m = Metrics::of(traj, theta_ref);
        println!(
            "{name:>16}: settles in {:.2} s, overshoot {:.2} %, max |tip| {:.1} mm, peak torque {:.2} N m",
            m.settling_time_s.unwrap_or(f64::NAN),
            m.overshoot_pct.unwrap_or(0.0),
            1e3 * m.max_abs_tip_m,
            m.max_abs_u
        );
    }
    Ok(())
}
