//! The tuning rules of the baseline controllers, written down so that a comparison with
//! the AMPC can be judged fair: each baseline is tuned from the AMPC's own weights or
//! from the AMPC's measured closed-loop speed, never by hand.

use crate::control::linear::{SampledLink, close_loop, sampled_radius_and_modes};
use crate::control::{Ampc, AmpcConfig, ControlError, PdConfig, config_error};
use crate::model::FlexibleLink;
use crate::sim::{DisturbanceSignal, SimSettings, simulate};

/// `x` with `(1 + x) e^-x = level`: the time (in units of `1/omega`) at which a
/// critically damped second-order step response reaches `1 - level`.
fn critically_damped_time(level: f64) -> f64 {
    // Newton on g(x) = (1 + x) e^-x - level, g' = -x e^-x; start past the inflection.
    let mut x: f64 = 2.0;
    for _ in 0..60 {
        let e = (-x).exp();
        let step = ((1.0 + x) * e - level) / (-x * e);
        x -= step;
        if step.abs() < 1e-15 * x {
            break;
        }
    }
    x
}

/// `omega * t_r` of a critically damped second-order system, `t_r` its 10–90 % rise
/// time (3.3579).
pub fn critically_damped_rise() -> f64 {
    critically_damped_time(0.1) - critically_damped_time(0.9)
}

/// The 10–90 % rise time of `y` from `y[0]` towards `target`, interpolated between
/// samples; `None` if it never reaches 90 %.
pub fn rise_time(t: &[f64], y: &[f64], target: f64) -> Option<f64> {
    let y0 = *y.first()?;
    let crossing = |level: f64| {
        let at = y0 + level * (target - y0);
        let above = |v: f64| (v - at) * (target - y0).signum() >= 0.0;
        let k = y.iter().position(|v| above(*v))?;
        if k == 0 {
            return Some(t[0]);
        }
        let frac = (at - y[k - 1]) / (y[k] - y[k - 1]);
        Some(t[k - 1] + frac * (t[k] - t[k - 1]))
    };
    Some(crossing(0.9)? - crossing(0.1)?)
}

/// The step the bandwidth rule times when the scenario's own setpoint is 0 (rad).
pub const UNIT_STEP_RAD: f64 = 1.0;

/// The AMPC's closed-loop bandwidth: the `omega` of the critically damped second-order
/// system with the same 10–90 % rise time as the step response of the AMPC `cfg`
/// without its constraints (so that an actuator limit of the scenario does not change
/// the baselines' tuning) on its own model (nominal, undisturbed, from rest,
/// `duration_s` long), to the scenario's setpoint or, for a regulation, to
/// [`UNIT_STEP_RAD`].
pub fn ampc_bandwidth_rad_s(
    model: &FlexibleLink,
    cfg: &AmpcConfig,
    duration_s: f64,
) -> Result<f64, ControlError> {
    // A regulation (theta_ref = 0) has no step to time: the rule then times a unit step
    // (1 rad), the move a user would tune for when none is given.
    let theta_ref = if cfg.reference[0] == 0.0 {
        UNIT_STEP_RAD
    } else {
        cfg.reference[0]
    };
    let cfg = AmpcConfig {
        constraints: Default::default(),
        output_constraints: Vec::new(),
        reference: [theta_ref, cfg.reference[1]],
        ..cfg.clone()
    };
    let step_s = cfg.sample_time_s;
    let mut ampc = Ampc::new(model.clone(), cfg)?;
    let settings = SimSettings {
        step_s,
        duration_s,
        divergence_bound: crate::sim::DEFAULT_DIVERGENCE_BOUND,
    };
    let run = simulate(
        model,
        &mut ampc,
        &mut DisturbanceSignal::none(),
        &vec![0.0; model.n_states()],
        &settings,
        &mut |_| {},
    )
    .map_err(|e| config_error("bandwidth_rad_s", format!("the AMPC's step response: {e}")))?;
    let tr = rise_time(&run.t, &run.theta(), theta_ref).ok_or_else(|| {
        config_error(
            "bandwidth_rad_s",
            "the AMPC's step response does not rise to 90 % within the run: give kp and kd",
        )
    })?;
    Ok(critically_damped_rise() / tr)
}

/// PD gains that put the rigid-body poles of `J theta'' + b theta' = k_u u` (`J` the
/// inertia about the hub, `b` the hub friction plus a motor's back-EMF, `k_u` the torque
/// per unit input) at a double pole `-omega`: `kp = J omega^2 / k_u`,
/// `kd = (2 J omega - b) / k_u`.
pub fn pd_pole_placement(model: &FlexibleLink, omega_rad_s: f64) -> (f64, f64) {
    let j = model.hub_inertia();
    let b = model.hub_damping();
    let k_u = model.coefficients().actuator.torque_per_input;
    (
        j * omega_rad_s * omega_rad_s / k_u,
        (2.0 * j * omega_rad_s - b) / k_u,
    )
}

/// Grid of the strain-gain search: `±10^e` N m/m for `e` in `[-2, 4]`, 20 per decade.
const STRAIN_GRID: (i32, i32, f64) = (-40, 80, 20.0);

/// The strain gain that maximizes the least damping ratio of the closed loop's modes
/// (rigid-body and flexible alike, a real pole counting as 1), with `kp` and `kd` fixed,
/// on the loop sampled every `sample_time_s`: searched over a log grid of both signs,
/// 20 points per decade; the loop must stay stable. 0 if no gain does better.
pub fn max_damping_strain_gain(
    model: &FlexibleLink,
    kp: f64,
    kd: f64,
    sample_time_s: f64,
) -> Result<f64, ControlError> {
    let link = SampledLink::at_rest(model, sample_time_s)?;
    let damping = |k_strain: f64| -> Result<Option<f64>, ControlError> {
        let cfg = PdConfig {
            kp,
            kd,
            k_strain,
            theta_ref: 0.0,
        };
        let loop_ = close_loop(&link.a, &link.b, &cfg.state_gain(model)?);
        let (radius, modes) = sampled_radius_and_modes(&loop_, sample_time_s)?;
        let stable = radius < 1.0 - 1e-12;
        let least = modes
            .iter()
            .map(|m| m.damping_ratio)
            .fold(f64::INFINITY, f64::min);
        Ok(stable.then_some(least))
    };
    let (mut best, mut best_damping) = (0.0, damping(0.0)?.unwrap_or(f64::NEG_INFINITY));
    let (lo, hi, per_decade) = STRAIN_GRID;
    for e in lo..=hi {
        for sign in [1.0, -1.0] {
            let k = sign * 10f64.powf(e as f64 / per_decade);
            if let Some(d) = damping(k)?
                && d > best_damping
            {
                (best, best_damping) = (k, d);
            }
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn critically_damped_rise_time_matches_the_step_response() {
        // y = 1 - (1 + w t) e^{-w t} sampled finely, w = 2: its rise time times w.
        let w = 2.0;
        let t: Vec<f64> = (0..200_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| 1.0 - (1.0 + w * t) * (-w * t).exp())
            .collect();
        let tr = rise_time(&t, &y, 1.0).unwrap();
        // Linear interpolation on a 1e-4 s grid: error ~ (1e-4)^2 * y'' / y'.
        assert!((tr * w - critically_damped_rise()).abs() < 1e-6);
        assert!((critically_damped_rise() - 3.3579).abs() < 1e-4);
    }

    #[test]
    fn pd_pole_placement_puts_a_double_rigid_pole_at_omega() {
        // On a rigid link (no flexible coupling effects at low frequency) the PD loop
        // J s^2 + (b + kd) s + kp has the double root -omega.
        let model = FlexibleLink::paper(0.045).unwrap();
        let (kp, kd) = pd_pole_placement(&model, 3.0);
        let (j, b) = (model.hub_inertia(), model.coefficients().viscous_friction);
        let disc = (b + kd) * (b + kd) - 4.0 * j * kp;
        assert!(disc.abs() < 1e-12, "{disc}");
        assert!(((b + kd) / (2.0 * j) - 3.0).abs() < 1e-12);
    }
}
