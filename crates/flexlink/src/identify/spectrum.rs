//! Where in frequency a residual lies: the power spectral density averaged over the
//! windows of a fit (Welch's method, one segment per window), so that a model's miss
//! can be told apart — a slow drift of the hub, a mode's band, sensor noise.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::Serialize;

/// The bands (Hz) in which a residual's power is split in reports: a hub's drift, a
/// flexible link's first mode, its higher modes, the rest.
pub const BANDS_HZ: [(f64, f64); 5] = [
    (0.0, 2.0),
    (2.0, 5.0),
    (5.0, 20.0),
    (20.0, 100.0),
    (100.0, f64::INFINITY),
];

/// One band's share of a channel's power.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandShare {
    /// Its lower edge (Hz, included).
    pub lo_hz: f64,
    /// Its upper edge (Hz, excluded; `None`: to the Nyquist frequency).
    pub hi_hz: Option<f64>,
    /// The share of the residual's power in it (%).
    pub residual_percent: f64,
    /// The share of the measurement's power in it (%).
    pub measured_percent: f64,
}

/// The shares of `residual`'s and `measured`'s power in each of [`BANDS_HZ`].
pub fn band_shares(residual: &Spectrum, measured: &Spectrum) -> Vec<BandShare> {
    let (rt, mt) = (
        residual.power_in(0.0, f64::INFINITY),
        measured.power_in(0.0, f64::INFINITY),
    );
    BANDS_HZ
        .iter()
        .map(|(lo, hi)| BandShare {
            lo_hz: *lo,
            hi_hz: hi.is_finite().then_some(*hi),
            residual_percent: 100.0 * residual.power_in(*lo, *hi) / rt,
            measured_percent: 100.0 * measured.power_in(*lo, *hi) / mt,
        })
        .collect()
}

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The frequencies (Hz), `0` to the Nyquist frequency in steps of `1 / T`, `T` the
    /// shortest segment's length.
    pub frequency_hz: Vec<f64>,
    /// The density at each (signal unit squared per Hz).
    pub density: Vec<f64>,
}

impl Spectrum {
    /// The power between `lo` (included) and `hi` (excluded), in the signal's unit
    /// squared: the density summed over those frequencies times their spacing. A
    /// frequency within a millionth of the spacing of an edge counts as on it (`k df`
    /// lands a rounding error beside a round edge).
    pub fn power_in(&self, lo: f64, hi: f64) -> f64 {
        let df = self.frequency_hz.get(1).copied().unwrap_or(0.0);
        let eps = 1e-6 * df;
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= lo - eps && **f < hi - eps)
            .map(|(_, p)| p * df)
            .sum()
    }
}

/// Welch's estimate from `segments` sampled every `dt` seconds: each segment cut to the
/// shortest one's length, its mean removed, a Hann window applied, its periodogram
/// `2 |X_k|^2 / (fs sum w^2)` (not doubled at 0 and the Nyquist frequency) averaged over
/// the segments. The scaling makes the density's integral the windowed signal's mean
/// square divided by the window's: for a stationary signal, its variance. `None` when
/// no segment has 4 samples.
pub fn welch(segments: &[&[f64]], dt: f64) -> Option<Spectrum> {
    let n = segments.iter().map(|s| s.len()).min()?;
    if n < 4 || !(dt > 0.0 && dt.is_finite()) {
        return None;
    }
    let window: Vec<f64> = (0..n)
        .map(|k| {
            let s = (std::f64::consts::PI * k as f64 / n as f64).sin();
            s * s
        })
        .collect();
    let energy: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(n);
    let bins = n / 2 + 1;
    let mut density = vec![0.0; bins];
    let mut buffer = vec![Complex::new(0.0, 0.0); n];
    for segment in segments {
        let seg = &segment[..n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((b, x), w) in buffer.iter_mut().zip(seg).zip(&window) {
            *b = Complex::new((x - mean) * w, 0.0);
        }
        fft.process(&mut buffer);
        for (k, d) in density.iter_mut().enumerate() {
            let one_sided = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            *d += one_sided * buffer[k].norm_sqr() * dt / energy;
        }
    }
    let count = segments.len() as f64;
    density.iter_mut().for_each(|d| *d /= count);
    let df = 1.0 / (n as f64 * dt);
    Some(Spectrum {
        frequency_hz: (0..bins).map(|k| k as f64 * df).collect(),
        density,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_puts_its_mean_square_at_its_frequency() {
        // 8 Hz, amplitude 0.3, in 1-s segments at 1 kHz: an integer number of cycles,
        // so the windowed mean square over the window's is exactly A^2 / 2 (the Hann
        // window squared has harmonics up to 2 Hz only, far below 2 x 8 Hz).
        let dt = 1e-3;
        let segs: Vec<Vec<f64>> = (0..3)
            .map(|s| {
                (0..1000)
                    .map(|k| {
                        let t = (s * 1000 + k) as f64 * dt;
                        0.3 * (std::f64::consts::TAU * 8.0 * t + 0.4).sin()
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = segs.iter().map(|s| s.as_slice()).collect();
        let s = welch(&refs, dt).unwrap();
        assert_eq!(s.frequency_hz.len(), 501);
        assert!((s.frequency_hz[1] - 1.0).abs() < 1e-12);
        let total = s.power_in(0.0, 1e9);
        assert!((total - 0.045).abs() < 1e-12, "{total}");
        // The Hann window spreads a bin-centred tone over its neighbours only.
        assert!((s.power_in(7.0, 10.0) - 0.045).abs() < 1e-12);
        let peak = (0..s.density.len())
            .max_by(|a, b| s.density[*a].total_cmp(&s.density[*b]))
            .unwrap();
        assert_eq!(s.frequency_hz[peak], 8.0);
    }

    #[test]
    fn white_noise_is_flat_at_its_variance_over_the_band() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let dt = 1e-3;
        let segs: Vec<Vec<f64>> = (0..200)
            .map(|_| {
                (0..500)
                    .map(|_| {
                        let e: f64 = StandardNormal.sample(&mut rng);
                        0.01 * e
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = segs.iter().map(|s| s.as_slice()).collect();
        let s = welch(&refs, dt).unwrap();
        // Density sigma^2 / (fs / 2) everywhere; halves of the band hold half each.
        // 200 segments of 500: the relative scatter of a half-band's power is ~1 %,
        // and the mean removal takes 1/500 of the variance.
        let (low, high) = (s.power_in(0.0, 250.0), s.power_in(250.0, 1e9));
        for half in [low, high] {
            assert!((half / 0.5e-4 - 1.0).abs() < 0.05, "{low} {high}");
        }
    }

    #[test]
    fn a_bin_a_rounding_error_below_an_edge_belongs_above_it() {
        let s = Spectrum {
            frequency_hz: vec![0.0, 0.999_999_999_9, 1.999_999_999_8, 2.999_999_999_7],
            density: vec![1.0, 2.0, 4.0, 8.0],
        };
        let df = s.frequency_hz[1];
        assert_eq!(s.power_in(0.0, 2.0), 3.0 * df);
        assert_eq!(s.power_in(2.0, 3.0), 4.0 * df);
    }

    #[test]
    fn too_short_or_bad_steps_give_none() {
        assert!(welch(&[&[1.0, 2.0, 3.0]], 1e-3).is_none());
        assert!(welch(&[], 1e-3).is_none());
        assert!(welch(&[&[1.0; 8]], 0.0).is_none());
    }
}
