//! What a fit hands back: the estimates with their statistics, the prediction of the
//! fitted windows, and the identified scenario.

use super::spec::{Criterion, DELAY_KEY, MAX_FIT_DELAY};
use super::spectrum::{BandShare, Spectrum, band_shares, welch};
use super::termination::Termination;
use crate::scenario::{FitKey, Scenario};

/// One window of a fit: its span and the initial state it started from.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedWindow {
    /// Its first sample's time (s).
    pub start_s: f64,
    /// Its last sample's time (s).
    pub end_s: f64,
    /// Its initial state, estimated or the scenario's (the model's layout); empty for a
    /// prediction-error fit, whose filter estimates the states itself.
    pub x0: Vec<f64>,
}

/// Measured and simulated channels over the fitted windows.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// Sample times, window after window.
    pub t: Vec<f64>,
    /// Channel names.
    pub names: Vec<String>,
    /// Their units.
    pub units: Vec<&'static str>,
    /// Per channel, the log's values.
    pub measured: Vec<Vec<f64>>,
    /// Per channel, the model's.
    pub simulated: Vec<Vec<f64>>,
    /// Per channel, NRMSE fit (%) over all the windows together.
    pub fit_percent: Vec<f64>,
    /// Per channel, the mean over the windows of each window's own NRMSE fit (%): what
    /// MATLAB's `compare` reports window by window (a window's spread is its own, so
    /// this is the stricter number when the hub drifts between windows).
    pub window_fit_percent: Vec<f64>,
    /// Per channel, RMS of `measured - simulated` (channel unit).
    pub residual_rms: Vec<f64>,
    /// What `simulated` is: a simulation (output error), or predictions `H` samples
    /// ahead through the EKF (prediction error).
    pub criterion: Criterion,
    /// The number of samples of each window, in order (they sum to `t.len()`).
    pub window_rows: Vec<usize>,
}

impl Prediction {
    /// Channel `c`'s windows, each a slice of `series` (`measured[c]`, `simulated[c]`
    /// or a residual of the same layout).
    fn windows_of<'a>(&self, series: &'a [f64]) -> Vec<&'a [f64]> {
        let mut at = 0;
        self.window_rows
            .iter()
            .map(|rows| {
                at += rows;
                &series[at - rows..at]
            })
            .collect()
    }

    /// The sample interval (s), from the first window.
    fn interval(&self) -> f64 {
        let rows = self.window_rows.first().copied().unwrap_or(0);
        if rows < 2 {
            return 0.0;
        }
        (self.t[rows - 1] - self.t[0]) / (rows - 1) as f64
    }

    /// The power spectral density of channel `c`'s residual `measured - simulated`,
    /// averaged over the windows (Welch, a segment per window, cut to the shortest);
    /// `None` for windows under 4 samples.
    pub fn residual_spectrum(&self, c: usize) -> Option<Spectrum> {
        let r: Vec<f64> = self.measured[c]
            .iter()
            .zip(&self.simulated[c])
            .map(|(a, b)| a - b)
            .collect();
        welch(&self.windows_of(&r), self.interval())
    }

    /// The power spectral density of channel `c`'s measurement, the same way.
    pub fn measured_spectrum(&self, c: usize) -> Option<Spectrum> {
        welch(&self.windows_of(&self.measured[c]), self.interval())
    }

    /// Channel `c`'s residual and measured power by band ([`BANDS_HZ`](super::BANDS_HZ)); `None` for
    /// windows under 4 samples.
    pub fn band_shares(&self, c: usize) -> Option<Vec<BandShare>> {
        Some(band_shares(
            &self.residual_spectrum(c)?,
            &self.measured_spectrum(c)?,
        ))
    }
}

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The fitted keys, in order.
    pub keys: Vec<String>,
    /// The starting values.
    pub start: Vec<f64>,
    /// The estimates (the last iterate when not converged).
    pub estimates: Vec<f64>,
    /// Standard errors (`None` when not identifiable).
    pub std_errors: Option<Vec<f64>>,
    /// Correlation matrix of the estimates (`None` when not identifiable).
    pub correlation: Option<Vec<Vec<f64>>>,
    /// The condition number of the column-normalized Jacobian.
    pub condition_number: f64,
    /// Why the data do not determine the parameters, when they do not.
    pub unidentifiable: Option<String>,
    /// Whether Levenberg–Marquardt met its convergence test.
    pub converged: bool,
    /// How it stopped.
    pub termination: Termination,
    /// Accepted iterations (Jacobian evaluations).
    pub iterations: usize,
    /// Model simulations (residual evaluations plus sensitivity runs).
    pub simulations: usize,
    /// `1/2 sum r^2` of the weighted residuals at the estimate.
    pub cost: f64,
    /// Each window's span and its initial state.
    pub windows: Vec<FittedWindow>,
    /// Per channel, the weight's sigma (channel unit).
    pub sigma: Vec<f64>,
    /// The fitted data against the model at the estimate.
    pub prediction: Prediction,
    /// The scenario's TOML with the estimates written in.
    pub table: toml::Table,
    /// With `controller.delay_samples` among the keys: the input delay chosen (samples),
    /// and the cost `1/2 sum r^2` of the best fit at every delay tried, in order.
    pub delay: Option<(usize, Vec<(usize, f64)>)>,
    /// What was minimized.
    pub criterion: Criterion,
}

impl Identification {
    /// 95 % confidence intervals, `estimate -+ 1.96 std_error` (normal: the residuals
    /// number thousands, so Student's t is the normal to three digits).
    pub fn ci95(&self) -> Option<Vec<[f64; 2]>> {
        self.std_errors.as_ref().map(|se| {
            self.estimates
                .iter()
                .zip(se)
                .map(|(e, s)| [e - 1.96 * s, e + 1.96 * s])
                .collect()
        })
    }

    /// Per key, whether its 95 % interval reaches a value the scenario refuses (a
    /// damping ratio below zero, a negative inertia): the data do not exclude an
    /// unphysical value, so the estimate is weaker than its interval reads. The bound is
    /// the scenario's own validation: each end is written into the identified scenario
    /// and validated. `None` per key when the interval is inside, and for every key
    /// without intervals.
    pub fn interval_crossings(&self) -> Vec<Option<String>> {
        let (Some(ci), Ok(scenario)) = (self.ci95(), Scenario::from_table(self.table.clone()))
        else {
            return vec![None; self.keys.len()];
        };
        self.keys
            .iter()
            .zip(&ci)
            .map(|(name, ends)| {
                let key = FitKey::parse(name).ok()?;
                ends.iter().zip(["lower", "upper"]).find_map(|(&end, which)| {
                    let mut t = self.table.clone();
                    key.write(&mut t, end, &scenario).ok()?;
                    Scenario::validate_only(t).err().map(|e| {
                        format!("the interval's {which} end {end:.3e} is refused by the scenario: {e}")
                    })
                })
            })
            .collect()
    }

    /// Whether every parameter is determined by the data.
    pub fn identifiable(&self) -> bool {
        self.unidentifiable.is_none()
    }

    /// The identified scenario as TOML, headed by comments saying where the estimates
    /// came from (`source`) and how sure they are, or that they are not.
    pub fn to_toml(&self, source: &str) -> Result<String, toml::ser::Error> {
        use std::fmt::Write as _;
        let body = toml::to_string(&self.table)?;
        let mut head = format!("# Identified by `flexlink identify` from {source}.\n");
        match &self.std_errors {
            Some(se) => {
                for ((k, v), s) in self.keys.iter().zip(&self.estimates).zip(se) {
                    let _ = writeln!(head, "#   {k} = {v:.6e} +- {s:.2e} (1 standard error)");
                }
            }
            None => {
                let _ = writeln!(
                    head,
                    "# NOT IDENTIFIABLE: {}\n# The values below are one point of a family that fits equally well.",
                    self.unidentifiable.as_deref().unwrap_or("")
                );
            }
        }
        if let Criterion::PredictionError { horizon } = self.criterion {
            let _ = writeln!(
                head,
                "# Criterion: prediction error, {horizon} sample(s) ahead through the EKF."
            );
        }
        if let Some((d, _)) = &self.delay {
            let _ = writeln!(
                head,
                "#   {DELAY_KEY} = {d} (profiled over 0..={MAX_FIT_DELAY}: the lowest cost)"
            );
        }
        if !self.converged {
            let _ = writeln!(
                head,
                "# DID NOT CONVERGE ({}): the last iterate.",
                self.termination
            );
        }
        Ok(format!("{head}\n{body}"))
    }
}
