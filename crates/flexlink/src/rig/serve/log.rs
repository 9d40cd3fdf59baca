//! The served rig's log: every answered sample, with room reserved before the loop so
//! that it does not allocate while it runs.

use crate::control::{Command, Parameters};
use crate::model::FlexibleLink;
use crate::sim::{Column, channel_unit_and_meaning, state_unit_and_meaning};

/// Every answered sample: what arrived, what was answered, when.
#[derive(Debug, Clone, Default)]
pub struct RigLog {
    /// The channels' names (the state's names without `[sensors]`).
    pub names: Vec<String>,
    /// The rig's time stamps (s).
    pub t: Vec<f64>,
    /// The rig's sequence numbers.
    pub seq: Vec<u64>,
    /// The measurements, row-major, `names.len()` per sample.
    pub y: Vec<f64>,
    /// The estimates, row-major, `n_estimate` per sample (empty without an estimator).
    pub estimates: Vec<f64>,
    /// Values per estimate.
    pub n_estimate: usize,
    /// The adapted keys (`[estimator] adapt`) and their units.
    pub parameter_names: Vec<(String, &'static str)>,
    /// Per sample, each key's estimate then its standard deviation (the layout of
    /// `Trajectory::parameters`; empty without adapted keys).
    pub parameters: Vec<f64>,
    /// The commands the controller computed.
    pub commands: Vec<Command>,
    /// The input sent to the rig (after the `[safety]` clip, or the stop ramp).
    pub applied: Vec<f64>,
    /// Nanoseconds from the arrival of the first valid sample to the packet's arrival
    /// and to the answer (the first sample's `rx_ns` is 0).
    pub rx_ns: Vec<u64>,
    /// See `rx_ns`.
    pub tx_ns: Vec<u64>,
    /// The controller's step (µs).
    pub compute_us: Vec<f64>,
}

/// One answered sample, as logged.
pub(super) struct Answered<'a> {
    pub(super) t_s: f64,
    pub(super) seq: u64,
    pub(super) y: &'a [f64],
    /// The state the controller acted on; `None` repeats the last one (a stop ramp).
    pub(super) estimate: Option<&'a [f64]>,
    /// The adapted keys' estimates; `None` repeats the last ones.
    pub(super) parameters: Option<Parameters<'a>>,
    pub(super) command: Command,
    pub(super) applied: f64,
    pub(super) rx_ns: u64,
    pub(super) tx_ns: u64,
    pub(super) compute_us: f64,
}

impl RigLog {
    /// Append `a` (into room reserved before the loop: no allocation while it runs).
    pub(super) fn record(&mut self, a: Answered) {
        self.t.push(a.t_s);
        self.seq.push(a.seq);
        self.y.extend_from_slice(a.y);
        match a.estimate {
            Some(e) => {
                self.n_estimate = e.len();
                self.estimates.extend_from_slice(e);
            }
            None if self.n_estimate > 0 => {
                let last = self.estimates.len() - self.n_estimate;
                self.estimates.extend_from_within(last..);
            }
            None => {}
        }
        let n = 2 * self.parameter_names.len();
        match a.parameters {
            Some(p) if n > 0 => {
                for (v, s) in p.values.iter().zip(p.std) {
                    self.parameters.extend_from_slice(&[*v, *s]);
                }
            }
            _ if n > 0 && self.parameters.len() >= n => {
                let last = self.parameters.len() - n;
                self.parameters.extend_from_within(last..);
            }
            _ => {}
        }
        self.commands.push(a.command);
        self.applied.push(a.applied);
        self.rx_ns.push(a.rx_ns);
        self.tx_ns.push(a.tx_ns);
        self.compute_us.push(a.compute_us);
    }
}

impl RigLog {
    /// An empty log of the channels `names` with room for `samples` samples of `m`
    /// channels, `n_estimate` estimated states and the adapted keys `parameter_names`.
    pub(super) fn with_room(
        names: Vec<String>,
        samples: usize,
        m: usize,
        n_estimate: usize,
        parameter_names: Vec<(String, &'static str)>,
    ) -> RigLog {
        RigLog {
            names,
            parameters: Vec::with_capacity(samples * 2 * parameter_names.len()),
            parameter_names,
            t: Vec::with_capacity(samples),
            seq: Vec::with_capacity(samples),
            y: Vec::with_capacity(samples * m),
            estimates: Vec::with_capacity(samples * n_estimate),
            commands: Vec::with_capacity(samples),
            applied: Vec::with_capacity(samples),
            rx_ns: Vec::with_capacity(samples),
            tx_ns: Vec::with_capacity(samples),
            compute_us: Vec::with_capacity(samples),
            ..RigLog::default()
        }
    }
}

impl RigLog {
    /// Channel `i` over the session.
    fn channel(&self, i: usize) -> Vec<f64> {
        let m = self.names.len();
        (0..self.t.len()).map(|k| self.y[k * m + i]).collect()
    }

    /// `trajectory.csv` of a session: the rig's time and sequence, each channel as
    /// received (`y_<channel>`), the estimate in `model`'s state order, the command's
    /// parts, the input sent, and the loop's timing.
    pub fn columns(&self, model: &FlexibleLink) -> Vec<Column> {
        let input = model.coefficients().actuator.unit;
        let column = |name: String, unit: &'static str, meaning: String, values: Vec<f64>| Column {
            name,
            unit,
            meaning,
            values,
        };
        let mut out = vec![
            column("t".into(), "s", "the rig's time".into(), self.t.clone()),
            column(
                "seq".into(),
                "-",
                "the rig's sequence number".into(),
                self.seq.iter().map(|s| *s as f64).collect(),
            ),
        ];
        for (i, name) in self.names.iter().enumerate() {
            let (unit, meaning) = channel_unit_and_meaning(name);
            out.push(column(
                format!("y_{name}"),
                unit,
                format!("{meaning}, as the rig sent it"),
                self.channel(i),
            ));
        }
        out.extend(self.estimate_columns(model));
        out.extend(self.parameter_columns());
        out.extend(self.command_columns(input));
        out
    }

    /// The estimate in `model`'s state order (none without an estimator).
    fn estimate_columns(&self, model: &FlexibleLink) -> Vec<Column> {
        let mut out = Vec::new();
        let column = |name: String, unit: &'static str, meaning: String, values: Vec<f64>| Column {
            name,
            unit,
            meaning,
            values,
        };
        let model_names = model.state_names();
        for i in 0..self.n_estimate {
            let (unit, meaning) = state_unit_and_meaning(i, model.n_modes());
            let name = model_names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("x{i}"));
            let values = (0..self.t.len())
                .map(|k| self.estimates[k * self.n_estimate + i])
                .collect();
            out.push(column(
                format!("{name}_hat"),
                unit,
                format!("estimate of the {meaning}"),
                values,
            ));
        }
        out
    }

    /// `p_<key>` and `p_<key>_std` of each adapted key, as `flexlink run` writes them.
    fn parameter_columns(&self) -> Vec<Column> {
        let n = self.parameter_names.len();
        let series = |j: usize| -> Vec<f64> {
            (0..self.t.len())
                .filter_map(|k| self.parameters.get(k * 2 * n + j).copied())
                .collect()
        };
        let mut out = Vec::with_capacity(2 * n);
        for (i, (name, unit)) in self.parameter_names.iter().enumerate() {
            out.push(Column {
                name: format!("p_{name}"),
                unit,
                meaning: format!("the estimate of the adapted key `{name}`"),
                values: series(2 * i),
            });
            out.push(Column {
                name: format!("p_{name}_std"),
                unit,
                meaning: format!("the standard deviation of `{name}`'s estimate"),
                values: series(2 * i + 1),
            });
        }
        out
    }

    /// The command's parts, the input sent (`input` its unit) and the loop's timing.
    fn command_columns(&self, input: &'static str) -> Vec<Column> {
        let part = |f: fn(&Command) -> f64| self.commands.iter().map(f).collect();
        let ns = |v: &[u64]| v.iter().map(|x| *x as f64).collect();
        let rest: [(&str, &'static str, &str, Vec<f64>); 7] = [
            (
                "u_nom",
                input,
                "the nominal controller's command",
                part(|c| c.u_nom),
            ),
            (
                "u_ism",
                input,
                "the sliding-mode layer's command",
                part(|c| c.u_ism),
            ),
            (
                "u",
                input,
                "the input sent (after the [safety] clip or the stop ramp)",
                self.applied.clone(),
            ),
            ("s", "-", "the sliding variable", part(|c| c.s)),
            (
                "rx_ns",
                "ns",
                "arrival from the first sample's",
                ns(&self.rx_ns),
            ),
            (
                "tx_ns",
                "ns",
                "answer from the first sample's arrival",
                ns(&self.tx_ns),
            ),
            (
                "compute_us",
                "us",
                "the controller's step",
                self.compute_us.clone(),
            ),
        ];
        rest.into_iter()
            .map(|(name, unit, meaning, values)| Column {
                name: name.into(),
                unit,
                meaning: meaning.into(),
                values,
            })
            .collect()
    }

    /// `log.csv` of a session: `t`, `u` and each channel, the columns `flexlink
    /// identify` reads (`input` is the input's unit).
    pub fn identify_columns(&self, input: &'static str) -> Vec<Column> {
        let mut out = vec![
            Column {
                name: "t".into(),
                unit: "s",
                meaning: "the rig's time".into(),
                values: self.t.clone(),
            },
            Column {
                name: "u".into(),
                unit: input,
                meaning: "the input sent to the rig".into(),
                values: self.applied.clone(),
            },
        ];
        for (i, name) in self.names.iter().enumerate() {
            let (unit, meaning) = channel_unit_and_meaning(name);
            out.push(Column {
                name: name.clone(),
                unit,
                meaning: meaning.into(),
                values: self.channel(i),
            });
        }
        out
    }
}
