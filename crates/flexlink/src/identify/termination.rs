//! How a fit's least squares stopped, from either solver (MINPACK's Levenberg–Marquardt
//! or the block-arrow one), as a type rather than a solver's debug string. Written as
//! the `levenberg-marquardt` crate writes its own reasons, so that reports read alike
//! whichever solver ran.

use serde::{Serialize, Serializer};

/// Why the least squares stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Termination {
    /// The cost's relative reduction (`ftol`) or the step's (`xtol`) fell below the
    /// tolerance: a minimum.
    Converged {
        /// By the cost.
        ftol: bool,
        /// By the step.
        xtol: bool,
    },
    /// The residuals are orthogonal to the Jacobian's columns: a stationary point.
    Orthogonal,
    /// The residuals are zero.
    ResidualsZero,
    /// No smaller step lowers the cost at the precision it is known (which tolerance
    /// said so, when the solver names one).
    NoImprovementPossible(Option<&'static str>),
    /// The evaluation budget ran out first.
    LostPatience,
    /// No step from the start lowered the cost: every trial was refused by the scenario
    /// or raised the cost.
    StalledAtStart,
    /// The solver could not go on (a numerical failure or a malformed problem), in its
    /// own words.
    Failed(String),
}

impl Termination {
    /// Whether it stopped at a minimum (or as close as the cost can tell).
    pub fn converged(&self) -> bool {
        matches!(
            self,
            Termination::Converged { .. }
                | Termination::Orthogonal
                | Termination::ResidualsZero
                | Termination::NoImprovementPossible(_)
        )
    }

    /// From MINPACK's reason.
    pub(super) fn of_lm(reason: &levenberg_marquardt::TerminationReason) -> Termination {
        use levenberg_marquardt::TerminationReason as T;
        match reason {
            T::Converged { ftol, xtol } => Termination::Converged {
                ftol: *ftol,
                xtol: *xtol,
            },
            T::Orthogonal => Termination::Orthogonal,
            T::ResidualsZero => Termination::ResidualsZero,
            T::NoImprovementPossible(which) => Termination::NoImprovementPossible(Some(which)),
            T::LostPatience => Termination::LostPatience,
            other => Termination::Failed(format!("{other:?}")),
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Termination::Converged { ftol, xtol } => {
                write!(f, "Converged {{ ftol: {ftol}, xtol: {xtol} }}")
            }
            Termination::Orthogonal => f.write_str("Orthogonal"),
            Termination::ResidualsZero => f.write_str("ResidualsZero"),
            Termination::NoImprovementPossible(None) => f.write_str("NoImprovementPossible"),
            Termination::NoImprovementPossible(Some(which)) => {
                write!(f, "NoImprovementPossible({which:?})")
            }
            Termination::LostPatience => f.write_str("LostPatience"),
            Termination::StalledAtStart => f.write_str(
                "Stalled: no step from the start lowered the cost; every trial was refused \
                 by the scenario or raised the cost (a parameter at a bound it may not \
                 cross, e.g. a friction at 0 the data would make negative: fix it, or start \
                 it inside)",
            ),
            Termination::Failed(why) => f.write_str(why),
        }
    }
}

/// As its sentence (`identify.json`'s `termination`).
impl Serialize for Termination {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minpack_reasons_read_as_the_crate_writes_them() {
        use levenberg_marquardt::TerminationReason as T;
        for reason in [
            T::Converged {
                ftol: true,
                xtol: false,
            },
            T::Orthogonal,
            T::ResidualsZero,
            T::NoImprovementPossible("gtol"),
            T::LostPatience,
            T::Numerical("jacobian"),
        ] {
            let ours = Termination::of_lm(&reason);
            assert_eq!(ours.to_string(), format!("{reason:?}"));
            let minpack = reason.was_successful() || matches!(reason, T::NoImprovementPossible(_));
            assert_eq!(ours.converged(), minpack, "{reason:?}");
        }
    }
}
