//! The `flexlink bench` measurements, one module per part: the AMPC step (and its
//! phases) and closed loops, the EKF, the rig's door from measurements, identification, tuning, the rig
//! over loopback and the comparison matrix. Medians, all measured in the same run.

mod ampc;
mod compare;
mod ekf;
mod firmware;
mod identify;
mod measured;
mod phases;
mod rig;
mod table;
mod tune;

use serde::Serialize;

use flexlink::numerics::kernel::Kernel;

/// The parts `flexlink bench PART...` runs (all when none is named).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Part {
    /// The AMPC step against the horizon, fast vs dense, by mode count and by phase;
    /// whole closed loops.
    Ampc,
    /// The EKF step by mode count.
    Ekf,
    /// The rig's door: the step from measurements, and the C ABI's call.
    Measured,
    /// Identification: a 20 s synthetic fit and the real Quanser record A.
    Identify,
    /// Tuning: closed loops judged per second, the shipped search.
    Tune,
    /// `flexlink rig` against the paced emulator over loopback.
    Rig,
    /// `flexlink compare`'s default matrix.
    Compare,
    /// The controller on a Cortex-M4F and M7 under QEMU, f32 and f64 (builds 36
    /// firmwares, some minutes; only when named, and only with the Rust target
    /// thumbv7em-none-eabihf and qemu-system-arm installed).
    Firmware,
}

impl Part {
    /// Every part run when none is named, in the order of the report (the firmware
    /// part builds firmwares for minutes: it runs when named).
    pub const ALL: [Part; 7] = [
        Part::Ampc,
        Part::Ekf,
        Part::Measured,
        Part::Identify,
        Part::Tune,
        Part::Rig,
        Part::Compare,
    ];

    /// As the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Part::Ampc => "ampc",
            Part::Ekf => "ekf",
            Part::Measured => "measured",
            Part::Identify => "identify",
            Part::Tune => "tune",
            Part::Rig => "rig",
            Part::Compare => "compare",
            Part::Firmware => "firmware",
        }
    }
}

/// How long each measurement runs: the figures of the README, or a smoke test.
#[derive(Debug, Clone, Copy)]
pub struct Effort {
    quick: bool,
}

impl Effort {
    /// `full` for the documented figures, `quick` for a smoke test (not for quoting).
    pub fn pick<T>(self, full: T, quick: T) -> T {
        if self.quick { quick } else { full }
    }
}

/// What `flexlink bench` reports: the kernel, and one section per part run (a part not
/// run leaves its keys out of the JSON).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// The kernel copy every other figure was measured with (`"avx2+fma"` or
    /// `"portable"`, see `control::kernel`).
    pub kernel: &'static str,
    /// The parts run, by name.
    pub parts: Vec<&'static str>,
    /// Figures measured with `--quick` are smoke tests, not for quoting.
    pub quick: bool,
    #[serde(flatten)]
    pub ampc: Option<ampc::AmpcBench>,
    #[serde(flatten)]
    pub ekf: Option<ekf::EkfBench>,
    #[serde(flatten)]
    pub measured: Option<measured::MeasuredBench>,
    #[serde(flatten)]
    pub identify: Option<identify::IdentifyBenches>,
    #[serde(flatten)]
    pub tune: Option<tune::TuneBench>,
    #[serde(flatten)]
    pub rig: Option<rig::RigBench>,
    #[serde(flatten)]
    pub compare: Option<compare::CompareBench>,
    #[serde(flatten)]
    pub firmware: Option<firmware::FirmwareBench>,
}

/// The median, rounded to 3 decimals (the clock and the machine are not better).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let m = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (m * 1e3).round() / 1e3
}

/// Run `parts` (every part when empty); `quick` shortens every measurement.
pub fn run(parts: &[Part], quick: bool) -> BenchReport {
    let mut parts = if parts.is_empty() {
        Part::ALL.to_vec()
    } else {
        parts.to_vec()
    };
    parts.sort();
    parts.dedup();
    let effort = Effort { quick };
    let runs = |part: Part| parts.contains(&part);
    BenchReport {
        kernel: Kernel::active().name(),
        parts: parts.iter().map(|p| p.name()).collect(),
        quick,
        ampc: runs(Part::Ampc).then(|| ampc::run(effort)),
        ekf: runs(Part::Ekf).then(|| ekf::run(effort)),
        measured: runs(Part::Measured).then(|| measured::run(effort)),
        identify: runs(Part::Identify).then(|| identify::run(effort)),
        tune: runs(Part::Tune).then(|| tune::run(effort)),
        rig: runs(Part::Rig).then(|| rig::run(effort)),
        compare: runs(Part::Compare).then(|| compare::run(effort)),
        firmware: runs(Part::Firmware).then(|| firmware::run(effort)),
    }
}
