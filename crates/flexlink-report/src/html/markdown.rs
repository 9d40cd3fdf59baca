//! The little markdown a report's own `.md` files use (headings, lists, tables,
//! `code`, **bold**), as HTML.

use std::fmt::Write;

use super::escape;

/// Escaped `text` with `` `code` `` spans as `<code>` and `**bold**` spans as
/// `<strong>`.
pub(super) fn inline(text: &str) -> String {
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
