//! The files of `flexlink tune`: `tuned.toml`, `tune.json`, the objective against the
//! evaluations, the best candidate's θ, tip deflection and input under every condition
//! against the starting point's, and `report.html`.

use flexlink::tune::{Evaluation, Judged, Problem, Tuned};

use crate::html::{escape, figures, page, section};
use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError};

fn params(e: &Evaluation) -> serde_json::Value {
    serde_json::Value::Object(
        e.params
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::json!(v)))
            .collect(),
    )
}

fn judged(j: &Judged) -> serde_json::Value {
    let metrics: serde_json::Map<String, serde_json::Value> = j
        .metrics
        .iter()
        .map(|(label, m)| {
            (
                label.clone(),
                m.as_ref()
                    .and_then(|m| serde_json::to_value(m).ok())
                    .unwrap_or(serde_json::Value::Null),
            )
        })
        .collect();
    serde_json::json!({
        "params": params(&j.evaluation),
        "objective": j.evaluation.objective,
        "feasible": j.evaluation.feasible,
        "reason": j.evaluation.reason,
        "metrics": metrics,
    })
}

/// `tune.json`.
pub fn json(tuned: &Tuned, seconds: f64) -> serde_json::Value {
    serde_json::json!({
        "best": judged(&tuned.best),
        "start": judged(&tuned.start),
        "history": tuned.history.iter().map(|e| serde_json::json!({
            "params": params(e),
            "objective": e.objective,
            "feasible": e.feasible,
            "reason": e.reason,
        })).collect::<Vec<_>>(),
        "evaluations": tuned.history.len(),
        "seconds": seconds,
        "conditions": tuned.labels,
        "nearby": {
            "points": tuned.nearby.points,
            "step": flexlink::tune::NEARBY_STEP,
            "feasible": tuned.nearby.feasible,
            "objective_min": tuned.nearby.objective_min,
            "objective_max": tuned.nearby.objective_max,
            "reasons": tuned.nearby.reasons,
        },
    })
}

/// What the points beside the best say, in a sentence (and a warning when the best's
/// feasibility does not hold there).
pub fn nearby_sentence(tuned: &Tuned) -> String {
    let n = &tuned.nearby;
    let mut text = format!(
        "beside the best ({} points, each parameter up to {} x {:.0e} of its range away): feasible at {} of {}, \
         objective {:.6} to {:.6}",
        n.points,
        n.points,
        flexlink::tune::NEARBY_STEP,
        n.feasible,
        n.points,
        n.objective_min,
        n.objective_max
    );
    if tuned.best.evaluation.feasible && n.feasible < n.points {
        text.push_str(
            ". WARNING: the best's feasibility is partly luck — its metrics scatter between \
             runs whose parameters differ in their last digits; tighten the bounds by that \
             scatter (docs/tune.md)",
        );
        if let Some(r) = n.reasons.first() {
            text.push_str(&format!(" (e.g. {r})"));
        }
    }
    text
}

/// Every file of a tuning into `out`.
pub fn write(
    out: &ReportDir,
    problem: &Problem,
    tuned: &Tuned,
    seconds: f64,
    plots: bool,
) -> Result<(), ReportError> {
    let toml = toml::to_string(&tuned.table).map_err(|e| ReportError::Encode {
        path: "tuned.toml".into(),
        reason: e.to_string(),
    })?;
    out.write(
        "tuned.toml",
        format!("{}{toml}", tuned_header(tuned)).as_bytes(),
    )?;
    let json = json(tuned, seconds);
    out.write_json("tune.json", &json)?;
    if plots {
        objective_figure(out, tuned)?;
        condition_figures(out, problem, tuned)?;
    }
    let table = params_table(tuned);
    let by_condition = conditions_table(problem, tuned, &json);
    let summary = format!(
        "<p>{} evaluations in {seconds:.1} s; objective {:.6} → {:.6} ({}).</p><p>{}.</p>",
        tuned.history.len(),
        tuned.start.evaluation.objective,
        tuned.best.evaluation.objective,
        if tuned.best.evaluation.feasible {
            "feasible"
        } else {
            "infeasible"
        },
        escape(&nearby_sentence(tuned))
    );
    let body = [
        section("params", "Parameters", &format!("{summary}{table}")),
        section("conditions", "Metrics per condition", &by_condition),
        section("figures", "Figures", &figures(out)?),
    ]
    .concat();
    out.write("report.html", page(out, "flexlink tune", &body).as_bytes())
}

/// The head of `tuned.toml`: the tuned values and the objective, as comments.
fn tuned_header(tuned: &Tuned) -> String {
    let mut head = String::from("# Tuned by `flexlink tune`:\n");
    for (k, v) in &tuned.best.evaluation.params {
        head.push_str(&format!("#   {k} = {v:.6e}\n"));
    }
    head.push_str(&format!(
        "# objective {:.6} ({}), start {:.6}\n\n",
        tuned.best.evaluation.objective,
        if tuned.best.evaluation.feasible {
            "feasible"
        } else {
            "INFEASIBLE"
        },
        tuned.start.evaluation.objective
    ));
    head
}

/// Each evaluation's objective and the best so far.
fn objective_figure(out: &ReportDir, tuned: &Tuned) -> Result<(), ReportError> {
    let n: Vec<f64> = (1..=tuned.history.len()).map(|i| i as f64).collect();
    let f: Vec<f64> = tuned.history.iter().map(|e| e.objective).collect();
    let mut best_so_far = Vec::with_capacity(f.len());
    let mut b = f64::INFINITY;
    for v in &f {
        b = b.min(*v);
        best_so_far.push(b);
    }
    let (lf, lb): (Vec<f64>, Vec<f64>) = (
        f.iter().map(|v| v.max(1e-300).log10()).collect(),
        best_so_far.iter().map(|v| v.max(1e-300).log10()).collect(),
    );
    plot::save(
        out,
        "objective",
        &Figure {
            title: "Objective of each evaluation, and the best so far".into(),
            y_label: "penalized objective".into(),
            y_log10: true,
            x_label: Some("evaluation".into()),
            series: vec![
                line("evaluation", &n, &lf, 4, false),
                line("best so far", &n, &lb, 0, false),
            ],
        },
    )?;
    Ok(())
}

/// Per condition (Monte Carlo draws aside), θ, the tip and the input of the tuned
/// controller against the start.
fn condition_figures(out: &ReportDir, problem: &Problem, tuned: &Tuned) -> Result<(), ReportError> {
    let best: Vec<f64> = tuned.best.evaluation.params.iter().map(|p| p.1).collect();
    let start: Vec<f64> = tuned.start.evaluation.params.iter().map(|p| p.1).collect();
    for (i, label) in tuned.labels.iter().enumerate() {
        if label.starts_with("montecarlo") {
            continue;
        }
        let (Some(sb), Some(ss)) = (
            problem.scenario_at(i, &best),
            problem.scenario_at(i, &start),
        ) else {
            continue;
        };
        let (Ok(tb), Ok(ts)) = (sb.run(&mut |_| {}), ss.run(&mut |_| {})) else {
            continue;
        };
        let stem: String = label
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let unit = sb.input_unit();
        for (what, y_label, pick) in [
            ("theta", "θ (rad)".to_string(), 0usize),
            ("tip", "w(L) (m)".to_string(), 1),
            ("input", format!("u ({unit})"), 2),
        ] {
            let get = |t: &flexlink::sim::Trajectory| match pick {
                0 => t.theta(),
                1 => t.tip_deflection.clone(),
                _ => t.u.clone(),
            };
            let (yb, ys) = (get(&tb), get(&ts));
            plot::save(
                out,
                &format!("{what}_{stem}"),
                &Figure {
                    title: format!("{label}: the tuned controller against the start"),
                    y_label: y_label.clone(),
                    y_log10: false,
                    x_label: None,
                    series: vec![
                        line("tuned", &tb.t, &yb, 0, false),
                        line("start", &ts.t, &ys, 1, true),
                    ],
                },
            )?;
        }
    }
    Ok(())
}

/// The parameters, start and tuned.
fn params_table(tuned: &Tuned) -> String {
    let mut table = String::from("<table><tr><th>key</th><th>start</th><th>tuned</th></tr>");
    for ((k, v), (_, v0)) in tuned
        .best
        .evaluation
        .params
        .iter()
        .zip(&tuned.start.evaluation.params)
    {
        table.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{v0:.6e}</td><td>{v:.6e}</td></tr>",
            escape(k)
        ));
    }
    table.push_str("</table>");
    table
}

/// Per condition, the metrics the spec names: start → tuned.
fn conditions_table(problem: &Problem, tuned: &Tuned, json: &serde_json::Value) -> String {
    let mut names: Vec<&str> = problem
        .spec()
        .objective
        .iter()
        .map(|o| o.metric.as_str())
        .collect();
    for c in &problem.spec().constraint {
        if !names.contains(&c.metric.as_str()) {
            names.push(&c.metric);
        }
    }
    let mut by_condition = String::from("<table><tr><th>condition</th>");
    for n in &names {
        by_condition.push_str(&format!(
            "<th><code>{}</code> start → tuned</th>",
            escape(n)
        ));
    }
    by_condition.push_str("</tr>");
    for label in &tuned.labels {
        by_condition.push_str(&format!("<tr><td>{}</td>", escape(label)));
        for n in &names {
            let v = |j: &serde_json::Value| {
                j["metrics"][label][*n]
                    .as_f64()
                    .map_or("—".to_string(), |x| format!("{x:.4}"))
            };
            by_condition.push_str(&format!(
                "<td>{} → {}</td>",
                v(&json["start"]),
                v(&json["best"])
            ));
        }
        by_condition.push_str("</tr>");
    }
    by_condition.push_str("</table>");
    by_condition
}
