//! The figures of a single `flexlink run` (its `metrics.json` is the core's `RunReport`).

use flexlink::metrics::constrained_output;
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError};

/// Figures of a single run: theta, q, torques and (with a sliding-mode layer) `s`.
pub fn run_figures(
    out: &ReportDir,
    scenario: &Scenario,
    traj: &Trajectory,
    nominal: Option<&Trajectory>,
) -> Result<(), ReportError> {
    let t = &traj.t;
    let theta = traj.theta();
    let reference: Vec<f64> = t.iter().map(|t| scenario.theta_reference_at(*t)).collect();
    let (theta_nom, q_nom) = nominal.map_or((Vec::new(), Vec::new()), |n| (n.theta(), n.q()));
    let mut theta_series = vec![line("θ", t, &theta, 0, false)];
    // Every mode of the plant, then the nominal twin's and the estimate's first mode.
    let subscripts = ["₁", "₂", "₃", "₄", "₅"];
    let modes: Vec<Vec<f64>> = (0..scenario.plant.n_modes())
        .map(|i| traj.component(1 + i).collect())
        .collect();
    let mut q_series: Vec<_> = modes
        .iter()
        .enumerate()
        .map(|(i, q)| line(&format!("q{}", subscripts[i % 5]), t, q, i, false))
        .collect();
    if nominal.is_some() {
        theta_series.push(line("θ, nominal run", t, &theta_nom, 1, true));
        q_series.push(line("q₁, nominal run", t, &q_nom, 1, true));
    }
    let q_hat = traj.estimate_component(1);
    if !q_hat.is_empty() {
        q_series.push(line("q̂₁, EKF estimate", t, &q_hat, 2, false));
    }
    theta_series.push(line("θ reference", t, &reference, 4, true));
    plot::save(
        out,
        "theta",
        &Figure {
            title: format!("{}: angular position", scenario.name),
            y_label: "θ (rad)".to_string(),
            y_log10: false,
            x_label: None,
            series: theta_series,
        },
    )?;
    plot::save(
        out,
        "q",
        &Figure {
            title: format!("{}: modal coordinates", scenario.name),
            y_label: "modal coordinates q (m)".to_string(),
            y_log10: false,
            x_label: None,
            series: q_series,
        },
    )?;
    plot::save(
        out,
        "tip_deflection",
        &Figure {
            title: format!("{}: tip deflection w(L) = Σ φᵢ(L) qᵢ", scenario.name),
            y_label: "w(L) (m)".to_string(),
            y_log10: false,
            x_label: None,
            series: vec![line("w(L)", t, &traj.tip_deflection, 0, false)],
        },
    )?;
    input_figure(out, scenario, traj)?;
    constraint_figures(out, scenario, traj)?;
    estimate_figures(out, scenario, traj)?;
    if scenario.ism.is_some() {
        sliding_figure(out, scenario, traj)?;
    }
    Ok(())
}

/// `sliding_variable`: the integral sliding variable `s`.
fn sliding_figure(
    out: &ReportDir,
    scenario: &Scenario,
    traj: &Trajectory,
) -> Result<(), ReportError> {
    plot::save(
        out,
        "sliding_variable",
        &Figure {
            title: format!("{}: integral sliding variable", scenario.name),
            y_label: "integral sliding variable s".to_string(),
            y_log10: false,
            x_label: None,
            series: vec![line("s", &traj.t, &traj.s, 0, false)],
        },
    )
}

/// `estimate_<key>` per adapted key (`[estimator] adapt`): the EKF's estimate with its
/// ±2σ band, and the truth when the simulation knows it (a tip mass).
fn estimate_figures(
    out: &ReportDir,
    scenario: &Scenario,
    traj: &Trajectory,
) -> Result<(), ReportError> {
    let t = &traj.t;
    for (k, key) in traj.parameter_names.iter().enumerate() {
        let (p, std) = traj.parameter_component(k);
        let band = |sign: f64| -> Vec<f64> {
            p.iter()
                .zip(&std)
                .map(|(v, s)| v + sign * 2.0 * s)
                .collect()
        };
        let (upper, lower) = (band(1.0), band(-1.0));
        let truth = scenario.true_value_over(key, t);
        let mut series = vec![
            line("estimate", t, &p, 0, false),
            line("estimate + 2σ", t, &upper, 1, true),
            line("estimate − 2σ", t, &lower, 1, true),
        ];
        if let Some(truth) = &truth {
            series.push(line("truth", t, truth, 4, false));
        }
        let unit = traj.parameter_units.get(k).copied().unwrap_or("");
        plot::save(
            out,
            &format!("estimate_{}", key.replace(['.', '[', ']'], "_")),
            &Figure {
                title: format!("the EKF's estimate of {key}, ±2σ"),
                y_label: if unit.is_empty() {
                    key.clone()
                } else {
                    format!("{key} ({unit})")
                },
                y_log10: false,
                x_label: None,
                series,
            },
        )?;
    }
    Ok(())
}

/// `torque`: the nominal command, the sliding-mode part and the applied input (volts
/// for a motor), the disturbance, and the input limits drawn.
fn input_figure(
    out: &ReportDir,
    scenario: &Scenario,
    traj: &Trajectory,
) -> Result<(), ReportError> {
    let t = &traj.t;
    let unit = scenario.input_unit();
    let volts = unit == "V";
    let nominal = if volts {
        "nominal voltage"
    } else {
        "nominal torque"
    };
    let mut torque = vec![line(nominal, t, &traj.u_nom, 0, false)];
    if scenario.ism.is_some() {
        torque.push(line("ISM torque", t, &traj.u_ism, 1, false));
        torque.push(line(
            "applied torque u (nominal + ISM)",
            t,
            &traj.u,
            2,
            false,
        ));
    }
    if !scenario.disturbances.is_empty() {
        torque.push(line("disturbance v", t, &traj.disturbance, 3, true));
    }
    let limits = &scenario.ampc.constraints;
    let limit_lines: Vec<(String, Vec<f64>)> = [
        ("lower limit", limits.u_min_nm),
        ("upper limit", limits.u_max_nm),
    ]
    .into_iter()
    .filter_map(|(name, v)| {
        v.map(|v| {
            let shown = format!("{name} {v} {unit}").replace('-', "\u{2212}");
            (shown, vec![v; traj.len()])
        })
    })
    .collect();
    for (label, v) in &limit_lines {
        torque.push(line(label, t, v, 4, true));
    }
    plot::save(
        out,
        "torque",
        &Figure {
            title: if volts {
                format!("{}: motor voltage", scenario.name)
            } else {
                format!("{}: torques", scenario.name)
            },
            y_label: if volts { "u (V)" } else { "τ (N m)" }.to_string(),
            y_log10: false,
            x_label: None,
            series: torque,
        },
    )?;
    Ok(())
}

/// Per `[[ampc.constraint]]` `i`: `constraint_<i>_<output>`, the plant's output with the
/// bounds drawn.
fn constraint_figures(
    out: &ReportDir,
    scenario: &Scenario,
    traj: &Trajectory,
) -> Result<(), ReportError> {
    for (i, c) in scenario.ampc.output_constraints.iter().enumerate() {
        let Some(z) = constrained_output(traj, &scenario.plant, c) else {
            continue;
        };
        let bounds: Vec<(String, Vec<f64>)> = [("min", c.min), ("max", c.max)]
            .into_iter()
            .filter_map(|(name, v)| v.map(|v| (format!("{name} = {v}"), vec![v; traj.len()])))
            .collect();
        let mut series = vec![line(&c.output.to_string(), &traj.t, &z, 0, false)];
        for (label, v) in &bounds {
            series.push(line(label, &traj.t, v, 1, true));
        }
        let kind = if c.soft { "soft" } else { "hard" };
        plot::save(
            out,
            &format!("constraint_{i}_{}", c.output),
            &Figure {
                title: format!(
                    "{}: ampc.constraint[{i}], {} ({kind})",
                    scenario.name,
                    c.describe()
                ),
                y_label: format!("{} ({})", c.output, c.output.unit()),
                y_log10: false,
                x_label: None,
                series,
            },
        )?;
    }
    Ok(())
}

/// Every file of `flexlink run` into `out`: `trajectory.csv`, `metrics.json`, the
/// figures (with `plots`) and `report.html`; `toml` is the scenario's text as given.
pub fn write(
    out: &ReportDir,
    scenario: &Scenario,
    toml: &str,
    outcome: &flexlink::studies::run::RunOutcome,
    plots: bool,
) -> Result<(), ReportError> {
    let traj = &outcome.trajectory;
    out.write(
        "trajectory.csv",
        &crate::closed_loop_csv(traj, &scenario.plant)?,
    )?;
    out.write_json("metrics.json", &outcome.report)?;
    if plots {
        run_figures(out, scenario, traj, outcome.nominal.as_ref())?;
    }
    let html = crate::html::run_page(out, scenario, toml, &outcome.report, traj)?;
    out.write("report.html", html.as_bytes())
}

/// The files of a run that failed, so that it can be diagnosed: `trajectory.csv` up to
/// the failure and `failure.json` (`error`, `t_s`: the time it stopped, or null,
/// `samples`, `warnings`). No `metrics.json`: a cut-short run has none worth the name.
pub fn write_failure(
    out: &ReportDir,
    scenario: &Scenario,
    failure: &flexlink::studies::run::RunFailure,
    warnings: &[String],
) -> Result<(), ReportError> {
    let partial = &failure.partial;
    if !partial.is_empty() {
        out.write(
            "trajectory.csv",
            &crate::closed_loop_csv(partial, &scenario.plant)?,
        )?;
    }
    out.write_json(
        "failure.json",
        &serde_json::json!({
            "scenario": scenario.name,
            "error": failure.error.to_string(),
            "t_s": partial.t.last(),
            "samples": partial.len(),
            "warnings": warnings,
        }),
    )
}
