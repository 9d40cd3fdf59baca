//! Disturbance torques added to the applied input (matched disturbances).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use super::PlantChange;

/// One disturbance component; the configured components are summed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Disturbance {
    /// `amplitude sin(2 pi f t + phase)`.
    Sine {
        /// Amplitude (N m).
        amplitude_nm: f64,
        /// Frequency (Hz).
        frequency_hz: f64,
        /// Phase at `t = 0` (rad).
        phase_rad: f64,
    },
    /// `size` from `time_s` on.
    Step {
        /// When it starts (s).
        time_s: f64,
        /// Its size (N m).
        size_nm: f64,
    },
    /// Gaussian noise of standard deviation `std_nm` through a first-order low-pass of
    /// corner `bandwidth_hz` (stationary standard deviation `std_nm`), reproducible by `seed`.
    Noise {
        /// Stationary standard deviation (N m).
        std_nm: f64,
        /// Corner of the low-pass (Hz).
        bandwidth_hz: f64,
        /// Seed of the generator.
        seed: u64,
    },
}

impl Disturbance {
    /// Bound on `|d|` and on `|d d/dt|` (the rate bound of band-limited noise is a
    /// 3-sigma estimate, not a hard bound).
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Disturbance::Sine {
                amplitude_nm,
                frequency_hz,
                ..
            } => (
                amplitude_nm.abs(),
                amplitude_nm.abs() * 2.0 * std::f64::consts::PI * frequency_hz.abs(),
            ),
            // A step has an unbounded rate at its instant; report the size and a zero
            // rate elsewhere (super-twisting absorbs it as a new initial condition).
            Disturbance::Step { size_nm, .. } => (size_nm.abs(), 0.0),
            Disturbance::Noise {
                std_nm,
                bandwidth_hz,
                ..
            } => (
                3.0 * std_nm,
                3.0 * std_nm * 2.0 * std::f64::consts::PI * bandwidth_hz,
            ),
        }
    }
}

/// The sum of several disturbances, sampled once per step (held over the step), and the
/// changes of the true plant (payload steps), which the doors' plant steppers apply.
#[derive(Debug, Clone)]
pub struct DisturbanceSignal {
    parts: Vec<Disturbance>,
    noise: Vec<NoiseState>,
    step_s: f64,
    plant_changes: Vec<PlantChange>,
}

#[derive(Debug, Clone)]
struct NoiseState {
    rng: ChaCha8Rng,
    value: f64,
    pole: f64,
    std: f64,
}

impl DisturbanceSignal {
    /// The sum of `parts`, sampled every `step_s` (the noise is held over a step).
    pub fn new(parts: &[Disturbance], step_s: f64) -> Self {
        let noise = parts
            .iter()
            .filter_map(|d| match *d {
                Disturbance::Noise {
                    std_nm,
                    bandwidth_hz,
                    seed,
                } => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    let first: f64 = StandardNormal.sample(&mut rng);
                    Some(NoiseState {
                        rng,
                        value: std_nm * first,
                        pole: (-2.0 * std::f64::consts::PI * bandwidth_hz * step_s).exp(),
                        std: std_nm,
                    })
                }
                _ => None,
            })
            .collect();
        DisturbanceSignal {
            parts: parts.to_vec(),
            noise,
            step_s,
            plant_changes: Vec::new(),
        }
    }

    /// The same torques, with the true plant changing as `changes` say (in time order).
    pub fn with_plant_changes(self, changes: &[PlantChange]) -> Self {
        DisturbanceSignal {
            plant_changes: changes.to_vec(),
            ..self
        }
    }

    /// The changes of the true plant, in time order.
    pub fn plant_changes(&self) -> &[PlantChange] {
        &self.plant_changes
    }

    /// No disturbance.
    pub fn none() -> Self {
        Self::new(&[], 1.0)
    }

    /// Whether no torque is configured (plant changes aside).
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The disturbance at sample `k` (time `k step_s`). Must be called for
    /// `k = 0, 1, 2, ...` in order (noise is a sequence).
    pub fn sample(&mut self, k: usize) -> f64 {
        let t = k as f64 * self.step_s;
        let mut total = 0.0;
        let mut noise_index = 0;
        for part in &self.parts {
            total += match *part {
                Disturbance::Sine {
                    amplitude_nm,
                    frequency_hz,
                    phase_rad,
                } => {
                    amplitude_nm * (2.0 * std::f64::consts::PI * frequency_hz * t + phase_rad).sin()
                }
                Disturbance::Step { time_s, size_nm } => {
                    if t >= time_s {
                        size_nm
                    } else {
                        0.0
                    }
                }
                Disturbance::Noise { .. } => {
                    let n = &mut self.noise[noise_index];
                    noise_index += 1;
                    let out = n.value;
                    let w: f64 = StandardNormal.sample(&mut n.rng);
                    n.value = n.pole * n.value + (1.0 - n.pole * n.pole).sqrt() * n.std * w;
                    out
                }
            };
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_reproducible_and_has_the_requested_spread() {
        let parts = [Disturbance::Noise {
            std_nm: 0.2,
            bandwidth_hz: 20.0,
            seed: 7,
        }];
        let mut a = DisturbanceSignal::new(&parts, 1e-3);
        let mut b = DisturbanceSignal::new(&parts, 1e-3);
        let xs: Vec<f64> = (0..200_000).map(|k| a.sample(k)).collect();
        assert!(xs.iter().enumerate().all(|(k, x)| *x == b.sample(k)));
        let var = xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64;
        // 200 s of noise with a 8 ms correlation time: ~25000 independent samples, so
        // the sample standard deviation is within a few percent of 0.2.
        assert!((var.sqrt() - 0.2).abs() < 0.02, "std {}", var.sqrt());
    }

    #[test]
    fn components_add_up() {
        let parts = [
            Disturbance::Sine {
                amplitude_nm: 0.4,
                frequency_hz: 1.0,
                phase_rad: 0.0,
            },
            Disturbance::Step {
                time_s: 0.5,
                size_nm: 0.1,
            },
        ];
        let mut d = DisturbanceSignal::new(&parts, 0.125);
        assert_eq!(d.sample(0), 0.0);
        assert!((d.sample(2) - 0.4).abs() < 1e-15); // t = 0.25: sine peak, before the step
        assert!((d.sample(4) - 0.1).abs() < 1e-12); // t = 0.5: sine zero, step on
    }
}
