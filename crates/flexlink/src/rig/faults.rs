//! Faults a rehearsal injects on purpose (`flexlink emulate --fault KIND@T`): what a
//! real rig does wrong, so that the controller's side can be seen to cope.

/// One fault, from rig time `at_s` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The first channel reads NaN (a broken sensor or an A/D fault).
    SensorNan {
        /// From when (s).
        at_s: f64,
    },
    /// The rig stops sending (a pulled cable).
    Silence {
        /// From when (s).
        at_s: f64,
    },
    /// The encoder channel keeps its last reading (a slipping or stuck encoder).
    StuckEncoder {
        /// From when (s).
        at_s: f64,
    },
}

/// The fault kinds, as `--fault` spells them.
pub const FAULT_KINDS: [&str; 3] = ["sensor-nan", "silence", "stuck-encoder"];

impl std::str::FromStr for Fault {
    type Err = String;

    /// `KIND@T`, e.g. `silence@3.0`.
    fn from_str(s: &str) -> Result<Fault, String> {
        let (kind, at) = s
            .split_once('@')
            .ok_or_else(|| format!("a fault is KIND@T (e.g. silence@3.0), got {s:?}"))?;
        let at_s: f64 = at
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| {
                format!("the fault's time must be a number of seconds >= 0, got {at:?}")
            })?;
        match kind {
            "sensor-nan" => Ok(Fault::SensorNan { at_s }),
            "silence" => Ok(Fault::Silence { at_s }),
            "stuck-encoder" => Ok(Fault::StuckEncoder { at_s }),
            _ => Err(format!(
                "unknown fault {kind:?}: expected one of {}",
                FAULT_KINDS.join(", ")
            )),
        }
    }
}

impl Fault {
    /// Whether it acts at rig time `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        match *self {
            Fault::SensorNan { at_s } | Fault::Silence { at_s } | Fault::StuckEncoder { at_s } => {
                t_s >= at_s
            }
        }
    }
}
