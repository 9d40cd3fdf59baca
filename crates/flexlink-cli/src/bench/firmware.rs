//! `flexlink bench firmware`: the controller on a Cortex-M, measured under QEMU. For
//! each target and precision, the beam's AMPC (Nc = 2) at 1..5 modes and Np = 2000, and
//! at 1 and 5 modes with Np = 200 and 20 000: `flexlink firmware --measure` of a 1 s
//! closed loop of it, built for thumbv7em-none-eabihf and run with `-icount
//! shift=0,align=off`. Instructions per step (SysTick under icount, calibrated on a loop
//! of known length: instructions, not cycles), the step's stack (painted), and the
//! ELF's flash and RAM. Skipped, saying why, without the Rust target or QEMU.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::Serialize;

use flexlink::firmware::{ELF_NAME, Options, Precision, Replay, Target, write_project};
use flexlink::scenario::Scenario;

use super::Effort;

/// One firmware's figures.
#[derive(Debug, Clone, Serialize)]
pub struct FirmwareFigures {
    /// Median instructions per control step over the first second of the move.
    pub instructions_per_step: u64,
    /// The largest.
    pub instructions_per_step_max: u64,
    /// Stack the step uses below its caller (bytes, from a painted stack).
    pub stack_bytes: u64,
    /// Code and constants in flash (bytes; the replayed samples' tables left out).
    pub flash_bytes: u64,
    /// Static RAM (bytes: `.data`, `.bss`; the controller itself lives on the stack of
    /// `main`, `controller_bytes`).
    pub ram_bytes: u64,
    /// The controller's state (`size_of`: model, horizon buffers, memory).
    pub controller_bytes: u64,
}

/// One prediction horizon's figures.
#[derive(Debug, Clone, Serialize)]
pub struct HorizonFigures {
    /// `cortex-m4f` or `cortex-m7`.
    pub target: &'static str,
    /// `f32` or `f64`.
    pub precision: &'static str,
    /// Assumed modes.
    pub modes: usize,
    /// Prediction horizon.
    pub np: usize,
    /// The figures, if the controller could step at this horizon.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub figures: Option<FirmwareFigures>,
    /// Why it could not (in f32 the Hessian of a long horizon may lose its positive
    /// definiteness).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Figures by target, precision and mode count (`"1"`..`"5"`).
pub type FiguresByTarget =
    BTreeMap<&'static str, BTreeMap<&'static str, BTreeMap<String, FirmwareFigures>>>;

/// The firmware part's figures, or why there are none.
#[derive(Debug, Clone, Serialize)]
pub struct FirmwareBench {
    /// `firmware[target][precision][modes]` at Np = 2000.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firmware: Option<FiguresByTarget>,
    /// 1 and 5 modes at Np = 200, 2000 and 20 000: what grows with Np (nothing should).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub firmware_np: Vec<HorizonFigures>,
    /// Why the part did not run (no Rust target, no QEMU, a build that failed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firmware_skipped: Option<String>,
}

const TARGETS: [Target; 2] = [Target::CortexM4f, Target::CortexM7];
const PRECISIONS: [Precision; 2] = [Precision::F32, Precision::F64];

fn beam(modes: usize, np: usize) -> Result<Scenario, String> {
    Scenario::from_toml_str(&format!(
        "name = \"beam, {modes} modes\"\nduration_s = 1.0\n[plant]\npreset = \"beam\"\n\
         [plant.beam]\nmodes = {modes}\n[ampc]\nnp = {np}\n"
    ))
    .map_err(|e| e.to_string())
}

/// Build and run one firmware; its figures.
fn measure(
    work: &Path,
    target: Target,
    precision: Precision,
    modes: usize,
    np: usize,
) -> Result<FirmwareFigures, String> {
    let scenario = beam(modes, np)?;
    let run = scenario.run(&mut |_| {}).map_err(|e| e.to_string())?;
    let replay = Replay {
        t: run.t,
        states: run.states,
        n_states: run.n_states,
    };
    let core = scenario.core_controller().map_err(|e| e.to_string())?;
    let project = work.join(format!(
        "{}-{}-{modes}-{np}",
        target.name(),
        precision.name()
    ));
    let options = Options {
        target,
        precision,
        replayed: true,
        measure: true,
    };
    write_project(&project, &scenario.name, &core, &replay, options)?;
    let (out, elf) = build_and_run(work, &project, target)?;
    let value = |key: &str| -> Result<u64, String> {
        out.lines()
            .find_map(|l| l.strip_prefix(key)?.strip_prefix('='))
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| format!("the firmware printed no `{key}`: {out}"))
    };
    let (flash, ram) = elf_sizes(&elf)?;
    // The replayed samples' tables (time and state, f64) are flash the controller does
    // not need.
    let tables = replay.len() as u64 * 8 * (replay.n_states as u64 + 1);
    Ok(FirmwareFigures {
        instructions_per_step: value("instructions_per_step_median")?,
        instructions_per_step_max: value("instructions_per_step_max")?,
        stack_bytes: value("stack_bytes")?,
        flash_bytes: flash.saturating_sub(tables),
        ram_bytes: ram,
        controller_bytes: value("controller_bytes")?,
    })
}

/// Build the project at `project` and run its ELF under QEMU with `-icount`: what it
/// printed, and the ELF.
fn build_and_run(work: &Path, project: &Path, target: Target) -> Result<(String, Vec<u8>), String> {
    // One target folder per CPU (their flags differ): the dependencies build once each.
    let target_dir = work.join(format!("target-{}", target.name()));
    let built = Command::new("cargo")
        .args(["build", "--release", "--locked", "--quiet"])
        .env("CARGO_TARGET_DIR", &target_dir)
        .current_dir(project)
        .stdout(Stdio::null())
        .output()
        .map_err(|e| format!("cargo: {e}"))?;
    if !built.status.success() {
        return Err(format!(
            "the firmware did not build: {}",
            String::from_utf8_lossy(&built.stderr)
                .lines()
                .take(3)
                .collect::<Vec<_>>()
                .join(" / ")
        ));
    }
    let elf = target_dir
        .join("thumbv7em-none-eabihf/release")
        .join(ELF_NAME);
    let (board, cpu) = target.qemu();
    let out = run_bounded(
        Command::new("qemu-system-arm")
            .args([
                "-M",
                board,
                "-cpu",
                cpu,
                "-icount",
                "shift=0,align=off",
                "-nographic",
                "-semihosting-config",
                "enable=on,target=native",
                "-kernel",
            ])
            .arg(&elf),
        Duration::from_secs(600),
    )?;
    let elf = std::fs::read(&elf).map_err(|e| e.to_string())?;
    Ok((out, elf))
}

/// `command`'s standard output, killed after `limit`.
fn run_bounded(command: &mut Command, limit: Duration) -> Result<String, String> {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("qemu-system-arm: {e}"))?;
    let start = Instant::now();
    loop {
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(_) => break,
            None if start.elapsed() > limit => {
                let _ = child.kill();
                return Err(format!("QEMU did not end within {} s", limit.as_secs()));
            }
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `(flash, ram)` of a 32-bit little-endian ELF: the allocated sections below
/// 0x2000_0000 and the initialized ones above (their image is in flash too), and every
/// allocated section above it.
fn elf_sizes(elf: &[u8]) -> Result<(u64, u64), String> {
    let bad = || "not a 32-bit little-endian ELF".to_string();
    let u16_at = |o: usize| {
        elf.get(o..o + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]) as u64)
    };
    let u32_at = |o: usize| {
        elf.get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64)
    };
    if elf.get(..6) != Some(&[0x7f, b'E', b'L', b'F', 1, 1][..]) {
        return Err(bad());
    }
    let shoff = u32_at(0x20).ok_or_else(bad)? as usize;
    let shentsize = u16_at(0x2e).ok_or_else(bad)? as usize;
    let shnum = u16_at(0x30).ok_or_else(bad)? as usize;
    const SHF_ALLOC: u64 = 2;
    const SHT_NOBITS: u64 = 8;
    let (mut flash, mut ram) = (0, 0);
    for i in 0..shnum.min(1024) {
        let h = shoff + i * shentsize;
        let (kind, flags, addr, size) = (
            u32_at(h + 4).ok_or_else(bad)?,
            u32_at(h + 8).ok_or_else(bad)?,
            u32_at(h + 12).ok_or_else(bad)?,
            u32_at(h + 20).ok_or_else(bad)?,
        );
        if flags & SHF_ALLOC == 0 {
            continue;
        }
        if addr >= 0x2000_0000 {
            ram += size;
            if kind != SHT_NOBITS {
                flash += size;
            }
        } else {
            flash += size;
        }
    }
    Ok((flash, ram))
}

/// Why the part cannot run here, if it cannot.
fn missing_tools() -> Option<String> {
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .any(|l| l == "thumbv7em-none-eabihf")
        })
        .unwrap_or(false);
    if !installed {
        return Some("the Rust target thumbv7em-none-eabihf is not installed (rustup target add thumbv7em-none-eabihf)".into());
    }
    let qemu = Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    if !qemu.is_ok_and(|s| s.success()) {
        return Some(
            "qemu-system-arm is not installed (Debian: apt-get install qemu-system-arm)".into(),
        );
    }
    None
}

/// Run the firmware part (`--quick`: the M4F in f32 at 1 mode only).
pub fn run(effort: Effort) -> FirmwareBench {
    let skipped = |why: String| FirmwareBench {
        firmware: None,
        firmware_np: Vec::new(),
        firmware_skipped: Some(why),
    };
    if let Some(why) = missing_tools() {
        return skipped(why);
    }
    let work = match tempfile::tempdir() {
        Ok(w) => w,
        Err(e) => return skipped(format!("no scratch folder: {e}")),
    };
    let targets: &[Target] = effort.pick(&TARGETS, &TARGETS[..1]);
    let precisions: &[Precision] = effort.pick(&PRECISIONS, &PRECISIONS[..1]);
    let modes: &[usize] = effort.pick(&[1, 2, 3, 4, 5], &[1]);
    let mut table = BTreeMap::new();
    let mut by_np = Vec::new();
    for &target in targets {
        for &precision in precisions {
            for &m in modes {
                match measure(work.path(), target, precision, m, 2000) {
                    Ok(f) => {
                        table
                            .entry(target.name())
                            .or_insert_with(BTreeMap::new)
                            .entry(precision.name())
                            .or_insert_with(BTreeMap::new)
                            .insert(m.to_string(), f);
                    }
                    Err(e) => {
                        return skipped(format!(
                            "{} {} {m} modes: {e}",
                            target.name(),
                            precision.name()
                        ));
                    }
                }
            }
            for m in effort.pick(vec![1, 5], vec![]) {
                for np in [200, 20_000] {
                    let measured = measure(work.path(), target, precision, m, np);
                    by_np.push(HorizonFigures {
                        target: target.name(),
                        precision: precision.name(),
                        modes: m,
                        np,
                        error: measured.as_ref().err().cloned(),
                        figures: measured.ok(),
                    });
                }
            }
        }
    }
    FirmwareBench {
        firmware: Some(table),
        firmware_np: by_np,
        firmware_skipped: None,
    }
}

impl FirmwareBench {
    /// The part's lines of the report.
    pub fn table(&self) -> String {
        let Some(table) = &self.firmware else {
            return format!(
                "firmware: not measured: {}\n",
                self.firmware_skipped.as_deref().unwrap_or("not run")
            );
        };
        let mut s = String::from(
            "firmware under QEMU (-icount: instructions, not cycles), AMPC step, Np = 2000, Nc = 2:\n\
             \x20 target      prec  modes  instr/step   stack B   flash B     RAM B  controller B\n",
        );
        for (target, precisions) in table {
            for (precision, modes) in precisions {
                for (m, f) in modes {
                    s.push_str(&format!(
                        "  {target:<11} {precision:<5} {m:>5} {:>11} {:>9} {:>9} {:>9} {:>13}\n",
                        f.instructions_per_step,
                        f.stack_bytes,
                        f.flash_bytes,
                        f.ram_bytes,
                        f.controller_bytes
                    ));
                }
            }
        }
        for h in &self.firmware_np {
            let what = match (&h.figures, &h.error) {
                (Some(f), _) => format!(
                    "{} instructions per step, stack {} B, controller {} B",
                    f.instructions_per_step, f.stack_bytes, f.controller_bytes
                ),
                (None, e) => format!("no step: {}", e.as_deref().unwrap_or("?")),
            };
            s.push_str(&format!(
                "  {} {} {} modes, Np = {}: {what}\n",
                h.target, h.precision, h.modes, h.np
            ));
        }
        s
    }
}
