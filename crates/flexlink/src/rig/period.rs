//! The rig's clock checked against the scenario's: the controller's model, estimator
//! and horizon were discretized at `step_s`, so a rig that samples at another rate
//! (1 kHz into a 500 Hz scenario is the likeliest mistake) gets answers computed for
//! the wrong time. The period of each accepted sample is its `t_s` step divided by its
//! `seq` step (a lost packet is not a slow clock).

use crate::scenario::{Limit, PeriodCheck, Trip};

/// Watches the rig's sample period.
#[derive(Debug, Clone)]
pub struct PeriodWatch {
    step_s: f64,
    check: PeriodCheck,
    last: Option<(u64, f64)>,
    beyond: usize,
}

impl PeriodWatch {
    /// A watch for a scenario sampled every `step_s`.
    pub fn new(step_s: f64, check: PeriodCheck) -> Self {
        PeriodWatch {
            step_s,
            check,
            last: None,
            beyond: 0,
        }
    }

    /// Take the sample `(seq, t_s)`: a trip once its period has been beyond the
    /// tolerance `trip_samples` times in a row.
    pub fn observe(&mut self, seq: u64, t_s: f64) -> Option<Trip> {
        let period = self.last.and_then(|last| sample_period(last, (seq, t_s)));
        self.last = Some((seq, t_s));
        let p = period?;
        // Written so that a NaN period (it cannot arise from finite stamps) counts too.
        let within = (p - self.step_s).abs() <= self.check.tolerance * self.step_s;
        self.beyond = if within { 0 } else { self.beyond + 1 };
        (self.beyond >= self.check.trip_samples).then_some(Trip {
            reason: Limit::SamplePeriod,
            value: p,
            limit: self.step_s,
        })
    }
}

/// The period (s) of the sample `(seq, t_s)` after `last`: the time step per `seq`
/// step; `None` unless `seq` is newer.
pub fn sample_period(last: (u64, f64), now: (u64, f64)) -> Option<f64> {
    (now.0 > last.0).then(|| (now.1 - last.1) / (now.0 - last.0) as f64)
}

/// What a `sample_period` trip says: the rate seen and the one the scenario was built for.
pub fn describe(period_s: f64, step_s: f64) -> String {
    format!(
        "the rig samples every {} ms ({} Hz), the scenario was built for {} ms ({} Hz): \
         set the rig's rate, or the scenario's step_s, to the other",
        round(period_s * 1e3),
        round(1.0 / period_s),
        round(step_s * 1e3),
        round(1.0 / step_s)
    )
}

/// Four significant digits, for a message.
fn round(v: f64) -> String {
    if v.is_finite() && v != 0.0 {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        let text = format!("{v:.digits$}");
        match digits {
            0 => text,
            _ => text.trim_end_matches('0').trim_end_matches('.').to_string(),
        }
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn watch() -> PeriodWatch {
        PeriodWatch::new(0.002, PeriodCheck::DEFAULT)
    }

    #[test]
    fn a_rig_at_twice_the_rate_trips_after_trip_samples() {
        let mut w = watch();
        let trips: Vec<bool> = (0..8)
            .map(|k| w.observe(k, k as f64 * 0.001).is_some())
            .collect();
        // Sample 0 has no period; samples 1..=4 are four beyond; the fifth trips.
        assert_eq!(trips, [false, false, false, false, false, true, true, true]);
    }

    #[test]
    fn jitter_within_tolerance_and_lost_packets_do_not_trip() {
        let mut w = watch();
        let mut t = 0.0;
        for k in 0..100u64 {
            // ±9 % jitter, and every tenth packet lost (its seq skipped).
            if k % 10 == 9 {
                continue;
            }
            t = k as f64 * 0.002 + if k % 2 == 0 { 0.00009 } else { -0.00009 };
            assert!(w.observe(k, t).is_none(), "sample {k}");
        }
        assert!(t > 0.0);
    }

    #[test]
    fn one_sample_back_in_tolerance_restarts_the_count() {
        let mut w = watch();
        let mut t = 0.0;
        let mut seq = 0;
        let mut step = |w: &mut PeriodWatch, dt: f64| {
            t += dt;
            seq += 1;
            w.observe(seq, t)
        };
        assert!(step(&mut w, 0.0).is_none());
        for _ in 0..4 {
            assert!(step(&mut w, 0.004).is_none());
        }
        assert!(step(&mut w, 0.002).is_none());
        for _ in 0..4 {
            assert!(step(&mut w, 0.004).is_none());
        }
        let trip = step(&mut w, 0.004).expect("the fifth in a row trips");
        assert_eq!(trip.reason, Limit::SamplePeriod);
        assert!((trip.value - 0.004).abs() < 1e-12 && trip.limit == 0.002);
    }

    #[test]
    fn the_message_names_both_rates() {
        let m = describe(0.001, 0.002);
        assert!(
            m.contains("1 ms (1000 Hz)") && m.contains("2 ms (500 Hz)"),
            "{m}"
        );
        let m = describe(0.0005, 0.02);
        assert!(
            m.contains("0.5 ms (2000 Hz)") && m.contains("20 ms (50 Hz)"),
            "{m}"
        );
    }
}
