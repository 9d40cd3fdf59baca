//! The page around a report's sections: its head (styles, script, a Content-Security-
//! Policy), the command line that made it, and text escaped for HTML.

use crate::ReportDir;

/// The stylesheet every report carries inline.
const STYLE: &str = include_str!("style.css");
/// The script every report carries inline (publishing and the self-test).
const SCRIPT: &str = include_str!("script.js");

/// Text for HTML content and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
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

/// A report page of `out`: `body` under the title, and how it was made (`out`'s
/// command line, when it has one, and flexlink's version).
pub fn page(out: &ReportDir, title: &str, body: &str) -> String {
    let made = match out.invocation() {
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
