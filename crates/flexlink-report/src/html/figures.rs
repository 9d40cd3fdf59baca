//! The run's figures inline, with their captions, and the resolved scenario.

use std::fmt::Write;

use super::escape;
use crate::{ReportDir, ReportError};

/// Every SVG this run wrote into `out`, inline, in name order.
pub fn figures(out: &ReportDir) -> Result<String, ReportError> {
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
