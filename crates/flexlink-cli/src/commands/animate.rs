//! `flexlink animate`: a scenario's closed loop as a looping GIF.

use std::path::PathBuf;

use flexlink::scenario::Scenario;
use flexlink_report::gif::{MAX_GIF_FRAMES, MAX_GIF_SIZE};

use crate::say;
use crate::terminal::{Failure, failed, invalid, progress_bar, step_ticker};

/// Flags of `flexlink animate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// The GIF to write.
    #[arg(long, default_value = "flexlink.gif")]
    out: PathBuf,
    /// Frames per second of the animation (real time).
    #[arg(long, default_value_t = 15.0)]
    fps: f64,
    /// Side of the square image (pixels).
    #[arg(long, default_value_t = 480)]
    size: u32,
    /// Animate only the first SECONDS of the run (default: all of it).
    #[arg(long, allow_hyphen_values = true)]
    seconds: Option<f64>,
}

/// Run the command.
pub fn run(args: Args) -> Result<(), Failure> {
    let Args {
        scenario,
        out,
        fps,
        size,
        seconds,
    } = args;
    if !(fps.is_finite() && (1.0..=60.0).contains(&fps)) {
        return Err(invalid(format!("--fps must be in 1..=60, got {fps:?}")));
    }
    if !(64..=MAX_GIF_SIZE).contains(&size) {
        return Err(invalid(format!(
            "--size must be in 64..={MAX_GIF_SIZE} pixels, got {size}"
        )));
    }
    let scenario = Scenario::from_path(&scenario).map_err(invalid)?;
    let span = match seconds {
        Some(s) if s.is_finite() && s > 0.0 => s.min(scenario.settings.duration_s),
        Some(s) => return Err(invalid(format!("--seconds must be positive, got {s:?}"))),
        None => scenario.settings.duration_s,
    };
    let frames = (span * fps).round() as usize + 1;
    if frames > MAX_GIF_FRAMES {
        return Err(invalid(format!(
            "{frames} frames (--seconds x --fps) exceed the limit {MAX_GIF_FRAMES}"
        )));
    }
    let bar = progress_bar(scenario.settings.n_steps() as u64, "simulating");
    let traj = scenario.run(&mut step_ticker(&bar)).map_err(failed)?;
    bar.finish_and_clear();
    let samples = (span / scenario.settings.step_s).round() as usize + 1;
    let motion = flexlink_report::motion::LinkMotion::of(&scenario, &traj, samples, frames);
    let bytes = flexlink_report::gif::encode(&motion, size, fps, &scenario.name)
        .map_err(|e| failed(format!("encoding the GIF: {e}")))?;
    flexlink::output::write_file(&out, &bytes).map_err(invalid)?;
    say!(
        "wrote {} ({} frames, {:.1} s at {fps} fps, deflection x {})",
        out.display(),
        motion.t.len(),
        span,
        motion.exaggeration
    )
}
