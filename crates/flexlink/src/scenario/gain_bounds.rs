//! What a run shows of the perturbation the sliding-mode layer must reject: the
//! disturbances' size and rate, and `F g(x)` of the controller's model along a run.

use super::Scenario;
use crate::control::PerturbationBounds;
use crate::sim::{Disturbance, Trajectory};

impl Scenario {
    /// Bounds for the gain guidance: the configured disturbances' size and rate, and
    /// `F g` of the controller's model along `reference_run`.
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
        let model = &scenario.model;
        let (nm, np) = (model.n_coords(), reference_run.n_states / 2);
        let mut g = vec![0.0; model.n_states()];
        let mut x = vec![0.0; model.n_states()];
        let mut fg: Vec<f64> = Vec::with_capacity(reference_run.len());
        for k in 0..reference_run.len() {
            let full = reference_run.state(k);
            x[..nm].copy_from_slice(&full[..nm]);
            x[nm..].copy_from_slice(&full[np..np + nm]);
            if model.input_vector(&x, &mut g).is_ok() {
                fg.push(f.iter().zip(&g).map(|(a, b)| a * b).sum());
            }
        }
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
}
