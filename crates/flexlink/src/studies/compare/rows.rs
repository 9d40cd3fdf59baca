//! The comparison's rows as data: one JSON object per cell, and the same as CSV.

use super::Comparison;
use crate::output::ReportError;

/// One JSON object per cell: `controller` (the kind), `label`, `condition`, every
/// metric of [`Metrics`](crate::metrics::Metrics) by its field name, and `error` (null if the run finished).
pub fn json_rows(c: &Comparison) -> serde_json::Value {
    let rows = c
        .cells
        .iter()
        .map(|cell| {
            let mut row = serde_json::Map::new();
            row.insert("controller".into(), cell.controller.clone().into());
            row.insert("label".into(), cell.label.clone().into());
            row.insert("condition".into(), cell.condition.clone().into());
            match &cell.metrics {
                Ok(m) => {
                    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(m) {
                        row.extend(fields);
                    }
                    row.insert("error".into(), serde_json::Value::Null);
                }
                Err(e) => {
                    row.insert("error".into(), e.clone().into());
                }
            }
            serde_json::Value::Object(row)
        })
        .collect();
    serde_json::Value::Array(rows)
}

/// The same rows as CSV (metrics as in `compare.json`; empty where undefined).
pub fn csv(c: &Comparison) -> Result<Vec<u8>, ReportError> {
    csv_of(&json_rows(c))
}

/// [`csv`](fn@csv) of rows already made by [`json_rows`].
pub fn csv_of(rows: &serde_json::Value) -> Result<Vec<u8>, ReportError> {
    let encode = |e: csv::Error| ReportError::Encode {
        path: "compare.csv".to_string(),
        reason: e.to_string(),
    };
    let empty = Vec::new();
    let rows = rows.as_array().unwrap_or(&empty);
    // Every key that any row has, in the order of the first full row.
    let mut keys: Vec<String> = Vec::new();
    for row in rows.iter().filter_map(|r| r.as_object()) {
        for k in row.keys() {
            if !keys.contains(k) && k != "error" {
                keys.push(k.clone());
            }
        }
    }
    keys.push("error".into());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&keys).map_err(encode)?;
    for row in rows.iter().filter_map(|r| r.as_object()) {
        let fields: Vec<String> = keys
            .iter()
            .map(|k| match row.get(k) {
                None | Some(serde_json::Value::Null) => String::new(),
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(serde_json::Value::Number(n)) => match n.as_f64() {
                    Some(v) => format!("{v:?}"),
                    None => n.to_string(),
                },
                Some(other) => other.to_string(),
            })
            .collect();
        w.write_record(&fields).map_err(encode)?;
    }
    w.into_inner().map_err(|e| ReportError::Encode {
        path: "compare.csv".to_string(),
        reason: e.to_string(),
    })
}
