//! What a run shows of the perturbation the sliding-mode layer must reject: the
//! disturbances' size and rate, and `F g(x)` of the controller's model along a run.

use super::Scenario;
use crate::control::{PerturbationBounds, move_numbers};
use crate::model::MAX_COEFFICIENT_NUMBERS;
use crate::sim::{Disturbance, Trajectory};

impl Scenario {
    /// Bounds for the gain guidance: the configured disturbances' size and rate, and
    /// `F g` of the controller's model along `reference_run` (at the adapted keys'
    /// estimate, [`Scenario::input_gains_along`]).
    pub fn perturbation_bounds(&self, reference_run: &Trajectory) -> PerturbationBounds {
        let scenario = self;
        let (d, d_rate) = scenario
            .disturbances
            .iter()
            .map(Disturbance::bounds)
            .fold((0.0, 0.0), |acc, b| (acc.0 + b.0, acc.1 + b.1));
        let f = scenario
            .ism
            .as_ref()
            .map(|i| i.f.clone())
            .unwrap_or_default();
        let fg = scenario.input_gains_along(reference_run, &f);
        let dt = scenario.settings.step_s;
        PerturbationBounds {
            disturbance_nm: d,
            disturbance_rate_nm_per_s: d_rate,
            fg_min: fg.iter().copied().fold(f64::INFINITY, f64::min),
            fg_max: fg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            fg_rate_max: fg
                .windows(2)
                .map(|w| ((w[1] - w[0]) / dt).abs())
                .fold(0.0, f64::max),
        }
    }

    /// `f . g(x)` of the controller's model along `run`, per sample: at the adapted
    /// keys' estimate of that sample when the run adapts keys that move the model
    /// (the sliding-mode layer's model then follows them), else the scenario's model.
    /// Samples where `g` cannot be formed are left out.
    pub fn input_gains_along(&self, run: &Trajectory, f: &[f64]) -> Vec<f64> {
        let mut model = self.model.clone();
        let (nm, np) = (model.n_coords(), run.n_states / 2);
        let keys = self.estimator.as_ref().map(|e| e.adapt.as_slice());
        let keys = keys.unwrap_or_default();
        let follows =
            run.parameter_names.len() == keys.len() && keys.iter().any(|k| k.effect.moves_model());
        let mut nominal = [0.0; MAX_COEFFICIENT_NUMBERS];
        let len = model.numbers(&mut nominal);
        let mut numbers = nominal;
        let stride = 2 * keys.len();
        let mut g = vec![0.0; model.n_states()];
        let mut x = vec![0.0; model.n_states()];
        let mut fg: Vec<f64> = Vec::with_capacity(run.len());
        for k in 0..run.len() {
            if follows {
                numbers[..len].copy_from_slice(&nominal[..len]);
                let p = &run.parameters[k * stride..(k + 1) * stride];
                move_numbers(keys, |i| p[2 * i] - keys[i].nominal, &mut numbers[..len]);
                if model.set_numbers(&numbers[..len]).is_err() {
                    continue;
                }
            }
            let full = run.state(k);
            x[..nm].copy_from_slice(&full[..nm]);
            x[nm..].copy_from_slice(&full[np..np + nm]);
            if model.input_vector(&x, &mut g).is_ok() {
                fg.push(f.iter().zip(&g).map(|(a, b)| a * b).sum());
            }
        }
        fg
    }
}
