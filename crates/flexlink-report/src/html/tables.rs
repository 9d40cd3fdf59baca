//! JSON for people: metrics with their units, records and matrices as tables, numbers to
//! four digits.

use std::fmt::Write;

use super::escape;

/// The unit of a `metrics.json` key (`input` is the plant input's unit: N m, or V): a
/// top-level metric's, and a later move's (`moves.0.settling_time_s`) that of the run's
/// own key; none for other nested keys (the gain check's bounds are in the units of `s`).
fn metric_unit(key: &str, input: &str) -> String {
    match key.strip_prefix("moves.") {
        Some(rest) => match rest.rsplit('.').next().unwrap_or(rest) {
            "t_s" => "s".into(),
            "theta_rad" => "rad".into(),
            field => metric_unit(field, input),
        },
        None if key.contains('.') => String::new(),
        None => flexlink::metrics::unit_of(key, input).unwrap_or_default(),
    }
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
        // An array of objects (the adapted keys) gets rows per element, named by its
        // `key` (or its index).
        if let Some(items) = v
            .as_array()
            .filter(|a| !a.is_empty() && a.iter().all(|i| i.is_object()))
        {
            for (i, item) in items.iter().enumerate() {
                let label = item["key"]
                    .as_str()
                    .map_or_else(|| i.to_string(), str::to_string);
                for (k, field) in item.as_object().into_iter().flatten() {
                    if k != "key" {
                        rows_of(&format!("{prefix}.{label}.{k}"), field, input_unit, rows);
                    }
                }
            }
            return;
        }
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
                let unit = metric_unit(prefix, input_unit);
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
