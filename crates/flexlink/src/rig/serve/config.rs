//! How a rig is served: where, from whom, how long, and the watchdog — checked once here
//! for every door.

use std::net::SocketAddr;
use std::time::Duration;

use super::super::RigError;
use super::super::field::{RigField, check_duration, check_wait};
use crate::scenario::Scenario;

/// How the server runs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// Where to listen.
    pub listen: SocketAddr,
    /// The only sender accepted; the first sender when `None`.
    pub peer: Option<SocketAddr>,
    /// Stop after the sample at this rig time (s); the rig decides when `None`.
    pub duration_s: Option<f64>,
    /// Stop when no valid measurement arrives for this long once the first has; `None`:
    /// `[safety] watchdog_samples`, else 20 ms (at least
    /// `hold_samples + 1` samples).
    pub watchdog: Option<Duration>,
    /// Give up when no valid measurement has arrived this long after the start (a rig
    /// that never comes: the loop must not wait forever); `None`: wait.
    pub first_packet: Option<Duration>,
}

/// How long `flexlink rig` waits for its rig's first measurement by default.
pub const DEFAULT_FIRST_PACKET_S: u64 = 600;

impl ServeConfig {
    /// The watchdog for `scenario`: the flag, else the scenario's
    /// ([`SafetyLimits::watchdog_samples_at`](crate::scenario::SafetyLimits::watchdog_samples_at)).
    pub fn watchdog_for(&self, scenario: &Scenario) -> Duration {
        let step = scenario.settings.step_s;
        let samples = scenario.safety_limits().watchdog_samples_at(step);
        self.watchdog
            .unwrap_or_else(|| Duration::from_secs_f64(samples as f64 * step))
    }
}

/// The longest watchdog a door may ask for.
pub const MAX_WATCHDOG: Duration = Duration::from_secs(60);

impl ServeConfig {
    /// A duration that is a positive finite time, and a watchdog of 1 ms to
    /// [`MAX_WATCHDOG`].
    pub fn validate(&self) -> Result<(), RigError> {
        check_duration(self.duration_s)?;
        match self.watchdog {
            Some(w) => check_wait(RigField::Watchdog, w, MAX_WATCHDOG),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::names::Door;

    fn config() -> ServeConfig {
        ServeConfig {
            listen: "127.0.0.1:0".parse().unwrap(),
            peer: None,
            duration_s: Some(1.0),
            watchdog: Some(Duration::from_millis(20)),
            first_packet: None,
        }
    }

    #[test]
    fn a_bad_field_is_named_as_each_door_spells_it() {
        assert!(config().validate().is_ok());
        let bad = ServeConfig {
            duration_s: Some(f64::NAN),
            ..config()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.spelled(Door::Cli).starts_with("--duration: "), "{e}");
        assert!(e.spelled(Door::Python).starts_with("duration_s=: "), "{e}");
        let bad = ServeConfig {
            watchdog: Some(Duration::ZERO),
            ..config()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.spelled(Door::Cli).starts_with("--watchdog-ms: "), "{e}");
        let bad = ServeConfig {
            watchdog: Some(MAX_WATCHDOG + Duration::from_millis(1)),
            ..config()
        };
        assert!(bad.validate().is_err());
    }
}
