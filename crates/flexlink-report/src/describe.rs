//! The resolved scenario as text: what `flexlink check` prints and the HTML report shows.

use std::fmt::Write;

use flexlink::control::{HorizonMethod, IsmLaw, SuperTwistingForm};
use flexlink::metrics::Metrics;
use flexlink::numerics::Discretization;
use flexlink::scenario::{ControllerKind, Scenario};
use flexlink::sim::Disturbance;

use crate::fmt_opt_unit;

/// `writeln!` into a description, whose `String` cannot fail to take it.
macro_rules! line {
    ($out:expr, $($arg:tt)*) => {{
        let _ = writeln!($out, $($arg)*);
    }};
}

fn law(l: &IsmLaw) -> String {
    match l {
        IsmLaw::SuperTwisting {
            form,
            alpha,
            lambda,
        } => format!(
            "super-twisting {}, alpha = {alpha:?}, lambda = {lambda:?}",
            match form {
                SuperTwistingForm::Eq34 => "Eq. (34)",
                SuperTwistingForm::Eq35 => "Eq. (35)",
            }
        ),
        IsmLaw::Sign { v_m, k } => format!("sign law, v_m = {v_m:?}, k = {k:?}"),
    }
}

fn disturbance(d: &Disturbance) -> String {
    match d {
        Disturbance::Sine {
            amplitude_nm,
            frequency_hz,
            phase_rad,
        } => format!("sine {amplitude_nm:?} N m at {frequency_hz:?} Hz, phase {phase_rad:?} rad"),
        Disturbance::Step { time_s, size_nm } => {
            format!("step of {size_nm:?} N m at t = {time_s:?} s")
        }
        Disturbance::Noise {
            std_nm,
            bandwidth_hz,
            seed,
        } => format!("noise, std {std_nm:?} N m, bandwidth {bandwidth_hz:?} Hz, seed {seed}"),
    }
}

/// The link's flexible modes, linearized at rest with the actuator at zero input (a
/// motor's back-EMF damps the hub), in Hz with their damping: what the strain gauge
/// rings at.
fn flexible_modes(link: &flexlink::model::FlexibleLink) -> Option<String> {
    use flexlink::control::linear::{SampledLink, continuous_modes};
    let at_rest = SampledLink::at_rest(link, 1e-3).ok()?;
    let modes: Vec<String> = continuous_modes(&at_rest.a_c)
        .ok()?
        .iter()
        .filter(|m| m.damped_frequency_rad_s > 0.0)
        .map(|m| {
            format!(
                "{:.3} Hz (damping {:.3})",
                m.natural_frequency_rad_s / std::f64::consts::TAU,
                m.damping_ratio
            )
        })
        .collect();
    (!modes.is_empty()).then(|| modes.join(", "))
}

/// The scenario as resolved (every default filled in), one item per line.
pub fn resolved(scenario: &Scenario) -> String {
    let mut out = String::new();
    let s = &scenario.settings;
    line!(
        out,
        "  simulation: {} s in steps of {} s ({} steps), divergence bound {}",
        s.duration_s,
        s.step_s,
        s.n_steps(),
        s.divergence_bound
    );
    line!(out, "  plant: {}", scenario.plant.describe());
    if let Some(m) = flexible_modes(&scenario.plant) {
        line!(
            out,
            "    flexible modes at rest (linearized, with the actuator at zero input): {m}"
        );
    }
    if scenario.model == scenario.plant {
        line!(out, "  model: identical to the plant");
    } else {
        line!(out, "  model: {}", scenario.model.describe());
        if let Some(m) = flexible_modes(&scenario.model) {
            line!(
                out,
                "    flexible modes at rest (linearized, with the actuator at zero input): {m}"
            );
        }
    }
    controller(&mut out, scenario);
    if let (None, Some(l)) = (&scenario.motor, scenario.input_limit) {
        line!(out, "  actuator: torque limited to ±{l} N m");
    }
    if let Some(m) = &scenario.motor {
        line!(
            out,
            "  actuator: DC motor in volts, ±{} V; {:.4} N m/V at stall, back-EMF damping {:.4} N m s/rad at the hub",
            m.voltage_limit_v,
            m.torque_per_volt(),
            m.actuator_model().back_emf_damping
        );
    }
    if matches!(scenario.controller_choice.kind, ControllerKind::Ampc) {
        ampc(&mut out, scenario);
    }
    layers(&mut out, scenario);
    out
}

/// The controller's kind, gains and tuning rules (the AMPC's are [`ampc`]'s).
fn controller(out: &mut String, scenario: &Scenario) {
    let a = &scenario.ampc;
    let choice = &scenario.controller_choice;
    match &choice.kind {
        ControllerKind::Ampc => {}
        ControllerKind::Lqr(c) => line!(
            out,
            "  controller: lqr, Q = {:?}, R = {:?}, {}, reference theta = {} rad",
            c.q_weights,
            c.r_weight,
            match c.integral_weight {
                Some(w) => format!("integral action (weight {w:?})"),
                None => "no integral action".to_string(),
            },
            a.reference[0]
        ),
        ControllerKind::Pd(c) | ControllerKind::ShapedPd(c) => line!(
            out,
            "  controller: {}, kp = {:?} N m/rad, kd = {:?} N m s/rad, k_strain = {:?} N m/m, reference theta = {} rad",
            choice.name(),
            c.kp,
            c.kd,
            c.k_strain,
            a.reference[0]
        ),
    }
    for rule in &choice.tuning {
        line!(out, "    tuned: {rule}");
    }
    if choice.shaper.is_some() && choice.tuning.iter().all(|r| !r.starts_with("shaper")) {
        line!(out, "    shaper on the reference");
    }
}

/// The AMPC's horizon, weights, outputs and constraints.
fn ampc(out: &mut String, scenario: &Scenario) {
    let a = &scenario.ampc;
    line!(
        out,
        "  ampc: Np = {}, Nc = {}, Q = {:?}, R = {:?}, {} discretization, {} horizon, \
     reference theta = {} rad, q = {}",
        a.np,
        a.nc,
        a.q_weights,
        a.r_weights,
        match a.discretization {
            Discretization::Zoh => "zero-order-hold",
            Discretization::Euler => "forward-Euler",
        },
        match a.horizon {
            HorizonMethod::Fast => "fast (doubling)",
            HorizonMethod::Dense => "dense",
        },
        a.reference[0],
        a.reference[1]
    );
    line!(
        out,
        "  predicted outputs: {}, {}",
        a.outputs[0],
        a.outputs[1]
    );
    if !a.constraints.is_empty() {
        line!(
            out,
            "  input limits: {}",
            a.constraints.describe(scenario.input_unit())
        );
    }
    for (i, c) in a.output_constraints.iter().enumerate() {
        let instants = c.resolve_instants(a.np);
        let shown: Vec<String> = instants.iter().take(4).map(|j| j.to_string()).collect();
        let more = if instants.len() > 4 { ", ..." } else { "" };
        let kind = if c.soft {
            format!(
                "soft, penalty {:e}",
                c.penalty.unwrap_or(a.default_slack_penalty())
            )
        } else {
            "hard".to_string()
        };
        line!(
            out,
            "  ampc.constraint[{i}]: {} at {} prediction samples ({}{more}, last {}), {kind}",
            c.describe(),
            instants.len(),
            shown.join(", "),
            instants.last().copied().unwrap_or(0),
        );
    }
}

/// The layers around the controller: sliding mode, estimator and sensors, command
/// delay, the safety limits, the disturbances.
fn layers(out: &mut String, scenario: &Scenario) {
    let s = &scenario.settings;
    match &scenario.ism {
        Some(ism) => line!(
            out,
            "  sliding-mode layer: {}, F = {:?}",
            law(&ism.law),
            ism.f
        ),
        None => line!(out, "  sliding-mode layer: none"),
    }
    if let Some(e) = &scenario.estimator {
        match e.ekf_bandwidth_hz(&scenario.model) {
            Some(f) => line!(
                out,
                "  estimator: {}; follows the hub up to about {f:.2} Hz (sqrt(torque noise / (J x encoder noise)))",
                e.describe()
            ),
            None => line!(out, "  estimator: {}", e.describe()),
        }
        line!(out, "  sensors: {}", e.sensors.describe());
    }
    if scenario.delay_samples > 0 {
        line!(
            out,
            "  command delay: {} sample(s) between a measurement and its command",
            scenario.delay_samples
        );
    }
    match &scenario.safety {
        Some(limits) => {
            line!(out, "  safety ([safety], enforced by `flexlink rig`):");
            for l in limits.describe(scenario.input_unit(), s.step_s) {
                line!(out, "    {l}");
            }
        }
        None => line!(
            out,
            "  safety: none; on a rig only the actuator's limit clips the command, the \
             rig's clock is checked and a silent rig stops after {} samples (add a \
             [safety] table: docs/scenario.md)",
            scenario.safety_limits().watchdog_samples_at(s.step_s)
        ),
    }
    if scenario.disturbances.is_empty() && scenario.plant_changes.is_empty() {
        line!(out, "  disturbances: none");
    }
    for d in &scenario.disturbances {
        line!(out, "  disturbance: {}", disturbance(d));
    }
    for c in &scenario.plant_changes {
        let p = c.plant.coefficients().payload;
        line!(
            out,
            "  disturbance: payload step at t = {} s: the plant's tip mass becomes {} kg \
             (the controller's model keeps its own)",
            c.t_s,
            p.mass_kg
        );
    }
}

/// The metrics of a run as `flexlink run` prints them.
pub fn metrics_lines(m: &Metrics, has_ism: bool, input_unit: &str) -> String {
    let u = input_unit;
    let u2 = if u == "N m" { "N² m²" } else { "V²" };
    format!(
        "  overshoot            {} (standard, / the move theta_ref - theta(0)); {:.2} % (paper's convention, / 2 pi)\n\
         \x20 settling time (5 %)  {}\n\
         \x20 max |q|              {:.5}\n\
         \x20 max |tip|            {:.2} mm\n\
         \x20 RMSE(q)              {:.5}\n\
         \x20 max |u|              {:.4} {u} (total variation {:.3} {u}, ∫u² dt {:.4} {u2} s)\n\
         \x20 max |s|              {}\n\
         \x20 u_ism variation      {:.4} {u}/s (total variation per second)\n",
        m.overshoot_pct.map_or_else(
            || "– (no move: theta(0) = theta_ref)".to_string(),
            |v| format!("{v:.2} %")
        ),
        m.paper_overshoot_pct,
        fmt_opt_unit(m.settling_time_s, 4, "s"),
        m.max_abs_q,
        1e3 * m.max_abs_tip_m,
        m.rmse_q,
        m.max_abs_u,
        m.u_total_variation,
        m.input_energy,
        if has_ism {
            format!("{:.3e}", m.max_abs_s)
        } else {
            "– (no sliding-mode layer)".to_string()
        },
        m.ism_total_variation_per_s,
    )
}

/// `flexlink check --log`: the log's rate and each sign, with what the model expects.
pub fn log_check(c: &flexlink::identify::LogCheck) -> String {
    let mut s = format!(
        "log: {} samples, every {:.4} ms ({:.1} Hz); the scenario: step_s = {} s ({:.1} Hz): {}\n",
        c.samples,
        c.period_s * 1e3,
        1.0 / c.period_s,
        c.scenario_period_s,
        1.0 / c.scenario_period_s,
        if c.rate_matches() {
            "the same rate"
        } else {
            "A DIFFERENT RATE"
        }
    );
    let verdict = |agrees: Option<bool>| match agrees {
        Some(true) => "as the model",
        Some(false) => "OPPOSITE to the model",
        None => "cannot tell (too little motion in the log)",
    };
    for (check, what) in [
        (&c.encoder, "the hub's acceleration per unit input"),
        (&c.gauge, "the gauge's answer to the hub's acceleration"),
    ] {
        if let Some(k) = check {
            s.push_str(&format!(
                "  {}: {what} {:+.4e} (t = {:.1}): {}\n",
                k.channel,
                k.coefficient,
                k.t_statistic,
                verdict(k.agrees())
            ));
        }
    }
    s
}
