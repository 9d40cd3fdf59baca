//! The fields of an identification or experiment request, named by the core and spelled
//! by each door: an error about the window count reads `--windows` on the command line,
//! `windows=` in Python and `windows` from Rust (issue 33: the core spelled CLI flags).

pub use crate::names::Door;

/// A field of [`super::IdentifySpec`] or [`super::ExcitationSpec`] (or of the log's
/// reading) that an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// The keys to fit.
    Fit,
    /// The log's column map.
    Columns,
    /// The span of the log fitted.
    Range,
    /// The number of windows.
    Windows,
    /// Where each window's initial state comes from.
    InitialState,
    /// What is minimized.
    Criterion,
    /// The prediction-error criterion's horizon.
    Horizon,
    /// The experiment's length.
    Duration,
    /// The excitation's amplitude.
    Amplitude,
    /// The excitation's band.
    Band,
    /// The P hub loop's gain during the experiment.
    ClosedLoopKp,
}

impl Field {
    /// `(Rust field, command-line flag, Python keyword)`.
    fn spellings(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Field::Fit => ("fit", "--fit", "fit="),
            Field::Columns => ("columns", "--columns", "columns="),
            Field::Range => ("range_s", "--range", "fit_range="),
            Field::Windows => ("windows", "--windows", "windows="),
            Field::InitialState => ("initial_state", "--initial-state", "initial_state="),
            Field::Criterion => ("criterion", "--criterion", "criterion="),
            Field::Horizon => ("horizon", "--horizon", "horizon="),
            Field::Duration => ("duration_s", "--duration", "duration_s="),
            Field::Amplitude => ("amplitude", "--amplitude", "amplitude="),
            Field::Band => ("band_hz", "--band", "band_hz="),
            Field::ClosedLoopKp => ("closed_loop_kp", "--closed-loop-kp", "closed_loop_kp="),
        }
    }

    /// The field as `door` spells it.
    pub fn spelled(self, door: Door) -> &'static str {
        let (rust, cli, python) = self.spellings();
        match door {
            Door::Rust => rust,
            Door::Cli => cli,
            Door::Python => python,
        }
    }
}
