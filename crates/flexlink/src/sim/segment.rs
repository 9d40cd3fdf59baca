//! A time window of a logged run, for the metrics of one move of a reference schedule.

use super::Trajectory;

impl Trajectory {
    /// The samples with `from_s <= t < to_s`, every series cut alike.
    pub fn between(&self, from_s: f64, to_s: f64) -> Trajectory {
        let lo = self.t.partition_point(|t| *t < from_s);
        let hi = self.t.partition_point(|t| *t < to_s).max(lo);
        // A series not logged (no estimator, no channels) stays empty.
        let rows = |v: &[f64], width: usize| {
            v.get(lo * width..hi * width)
                .map(<[f64]>::to_vec)
                .unwrap_or_default()
        };
        let measured = self.measurement_names.len();
        let adapted = 2 * self.parameter_names.len();
        Trajectory {
            n_states: self.n_states,
            t: rows(&self.t, 1),
            states: rows(&self.states, self.n_states),
            u_nom: rows(&self.u_nom, 1),
            u_ism: rows(&self.u_ism, 1),
            u: rows(&self.u, 1),
            disturbance: rows(&self.disturbance, 1),
            s: rows(&self.s, 1),
            tip_deflection: rows(&self.tip_deflection, 1),
            energy: rows(&self.energy, 1),
            slack: rows(&self.slack, 1),
            constraint_active: self
                .constraint_active
                .get(lo..hi)
                .map(<[bool]>::to_vec)
                .unwrap_or_default(),
            estimates: rows(&self.estimates, self.n_estimate),
            n_estimate: self.n_estimate,
            measurements: rows(&self.measurements, measured),
            measurement_names: self.measurement_names.clone(),
            parameters: rows(&self.parameters, adapted),
            parameter_names: self.parameter_names.clone(),
            parameter_units: self.parameter_units.clone(),
        }
    }
}
