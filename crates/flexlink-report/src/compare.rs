//! The files of `flexlink compare`: `compare.md`, `compare.json` (a list of rows),
//! `compare.csv`, per condition a figure of the hub angle and of the tip deflection,
//! and `report.html`.

use std::fmt::Write;

use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError, html};
use flexlink::metrics::Metrics;
use flexlink::studies::compare::{Cell, Comparison, csv_of, json_rows};

/// A column of the table: its heading, how to read it, digits shown.
struct Column {
    heading: &'static str,
    value: fn(&Metrics) -> Option<f64>,
    digits: usize,
}

/// The metrics every row shows (lower is better for each).
const COLUMNS: [Column; 10] = [
    Column {
        heading: "overshoot %",
        value: |m| m.overshoot_pct,
        digits: 2,
    },
    Column {
        heading: "t_s 5 % (s)",
        value: |m| m.settling_time_s,
        digits: 3,
    },
    Column {
        heading: "late max abs θ err (mrad)",
        value: |m| Some(1e3 * m.late_max_abs_theta_error_rad),
        digits: 2,
    },
    Column {
        heading: "max abs q",
        value: |m| Some(m.max_abs_q),
        digits: 4,
    },
    Column {
        heading: "max abs tip (mm)",
        value: |m| Some(1e3 * m.max_abs_tip_m),
        digits: 2,
    },
    Column {
        heading: "RMSE(q)",
        value: |m| Some(m.rmse_q),
        digits: 5,
    },
    Column {
        heading: "max abs u (N m)",
        value: |m| Some(m.max_abs_u),
        digits: 3,
    },
    Column {
        heading: "TV(u) (N m)",
        value: |m| Some(m.u_total_variation),
        digits: 2,
    },
    Column {
        heading: "TV(u) settled (N m/s)",
        value: |m| m.u_total_variation_after_settling,
        digits: 3,
    },
    Column {
        heading: "∫u² dt (N² m² s)",
        value: |m| Some(m.input_energy),
        digits: 3,
    },
];

/// The Markdown table, one row per controller × condition, grouped by condition; the
/// best value of each metric under each condition in bold.
pub fn markdown(c: &Comparison) -> String {
    let mut md = String::from("| condition | controller | kind |");
    for col in &COLUMNS {
        let _ = write!(md, " {} |", col.heading);
    }
    md.push('\n');
    md.push_str(&"|---".repeat(3 + COLUMNS.len()));
    md.push_str("|\n");
    for condition in &c.conditions {
        let rows: Vec<&Cell> = c
            .cells
            .iter()
            .filter(|x| &x.condition == condition)
            .collect();
        let best: Vec<Option<f64>> = COLUMNS
            .iter()
            .map(|col| {
                rows.iter()
                    .filter_map(|r| r.metrics.as_ref().ok().and_then(col.value))
                    .map(|v| round_to(v, col.digits))
                    .min_by(f64::total_cmp)
            })
            .collect();
        for r in rows {
            let _ = write!(md, "| {} | {} | {} |", condition, r.label, r.controller);
            match &r.metrics {
                Ok(m) => {
                    for (col, best) in COLUMNS.iter().zip(&best) {
                        let cell = match (col.value)(m) {
                            None if col.heading.starts_with("t_s") => "never".to_string(),
                            None => "–".to_string(),
                            Some(v) => {
                                let shown = format!("{:.*}", col.digits, v);
                                if Some(round_to(v, col.digits)) == *best {
                                    format!("**{shown}**")
                                } else {
                                    shown
                                }
                            }
                        };
                        let _ = write!(md, " {cell} |");
                    }
                }
                Err(e) => {
                    let _ = write!(md, " failed: {e} |{}", " |".repeat(COLUMNS.len() - 1));
                }
            }
            md.push('\n');
        }
    }
    md.push_str("\nBold: the best value of the column under that condition (lower is better).\n");
    md.push_str("\n## How each controller was tuned\n\n");
    for (label, rules) in &c.tuning {
        if rules.is_empty() {
            let _ = writeln!(
                md,
                "- **{label}**: its scenario's own settings (no rule applied)."
            );
        }
        for rule in rules {
            let _ = writeln!(md, "- **{label}**: {rule}");
        }
    }
    md
}

fn round_to(v: f64, digits: usize) -> f64 {
    format!("{v:.digits$}").parse().unwrap_or(v)
}

/// A file-name part for a label: lower case, runs of other characters as one `-`.
pub fn slug(label: &str) -> String {
    let mut s = String::new();
    for ch in label.chars().flat_map(char::to_lowercase) {
        if ch.is_ascii_alphanumeric() {
            s.push(ch);
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    let s = s.trim_matches('-').to_string();
    if s.is_empty() { "condition".into() } else { s }
}

/// Per condition (numbered, so names never collide): `NN_<slug>_theta`,
/// `NN_<slug>_tip` and `NN_<slug>_torque`, one curve per controller.
pub fn figures(out: &ReportDir, c: &Comparison) -> Result<(), ReportError> {
    for (n, condition) in c.conditions.iter().enumerate() {
        let rows: Vec<&Cell> = c
            .cells
            .iter()
            .filter(|x| &x.condition == condition && !x.t.is_empty())
            .collect();
        let stem = format!("{:02}_{}", n + 1, slug(condition));
        let reference = rows
            .first()
            .map(|r| r.theta_ref.clone())
            .unwrap_or_default();
        let mut theta: Vec<_> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| line(&r.label, &r.t, &r.theta, plot::curve_color(i), false))
            .collect();
        if let Some(r) = rows.first() {
            theta.push(line("θ reference", &r.t, &reference, 4, true));
        }
        let tip_mm: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| r.tip.iter().map(|v| 1e3 * v).collect())
            .collect();
        let tip: Vec<_> = rows
            .iter()
            .zip(&tip_mm)
            .enumerate()
            .map(|(i, (r, y))| line(&r.label, &r.t, y, plot::curve_color(i), false))
            .collect();
        let torque: Vec<_> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| line(&r.label, &r.t, &r.u, plot::curve_color(i), false))
            .collect();
        for (suffix, what, y_label, series) in [
            ("theta", "hub angle", "θ (rad)", theta),
            ("tip", "tip deflection", "w(L) (mm)", tip),
            ("torque", "applied torque", "u (N m)", torque),
        ] {
            plot::save(
                out,
                &format!("{stem}_{suffix}"),
                &Figure {
                    title: format!("{condition}: {what}"),
                    y_label: y_label.into(),
                    y_log10: false,
                    x_label: None,
                    series,
                },
            )?;
        }
    }
    Ok(())
}

/// `report.html`: the table, the tuning, the figures.
pub fn page(out: &ReportDir, md: &str) -> Result<String, ReportError> {
    let body = format!(
        "{}{}",
        html::section("table", "Controllers × conditions", &html::markdown(md)),
        html::section("figures", "Figures", &html::figures(out)?)
    );
    Ok(html::page(out, "flexlink compare", &body))
}

/// Write every file of the comparison into `out` (not committed).
pub fn write(out: &ReportDir, c: &Comparison, plots: bool) -> Result<String, ReportError> {
    let md = markdown(c);
    out.write(
        "compare.md",
        format!("# flexlink compare\n\n{md}").as_bytes(),
    )?;
    let rows = json_rows(c);
    out.write_json("compare.json", &rows)?;
    out.write("compare.csv", &csv_of(&rows)?)?;
    if plots {
        figures(out, c)?;
    }
    out.write("report.html", page(out, &md)?.as_bytes())?;
    Ok(md)
}
