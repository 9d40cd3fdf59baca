//! What the binary owes a terminal: errors as messages with exit codes, output that
//! survives a closed pipe, progress bars.

use std::io::Write;

use indicatif::{ProgressBar, ProgressStyle};

/// A failure and its exit code: 2 for invalid input (including an output directory
/// that cannot be written), 1 for a run that failed (divergence, singular controller).
pub struct Failure {
    /// The process's exit code.
    pub code: u8,
    /// What to print on standard error (nothing if empty).
    pub message: String,
}

/// The exit code of a safety stop: the rig's trips, and the emulated rig's own stop.
pub const SAFETY_STOP: u8 = 3;

/// Invalid input: exit 2.
pub fn invalid(e: impl std::fmt::Display) -> Failure {
    Failure {
        code: 2,
        message: e.to_string(),
    }
}

/// A run that failed: exit 1.
pub fn failed(e: impl std::fmt::Display) -> Failure {
    Failure {
        code: 1,
        message: e.to_string(),
    }
}

/// An identification error for the command line, its field spelled as the flag: the
/// model failing to simulate is a failed run (1), anything else invalid input (2).
pub fn identify_failure(e: flexlink::identify::IdentifyError) -> Failure {
    let message = e.spelled(flexlink::identify::Door::Cli);
    match e {
        flexlink::identify::IdentifyError::Model { .. } => failed(message),
        _ => invalid(message),
    }
}

/// Standard output closed under us (`flexlink check s.toml | head -0`): stop quietly,
/// as `grep` or `rg` do; any other write error is a failure.
fn stdout_error(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure {
            code: 0,
            message: String::new(),
        }
    } else {
        failed(format!("cannot write to standard output: {e}"))
    }
}

/// Print to standard output; a closed pipe is not a panic.
pub fn emit(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(stdout_error)
}

/// `emit` with `format!` arguments and a newline.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::terminal::emit(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// A progress bar of `total` steps, labelled.
pub fn progress_bar(total: u64, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(label.to_string());
    bar
}

/// A callback for runs that report their step count so far (restarting from 0 when a
/// second run begins): advances `bar` by the new steps.
pub fn step_ticker(bar: &ProgressBar) -> impl FnMut(usize) + '_ {
    let mut done = 0usize;
    move |k| {
        if k < done {
            done = 0;
        }
        bar.inc((k - done) as u64);
        done = k;
    }
}
