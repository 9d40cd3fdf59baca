//! The link's motion for pictures: the hub angle and the deflected beam
//! `w(x, t) = sum phi_i(x) q_i(t)` at evenly spaced frames (the HTML animation, the GIF).

use flexlink::model::{ModeShape, clamped_free_root};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

/// Points along the beam.
pub const BEAM_POINTS: usize = 25;

/// Frames of the link's motion.
#[derive(Debug, Clone)]
pub struct LinkMotion {
    /// Beam length `L` (m).
    pub length_m: f64,
    /// Positions along the beam, `0..=L` (m).
    pub x: Vec<f64>,
    /// Frame times (s).
    pub t: Vec<f64>,
    /// Hub angle per frame (rad).
    pub theta: Vec<f64>,
    /// Deflection at each `x`, per frame (m).
    pub w: Vec<Vec<f64>>,
    /// Drawing scale of the deflection: the largest shows as a quarter of `L`.
    pub exaggeration: f64,
    /// The setpoint in force per frame (rad): `[reference] steps` move it.
    pub theta_ref: Vec<f64>,
    /// Sample index of each frame in the trajectory.
    pub samples: Vec<usize>,
}

/// `n` indices spread over `0..len`, both ends included.
pub fn spread(len: usize, n: usize) -> Vec<usize> {
    if len <= n || n < 2 {
        return (0..len).collect();
    }
    (0..n)
        .map(|i| ((i as f64) * (len - 1) as f64 / (n - 1) as f64).round() as usize)
        .collect()
}

impl LinkMotion {
    /// `frames` frames of the first `samples` samples of `traj`, a run of `scenario`'s
    /// plant.
    pub fn of(scenario: &Scenario, traj: &Trajectory, samples: usize, frames: usize) -> LinkMotion {
        let plant = &scenario.plant;
        let c = plant.coefficients();
        let length = c.payload.lever_m;
        // phi_i(x) = phi_i(L) psi_i(x) / psi_i(L): the clamped-free shapes, scaled to the
        // model's tip values (exact for both presets, whose modes are these shapes).
        let x: Vec<f64> = (0..BEAM_POINTS)
            .map(|j| length * j as f64 / (BEAM_POINTS - 1) as f64)
            .collect();
        let shapes: Vec<Vec<f64>> = c
            .modes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let psi = ModeShape::new(clamped_free_root(i), length);
                x.iter()
                    .map(|&r| m.tip_shape * psi.value(r) / psi.value(length))
                    .collect()
            })
            .collect();
        let samples = spread(samples.min(traj.len()), frames);
        let w: Vec<Vec<f64>> = samples
            .iter()
            .map(|&k| {
                let state = traj.state(k);
                (0..BEAM_POINTS)
                    .map(|j| {
                        shapes
                            .iter()
                            .enumerate()
                            .map(|(i, s)| s[j] * state[1 + i])
                            .sum()
                    })
                    .collect()
            })
            .collect();
        let peak = w.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let exaggeration = if peak > 0.0 {
            (0.25 * length / peak).max(1.0).round()
        } else {
            1.0
        };
        LinkMotion {
            length_m: length,
            t: samples.iter().map(|&k| traj.t[k]).collect(),
            theta: samples.iter().map(|&k| traj.state(k)[0]).collect(),
            w,
            x,
            exaggeration,
            theta_ref: samples
                .iter()
                .map(|&k| scenario.theta_reference_at(traj.t[k]))
                .collect(),
            samples,
        }
    }

    /// Frame `i`'s beam as points in units of `L`, `y` up: `(x, y)` along the deflected
    /// link.
    pub fn beam(&self, i: usize) -> Vec<(f64, f64)> {
        let (s, c) = self.theta[i].sin_cos();
        self.x
            .iter()
            .zip(&self.w[i])
            .map(|(&x, &w)| {
                let (a, b) = (x / self.length_m, w * self.exaggeration / self.length_m);
                (a * c - b * s, a * s + b * c)
            })
            .collect()
    }
}
