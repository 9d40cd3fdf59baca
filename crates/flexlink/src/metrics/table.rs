//! The metrics' vocabulary as data: each `metrics.json` key with its unit class and
//! meaning, and how to read it from [`Metrics`]. Tune, the reports and the docs' test read
//! this table, so that no door lists the names or guesses a unit from a suffix.

use super::Metrics;

/// What a metric's unit is: fixed, or the plant input's (N m for a torque, V for a motor)
/// raised or divided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitClass {
    /// A unit of its own (`s`, `rad`, `%`, ...).
    Fixed(&'static str),
    /// The input's unit.
    Input,
    /// The input's unit per second.
    InputPerSecond,
    /// The input's unit squared, times seconds (an energy of the input).
    InputSquaredSeconds,
}

impl UnitClass {
    /// The unit for a plant whose input is in `input` (`"N m"` or `"V"`).
    pub fn unit(self, input: &str) -> String {
        match self {
            UnitClass::Fixed(u) => u.to_string(),
            UnitClass::Input => input.to_string(),
            UnitClass::InputPerSecond => format!("{input}/s"),
            UnitClass::InputSquaredSeconds => match input {
                "V" => "V² s".to_string(),
                "N m" => "N² m² s".to_string(),
                other => format!("({other})² s"),
            },
        }
    }
}

impl UnitClass {
    /// The unit as a reader is told it, whatever the input (`docs/vocabulary.md`).
    pub fn described(self) -> String {
        match self {
            UnitClass::Fixed(u) => u.to_string(),
            UnitClass::Input => "the input's (N m or V)".to_string(),
            UnitClass::InputPerSecond => "the input's per second".to_string(),
            UnitClass::InputSquaredSeconds => "the input's squared times s".to_string(),
        }
    }
}

/// One metric of `metrics.json`.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// The key in `metrics.json` (and a column of `compare.csv`, `sweep.csv`, ...).
    pub key: &'static str,
    /// Its unit.
    pub unit: UnitClass,
    /// What it measures, in a line.
    pub meaning: &'static str,
    read: fn(&Metrics) -> Option<f64>,
}

impl Metric {
    /// The metric's value in `m` (`None`: not reached, e.g. a run that never settles).
    pub fn of(&self, m: &Metrics) -> Option<f64> {
        (self.read)(m)
    }

    /// The metric named `key`.
    pub fn named(key: &str) -> Option<&'static Metric> {
        METRICS.iter().find(|m| m.key == key)
    }

    /// Every key, sorted (as a refusal lists them).
    pub fn keys_sorted() -> Vec<&'static str> {
        let mut keys: Vec<&str> = METRICS.iter().map(|m| m.key).collect();
        keys.sort_unstable();
        keys
    }
}

const fn metric(
    key: &'static str,
    unit: UnitClass,
    meaning: &'static str,
    read: fn(&Metrics) -> Option<f64>,
) -> Metric {
    Metric {
        key,
        unit,
        meaning,
        read,
    }
}

use UnitClass::{Fixed, Input, InputPerSecond, InputSquaredSeconds};

/// Every metric of [`Metrics`], in its fields' order.
pub const METRICS: &[Metric] = &[
    metric(
        "overshoot_pct",
        Fixed("%"),
        "excursion past the setpoint in the direction of the move, relative to the move",
        |m| m.overshoot_pct,
    ),
    metric(
        "paper_overshoot_pct",
        Fixed("%"),
        "the paper's Table 3 convention, (max theta - theta_ref) / (2 pi)",
        |m| Some(m.paper_overshoot_pct),
    ),
    metric(
        "settling_time_s",
        Fixed("s"),
        "last entry into the 5 % band around the setpoint (none if never settled)",
        |m| m.settling_time_s,
    ),
    metric(
        "max_abs_q",
        Fixed("m"),
        "peak of the first modal coordinate",
        |m| Some(m.max_abs_q),
    ),
    metric(
        "late_max_abs_theta_error_rad",
        Fixed("rad"),
        "peak hub-angle error over the second half of the run",
        |m| Some(m.late_max_abs_theta_error_rad),
    ),
    metric(
        "max_abs_tip_m",
        Fixed("m"),
        "peak tip deflection, all of the plant's modes",
        |m| Some(m.max_abs_tip_m),
    ),
    metric(
        "rmse_q",
        Fixed("m"),
        "RMS of the first modal coordinate over all samples",
        |m| Some(m.rmse_q),
    ),
    metric("max_abs_u", Input, "peak applied input", |m| {
        Some(m.max_abs_u)
    }),
    metric(
        "max_abs_s",
        Fixed("units of s"),
        "peak of the sliding variable (0 without a sliding-mode layer)",
        |m| Some(m.max_abs_s),
    ),
    metric(
        "ism_total_variation_per_s",
        InputPerSecond,
        "chattering of the sliding-mode command: its total variation per second",
        |m| Some(m.ism_total_variation_per_s),
    ),
    metric(
        "u_total_variation_per_s",
        InputPerSecond,
        "total variation per second of the applied input",
        |m| Some(m.u_total_variation_per_s),
    ),
    metric(
        "u_total_variation",
        Input,
        "total variation of the applied input, the sum of its steps' sizes",
        |m| Some(m.u_total_variation),
    ),
    metric(
        "input_energy",
        InputSquaredSeconds,
        "energy of the input, the integral of u^2 dt",
        |m| Some(m.input_energy),
    ),
    metric(
        "u_rms_after_settling",
        Input,
        "RMS of the input from the settling time on",
        |m| m.u_rms_after_settling,
    ),
    metric(
        "u_total_variation_after_settling",
        InputPerSecond,
        "total variation per second of the input from the settling time on",
        |m| m.u_total_variation_after_settling,
    ),
    metric(
        "u_total_variation_nm",
        Input,
        "deprecated name of u_total_variation",
        |m| Some(m.u_total_variation_nm),
    ),
    metric(
        "input_energy_n2m2s",
        InputSquaredSeconds,
        "deprecated name of input_energy",
        |m| Some(m.input_energy_n2m2s),
    ),
    metric(
        "rmse_theta_estimation_error",
        Fixed("rad"),
        "RMS of the estimator's hub-angle error (with an estimator)",
        |m| m.rmse_theta_estimation_error,
    ),
    metric(
        "rmse_q_estimation_error",
        Fixed("m"),
        "RMS of the estimator's first-mode error (with an estimator)",
        |m| m.rmse_q_estimation_error,
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Metrics whose every field holds a different value, so a row that reads the wrong
    /// field is caught.
    fn distinct() -> Metrics {
        let mut next = 0.0;
        let mut v = || {
            next += 1.0;
            next
        };
        Metrics {
            overshoot_pct: Some(v()),
            paper_overshoot_pct: v(),
            settling_time_s: Some(v()),
            max_abs_q: v(),
            late_max_abs_theta_error_rad: v(),
            max_abs_tip_m: v(),
            rmse_q: v(),
            max_abs_u: v(),
            max_abs_s: v(),
            ism_total_variation_per_s: v(),
            u_total_variation_per_s: v(),
            u_total_variation: v(),
            input_energy: v(),
            u_rms_after_settling: Some(v()),
            u_total_variation_after_settling: Some(v()),
            u_total_variation_nm: v(),
            input_energy_n2m2s: v(),
            rmse_theta_estimation_error: Some(v()),
            rmse_q_estimation_error: Some(v()),
        }
    }

    #[test]
    fn the_table_reads_every_serialized_key_and_its_own_field() {
        let m = distinct();
        let json = serde_json::to_value(m).unwrap();
        let object = json.as_object().unwrap();
        assert_eq!(
            object.len(),
            METRICS.len(),
            "a field without a row, or a row too many"
        );
        for row in METRICS {
            assert_eq!(
                object.get(row.key).and_then(|v| v.as_f64()),
                row.of(&m),
                "{}",
                row.key
            );
        }
    }

    #[test]
    fn units_follow_the_input() {
        let unit = |key| Metric::named(key).unwrap().unit;
        assert_eq!(unit("max_abs_u").unit("V"), "V");
        assert_eq!(unit("u_total_variation_per_s").unit("N m"), "N m/s");
        assert_eq!(unit("input_energy").unit("V"), "V² s");
        assert_eq!(unit("settling_time_s").unit("V"), "s");
        assert!(Metric::named("no_such_metric").is_none());
    }
}
