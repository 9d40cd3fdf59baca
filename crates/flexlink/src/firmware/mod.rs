//! A scenario's controller on a microcontroller: the `no_std` core's AMPC with the
//! scenario's numbers resolved here (its model's equations, the ZOH's scaling found on
//! it, the weights and setpoints), written into a standalone firmware project
//! ([`write_project`]) that replays a run's measurements under QEMU or on a board.
//!
//! What the core has no step for yet is refused, naming the scenario's key: a
//! controller other than the AMPC, a shaped reference or a schedule of setpoints, the
//! sliding-mode layer, sensors and the estimator, input saturation, constraints, a
//! command delay, an oracle told of plant changes, a model of fewer modes than the plant.

mod project;
mod replay;

pub use project::{ELF_NAME, Options, core_source_names, write_project};
pub use replay::{MAX_REPLAY_SAMPLES, Replay, read_replay};

use flexlink_core::Real;
use flexlink_core::ampc::{Ampc, AmpcError, AmpcSpec, MAX_SPEC_MOVES};
use flexlink_core::link::MAX_STATES;

use crate::control::ControlError;
use crate::scenario::{ControllerKind, Scenario};

/// The microcontroller a firmware is built for (both `thumbv7em-none-eabihf`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Cortex-M4F: a single-precision FPU (`f64` in software).
    CortexM4f,
    /// Cortex-M7: a double-precision FPU.
    CortexM7,
}

impl Target {
    /// `cortex-m4f` or `cortex-m7`.
    pub fn name(self) -> &'static str {
        match self {
            Target::CortexM4f => "cortex-m4f",
            Target::CortexM7 => "cortex-m7",
        }
    }

    /// The CPU LLVM tunes for (and whose FPU it uses).
    pub fn cpu(self) -> &'static str {
        match self {
            Target::CortexM4f => "cortex-m4",
            Target::CortexM7 => "cortex-m7",
        }
    }

    /// The QEMU board and CPU that emulate it.
    pub fn qemu(self) -> (&'static str, &'static str) {
        match self {
            Target::CortexM4f => ("mps2-an386", "cortex-m4"),
            Target::CortexM7 => ("mps2-an500", "cortex-m7"),
        }
    }
}

impl std::str::FromStr for Target {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cortex-m4f" => Ok(Target::CortexM4f),
            "cortex-m7" => Ok(Target::CortexM7),
            _ => Err(format!("{s:?}: expected \"cortex-m4f\" or \"cortex-m7\"")),
        }
    }
}

/// The scalar the firmware computes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// Single precision.
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// `f32` or `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(Precision::F32),
            "f64" => Ok(Precision::F64),
            _ => Err(format!("{s:?}: expected \"f32\" or \"f64\"")),
        }
    }
}

/// The resolved unconstrained AMPC of a scenario, as the core takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct CoreController {
    /// The core's settings, in `f64`.
    pub spec: AmpcSpec<f64>,
}

/// The firmware cannot take this scenario.
fn unsupported(key: &str, reason: &str) -> ControlError {
    crate::control::config_error(key, format!("flexlink firmware: {reason}"))
}

impl Scenario {
    /// The scenario's controller as the `no_std` core runs it, or a refusal naming the
    /// key the core has no step for.
    pub fn core_controller(&self) -> Result<CoreController, ControlError> {
        let choice = &self.controller_choice;
        let checks: [(bool, &str, &str); 10] = [
            (
                !matches!(choice.kind, ControllerKind::Ampc),
                "controller.kind",
                "only the AMPC is in the core",
            ),
            (
                choice.shaper.is_some(),
                "controller.shaper",
                "no input shaper in the core yet",
            ),
            (
                !self.reference_steps.is_empty(),
                "reference.steps",
                "one setpoint only",
            ),
            (
                self.ism.is_some(),
                "ism",
                "the sliding-mode layer is not in the core yet",
            ),
            (
                self.sensors_declared,
                "sensors",
                "the firmware takes the full state",
            ),
            (
                self.estimator.is_some(),
                "estimator",
                "the estimator is not in the core yet",
            ),
            (
                self.input_limit.is_some(),
                "actuator",
                "no input saturation in the core yet",
            ),
            (
                self.delay_samples > 0,
                "controller.delay_samples",
                "no command delay",
            ),
            (
                self.oracle && !self.plant_changes.is_empty(),
                "controller.oracle",
                "the firmware's model does not change",
            ),
            (
                self.model.n_modes() != self.plant.n_modes(),
                "model",
                "the model must have the plant's modes (the replayed state is the plant's)",
            ),
        ];
        if let Some((_, key, reason)) = checks.iter().find(|(refused, ..)| *refused) {
            return Err(unsupported(key, reason));
        }
        let ampc = crate::control::Ampc::new(self.model.clone(), self.ampc.clone())?;
        Ok(CoreController {
            spec: ampc.core_spec()?,
        })
    }
}

impl CoreController {
    /// The model's state count.
    pub fn n_states(&self) -> usize {
        self.spec.link.n_states()
    }

    /// The commands the core computes in `precision` on the host for `replay`'s states,
    /// its products rounded as a Cortex-M rounds them (separately, not fused): what the
    /// firmware prints, one `t,u` line each (17 significant digits), or the step's error
    /// at the sample it stopped.
    pub fn host_lines(&self, precision: Precision, replay: &Replay) -> Result<String, String> {
        match precision {
            Precision::F32 => self.lines_in::<f32>(replay),
            Precision::F64 => self.lines_in::<f64>(replay),
        }
    }

    /// A step of the core's AMPC in `R` on the host, from rest: `fused` rounds the
    /// products with fused multiply-adds (as `flexlink`'s AVX2 + FMA kernel does), else
    /// separately (as its portable kernel and a Cortex-M do).
    pub fn stepper<R: Real + Send>(&self, fused: bool) -> Result<Stepper<R>, AmpcError> {
        host_stepper(&self.spec.cast(), self.n_states(), fused)
    }

    fn lines_in<R: Real + Send + std::fmt::LowerExp>(
        &self,
        replay: &Replay,
    ) -> Result<String, String> {
        let mut out = String::new();
        let mut step = self.stepper::<R>(false).map_err(|e| format!("{e:?}"))?;
        let mut x = [R::ZERO; MAX_STATES];
        let n = self.n_states();
        for (k, t) in replay.t.iter().enumerate() {
            for (xi, v) in x.iter_mut().zip(replay.state(k)) {
                *xi = R::from_f64(*v);
            }
            let u = step(&x[..n]).map_err(|e| format!("sample {k} (t = {t}): {e:?}"))?;
            out.push_str(&format!("{t:.16e},{u:.16e}\n"));
        }
        Ok(out)
    }
}

/// A boxed step of the core's AMPC: the measured state in, the command out.
pub type Stepper<R> = Box<dyn FnMut(&[R]) -> Result<R, AmpcError> + Send>;

/// The core's AMPC of `spec` for `n` states (1..=5 modes, with or without the command
/// filter), boxed.
fn host_stepper<R: Real + Send>(
    spec: &AmpcSpec<R>,
    n: usize,
    fused: bool,
) -> Result<Stepper<R>, AmpcError> {
    fn boxed<const NX: usize, const NZ: usize, const NA: usize, R: Real + Send>(
        spec: &AmpcSpec<R>,
        fused: bool,
    ) -> Result<Stepper<R>, AmpcError> {
        let mut ampc = Ampc::<NX, NZ, NA, MAX_SPEC_MOVES, R>::new(spec)?;
        Ok(if fused {
            Box::new(move |x| ampc.step::<true>(x))
        } else {
            Box::new(move |x| ampc.step::<false>(x))
        })
    }
    let filtered = spec.filter_pole != R::ZERO;
    match (n, filtered) {
        (4, false) => boxed::<4, 4, 6, R>(spec, fused),
        (6, false) => boxed::<6, 6, 8, R>(spec, fused),
        (8, false) => boxed::<8, 8, 10, R>(spec, fused),
        (10, false) => boxed::<10, 10, 12, R>(spec, fused),
        (12, false) => boxed::<12, 12, 14, R>(spec, fused),
        (4, true) => boxed::<4, 5, 7, R>(spec, fused),
        (6, true) => boxed::<6, 7, 9, R>(spec, fused),
        (8, true) => boxed::<8, 9, 11, R>(spec, fused),
        (10, true) => boxed::<10, 11, 13, R>(spec, fused),
        (12, true) => boxed::<12, 13, 15, R>(spec, fused),
        _ => Err(AmpcError::Setting("modes")),
    }
}
