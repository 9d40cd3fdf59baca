//! Reproduction of the paper: Table 3 and Figs. 3–5 from the shipped scenarios.

use serde::Serialize;

use flexlink::control::{GainCheck, IsmLaw, SuperTwistingForm};
use flexlink::metrics::Metrics;
use flexlink::scenario::Scenario;
use flexlink::studies::paper::{
    CaseResult, PaperError as StudyError, PaperRow, ROBUST_SCENARIOS, TABLE3, load,
    paper_scenarios, run_all,
};
use flexlink::studies::run::RunReport;

use crate::plot::{self, Figure, PALETTE, Series};

use crate::{ReportDir, ReportError, fmt_opt};

mod robustness;

use robustness::robustness_figures;

/// Why the paper job failed.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A scenario or a run of the study failed.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// An output could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn pct_error(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        return "–".to_string();
    }
    format!("{:+.1} %", 100.0 * (ours - paper) / paper)
}

/// One row of `table3.json`: the paper's printed values and flexlink's metrics.
#[derive(Debug, Clone, Serialize)]
pub struct Table3Row {
    /// Prediction horizon.
    pub np: usize,
    /// The paper's overshoot (its convention, %).
    pub paper_overshoot_pct: f64,
    /// `null` where the paper prints `>> 10 s`.
    pub paper_settling_time_s: Option<f64>,
    /// The paper's `max |q|`.
    pub paper_max_abs_q: f64,
    /// As printed (case 1's 0.0580 is a slip for 0.0058).
    pub paper_rmse_q: f64,
    /// What flexlink measures for the same case.
    pub flexlink: Metrics,
}

/// The rows of `table3.json`.
pub fn table3_rows(results: &[CaseResult]) -> Vec<Table3Row> {
    results
        .iter()
        .filter_map(|r| {
            TABLE3
                .iter()
                .find(|p| p.np == r.scenario.ampc.np)
                .map(|p| Table3Row {
                    np: p.np,
                    paper_overshoot_pct: p.overshoot_pct,
                    paper_settling_time_s: p.settling_time_s,
                    paper_max_abs_q: p.max_abs_q,
                    paper_rmse_q: p.rmse_q,
                    flexlink: r.metrics,
                })
        })
        .collect()
}

/// `table3.md`: the paper's Table 3 and flexlink's numbers side by side.
pub fn table3_markdown(results: &[CaseResult]) -> String {
    let mut md = String::new();
    md.push_str("# Table 3: paper vs flexlink\n\n");
    md.push_str(
        "Overshoot is compared in the paper's convention, `(max theta - theta_ref) / (2 pi)`; \
         the standard overshoot, `(max theta - theta_ref) / theta_ref`, is given beside it. \
         Settling time: last entry into the 5 % band. `max |q|` and `RMSE(q)` over all samples \
         of the 10 s run.\n\n",
    );
    md.push_str(
        "| Case | Np | Overshoot % (paper conv.) paper | flexlink | Standard overshoot % \
         | t_s 5 % paper (s) | flexlink (s) | max abs q paper | flexlink | RMSE(q) paper | flexlink |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, r) in results.iter().enumerate() {
        let m = &r.metrics;
        let paper = TABLE3.iter().find(|p| p.np == r.scenario.ampc.np);
        let cell = |f: &dyn Fn(&PaperRow) -> String| paper.map_or("–".to_string(), f);
        md.push_str(&format!(
            "| {} | {} | {} | {:.2} | {} | {} | {} | {} | {:.4} | {} | {:.4} |\n",
            i + 1,
            r.scenario.ampc.np,
            cell(&|p| format!("{:.2}", p.overshoot_pct)),
            m.paper_overshoot_pct,
            fmt_opt(m.overshoot_pct, 2),
            cell(&|p| p
                .settling_time_s
                .map_or(">> 10".to_string(), |t| format!("{t:.4}"))),
            fmt_opt(m.settling_time_s, 4),
            cell(&|p| format!("{:.4}", p.max_abs_q)),
            m.max_abs_q,
            cell(&|p| if p.rmse_q > p.max_abs_q {
                format!(
                    "{:.4} (printed; {:.4} meant?)",
                    p.rmse_q,
                    p.rmse_q_corrected()
                )
            } else {
                format!("{:.4}", p.rmse_q)
            }),
            m.rmse_q,
        ));
    }
    md.push_str("\nRelative differences (flexlink vs paper):\n\n");
    md.push_str("| Case | Overshoot | t_s | max abs q | RMSE(q) (case 1: vs 0.0058) |\n|---|---|---|---|---|\n");
    for (i, r) in results.iter().enumerate() {
        if let Some(p) = TABLE3.iter().find(|p| p.np == r.scenario.ampc.np) {
            let m = &r.metrics;
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                i + 1,
                pct_error(m.paper_overshoot_pct, p.overshoot_pct),
                match (m.settling_time_s, p.settling_time_s) {
                    (Some(a), Some(b)) => pct_error(a, b),
                    (None, None) => "both never".to_string(),
                    _ => "differs".to_string(),
                },
                pct_error(m.max_abs_q, p.max_abs_q),
                pct_error(m.rmse_q, p.rmse_q_corrected()),
            ));
        }
    }
    let xi = results
        .first()
        .map(|r| r.scenario.plant.coefficients().modes[0].damping_ratio);
    if let Some(xi) = xi {
        md.push_str(&format!(
            "\nModal damping ratio of the plant: xi = {xi} (the paper does not give it).\n"
        ));
    }
    md
}

/// Figs. 3–5: theta, q and torque for the three horizons on shared axes.
pub fn horizon_figures(out: &ReportDir, results: &[CaseResult]) -> Result<(), ReportError> {
    let thetas: Vec<Vec<f64>> = results.iter().map(|r| r.trajectory.theta()).collect();
    let qs: Vec<Vec<f64>> = results.iter().map(|r| r.trajectory.q()).collect();
    fn series<'a>(results: &'a [CaseResult], data: &'a [Vec<f64>]) -> Vec<Series<'a>> {
        results
            .iter()
            .zip(data)
            .enumerate()
            .map(|(i, (r, y))| Series {
                label: format!("Np = {}", r.scenario.ampc.np),
                t: &r.trajectory.t,
                y,
                color: PALETTE[i % PALETTE.len()],
                dashed: false,
            })
            .collect()
    }
    let reference: Vec<f64> = results
        .first()
        .map(|r| vec![r.scenario.reference.theta_rad; r.trajectory.len()])
        .unwrap_or_default();
    let mut theta_series = series(results, &thetas);
    if let Some(r) = results.first() {
        theta_series.push(Series {
            label: "θ reference".to_string(),
            t: &r.trajectory.t,
            y: &reference,
            color: PALETTE[4],
            dashed: true,
        });
    }
    plot::save(
        out,
        "fig3_theta",
        &Figure {
            title: "Fig. 3: angular position for different prediction horizons".to_string(),
            y_label: "θ (rad)".to_string(),
            y_log10: false,
            x_label: None,
            series: theta_series,
        },
    )?;
    plot::save(
        out,
        "fig4_q",
        &Figure {
            title: "Fig. 4: modal coordinate for different prediction horizons".to_string(),
            y_label: "q₁, first modal coordinate (m)".to_string(),
            y_log10: false,
            x_label: None,
            series: series(results, &qs),
        },
    )?;
    let torques: Vec<Vec<f64>> = results.iter().map(|r| r.trajectory.u_nom.clone()).collect();
    plot::save(
        out,
        "fig5_torque",
        &Figure {
            title: "Fig. 5: nominal control torque for different prediction horizons".to_string(),
            y_label: "nominal torque (N m)".to_string(),
            y_log10: false,
            x_label: None,
            series: series(results, &torques),
        },
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Single runs and the robustness study (Sec. 4 and the end of Sec. 5).

/// One row of the robustness table.
#[derive(Debug, Clone, Serialize)]
pub struct RobustRow {
    /// The case's name.
    pub case: String,
    /// Its metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// `max |theta - theta_nominal|` (rad).
    pub max_abs_theta_deviation: f64,
    /// `max |q - q_nominal|`.
    pub max_abs_q_deviation: f64,
    /// Gain guidance for the sliding-mode layer, if there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gain_check: Option<GainCheck>,
}

/// Everything `flexlink paper` makes. Returns the text it prints.
///
/// `damping_ratio` replaces the shipped scenarios' modal damping ratio (0.045) in plant
/// and model alike.
pub fn reproduce(
    out: &ReportDir,
    plots: bool,
    damping_ratio: Option<f64>,
    tick: &(dyn Fn(u64) + Sync),
) -> Result<String, PaperError> {
    let with_xi = |s: Scenario| -> Result<Scenario, PaperError> {
        match damping_ratio {
            None => Ok(s),
            Some(xi) => s.with_damping_ratio(xi).map_err(|source| {
                StudyError::Scenario {
                    file: "--damping-ratio".to_string(),
                    source,
                }
                .into()
            }),
        }
    };
    let table_cases = paper_scenarios()?
        .into_iter()
        .map(with_xi)
        .collect::<Result<Vec<_>, _>>()?;
    let cases = run_all(table_cases, tick)?;
    let table3 = table3_markdown(&cases);
    out.write("table3.md", table3.as_bytes())?;
    out.write_json("table3.json", &table3_rows(&cases))?;
    let nominal = &cases[2];

    // The robustness runs, plus Eq. (35) with gains proposed from the nominal run.
    let mut robust: Vec<Scenario> = ROBUST_SCENARIOS
        .iter()
        .map(|(f, t)| load(f, t).map_err(PaperError::from).and_then(with_xi))
        .collect::<Result<_, _>>()?;
    // Each run's folder of trajectories: its scenario file's stem.
    let mut folders: Vec<String> = ROBUST_SCENARIOS
        .iter()
        .map(|(f, _)| f.trim_end_matches(".toml").to_string())
        .collect();
    let eq35 = robust[2].clone();
    let check = GainCheck::assess(
        &eq35.ism.as_ref().expect("eq35 scenario has ism").law,
        eq35.perturbation_bounds(&nominal.trajectory),
    );
    if let (Some(p), Some(ism)) = (check.proposed, eq35.ism.as_ref()) {
        let mut proposed = eq35.clone();
        proposed.name = "disturbed, STISMC Eq. (35), proposed gains".to_string();
        let mut cfg = ism.clone();
        cfg.law = IsmLaw::SuperTwisting {
            form: SuperTwistingForm::Eq35,
            alpha: p.alpha,
            lambda: p.lambda,
        };
        proposed.ism = Some(cfg);
        robust.insert(3, proposed);
        folders.insert(3, "robust_stismc_eq35_proposed".to_string());
    }
    let runs = run_all(robust, tick)?;
    // Every case's trajectory and metrics, so that any figure can be re-plotted.
    let named = cases
        .iter()
        .enumerate()
        .map(|(i, c)| (format!("case{}", i + 1), c))
        .chain(folders.into_iter().zip(&runs));
    for (folder, c) in named {
        let csv = crate::closed_loop_csv(&c.trajectory, &c.scenario.plant)?;
        out.write(&format!("{folder}/trajectory.csv"), &csv)?;
        out.write_json(&format!("{folder}/metrics.json"), &c.metrics)?;
    }
    let mut rows = vec![robust_row(nominal, nominal)];
    rows.extend(runs.iter().map(|r| robust_row(r, nominal)));
    let robustness = robustness_markdown(&rows);
    out.write("robustness.md", robustness.as_bytes())?;
    out.write_json("robustness.json", &rows)?;
    if plots {
        horizon_figures(out, &cases)?;
        robustness_figures(out, nominal, &runs)?;
    }
    Ok(format!("{table3}\n{robustness}"))
}

fn robust_row(run: &CaseResult, nominal: &CaseResult) -> RobustRow {
    let report = RunReport::new(&run.scenario, &run.trajectory, Some(&nominal.trajectory));
    RobustRow {
        case: run.scenario.name.clone(),
        metrics: run.metrics,
        max_abs_theta_deviation: report.max_abs_theta_deviation.unwrap_or(0.0),
        max_abs_q_deviation: report.max_abs_q_deviation.unwrap_or(0.0),
        gain_check: report.gain_check,
    }
}

/// `robustness.md`: per case, the Table 3 metrics and the deviation from the nominal run.
pub fn robustness_markdown(rows: &[RobustRow]) -> String {
    let mut md = String::from(
        "# Robustness study: Np = 2000, v(t) = 0.4 sin(2 pi t) added to the torque\n\n\
         Deviations are against the nominal run (no disturbance, plant = model). \
         Chattering is the total variation of u_ism per second.\n\n\
         | Case | Overshoot % (paper conv.) | t_s 5 % (s) | max abs q | RMSE(q) | max abs(theta - theta_nom) (rad) | max abs(q - q_nom) | max abs s | u_ism variation (N m/s) | gains: k2 > C / Levant |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = &r.metrics;
        let gains = r.gain_check.as_ref().map_or("–".to_string(), |g| {
            format!(
                "{} / {}",
                if g.necessary_condition_holds {
                    "yes"
                } else {
                    "no"
                },
                g.levant_condition_holds
                    .map_or("–", |l| if l { "yes" } else { "no" })
            )
        });
        let max_s = match r.gain_check {
            Some(_) => format!("{:.2e}", m.max_abs_s),
            None => "–".to_string(),
        };
        md.push_str(&format!(
            "| {} | {:.2} | {} | {:.4} | {:.4} | {:.2e} | {:.2e} | {max_s} | {:.3} | {} |\n",
            r.case,
            m.paper_overshoot_pct,
            fmt_opt(m.settling_time_s, 4),
            m.max_abs_q,
            m.rmse_q,
            r.max_abs_theta_deviation,
            r.max_abs_q_deviation,
            m.ism_total_variation_per_s,
            gains,
        ));
    }
    if let Some(base) = rows
        .iter()
        .find(|r| r.gain_check.is_none() && r.max_abs_theta_deviation > 0.0)
    {
        md.push_str(&format!(
            "\nImprovement over no compensation (`{}`), max abs(theta - theta_nom) and max abs(q - q_nom):\n\n",
            base.case
        ));
        for r in rows.iter().filter(|r| r.gain_check.is_some()) {
            let theta =
                base.max_abs_theta_deviation / r.max_abs_theta_deviation.max(f64::MIN_POSITIVE);
            let q = base.max_abs_q_deviation / r.max_abs_q_deviation.max(f64::MIN_POSITIVE);
            let verdict = if theta < 1.0 && q < 1.0 {
                " — worse than no compensation"
            } else {
                ""
            };
            md.push_str(&format!(
                "- {}: theta {}, q {}{verdict}\n",
                r.case,
                ratio(theta),
                ratio(q),
            ));
        }
    }
    md
}

/// An improvement factor: two significant digits below 10 (0.79x is worse, not "1x").
fn ratio(x: f64) -> String {
    if x < 10.0 {
        format!("{x:.2}x")
    } else {
        format!("{x:.0}x")
    }
}

/// Every file of `flexlink paper` into `out` (tables, figures with `plots`, and
/// `report.html`). Returns the text it prints.
pub fn write(
    out: &ReportDir,
    plots: bool,
    damping_ratio: Option<f64>,
    tick: &(dyn Fn(u64) + Sync),
) -> Result<String, PaperError> {
    let summary = reproduce(out, plots, damping_ratio, tick)?;
    let html = crate::html::paper_page(out, &paper_scenarios()?)?;
    out.write("report.html", html.as_bytes())?;
    Ok(summary)
}
