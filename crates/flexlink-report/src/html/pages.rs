//! The pages of each command's output directory: a run's, the paper's, a study's.

use std::fmt::Write;

use super::markdown::inline;
use super::{animation, figures, histograms, markdown, metrics_table, page, scenario, section};
use crate::{ReportDir, ReportError};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

/// `report.html` of `flexlink run`.
pub fn run_page(
    out: &ReportDir,
    scenario: &Scenario,
    toml: &str,
    report: &flexlink::studies::run::RunReport,
    traj: &Trajectory,
) -> Result<String, ReportError> {
    let metrics = serde_json::to_value(report).map_err(|e| ReportError::Encode {
        path: "report.html".to_string(),
        reason: e.to_string(),
    })?;
    let body = [
        section(
            "metrics",
            "Metrics (metrics.json)",
            &metrics_table(&metrics, scenario.input_unit()),
        ),
        section(
            "animation",
            "The link in motion",
            &animation(scenario, traj),
        ),
        section("figures", "Figures", &figures(out)?),
        section(
            "scenario",
            "Scenario as resolved",
            &self::scenario(&crate::describe::resolved(scenario), Some(toml)),
        ),
    ]
    .concat();
    Ok(page(
        out,
        &format!("flexlink run: {}", scenario.name),
        &body,
    ))
}

/// `report.html` of `flexlink paper`: its tables, figures and scenarios.
pub fn paper_page(out: &ReportDir, scenarios: &[Scenario]) -> Result<String, ReportError> {
    let text = |name: &str| -> Result<String, ReportError> {
        Ok(String::from_utf8_lossy(&out.read(name)?).into_owned())
    };
    let resolved: String = scenarios
        .iter()
        .map(|s| format!("{}\n{}\n", s.name, crate::describe::resolved(s)))
        .collect();
    let body = [
        section(
            "table3",
            "Table 3 (table3.md)",
            &markdown(&text("table3.md")?),
        ),
        section(
            "robustness",
            "Robustness (robustness.md)",
            &markdown(&text("robustness.md")?),
        ),
        section("figures", "Figures", &figures(out)?),
        section(
            "scenario",
            "Scenarios as resolved",
            &scenario(&resolved, None),
        ),
    ]
    .concat();
    Ok(page(
        out,
        "flexlink paper: Table 3 and Figs. 3–9 reproduced",
        &body,
    ))
}

/// `report.html` of a study (`sweep` or `montecarlo`): its table, the distribution of
/// each metric (Monte Carlo), and the scenarios.
pub fn study_page(
    out: &ReportDir,
    title: &str,
    table_md: &str,
    points: &[flexlink::studies::sweep::SweepPoint],
    with_histograms: bool,
    scenarios: &[(String, String)],
    inputs: &[String],
) -> String {
    let mut list = String::from("<ul>\n");
    for i in inputs {
        let _ = writeln!(list, "<li>{}</li>", inline(i));
    }
    let names: Vec<String> = scenarios.iter().map(|(n, _)| format!("`{n}`")).collect();
    let _ = writeln!(list, "<li>scenarios: {}</li>", inline(&names.join(", ")));
    list.push_str("</ul>\n");
    let mut body = section("inputs", "Inputs", &list);
    body.push_str(&section("table", "Results", &markdown(table_md)));
    if with_histograms {
        let ok: Vec<&flexlink::metrics::Metrics> = points
            .iter()
            .filter_map(|p| p.metrics.as_ref().ok())
            .collect();
        let column = |f: fn(&flexlink::metrics::Metrics) -> Option<f64>| -> Vec<f64> {
            ok.iter().filter_map(|m| f(m)).collect()
        };
        let metrics = [
            (
                "overshoot % (paper conv.)",
                column(|m| Some(m.paper_overshoot_pct)),
            ),
            ("settling time (s)", column(|m| m.settling_time_s)),
            ("max |q|", column(|m| Some(m.max_abs_q))),
            ("RMSE(q)", column(|m| Some(m.rmse_q))),
            ("max |u| (N m)", column(|m| Some(m.max_abs_u))),
        ];
        body.push_str(&section(
            "distributions",
            "Distributions",
            &histograms(&metrics),
        ));
    }
    let resolved: String = scenarios
        .iter()
        .map(|(name, text)| match Scenario::from_toml_str(text) {
            Ok(s) => format!("{name}\n{}\n", crate::describe::resolved(&s)),
            Err(e) => format!("{name}: {e}\n"),
        })
        .collect();
    body.push_str(&section(
        "scenario",
        "Scenarios as resolved",
        &scenario(&resolved, None),
    ));
    page(out, title, &body)
}
