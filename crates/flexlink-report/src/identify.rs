//! The files of `flexlink identify`: `identified.toml`, `identify.json`, the measured
//! against simulated channels, the residuals and their autocorrelation, `report.html`.

use flexlink::scenario::unit_of_key;
use std::fmt::Write as _;

use flexlink::identify::{
    BANDS_HZ, BandShare, Identification, Prediction, autocorrelation, band_shares,
};
use serde::Serialize;
use serde::ser::SerializeMap;

use crate::html;
use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError};

/// Most points a figure's curve is drawn with: a 60 s log at 1 kHz is decimated by
/// striding (the figure is a picture, the CSV-level data stay in the log).
const MAX_POINTS: usize = 4000;
/// Lags of the residuals' autocorrelation shown.
const LAGS: usize = 200;

/// A JSON object whose keys keep the order given (the fit's key order).
struct Ordered<'a, T: Serialize>(Vec<(&'a str, T)>);

impl<T: Serialize> Serialize for Ordered<'_, T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

fn per_key<'a, T: Serialize + Clone>(keys: &'a [String], v: &[T]) -> Ordered<'a, T> {
    Ordered(
        keys.iter()
            .map(String::as_str)
            .zip(v.iter().cloned())
            .collect(),
    )
}

/// `identify.json` of a fit (and its validation on another log, if any).
pub fn json(id: &Identification, validation: Option<&Prediction>) -> serde_json::Value {
    let p = &id.prediction;
    let channels = |pred: &Prediction| {
        serde_json::json!({
            "fit_percent": per_key(&pred.names, &pred.fit_percent),
            "window_fit_percent": per_key(&pred.names, &pred.window_fit_percent),
            "residual_rms": per_key(&pred.names, &pred.residual_rms),
        })
    };
    serde_json::json!({
        "keys": id.keys,
        "units": id
            .keys
            .iter()
            .map(|k| (k.clone(), serde_json::json!(unit_of_key(k))))
            .collect::<serde_json::Map<_, _>>(),
        "start": per_key(&id.keys, &id.start),
        "estimates": per_key(&id.keys, &id.estimates),
        "std_errors": id.std_errors.as_ref().map(|se| per_key(&id.keys, se)),
        "ci95": id.ci95().map(|ci| per_key(&id.keys, &ci)),
        "interval_crosses_bound": id
            .keys
            .iter()
            .zip(id.interval_crossings())
            .map(|(k, c)| (k.clone(), serde_json::json!(c)))
            .collect::<serde_json::Map<_, _>>(),
        "correlation": id.correlation,
        "fit_percent": per_key(&p.names, &p.fit_percent),
        "window_fit_percent": per_key(&p.names, &p.window_fit_percent),
        "residual_rms": per_key(&p.names, &p.residual_rms),
        "sigma": per_key(&p.names, &id.sigma),
        "iterations": id.iterations,
        "simulations": id.simulations,
        "cost": id.cost,
        "condition_number": finite_or_null(id.condition_number),
        "identifiable": id.identifiable(),
        "unidentifiable_reason": id.unidentifiable,
        "converged": id.converged,
        "termination": id.termination,
        "samples": p.t.len(),
        "windows": id.windows.iter().map(|w| serde_json::json!({
            "t_start_s": w.start_s, "t_end_s": w.end_s, "initial_state": w.x0,
        })).collect::<Vec<_>>(),
        "validation": validation.map(channels),
        "criterion": id.criterion.name(),
        "horizon": id.criterion.horizon(),
        "delay_samples": id.delay.as_ref().map(|(d, _)| d),
        "delay_profile": id.delay.as_ref().map(|(_, p)| p.iter().map(|(d, cost)| serde_json::json!({
            "delay_samples": d, "cost": cost,
        })).collect::<Vec<_>>()),
    })
}

/// A prediction as CSV: `t`, then per channel the log's `<channel>` and the model's
/// `<channel>_model` (simulated, or predicted ahead), every sample of every window.
pub fn prediction_csv(pred: &Prediction) -> Result<Vec<u8>, ReportError> {
    let mut header = vec!["t".to_string()];
    for name in &pred.names {
        header.push(name.clone());
        header.push(format!("{name}_model"));
    }
    crate::to_csv(
        &header,
        (0..pred.t.len()).map(|k| {
            let mut row = Vec::with_capacity(header.len());
            row.push(pred.t[k]);
            for c in 0..pred.names.len() {
                row.push(pred.measured[c][k]);
                row.push(pred.simulated[c][k]);
            }
            row
        }),
    )
}

/// What the model's curve is: a simulation, or predictions some samples ahead.
fn model_kind(pred: &Prediction) -> String {
    match pred.criterion.horizon() {
        None => "simulated".to_string(),
        Some(h) => format!("{h}-step-ahead predicted"),
    }
}

fn finite_or_null(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn stride(len: usize) -> usize {
    len.div_ceil(MAX_POINTS).max(1)
}

fn every<T: Copy>(v: &[T], step: usize) -> Vec<T> {
    v.iter().step_by(step).copied().collect()
}

/// The figures of a prediction, stems prefixed by `prefix` (`fit`, `validation`).
pub fn prediction_figures(
    out: &ReportDir,
    pred: &Prediction,
    prefix: &str,
) -> Result<(), ReportError> {
    let step = stride(pred.t.len());
    let t = every(&pred.t, step);
    for (c, name) in pred.names.iter().enumerate() {
        let measured = every(&pred.measured[c], step);
        let simulated = every(&pred.simulated[c], step);
        plot::save(
            out,
            &format!("{prefix}_{name}"),
            &Figure {
                title: format!(
                    "{name}: measured and {} ({prefix}, fit {:.1} %)",
                    model_kind(pred),
                    pred.fit_percent[c]
                ),
                y_label: format!("{name} ({})", pred.units[c]),
                y_log10: false,
                x_label: None,
                series: vec![
                    line("measured", &t, &measured, 4, false),
                    line("model", &t, &simulated, 0, true),
                ],
            },
        )?;
    }
    Ok(())
}

/// Every file of a fit into `out`.
pub fn write(
    out: &ReportDir,
    id: &Identification,
    validation: Option<&Prediction>,
    source: &str,
    plots: bool,
) -> Result<(), ReportError> {
    let toml = id.to_toml(source).map_err(|e| ReportError::Encode {
        path: "identified.toml".to_string(),
        reason: e.to_string(),
    })?;
    out.write("identified.toml", toml.as_bytes())?;
    let pred = &id.prediction;
    let shares = spectra(out, pred, "", plots)?;
    let mut json = json(id, validation);
    json["residual_bands"] = bands_json(pred, shares.as_deref());
    out.write_json("identify.json", &json)?;
    out.write("fit.csv", &prediction_csv(pred)?)?;
    if let Some(v) = validation {
        out.write("validation.csv", &prediction_csv(v)?)?;
    }
    if plots {
        prediction_figures(out, pred, "fit")?;
        residual_figures(out, pred, "")?;
        if let Some(v) = validation {
            prediction_figures(out, v, "validation")?;
        }
    }
    let mut body = String::new();
    let verdict = match (id.identifiable(), id.converged) {
        (true, true) => "<p>Converged; every parameter is determined by the data.</p>".to_string(),
        (false, _) => format!(
            "<p><strong>Not identifiable:</strong> {}</p>",
            html::escape(id.unidentifiable.as_deref().unwrap_or(""))
        ),
        (true, false) => format!(
            "<p><strong>Did not converge</strong> ({}): the values are the last iterate.</p>",
            html::escape(&id.termination.to_string())
        ),
    };
    body.push_str(&html::section("verdict", "Result", &verdict));
    let table = estimates_table(id);
    body.push_str(&html::section("estimates", "Estimates", &table));
    body.push_str(&spectrum_section(pred, shares.as_deref()));
    body.push_str(&html::section(
        "numbers",
        "identify.json",
        &html::key_values(&json),
    ));
    body.push_str(&html::section("figures", "Figures", &html::figures(out)?));
    out.write(
        "report.html",
        html::page(out, "flexlink identify", &body).as_bytes(),
    )?;
    Ok(())
}

/// The figures show the spectra up to this frequency (Hz): a flexible link's modes
/// and a hub loop's band lie below it; the CSV has them to the Nyquist frequency.
const SPECTRUM_SHOWN_HZ: f64 = 100.0;

/// Per channel, the residual's and the measurement's power spectral densities averaged
/// over the windows: the figure `{prefix}spectrum_<ch>`, the CSV `{prefix}spectrum.csv`
/// (`frequency_hz`, then `<ch>_residual` and `<ch>_measured` per channel), and the
/// share of each one's power in `BANDS_HZ` (`None` for windows too short).
pub fn spectra(
    out: &ReportDir,
    pred: &Prediction,
    prefix: &str,
    plots: bool,
) -> Result<Option<Vec<BandShares>>, ReportError> {
    let mut all = Vec::new();
    for c in 0..pred.names.len() {
        match (pred.residual_spectrum(c), pred.measured_spectrum(c)) {
            (Some(r), Some(m)) => all.push((r, m)),
            _ => return Ok(None),
        }
    }
    let Some((first, _)) = all.first() else {
        return Ok(None);
    };
    let freq = first.frequency_hz.clone();
    let mut header = vec!["frequency_hz".to_string()];
    for name in &pred.names {
        header.push(format!("{name}_residual"));
        header.push(format!("{name}_measured"));
    }
    let csv = crate::to_csv(
        &header,
        (0..freq.len()).map(|k| {
            let mut row = vec![freq[k]];
            for (r, m) in &all {
                row.push(r.density[k]);
                row.push(m.density[k]);
            }
            row
        }),
    )?;
    out.write(&format!("{prefix}spectrum.csv"), &csv)?;
    if plots {
        // From the first bin above zero: the means were removed.
        let shown: Vec<usize> = (1..freq.len())
            .filter(|k| freq[*k] <= SPECTRUM_SHOWN_HZ)
            .collect();
        let f: Vec<f64> = shown.iter().map(|k| freq[*k]).collect();
        let log = |d: &[f64]| -> Vec<f64> {
            shown
                .iter()
                .map(|k| d[*k].max(f64::MIN_POSITIVE).log10())
                .collect()
        };
        for (c, name) in pred.names.iter().enumerate() {
            let (r, m) = (log(&all[c].0.density), log(&all[c].1.density));
            plot::save(
                out,
                &format!("{prefix}spectrum_{name}"),
                &Figure {
                    title: format!(
                        "{name}: power spectral density of the measurement and of the residual"
                    ),
                    y_label: format!("PSD ({}²/Hz)", pred.units[c]),
                    y_log10: true,
                    x_label: Some("frequency (Hz)".to_string()),
                    series: vec![
                        line("measured", &f, &m, 4, false),
                        line("residual", &f, &r, 0, true),
                    ],
                },
            )?;
        }
    }
    Ok(Some(all.iter().map(|(r, m)| band_shares(r, m)).collect()))
}

/// A channel's [`BandShare`]s, in the order of `flexlink::identify::BANDS_HZ`.
pub type BandShares = Vec<BandShare>;

/// The band shares by channel name (`null` when the windows are too short).
fn bands_json(pred: &Prediction, shares: Option<&[BandShares]>) -> serde_json::Value {
    match shares {
        Some(s) => serde_json::Value::Object(
            pred.names
                .iter()
                .zip(s)
                .map(|(n, b)| (n.clone(), serde_json::json!(b)))
                .collect(),
        ),
        None => serde_json::Value::Null,
    }
}

/// The band shares as an HTML table: a row per channel, a column per band, each cell
/// "residual % (measured %)".
fn band_table(pred: &Prediction, shares: &[BandShares]) -> String {
    let mut t = String::from("<table><tr><th>channel</th>");
    for (lo, hi) in BANDS_HZ {
        let _ = if hi.is_finite() {
            write!(t, "<th>{lo}–{hi} Hz</th>")
        } else {
            write!(t, "<th>≥ {lo} Hz</th>")
        };
    }
    t.push_str("</tr>");
    for (name, bands) in pred.names.iter().zip(shares) {
        let _ = write!(t, "<tr><td><code>{}</code></td>", html::escape(name));
        for b in bands {
            let _ = write!(
                t,
                "<td>{:.0} % ({:.0} %)</td>",
                b.residual_percent, b.measured_percent
            );
        }
        t.push_str("</tr>");
    }
    t.push_str("</table>");
    t
}

/// The report's section on where the residual's power lies, if the windows allow it.
fn spectrum_section(pred: &Prediction, shares: Option<&[BandShares]>) -> String {
    match shares {
        Some(s) => html::section(
            "spectrum",
            "Where the residual is",
            &format!(
                "<p>The share of each channel's residual power (of its measured power, in \
                 brackets) by frequency band: Welch's estimate, one Hann-windowed segment \
                 per window, averaged.</p>{}",
                band_table(pred, s)
            ),
        ),
        None => String::new(),
    }
}

/// Per channel: the residual (measured − model) and its autocorrelation with the 95 %
/// band of white noise, as `{prefix}residuals_<ch>` and `{prefix}autocorrelation_<ch>`.
fn residual_figures(out: &ReportDir, pred: &Prediction, prefix: &str) -> Result<(), ReportError> {
    let step = stride(pred.t.len());
    let t = every(&pred.t, step);
    let dt = if pred.t.len() > 1 {
        pred.t[1] - pred.t[0]
    } else {
        1.0
    };
    for (c, name) in pred.names.iter().enumerate() {
        let r: Vec<f64> = pred.measured[c]
            .iter()
            .zip(&pred.simulated[c])
            .map(|(a, b)| a - b)
            .collect();
        let shown = every(&r, step);
        plot::save(
            out,
            &format!("{prefix}residuals_{name}"),
            &Figure {
                title: format!("{name}: residual, measured − model"),
                y_label: format!("residual ({})", pred.units[c]),
                y_log10: false,
                x_label: None,
                series: vec![line("residual", &t, &shown, 0, false)],
            },
        )?;
        let ac = autocorrelation(&r, LAGS);
        let lags: Vec<f64> = (0..ac.len()).map(|l| l as f64 * dt).collect();
        let band = 1.96 / (r.len() as f64).sqrt();
        let (hi, lo) = (vec![band; ac.len()], vec![-band; ac.len()]);
        plot::save(
            out,
            &format!("{prefix}autocorrelation_{name}"),
            &Figure {
                title: format!("{name}: autocorrelation of the residual"),
                y_label: "autocorrelation".to_string(),
                y_log10: false,
                x_label: Some("lag (s)".to_string()),
                series: vec![
                    line("autocorrelation", &lags, &ac, 0, false),
                    line("+1.96/√N", &lags, &hi, 4, true),
                    line("−1.96/√N", &lags, &lo, 5, true),
                ],
            },
        )?;
    }
    Ok(())
}

/// The estimates as a table: each key's unit, start, estimate, standard error, 95 %
/// interval and a note where the interval reaches a value the scenario refuses.
fn estimates_table(id: &Identification) -> String {
    let mut table = String::from(
        "<table><tr><th>key</th><th>unit</th><th>start</th><th>estimate</th><th>std. error</th><th>95 % interval</th><th>note</th></tr>",
    );
    let ci = id.ci95();
    let crossings = id.interval_crossings();
    for (i, k) in id.keys.iter().enumerate() {
        let note = crossings[i].as_deref().map_or(String::new(), |c| {
            format!("<strong>⚠ {}</strong>", html::escape(c))
        });
        let se = id
            .std_errors
            .as_ref()
            .map_or("—".to_string(), |s| format!("{:.3e}", s[i]));
        let interval = ci.as_ref().map_or("—".to_string(), |c| {
            format!("[{:.6e}, {:.6e}]", c[i][0], c[i][1])
        });
        let _ = write!(
            table,
            "<tr><td><code>{}</code></td><td>{}</td><td>{:.6e}</td><td>{:.6e}</td><td>{se}</td><td>{interval}</td><td>{note}</td></tr>",
            html::escape(k),
            html::escape(unit_of_key(k).unwrap_or(if k.starts_with("sensors.") {
                "the reading's unit"
            } else {
                "—"
            })),
            id.start[i],
            id.estimates[i]
        );
    }
    table.push_str("</table>");
    table
}

/// `flexlink validate`'s files: `validate.json`, the figures (measured against the
/// model, residuals, their autocorrelation) and `report.html`, which says what was
/// checked against what.
pub fn write_validation(
    out: &ReportDir,
    pred: &Prediction,
    windows: usize,
    source: &str,
    plots: bool,
) -> Result<(), ReportError> {
    let shares = spectra(out, pred, "validation_", plots)?;
    let mut json = validation_json(pred, windows, source);
    json["residual_bands"] = bands_json(pred, shares.as_deref());
    out.write_json("validate.json", &json)?;
    out.write("validation.csv", &prediction_csv(pred)?)?;
    if plots {
        prediction_figures(out, pred, "validation")?;
        residual_figures(out, pred, "validation_")?;
    }
    let mut table = String::from(
        "<table><tr><th>channel</th><th>fit, windows together (%)</th><th>fit, window by window (%)</th><th>residual RMS</th></tr>",
    );
    for (c, name) in pred.names.iter().enumerate() {
        let _ = write!(
            table,
            "<tr><td><code>{}</code></td><td>{:.1}</td><td>{:.1}</td><td>{:.3e} {}</td></tr>",
            html::escape(name),
            pred.fit_percent[c],
            pred.window_fit_percent[c],
            pred.residual_rms[c],
            html::escape(pred.units[c])
        );
    }
    table.push_str("</table>");
    let how = match pred.criterion.horizon() {
        None => "each simulated from its own estimated initial state".to_string(),
        Some(h) => format!(
            "each measurement predicted {h} sample(s) ahead through the EKF on the \
             scenario's channels"
        ),
    };
    let inputs = format!(
        "<p>The model <code>{}</code> on {} samples in {windows} window(s), {how}; fit is \
         MATLAB's NRMSE, 100 (1 − ‖y − ŷ‖ / ‖y − mean y‖).</p>",
        html::escape(source),
        pred.t.len(),
    );
    let mut body = html::section("inputs", "What was checked", &inputs);
    body.push_str(&html::section("fit", "Fit per channel", &table));
    body.push_str(&spectrum_section(pred, shares.as_deref()));
    body.push_str(&html::section("figures", "Figures", &html::figures(out)?));
    out.write(
        "report.html",
        html::page(out, "flexlink validate", &body).as_bytes(),
    )?;
    Ok(())
}

/// `validate.json` of a model on a log: fit and residual per channel, the windows.
pub fn validation_json(pred: &Prediction, windows: usize, source: &str) -> serde_json::Value {
    serde_json::json!({
        "scenario": source,
        "fit_percent": per_key(&pred.names, &pred.fit_percent),
        "window_fit_percent": per_key(&pred.names, &pred.window_fit_percent),
        "residual_rms": per_key(&pred.names, &pred.residual_rms),
        "samples": pred.t.len(),
        "windows": windows,
        "criterion": pred.criterion.name(),
        "horizon": pred.criterion.horizon(),
    })
}
