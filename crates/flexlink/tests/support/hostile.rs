//! Hostile values for every numeric key of every shipped scenario: shared by the tests
//! that validate them at each door (the core, the CLI, the C ABI; Python and FMI read
//! the same list from `flexlink-hostile-cases`). A key is numeric if setting it to a
//! number is not a type error; the keys of a scenario are those its tables accept (the
//! parser's own list, read from serde's refusal of a probe key) plus every number it
//! sets (inside `[[disturbance]]` too).
#![allow(dead_code)] // each door's test uses a part

use std::path::{Path, PathBuf};

use flexlink::scenario::Scenario;

/// The values of the issue: subnormal, tiny, huge and the largest finite, both signs.
pub const VALUES: [f64; 7] = [1e-300, -1e-300, 1e300, -1e300, f64::MAX, -f64::MAX, 5e-324];

/// How long one validation may take at any door (s): a shipped scenario validates in
/// milliseconds, and a refusal that names its key validates once per number more.
pub const TIME_LIMIT_S: f64 = 5.0;

const PROBE: &str = "zzz_not_a_key";

/// The shipped scenarios that are whole scenarios (not fragments).
pub fn shipped() -> Vec<PathBuf> {
    // The checkout's scenarios/, from whichever crate of the workspace includes this.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|d| d.join("scenarios"))
        .find(|d| d.join("paper_case3.toml").is_file())
        .expect("scenarios/ above the crate");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("scenarios/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    out.push(root.join("compare/base.toml"));
    out.sort();
    out
}

/// One hostile case: `key` of the scenario `text` set to `value`.
#[derive(Debug, Clone)]
pub struct Case {
    /// The scenario's file name.
    pub scenario: String,
    /// The scenario's own text.
    pub text: String,
    /// The dotted key (`plant.beam.ei`, `disturbance[0].amplitude_nm`: an entry of an
    /// array of tables is named with its index).
    pub key: String,
    /// The value.
    pub value: f64,
}

impl Case {
    /// The scenario's TOML table with the key set.
    pub fn table(&self) -> toml::Table {
        let mut t: toml::Table = toml::from_str(&self.text).expect("shipped TOML");
        set(&mut t, &self.key, toml::Value::Float(self.value));
        t
    }

    /// The scenario's TOML text with the key set.
    pub fn toml(&self) -> String {
        toml::to_string(&self.table()).expect("a table serializes")
    }

    /// `--set KEY=VALUE` as the CLI spells it, if the key is settable there (not an
    /// entry of an array of tables).
    pub fn setting(&self) -> Option<String> {
        (!self.key.contains('[')).then(|| format!("{}={:e}", self.key, self.value))
    }

    /// Whether `message` names this case's key (its full dotted path, or its table and
    /// its name, as a model's refusal of a per-mode key does: `plant.modes[0].stiffness`).
    pub fn named_in(&self, message: &str) -> bool {
        let plain = self.key.replace(['[', ']'], "");
        let first = self.key.split('.').next().unwrap_or("");
        let first = first.split('[').next().unwrap_or(first);
        let last = self.key.rsplit('.').next().unwrap_or("");
        message.contains(&self.key)
            || message.contains(&plain)
            || (message.contains(first) && message.contains(last))
    }
}

/// Set the dotted `key` (with `name[i]` for an entry of an array of tables).
fn set(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("a key");
    let mut here = table;
    for part in parts {
        let next = match part.split_once('[') {
            Some((name, i)) => {
                let i: usize = i.trim_end_matches(']').parse().expect("an index");
                here.get_mut(name)
                    .and_then(|v| v.as_array_mut())
                    .and_then(|a| a.get_mut(i))
                    .and_then(|v| v.as_table_mut())
                    .expect("the array entry exists")
            }
            None => here
                .entry(part)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .expect("a table"),
        };
        here = next;
    }
    here.insert(last.to_string(), value);
}

/// The keys serde lists for the table at `path` of `table` (probed in place, so that a
/// table's `kind` chooses its keys).
fn accepted(table: &toml::Table, path: &str) -> Vec<String> {
    let mut probe = table.clone();
    let key = if path.is_empty() {
        PROBE.to_string()
    } else {
        format!("{path}.{PROBE}")
    };
    set(&mut probe, &key, toml::Value::Integer(1));
    let message = match Scenario::from_table(probe) {
        Ok(_) => return Vec::new(),
        Err(e) => e.to_string(),
    };
    let Some(list) = message.split(&format!("unknown field `{PROBE}`, ")).nth(1) else {
        return Vec::new();
    };
    let list = list
        .trim_start_matches("expected ")
        .trim_start_matches("one of ")
        .replace(" or ", ", ");
    list.lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(|k| k.trim().trim_matches('`').to_string())
        .filter(|k| !k.is_empty())
        .collect()
}

/// Whether setting `key` to a number is something other than a type error.
fn takes_a_number(table: &toml::Table, key: &str) -> bool {
    let mut t = table.clone();
    set(&mut t, key, toml::Value::Float(1.5));
    match Scenario::from_table(t) {
        Ok(_) => true,
        Err(e) => {
            let m = e.to_string();
            !(m.contains("invalid type") || m.contains("expected a table"))
        }
    }
}

/// The numeric keys of the scenario `text`.
pub fn numeric_keys(text: &str) -> Vec<String> {
    let table: toml::Table = toml::from_str(text).expect("shipped TOML");
    let mut keys = std::collections::BTreeSet::new();
    // The tables it has, and the keys they accept.
    let mut tables = vec![String::new()];
    collect_tables(&table, "", &mut tables);
    for path in &tables {
        for k in accepted(&table, path) {
            let full = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            let is_table = lookup(&table, &full).is_some_and(|v| v.is_table());
            if !is_table && !full.contains('[') && takes_a_number(&table, &full) {
                keys.insert(full);
            }
        }
    }
    // Every number it sets, arrays of tables included.
    numbers_in(&table, "", &mut keys);
    keys.into_iter().collect()
}

fn lookup<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut here = table.get(parts.next()?)?;
    for p in parts {
        here = here.as_table()?.get(p)?;
    }
    Some(here)
}

fn collect_tables(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if let toml::Value::Table(t) = v {
            out.push(path.clone());
            collect_tables(t, &path, out);
        }
    }
}

fn numbers_in(table: &toml::Table, prefix: &str, out: &mut std::collections::BTreeSet<String>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Float(_) => {
                out.insert(path);
            }
            toml::Value::Table(t) => numbers_in(t, &path, out),
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::Value::Table(t) = item {
                        numbers_in(t, &format!("{path}[{i}]"), out);
                    }
                }
            }
            _ => {}
        }
    }
}

/// Every case: each numeric key of each shipped scenario at each of [`VALUES`].
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for path in shipped() {
        let text = std::fs::read_to_string(&path).expect("a shipped scenario");
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        for key in numeric_keys(&text) {
            for value in VALUES {
                out.push(Case {
                    scenario: name.clone(),
                    text: text.clone(),
                    key: key.clone(),
                    value,
                });
            }
        }
    }
    out
}

/// How one case ended at a door.
#[derive(Debug)]
pub enum Ended<T> {
    /// Within the limit, with this.
    Done(T),
    /// Still running at the limit (the thread is left behind: the test fails anyway).
    Hung,
    /// It panicked.
    Panicked,
}

/// `work()` on a thread of its own, within [`TIME_LIMIT_S`].
pub fn within_limit<T: Send + 'static>(work: impl FnOnce() -> T + Send + 'static) -> Ended<T> {
    use std::sync::mpsc::RecvTimeoutError;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    match rx.recv_timeout(std::time::Duration::from_secs_f64(TIME_LIMIT_S)) {
        Ok(v) => Ended::Done(v),
        Err(RecvTimeoutError::Timeout) => Ended::Hung,
        Err(RecvTimeoutError::Disconnected) => Ended::Panicked,
    }
}
