//! `report.html`: one self-contained page per output directory (inline SVG figures,
//! styles and script; a Content-Security-Policy that forbids any network access), with
//! the metrics, the scenario as resolved, every figure, and for runs an animation of the
//! link. `#run-selftest` in the URL makes the page check itself (frames advance, the slider
//! moves the link, figures rendered, no script error) and write the verdict into
//! `<pre id="selftest">`, for the headless-browser test.

use std::fmt::Write;

use crate::motion::{LinkMotion, spread};
use crate::{OutputDir, ReportError};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

/// Most animation frames (25 per second of the run, at most this many).
const MAX_FRAMES: usize = 500;
/// Points of the trace panels.
const TRACE_POINTS: usize = 1000;

/// Text for HTML content and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The whole page around `body`.
static INVOCATION: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Record the command line that makes this process's reports (the CLI's own), so that
/// every report says how to reproduce it. Later calls are ignored.
pub fn set_invocation(command: &str) {
    let _ = INVOCATION.set(command.to_string());
}

/// The command line, each argument shell-quoted where it needs it.
pub fn shell_line(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+%@".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A report page: `body` under the title, and how it was made (the command line, when
/// recorded, and flexlink's version).
pub fn page(title: &str, body: &str) -> String {
    let made = match INVOCATION.get() {
        Some(cmd) => format!(
            "<section id=\"made\">\n<h2>How this was made</h2>\n<p>Reproduce with \
             <code>{} --out DIR</code> (flexlink {}).</p>\n</section>\n",
            escape(cmd),
            env!("CARGO_PKG_VERSION")
        ),
        None => String::new(),
    };
    let body = format!("{body}{made}");
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<header><h1>{t}</h1>\
         <p class=\"by\">flexlink {v}: report generated from this directory's files</p></header>\n\
         <main>\n{body}\n</main>\n<pre id=\"selftest\" hidden></pre>\n<script>{SCRIPT}</script>\n\
         </body>\n</html>\n",
        t = escape(title),
        v = env!("CARGO_PKG_VERSION"),
    )
}

/// A section with a heading.
pub fn section(id: &str, heading: &str, content: &str) -> String {
    format!(
        "<section id=\"{id}\">\n<h2>{}</h2>\n{content}\n</section>\n",
        escape(heading)
    )
}

/// The unit of a `metrics.json` key (`input` is the plant input's unit: N m, or V).
fn metric_unit(key: &str, input: &str) -> String {
    flexlink::metrics::unit_of(key, input).unwrap_or_default()
}

/// Four significant digits, without a trail of zeros or a "−0".
fn rounded(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    let text = if !(-3..5).contains(&magnitude) {
        format!("{v:.3e}")
    } else {
        let decimals = (3 - magnitude).max(0) as usize;
        let t = format!("{v:.decimals$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    text.replace('-', "\u{2212}")
}

/// `metrics.json` as a table: metric, value (four significant digits), unit; nested
/// objects (the gain check) as their own rows, arrays element by element.
pub fn metrics_table(value: &serde_json::Value, input_unit: &str) -> String {
    fn cell(v: &serde_json::Value) -> String {
        match v {
            serde_json::Value::Null => "—".into(),
            serde_json::Value::Number(n) => n.as_f64().map(rounded).unwrap_or_default(),
            serde_json::Value::Array(a) if a.is_empty() => "none".into(),
            serde_json::Value::Array(a) => a.iter().map(cell).collect::<Vec<_>>().join(", "),
            serde_json::Value::String(s) => escape(s),
            serde_json::Value::Bool(b) => if *b { "yes" } else { "no" }.into(),
            serde_json::Value::Object(_) => escape(&v.to_string()),
        }
    }
    fn rows_of(prefix: &str, v: &serde_json::Value, input_unit: &str, rows: &mut String) {
        match v.as_object() {
            Some(map) => {
                for (k, v) in map {
                    let name = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    rows_of(&name, v, input_unit, rows);
                }
            }
            None => {
                let last = prefix.rsplit('.').next().unwrap_or(prefix);
                let unit = if prefix.contains('.') {
                    String::new()
                } else {
                    metric_unit(last, input_unit)
                };
                let _ = writeln!(
                    rows,
                    "<tr><th>{}</th><td>{}</td><td>{}</td></tr>",
                    escape(prefix),
                    cell(v),
                    escape(&unit)
                );
            }
        }
    }
    if !value.is_object() {
        return key_values(value);
    }
    let mut rows = String::new();
    rows_of("", value, input_unit, &mut rows);
    format!(
        "<table class=\"kv\">\n<tr><th>metric</th><th>value</th><th>unit</th></tr>\n{rows}</table>"
    )
}

/// A two-column table of a JSON object (nested values shown as JSON).
pub fn key_values(value: &serde_json::Value) -> String {
    let mut rows = String::new();
    if let Some(map) = value.as_object() {
        for (k, v) in map {
            let _ = writeln!(rows, "<tr><th>{}</th><td>{}</td></tr>", escape(k), cell(v));
        }
    }
    format!("<table class=\"kv\">\n{rows}</table>")
}

/// A JSON value for people (HTML): numbers to four significant digits (the file keeps
/// every digit), a list of numbers in brackets, a matrix as a table, an object as a
/// nested table of its keys.
fn cell(v: &serde_json::Value) -> String {
    use serde_json::Value;
    let number = |v: &Value| v.as_f64().map(rounded);
    match v {
        Value::Null => "—".to_string(),
        Value::String(s) => escape(s),
        Value::Number(n) if n.is_f64() => escape(&rounded(n.as_f64().unwrap_or(f64::NAN))),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Array(items) => {
            if let Some(numbers) = items.iter().map(number).collect::<Option<Vec<_>>>() {
                return format!("[{}]", escape(&numbers.join(", ")));
            }
            let matrix: Option<Vec<Vec<String>>> = items
                .iter()
                .map(|row| row.as_array()?.iter().map(number).collect())
                .collect();
            if let Some(words) = items.iter().map(|x| x.as_str()).collect::<Option<Vec<_>>>() {
                return escape(&words.join(", "));
            }
            // Records of the same keys: a table with a header.
            let records: Option<Vec<&serde_json::Map<String, Value>>> =
                items.iter().map(|x| x.as_object()).collect();
            if let Some(records) = records.filter(|r| !r.is_empty()) {
                let keys: Vec<&String> = records[0].keys().collect();
                if records.iter().all(|r| r.keys().eq(keys.iter().copied())) {
                    let mut t = String::from("<table class=\"matrix\"><tr>");
                    for k in &keys {
                        let _ = write!(t, "<th>{}</th>", escape(k));
                    }
                    t.push_str("</tr>");
                    for r in &records {
                        t.push_str("<tr>");
                        for k in &keys {
                            let _ = write!(t, "<td>{}</td>", cell(&r[k.as_str()]));
                        }
                        t.push_str("</tr>");
                    }
                    return t + "</table>";
                }
            }
            match matrix {
                Some(rows) => {
                    let mut t = String::from("<table class=\"matrix\">");
                    for row in rows {
                        t.push_str("<tr>");
                        for x in row {
                            let _ = write!(t, "<td>{}</td>", escape(&x));
                        }
                        t.push_str("</tr>");
                    }
                    t + "</table>"
                }
                None => escape(&v.to_string()),
            }
        }
        Value::Object(_) => key_values(v),
    }
}

/// Escaped `text` with `` `code` `` spans as `<code>` and `**bold**` spans as
/// `<strong>`.
fn inline(text: &str) -> String {
    let spans: Vec<&str> = text.split('`').collect();
    if spans.len().is_multiple_of(2) {
        // An unpaired backtick: no code spans.
        return bold(text);
    }
    spans
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i % 2 == 1 {
                format!("<code>{}</code>", escape(p))
            } else {
                bold(p)
            }
        })
        .collect()
}

/// Escaped `text` with `**bold**` spans as `<strong>`.
fn bold(text: &str) -> String {
    let parts: Vec<&str> = text.split("**").collect();
    if parts.len().is_multiple_of(2) {
        // An unpaired `**`: show the text as written.
        return escape(text);
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i % 2 == 1 {
                format!("<strong>{}</strong>", escape(p))
            } else {
                escape(p)
            }
        })
        .collect()
}

/// Markdown as written by flexlink (headings, pipe tables, `- ` lists, paragraphs,
/// `**bold**`) as HTML.
pub fn markdown(md: &str) -> String {
    let mut html = String::new();
    let mut table: Vec<Vec<String>> = Vec::new();
    let flush = |table: &mut Vec<Vec<String>>, html: &mut String| {
        if table.is_empty() {
            return;
        }
        html.push_str("<table>\n");
        for (i, row) in table.iter().enumerate() {
            // The second row of a Markdown table is its alignment line.
            if i == 1 && row.iter().all(|c| c.chars().all(|ch| "-: ".contains(ch))) {
                continue;
            }
            let tag = if i == 0 { "th" } else { "td" };
            html.push_str("<tr>");
            for cell in row {
                let _ = write!(html, "<{tag}>{}</{tag}>", inline(cell.trim()));
            }
            html.push_str("</tr>\n");
        }
        html.push_str("</table>\n");
        table.clear();
    };
    let mut in_list = false;
    for line in md.lines() {
        let line = line.trim_end();
        if let Some(row) = line.strip_prefix('|') {
            let row = row.strip_suffix('|').unwrap_or(row);
            table.push(row.split('|').map(str::to_string).collect());
            continue;
        }
        flush(&mut table, &mut html);
        let item = line.strip_prefix("- ");
        if in_list && item.is_none() {
            html.push_str("</ul>\n");
            in_list = false;
        }
        if let Some(item) = item {
            if !in_list {
                html.push_str("<ul>\n");
                in_list = true;
            }
            let _ = writeln!(html, "<li>{}</li>", inline(item));
        } else if let Some(h) = line.strip_prefix("## ") {
            let _ = writeln!(html, "<h3>{}</h3>", inline(h));
        } else if let Some(h) = line.strip_prefix("# ") {
            let _ = writeln!(html, "<h3>{}</h3>", inline(h));
        } else if !line.is_empty() {
            let _ = writeln!(html, "<p>{}</p>", inline(line));
        }
    }
    flush(&mut table, &mut html);
    if in_list {
        html.push_str("</ul>\n");
    }
    html
}

/// Every SVG this run wrote into `out`, inline, in name order.
pub fn figures(out: &OutputDir) -> Result<String, ReportError> {
    let mut html = String::new();
    // Captions from figures.md (`- `stem` (.svg, .png, .pdf): caption`).
    let captions = out
        .read("figures.md")
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_default();
    let caption = |stem: &str| {
        let head = format!("- `{stem}` ");
        captions
            .lines()
            .find_map(|l| l.strip_prefix(&head))
            .and_then(|rest| rest.split_once(": "))
            .map(|(_, c)| c.to_string())
    };
    for name in out.written().iter().filter(|n| n.ends_with(".svg")) {
        let svg = String::from_utf8_lossy(&out.read(name)?).into_owned();
        // Inline SVG needs no XML prolog.
        let svg = match svg.find("<svg") {
            Some(i) => &svg[i..],
            None => continue,
        };
        let stem = name.trim_end_matches(".svg");
        let text = caption(stem)
            .map(|c| format!("{}. ", escape(&c)))
            .unwrap_or_default();
        let _ = writeln!(
            html,
            "<figure id=\"fig-{stem}\">{svg}<figcaption>{text}<code>{stem}.svg</code>, \
             <code>.png</code>, <code>.pdf</code></figcaption></figure>",
            stem = escape(stem)
        );
    }
    if html.is_empty() {
        html.push_str("<p>No figures (run without <code>--no-plots</code> to draw them).</p>");
    }
    Ok(html)
}

/// The resolved scenario and its TOML.
pub fn scenario(resolved: &str, toml: Option<&str>) -> String {
    let mut html = format!("<pre class=\"resolved\">{}</pre>", escape(resolved));
    if let Some(toml) = toml {
        let _ = write!(
            html,
            "<details><summary>scenario TOML</summary><pre>{}</pre></details>",
            escape(toml)
        );
    }
    html
}

fn json_array(v: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = v
        .into_iter()
        .map(|x| {
            if x.is_finite() {
                format!("{x:.6e}")
            } else {
                "0".into()
            }
        })
        .collect();
    format!("[{}]", items.join(","))
}

/// The animation of the link for a run: the hub turning by `theta`, the beam drawn with
/// its deflection `w(x, t) = sum phi_i(x) q_i(t)` (exaggerated, factor on screen), play,
/// pause, a time slider, and `theta(t)` and torque traces with a cursor.
pub fn animation(scenario: &Scenario, traj: &Trajectory) -> String {
    let duration = traj.t.last().copied().unwrap_or(0.0);
    let n = ((duration * 25.0) as usize + 1).clamp(2, MAX_FRAMES);
    let motion = LinkMotion::of(scenario, traj, traj.len(), n);
    let (length, exaggeration) = (motion.length_m, motion.exaggeration);
    let (xs, frames, w) = (&motion.x, &motion.samples, &motion.w);
    let trace = spread(traj.len(), TRACE_POINTS);
    let data = format!(
        "{{\"length_m\":{length:.6e},\"exaggeration\":{exaggeration},\"theta_ref\":{:.6e},\
         \"x\":{},\"t\":{},\"theta\":{},\"w\":[{}],\
         \"trace\":{{\"t\":{},\"theta\":{},\"u\":{},\"u_label\":\"{}\"}}}}",
        scenario.reference.theta_rad,
        json_array(xs.iter().copied()),
        json_array(frames.iter().map(|&k| traj.t[k])),
        json_array(frames.iter().map(|&k| traj.state(k)[0])),
        w.iter()
            .map(|f| json_array(f.iter().copied()))
            .collect::<Vec<_>>()
            .join(","),
        json_array(trace.iter().map(|&k| traj.t[k])),
        json_array(trace.iter().map(|&k| traj.state(k)[0])),
        json_array(trace.iter().map(|&k| traj.u[k])),
        // The input's axis in its unit: a torque, or a motor's voltage.
        if scenario.input_unit() == "V" {
            "u (V)"
        } else {
            "\u{3c4} (N m)"
        },
    );
    format!(
        "<div class=\"animation\">\n\
         <svg id=\"link\" viewBox=\"-1.25 -1.25 2.5 2.5\" role=\"img\" aria-label=\"the flexible link\">\
         <circle cx=\"0\" cy=\"0\" r=\"1.12\" class=\"ring\"/>\
         <line id=\"ref\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\" class=\"ref\"/>\
         <line id=\"rigid\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\" class=\"rigid\"/>\
         <polyline id=\"beam\" points=\"0,0 1,0\" class=\"beam\"/>\
         <circle id=\"tip\" cx=\"1\" cy=\"0\" r=\"0.035\" class=\"tipdot\"/>\
         <circle cx=\"0\" cy=\"0\" r=\"0.08\" class=\"hub\"/></svg>\n\
         <div class=\"side\">\
         <p class=\"readout\"><span id=\"time\">t = 0.000 s</span> · <span id=\"angle\"></span></p>\
         <p class=\"note\">beam deflection drawn <b id=\"exaggeration\"></b> (dashed: the rigid link; \
         grey: θ_ref)</p>\
         <p><button id=\"play\" type=\"button\">play</button> \
         <input id=\"slider\" type=\"range\" min=\"0\" max=\"{max}\" value=\"0\" step=\"1\" \
         aria-label=\"time\"></p>\
         <svg id=\"trace-theta\" class=\"trace\" viewBox=\"0 0 400 120\"></svg>\
         <svg id=\"trace-u\" class=\"trace\" viewBox=\"0 0 400 120\"></svg>\
         </div></div>\n\
         <script type=\"application/json\" id=\"animation-data\">{data}</script>",
        max = frames.len() - 1,
    )
}

/// Histograms of each metric over the runs of a study (failed runs left out).
pub fn histograms(metrics: &[(&str, Vec<f64>)]) -> String {
    let mut html = String::from("<div class=\"histograms\">");
    for (name, values) in metrics {
        let values: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let _ = write!(
            html,
            "<figure class=\"hist\">{}",
            histogram(values.as_slice())
        );
        let _ = write!(
            html,
            "<figcaption>{} ({} runs)</figcaption></figure>",
            escape(name),
            values.len()
        );
    }
    html.push_str("</div>");
    html
}

fn histogram(values: &[f64]) -> String {
    let (w, h, bins) = (320.0, 160.0, 20usize);
    let mut svg = format!("<svg viewBox=\"0 0 {w} {h}\" role=\"img\">");
    if values.is_empty() {
        svg.push_str("<text x=\"10\" y=\"80\">no runs</text></svg>");
        return svg;
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut counts = vec![0usize; bins];
    for v in values {
        let b = (((v - lo) / span) * bins as f64).floor() as usize;
        counts[b.min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64;
    // Room on the left for the count axis.
    let (x0, y0, pw, ph) = (34.0, 10.0, w - 44.0, h - 40.0);
    let _ = write!(
        svg,
        "<line x1=\"{x0}\" y1=\"{y0}\" x2=\"{x0}\" y2=\"{yb}\" class=\"axis\"/>\
         <text x=\"{tx}\" y=\"{ty0}\" text-anchor=\"end\">{top}</text>\
         <text x=\"{tx}\" y=\"{yb}\" text-anchor=\"end\">0</text>\
         <text x=\"8\" y=\"{ym}\" transform=\"rotate(-90 8 {ym})\" text-anchor=\"middle\">count</text>",
        yb = y0 + ph,
        tx = x0 - 4.0,
        ty0 = y0 + 8.0,
        ym = y0 + ph / 2.0,
    );
    for (i, &c) in counts.iter().enumerate() {
        let bh = ph * c as f64 / top;
        let _ = write!(
            svg,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" class=\"bar\"/>",
            x0 + pw * i as f64 / bins as f64 + 0.5,
            y0 + ph - bh,
            pw / bins as f64 - 1.0
        );
    }
    let _ = write!(
        svg,
        "<line x1=\"{x0}\" y1=\"{y}\" x2=\"{x1}\" y2=\"{y}\" class=\"axis\"/>\
         <text x=\"{x0}\" y=\"{ty}\">{lo}</text><text x=\"{x1}\" y=\"{ty}\" text-anchor=\"end\">{hi}</text></svg>",
        y = y0 + ph,
        x1 = x0 + pw,
        ty = h - 12.0,
        lo = crate::plot::tick_label(lo, span),
        hi = crate::plot::tick_label(hi, span),
    );
    svg
}

const STYLE: &str = r#"
body{font-family:"DejaVu Sans",Verdana,Helvetica,Arial,sans-serif;margin:0;color:#1b1b1b;background:#fafafa}
header{background:#0b3d5c;color:#fff;padding:18px 28px}header h1{margin:0;font-size:1.5em}
.by{margin:4px 0 0;opacity:.8;font-size:.9em}main{max-width:1200px;margin:0 auto;padding:10px 28px 40px}
section{background:#fff;border:1px solid #ddd;border-radius:6px;padding:6px 20px 16px;margin:18px 0}
h2{font-size:1.2em;color:#0b3d5c}table{border-collapse:collapse;margin:8px 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:4px 9px;text-align:left}table.kv td{overflow-wrap:anywhere}th{background:#eef3f7}
table.kv th{font-weight:normal;font-family:monospace}pre{background:#f4f4f4;padding:10px;overflow-x:auto;font-size:.85em}
figure{margin:14px 0}figure svg{width:100%;max-width:960px;height:auto;border:1px solid #eee}figcaption{font-size:.85em;color:#555}
.animation{display:flex;flex-wrap:wrap;gap:20px;align-items:flex-start}
#link{width:420px;height:420px;background:#fff;border:1px solid #ddd;transform:scaleY(-1)}
.ring{fill:none;stroke:#eee;stroke-width:.01}.ref{stroke:#999;stroke-width:.01;stroke-dasharray:.04 .03}
.rigid{stroke:#0072b2;stroke-width:.012;stroke-dasharray:.05 .04;opacity:.6}
.beam{fill:none;stroke:#d55e00;stroke-width:.03;stroke-linecap:round;stroke-linejoin:round}
.tipdot{fill:#d55e00}.hub{fill:#333}.side{flex:1;min-width:320px}.trace{width:100%;max-width:520px;height:auto;background:#fff;border:1px solid #ddd;margin-top:8px}
.trace polyline{fill:none;stroke:#0072b2;stroke-width:1.5}.trace .cursor{stroke:#d55e00;stroke-width:1.5}
.trace text{font-size:11px;fill:#333}.trace .tick{stroke:#333}.readout{font-family:monospace;font-size:1.05em}.note{color:#555;font-size:.9em}
button{font-size:1em;padding:4px 14px}#slider{width:60%;vertical-align:middle}
.histograms{display:flex;flex-wrap:wrap;gap:12px}.hist{width:340px}.hist svg{border:none}
.bar{fill:#0072b2}.axis{stroke:#333}.hist text{font-size:11px}
"#;

const SCRIPT: &str = r##"
(function () {
  "use strict";
  var status = { errors: [], frames_drawn: 0, advanced: false, slider_moved: false,
                 figures: 0, figures_rendered: 0, animation: false, done: false };
  window.flexlinkStatus = status;
  window.addEventListener("error", function (e) { status.errors.push(String(e.message)); publish(); });
  document.addEventListener("securitypolicyviolation", function (e) {
    status.errors.push("blocked: " + e.blockedURI); publish(); });
  function publish() {
    var el = document.getElementById("selftest");
    if (el) { el.textContent = JSON.stringify(status); }
  }
  function countFigures() {
    var figs = document.querySelectorAll("figure svg");
    status.figures = figs.length;
    status.figures_rendered = 0;
    for (var i = 0; i < figs.length; i++) {
      var b = figs[i].getBoundingClientRect();
      if (b.width > 0 && b.height > 0 && figs[i].querySelector("path, polyline, rect, line")) {
        status.figures_rendered += 1;
      }
    }
  }
  var player = null;
  var dataEl = document.getElementById("animation-data");
  if (dataEl) { player = animate(JSON.parse(dataEl.textContent)); status.animation = true; }

  function animate(d) {
    var beam = document.getElementById("beam"), tip = document.getElementById("tip");
    var rigid = document.getElementById("rigid"), ref = document.getElementById("ref");
    var slider = document.getElementById("slider"), play = document.getElementById("play");
    var n = d.t.length, k = 0, timer = null, L = d.length_m, E = d.exaggeration;
    var scale = 1.0 / L;
    document.getElementById("exaggeration").textContent = "\u00d7 " + E;
    ref.setAttribute("x2", Math.cos(d.theta_ref)); ref.setAttribute("y2", Math.sin(d.theta_ref));
    var traces = [trace("trace-theta", d.trace.t, d.trace.theta, "\u03b8 (rad)"),
                  trace("trace-u", d.trace.t, d.trace.u, d.trace.u_label || "\u03c4 (N m)")];
    function draw(i) {
      k = i;
      var th = d.theta[i], c = Math.cos(th), s = Math.sin(th), w = d.w[i], pts = [];
      for (var j = 0; j < d.x.length; j++) {
        var x = d.x[j] * scale, y = w[j] * E * scale;
        pts.push((x * c - y * s).toFixed(4) + "," + (x * s + y * c).toFixed(4));
      }
      beam.setAttribute("points", pts.join(" "));
      var last = pts[pts.length - 1].split(",");
      tip.setAttribute("cx", last[0]); tip.setAttribute("cy", last[1]);
      rigid.setAttribute("x2", c.toFixed(4)); rigid.setAttribute("y2", s.toFixed(4));
      slider.value = String(i);
      document.getElementById("time").textContent = "t = " + d.t[i].toFixed(3) + " s";
      document.getElementById("angle").textContent = "\u03b8 = " + th.toFixed(4) + " rad, w(L) = "
        + w[w.length - 1].toExponential(2) + " m";
      for (var m = 0; m < traces.length; m++) { traces[m](d.t[i]); }
      status.frames_drawn += 1;
    }
    function tick() { draw((k + 1) % n); }
    function start() { if (!timer) { timer = setInterval(tick, 40); play.textContent = "pause"; } }
    function stop() { if (timer) { clearInterval(timer); timer = null; play.textContent = "play"; } }
    play.addEventListener("click", function () { if (timer) { stop(); } else { start(); } });
    slider.addEventListener("input", function () { stop(); draw(parseInt(slider.value, 10)); });
    draw(0);
    return { frame: function () { return k; }, start: start, stop: stop, n: n, slider: slider };
  }

  function trace(id, t, y, label) {
    var svg = document.getElementById(id), W = 400, H = 120, pad = 34;
    var t0 = t[0], t1 = t[t.length - 1] || 1, lo = Math.min.apply(null, y), hi = Math.max.apply(null, y);
    if (hi <= lo) { hi = lo + 1; }
    function X(v) { return pad + (W - pad - 6) * (v - t0) / ((t1 - t0) || 1); }
    function Y(v) { return H - 18 - (H - 30) * (v - lo) / (hi - lo); }
    var pts = [];
    for (var i = 0; i < t.length; i++) { pts.push(X(t[i]).toFixed(1) + "," + Y(y[i]).toFixed(1)); }
    var ns = "http://www.w3.org/2000/svg";
    function el(name, attrs, text) {
      var e = document.createElementNS(ns, name);
      for (var a in attrs) { e.setAttribute(a, attrs[a]); }
      if (text) { e.textContent = text; }
      svg.appendChild(e); return e;
    }
    el("polyline", { points: pts.join(" ") });
    el("text", { x: 4, y: 12 }, label);
    el("text", { x: 4, y: H - 20 }, lo.toPrecision(3));
    el("text", { x: 4, y: 26 }, hi.toPrecision(3));
    // Time ticks: the start, the middle and the end of the run.
    [t0, 0.5 * (t0 + t1), t1].forEach(function (v, j) {
      el("line", { "class": "tick", x1: X(v), x2: X(v), y1: H - 18, y2: H - 14 });
      el("text", { x: X(v), y: H - 4, "text-anchor": ["start", "middle", "end"][j] }, String(Math.round(v * 100) / 100));
    });
    el("text", { x: W - 6, y: H - 22, "text-anchor": "end" }, "t (s)");
    var cursor = el("line", { "class": "cursor", x1: X(t0), x2: X(t0), y1: 6, y2: H - 18 });
    return function (now) { var x = X(now).toFixed(1); cursor.setAttribute("x1", x); cursor.setAttribute("x2", x); };
  }

  function selfTest() {
    countFigures();
    if (!player) { status.done = true; publish(); return; }
    var before = player.frame();
    player.start();
    setTimeout(function () {
      player.stop();
      status.advanced = player.frame() !== before && status.frames_drawn > 5;
      var target = Math.floor(player.n / 2);
      player.slider.value = String(target);
      player.slider.dispatchEvent(new Event("input"));
      status.slider_moved = player.frame() === target;
      status.done = true;
      publish();
    }, 1000);
  }
  publish();
  if (location.hash === "#run-selftest") {
    document.getElementById("selftest").hidden = false;
    selfTest();
  }
})();
"##;

/// `report.html` of `flexlink run`.
pub fn run_page(
    out: &OutputDir,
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
    Ok(page(&format!("flexlink run: {}", scenario.name), &body))
}

/// `report.html` of `flexlink paper`: its tables, figures and scenarios.
pub fn paper_page(out: &OutputDir, scenarios: &[Scenario]) -> Result<String, ReportError> {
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
        "flexlink paper: Table 3 and Figs. 3–9 reproduced",
        &body,
    ))
}

/// `report.html` of a study (`sweep` or `montecarlo`): its table, the distribution of
/// each metric (Monte Carlo), and the scenarios.
pub fn study_page(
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
    page(title, &body)
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_cells_are_formatted_for_people() {
        let v = serde_json::json!({
            "x": 0.123456789, "n": 40001, "none": null, "list": [1.23456789, 2.0],
            "words": ["a", "b"], "matrix": [[1.0, 0.5], [0.5, 1.0]],
            "records": [{"lo": 0.0, "hi": 2.0}, {"lo": 2.0, "hi": null}],
            "nested": {"k": 1e-10}
        });
        let html = super::key_values(&v);
        for shown in [
            "<td>0.1235</td>",
            "<td>40001</td>",
            "<td>—</td>",
            "[1.235, 2]",
            "<td>a, b</td>",
            "<table class=\"matrix\"><tr><td>1</td><td>0.5</td></tr>",
            "<th>hi</th><th>lo</th>",
            "<td>1.000e−10</td>",
        ] {
            assert!(html.contains(shown), "{shown} not in {html}");
        }
    }

    use super::{markdown, metrics_table};

    #[test]
    fn the_metrics_table_rounds_names_units_and_flattens() {
        let m = serde_json::json!({
            "settling_time_s": 2.204425064724917,
            "max_abs_u": -0.000012345,
            "max_abs_s": 6.9e-5,
            "gain_check": {"proposed": {"alpha": 5.046204955101405}},
            "rmse_q_estimation_error": null
        });
        let t = metrics_table(&m, "V");
        assert!(t.contains("<td>2.204</td><td>s</td>"), "{t}");
        assert!(
            t.contains("<td>\u{2212}1.234e\u{2212}5</td><td>V</td>"),
            "{t}"
        );
        assert!(
            t.contains("<td>6.900e\u{2212}5</td><td>units of s</td>"),
            "{t}"
        );
        assert!(
            t.contains("<th>gain_check.proposed.alpha</th><td>5.046</td>"),
            "{t}"
        );
        assert!(t.contains("<td>—</td>"), "{t}");
    }

    #[test]
    fn markdown_has_bold_lists_and_escapes() {
        let html = markdown("| a | b |\n|---|---|\n| **1** | 2 < 3 |\n\n- **x**: y\n- z\n\nend **");
        assert!(
            html.contains("<td><strong>1</strong></td><td>2 &lt; 3</td>"),
            "{html}"
        );
        assert!(
            html.contains("<ul>\n<li><strong>x</strong>: y</li>\n<li>z</li>\n</ul>"),
            "{html}"
        );
        // An unpaired marker stays as written.
        assert!(html.contains("<p>end **</p>"), "{html}");
    }
}
