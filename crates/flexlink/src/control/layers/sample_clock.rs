//! The time of a controller's samples must increase: every stack integrates, estimates
//! and predicts over `t` — a sample stamped before the last one (a rig's clock reset, a
//! replayed log, a caller's bug) would be stepped as if time had moved forward.

use crate::control::ControlError;

/// The last sample's time, checked against the next.
#[derive(Debug, Clone, Copy, Default)]
pub struct SampleClock {
    last_s: Option<f64>,
}

impl SampleClock {
    /// Whether `t_s` may come next (finite, after the last sample), without taking it.
    pub fn check(&self, t_s: f64) -> Result<(), ControlError> {
        if !t_s.is_finite() {
            return Err(ControlError::Time {
                reason: format!("t = {t_s} s is not finite"),
            });
        }
        match self.last_s {
            Some(last) if t_s <= last => Err(ControlError::Time {
                reason: format!(
                    "t = {t_s} s is not after the last sample's t = {last} s: time must \
                     increase from sample to sample (reset the controller to start again)"
                ),
            }),
            _ => Ok(()),
        }
    }

    /// [`SampleClock::check`], then `t_s` is the last sample.
    pub fn advance(&mut self, t_s: f64) -> Result<(), ControlError> {
        self.check(t_s)?;
        self.last_s = Some(t_s);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_must_increase_and_a_refusal_names_both_times() {
        let mut c = SampleClock::default();
        c.advance(0.0).unwrap();
        c.advance(0.2).unwrap();
        for t in [0.1, 0.2] {
            let e = c.advance(t).unwrap_err().to_string();
            assert!(
                e.contains(&format!("t = {t} s")) && e.contains("t = 0.2 s"),
                "{e}"
            );
        }
        assert!(c.advance(f64::NAN).is_err());
        // A refusal leaves the clock where it was.
        c.advance(0.3).unwrap();
    }
}
