//! The tables of a study: Markdown and CSV, one row per point, and the distribution of
//! each metric for Monte Carlo studies.

use super::point::SweepPoint;
use crate::metrics::Metrics;

/// One metric of a run (`None`: not defined, e.g. never settled).
type MetricOf = fn(&Metrics) -> Option<f64>;

/// Distribution of each metric over the points that ran, per scenario.
pub fn summary_markdown(points: &[SweepPoint]) -> String {
    let mut md = String::from(
        "| scenario | metric | runs | mean | std | min | p5 | median | p95 | max |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut names: Vec<&str> = points.iter().map(|p| p.scenario.as_str()).collect();
    names.dedup();
    for name in names {
        let of_scenario: Vec<&SweepPoint> = points.iter().filter(|p| p.scenario == name).collect();
        let ok: Vec<&Metrics> = of_scenario
            .iter()
            .filter_map(|p| p.metrics.as_ref().ok())
            .collect();
        let failed = of_scenario.len() - ok.len();
        let never = ok.iter().filter(|m| m.settling_time_s.is_none()).count();
        let metrics: [(&str, MetricOf); 5] = [
            ("overshoot % (paper conv.)", |m| Some(m.paper_overshoot_pct)),
            ("settling time (s)", |m| m.settling_time_s),
            ("max abs q", |m| Some(m.max_abs_q)),
            ("RMSE(q)", |m| Some(m.rmse_q)),
            ("max abs u (N m)", |m| Some(m.max_abs_u)),
        ];
        for (label, get) in metrics {
            let mut v: Vec<f64> = ok.iter().filter_map(|m| get(m)).collect();
            v.sort_by(f64::total_cmp);
            if v.is_empty() {
                md.push_str(&format!("| {name} | {label} | 0 | | | | | | | |\n"));
                continue;
            }
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
            let pct = |p: f64| v[((p * (n - 1.0)).round() as usize).min(v.len() - 1)];
            md.push_str(&format!(
                "| {name} | {label} | {} | {mean:.4} | {std:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |\n",
                v.len(),
                v[0],
                pct(0.05),
                pct(0.5),
                pct(0.95),
                v[v.len() - 1]
            ));
        }
        md.push_str(&format!(
            "\n`{name}`: {} runs, {failed} failed (diverged or invalid), {never} never settled.\n\n",
            of_scenario.len()
        ));
    }
    md
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "never".to_string(), |x| format!("{x:.digits$}"))
}

/// A Markdown table of the sweep.
pub fn markdown(points: &[SweepPoint]) -> String {
    let keys: Vec<&str> = points
        .first()
        .map(|p| p.settings.iter().map(|(k, _)| k.as_str()).collect())
        .unwrap_or_default();
    let mut md = format!(
        "| scenario | {} | overshoot % (paper conv.) | overshoot % | t_s 5 % (s) | max abs q | RMSE(q) | max abs u (N m) |\n|---|{}---|---|---|---|---|---|\n",
        keys.join(" | "),
        "---|".repeat(keys.len())
    );
    for p in points {
        let values: Vec<&str> = p.settings.iter().map(|(_, v)| v.as_str()).collect();
        let cells = match &p.metrics {
            Ok(m) => format!(
                "{:.2} | {} | {} | {:.4} | {:.4} | {:.3}",
                m.paper_overshoot_pct,
                opt(m.overshoot_pct, 2),
                opt(m.settling_time_s, 4),
                m.max_abs_q,
                m.rmse_q,
                m.max_abs_u
            ),
            Err(e) => format!("failed: {} | | | | |", e.replace('|', "/")),
        };
        md.push_str(&format!(
            "| {} | {} | {cells} |\n",
            p.scenario,
            values.join(" | ")
        ));
    }
    md
}

/// A CSV of the sweep (one row per point; empty metric cells where it failed).
pub fn csv(points: &[SweepPoint]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let keys: Vec<String> = points
        .first()
        .map(|p| p.settings.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let mut header = vec!["scenario".to_string()];
    header.extend(keys);
    header.extend(
        [
            "paper_overshoot_pct",
            "overshoot_pct",
            "settling_time_s",
            "max_abs_q",
            "rmse_q",
            "max_abs_u",
            "error",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    for p in points {
        let mut row = vec![p.scenario.clone()];
        row.extend(p.settings.iter().map(|(_, v)| v.clone()));
        match &p.metrics {
            Ok(m) => {
                let o = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
                row.extend([
                    m.paper_overshoot_pct.to_string(),
                    o(m.overshoot_pct),
                    o(m.settling_time_s),
                    m.max_abs_q.to_string(),
                    m.rmse_q.to_string(),
                    m.max_abs_u.to_string(),
                    String::new(),
                ]);
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 6));
                row.push(e.clone());
            }
        }
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}
