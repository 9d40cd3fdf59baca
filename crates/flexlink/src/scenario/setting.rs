//! One edit of a scenario from the command line or a binding: `KEY=VALUE`, a dotted key
//! and a TOML value (`ampc.np=500`, `ampc.q_weights=[10, 1e4]`, `estimator.kind=ekf`).

use super::{ScenarioError, parse_error};

/// A dotted scenario key and the value it is set to.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// Dotted path into the scenario's TOML tables.
    pub key: String,
    /// The value.
    pub value: toml::Value,
}

impl std::str::FromStr for Setting {
    type Err = String;

    /// `KEY=VALUE`; VALUE is a TOML value, or a bare word (`ekf`, `eq-34`) taken as a
    /// string.
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected KEY=VALUE"))?;
        let (key, value) = (key.trim(), value.trim());
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(format!(
                "`{s}`: the key must be a dotted path like plant.damping_ratio"
            ));
        }
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"));
        let bare_word = !value.is_empty()
            && value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        let value = match parsed {
            Some(v) => v,
            None if bare_word => toml::Value::String(value.to_string()),
            None => return Err(format!("`{key}`: `{value}` is not a TOML value")),
        };
        Ok(Setting {
            key: key.to_string(),
            value,
        })
    }
}

/// Longest dotted key (characters) and most parts it may have: the deepest scenario key
/// is three parts (`plant.beam.length_m`), so anything far beyond is a mistake, refused
/// before any table is built for it.
pub const MAX_KEY_CHARS: usize = 256;
/// See [`MAX_KEY_CHARS`].
pub const MAX_KEY_PARTS: usize = 8;

/// Set the dotted `key` (`ampc.np`, `plant.beam.length_m`) of a scenario's TOML to
/// `value`, creating tables on the way (as `--set` does); validation comes after.
pub fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    if key.chars().count() > MAX_KEY_CHARS {
        return Err(format!("the key is longer than {MAX_KEY_CHARS} characters"));
    }
    if key.split('.').count() > MAX_KEY_PARTS {
        return Err(format!(
            "the key has more than {MAX_KEY_PARTS} dotted parts"
        ));
    }
    if key.split('.').any(str::is_empty) {
        return Err("the key has an empty part (two dots, or a dot at an end)".to_string());
    }
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut here = table;
    for part in parts {
        here = here
            .entry(part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{part}` is not a table"))?;
    }
    here.insert(last.to_string(), value);
    Ok(())
}

/// The scenario text with `settings` applied in order (the text itself when there are
/// none, so that an unedited scenario is reported exactly as written).
pub fn apply_settings(text: &str, settings: &[Setting]) -> Result<String, ScenarioError> {
    if settings.is_empty() {
        return Ok(text.to_string());
    }
    let mut table: toml::Table = toml::from_str(text).map_err(parse_error)?;
    for s in settings {
        set_dotted(&mut table, &s.key, s.value.clone()).map_err(|reason| {
            ScenarioError::Invalid {
                field: s.key.clone(),
                reason,
            }
        })?;
    }
    toml::to_string(&table).map_err(parse_error)
}

/// When `text` is a well-formed scenario but `settings` applied to it are not, the
/// first setting that breaks it, as a refusal naming that setting (`KEY=VALUE`) — the
/// parser's line numbers would point into the edited text, where the user never looked.
/// `None` when the file itself is malformed (its own error stands).
pub(super) fn malformed_setting(text: &str, settings: &[Setting]) -> Option<ScenarioError> {
    let shape = |t: &str| toml::from_str::<super::file::ScenarioFile>(t).map(|_| ());
    shape(text).ok()?;
    (1..=settings.len()).find_map(|n| {
        let edited = apply_settings(text, &settings[..n]).ok()?;
        let e = shape(&edited).err()?;
        let s = &settings[n - 1];
        Some(ScenarioError::Invalid {
            field: s.key.clone(),
            reason: format!(
                "the setting `{}={}` (the file itself is well formed): {}",
                s.key,
                s.value,
                e.message()
            ),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_toml_or_bare_words() {
        let s: Setting = "ampc.np=500".parse().unwrap();
        assert_eq!(
            (s.key.as_str(), s.value.as_integer()),
            ("ampc.np", Some(500))
        );
        let s: Setting = "ampc.q_weights=[10, 1e4]".parse().unwrap();
        assert_eq!(s.value.as_array().map(Vec::len), Some(2));
        let s: Setting = "estimator.kind=ekf".parse().unwrap();
        assert_eq!(s.value.as_str(), Some("ekf"));
        assert!("ampc.np".parse::<Setting>().is_err());
        assert!("=3".parse::<Setting>().is_err());
        assert!("a..b=3".parse::<Setting>().is_err());
        let text = "[ampc]\nnp = 10\n";
        let typo: Setting = "ampc.nq=5".parse().unwrap();
        let fine: Setting = "ampc.np=20".parse().unwrap();
        let e = malformed_setting(text, &[fine.clone(), typo])
            .unwrap()
            .to_string();
        assert!(
            e.contains("`ampc.nq=5`") && e.contains("unknown field"),
            "{e}"
        );
        assert!(!e.contains("line"), "{e}");
        assert!(malformed_setting(text, std::slice::from_ref(&fine)).is_none());
        assert!(
            malformed_setting("[ampc]\nnq = 1\n", &[fine]).is_none(),
            "the file's own"
        );
        assert!(
            "a=[1,"
                .parse::<Setting>()
                .unwrap_err()
                .contains("not a TOML value")
        );
    }

    #[test]
    fn settings_edit_the_text_in_order() {
        let text = "name = \"x\"\n[ampc]\nnp = 100\n";
        assert_eq!(apply_settings(text, &[]).unwrap(), text);
        let edited = apply_settings(
            text,
            &[
                "ampc.np=200".parse().unwrap(),
                "ampc.np=300".parse().unwrap(),
            ],
        )
        .unwrap();
        let t: toml::Table = toml::from_str(&edited).unwrap();
        assert_eq!(t["ampc"]["np"].as_integer(), Some(300));
        let e = apply_settings(text, &["name.x=1".parse().unwrap()]).unwrap_err();
        assert!(e.to_string().contains("name.x"), "{e}");
    }
}
