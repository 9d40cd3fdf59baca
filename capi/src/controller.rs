//! `flexlink_controller_*`: the scenario's controller from the rig's measurement `y`.

use std::ffi::{CString, c_char, c_int};

use flexlink::control::{Command, Measured};
use flexlink::scenario::{Scenario, Stack};

use crate::status::*;

/// A scenario's controller stack: estimator, nominal controller, sliding mode,
/// saturation. Opaque to C.
pub struct FlexlinkController {
    scenario: Scenario,
    measured: Measured<Stack>,
    names: Vec<CString>,
    parameter_names: Vec<CString>,
    unit: CString,
    last: Command,
    failed: bool,
    last_error: CString,
}

impl FlexlinkController {
    fn fail(&mut self, code: c_int, msg: String) -> c_int {
        self.last_error = c_string(msg);
        code
    }

    /// A call that succeeded: `last_error` is empty again (as the header says), without
    /// an allocation when it already was.
    fn ok(&mut self) -> c_int {
        if !self.last_error.is_empty() {
            self.last_error = CString::default();
        }
        FLEXLINK_OK
    }
}

/// A controller from a scenario's TOML text (`len` bytes at `toml`, no NUL needed).
/// Null on failure, with the reason written (cut, NUL-terminated) into `err`
/// (`err_len` bytes; null or 0 to ignore).
///
/// # Safety
/// `toml` points to `len` readable bytes; `err` is null or points to `err_len`
/// writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_new(
    toml: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut FlexlinkController {
    // SAFETY: forwarded from the caller.
    unsafe {
        construct(toml, len, err, err_len, |scenario: Scenario| {
            let measured = scenario.measured_controller().map_err(|e| e.to_string())?;
            let names = match scenario.measurement_names() {
                n if !n.is_empty() => n.into_iter().map(c_string).collect(),
                _ => scenario
                    .plant
                    .state_names()
                    .into_iter()
                    .map(c_string)
                    .collect(),
            };
            let parameter_names = (scenario.estimator.iter())
                .flat_map(|e| &e.adapt)
                .map(|k| c_string(k.name.clone()))
                .collect();
            Ok(FlexlinkController {
                unit: c_string(scenario.input_unit()),
                scenario,
                measured,
                names,
                parameter_names,
                last: Command::default(),
                failed: false,
                last_error: CString::default(),
            })
        })
    }
}

/// The command for the measurement `y` (`ny` values: the scenario's channels in order,
/// or the plant's full state without `[sensors]`) read at `t` seconds, written to `*u`
/// in the plant's input unit (N m, or V for a motor). Call once per sample, `t = k
/// step_s`; a `t` not after the last sample's is `FLEXLINK_ERR_INVALID` (both times in
/// the reason; the controller is untouched). `FLEXLINK_OK` (and `last_error` empty), or
/// a status (reason in `flexlink_controller_last_error`); after `FLEXLINK_ERR_FAILED`
/// every step is `FLEXLINK_ERR_POISONED` until reset.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`; `y` points to `ny` doubles; `u` to
/// one writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_step(
    ctrl: *mut FlexlinkController,
    t: f64,
    y: *const f64,
    ny: usize,
    u: *mut f64,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(c) = (unsafe { ctrl.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    guarded(FLEXLINK_ERR_INTERNAL, || {
        if u.is_null() {
            return c.fail(FLEXLINK_ERR_NULL, "`u` is null".into());
        }
        if c.failed {
            return c.fail(
                FLEXLINK_ERR_POISONED,
                "an earlier step failed: call flexlink_controller_reset".into(),
            );
        }
        if let Err(e) = c.measured.check_time(t) {
            // Refused, not failed: the controller is untouched and the next sample may
            // come.
            return c.fail(FLEXLINK_ERR_INVALID, format!("`t`: {e}"));
        }
        let expected = c.measured.measurement_len();
        // SAFETY: the caller gives ny doubles at y.
        let y = match unsafe { doubles(y, ny, expected, "y") } {
            Ok(y) => y,
            Err((code, msg)) => return c.fail(code, msg),
        };
        match c.measured.step_measured(t, y) {
            Ok(cmd) if cmd.torque().is_finite() => {
                c.last = cmd;
                // SAFETY: u is a writable double, checked non-null above.
                unsafe { *u = cmd.torque() };
                c.ok()
            }
            outcome => {
                c.failed = true;
                let why = match outcome {
                    Err(e) => format!("at t = {t} s: {e}"),
                    Ok(cmd) => {
                        format!("at t = {t} s: the command is not finite ({})", cmd.torque())
                    }
                };
                c.fail(FLEXLINK_ERR_FAILED, why)
            }
        }
    })
}

/// The parts of the last command: nominal, sliding-mode correction, sliding variable
/// (any pointer may be null to skip it).
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`; the others null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_last_command(
    ctrl: *const FlexlinkController,
    u_nom: *mut f64,
    u_ism: *mut f64,
    s: *mut f64,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(c) = (unsafe { ctrl.as_ref() }) else {
        return FLEXLINK_ERR_NULL;
    };
    for (p, v) in [(u_nom, c.last.u_nom), (u_ism, c.last.u_ism), (s, c.last.s)] {
        if !p.is_null() {
            // SAFETY: writable by the contract.
            unsafe { *p = v };
        }
    }
    FLEXLINK_OK
}

/// How many values `y` has.
///
/// # Safety
/// `ctrl` is null (0 is returned) or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_measurement_len(
    ctrl: *const FlexlinkController,
) -> usize {
    // SAFETY: null or ours, by the contract.
    unsafe { ctrl.as_ref() }.map_or(0, |c| c.measured.measurement_len())
}

/// The name of `y[i]` (`"encoder"`, `"strain"`, ..., or a state name), NUL-terminated,
/// owned by `ctrl`; null when `i` is out of range.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_measurement_name(
    ctrl: *const FlexlinkController,
    i: usize,
) -> *const c_char {
    // SAFETY: null or ours, by the contract.
    match unsafe { ctrl.as_ref() }.and_then(|c| c.names.get(i)) {
        Some(n) => n.as_ptr(),
        None => std::ptr::null(),
    }
}

/// How many keys the controller's EKF adapts (`[estimator] adapt`; 0 without).
///
/// # Safety
/// `ctrl` is null (0 is returned) or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_parameter_count(
    ctrl: *const FlexlinkController,
) -> usize {
    // SAFETY: null or ours, by the contract.
    unsafe { ctrl.as_ref() }
        .and_then(|c| c.measured.parameters())
        .map_or(0, |p| p.values.len())
}

/// The estimate of adapted key `i` (in `[estimator] adapt`'s order) after the last
/// step, and its standard deviation (either pointer may be null to skip it). Status:
/// `FLEXLINK_ERR_NULL` for a null `ctrl`, `FLEXLINK_ERR_INVALID` for an `i` out of range.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`; `value` and `std` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_parameter(
    ctrl: *const FlexlinkController,
    i: usize,
    value: *mut f64,
    std: *mut f64,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(c) = (unsafe { ctrl.as_ref() }) else {
        return FLEXLINK_ERR_NULL;
    };
    let Some((v, s)) = c
        .measured
        .parameters()
        .and_then(|p| Some((*p.values.get(i)?, *p.std.get(i)?)))
    else {
        return FLEXLINK_ERR_INVALID;
    };
    for (p, x) in [(value, v), (std, s)] {
        if !p.is_null() {
            // SAFETY: writable by the contract.
            unsafe { *p = x };
        }
    }
    FLEXLINK_OK
}

/// The name of adapted key `i` (`"plant.tip_mass_kg"`), NUL-terminated, owned by
/// `ctrl`; null when `i` is out of range.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_parameter_name(
    ctrl: *const FlexlinkController,
    i: usize,
) -> *const c_char {
    // SAFETY: null or ours, by the contract.
    match unsafe { ctrl.as_ref() }.and_then(|c| c.parameter_names.get(i)) {
        Some(n) => n.as_ptr(),
        None => std::ptr::null(),
    }
}

/// Return the adapted keys' standard deviations to their start (`[estimator.adapt_std]`;
/// the estimates stay) before the next step: call it when the arm is known to have
/// changed (a payload picked up). Status: `FLEXLINK_ERR_NULL` for a null `ctrl`,
/// `FLEXLINK_ERR_INVALID` when the controller adapts no key.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_reset_adaptation(
    ctrl: *mut FlexlinkController,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(c) = (unsafe { ctrl.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    if c.measured.reset_adaptation() {
        FLEXLINK_OK
    } else {
        FLEXLINK_ERR_INVALID
    }
}

/// The command's unit, `"N m"` or `"V"`, owned by `ctrl`; null for a null `ctrl`.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_input_unit(
    ctrl: *const FlexlinkController,
) -> *const c_char {
    // SAFETY: null or ours, by the contract.
    unsafe { ctrl.as_ref() }.map_or(std::ptr::null(), |c| c.unit.as_ptr())
}

/// Why the last call on `ctrl` failed (empty if none), NUL-terminated, owned by `ctrl`
/// and valid until its next call; null for a null `ctrl`.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_last_error(
    ctrl: *const FlexlinkController,
) -> *const c_char {
    // SAFETY: null or ours, by the contract.
    unsafe { ctrl.as_ref() }.map_or(std::ptr::null(), |c| c.last_error.as_ptr())
}

/// Back to the initial state (estimator, integrators, previous input), clearing a
/// failure.
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_reset(ctrl: *mut FlexlinkController) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(c) = (unsafe { ctrl.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    guarded(FLEXLINK_ERR_INTERNAL, || {
        match c.scenario.measured_controller() {
            Ok(m) => {
                c.measured = m;
                c.last = Command::default();
                c.failed = false;
                c.last_error = CString::default();
                FLEXLINK_OK
            }
            Err(e) => c.fail(FLEXLINK_ERR_INVALID, e.to_string()),
        }
    })
}

/// Free a controller (null is ignored).
///
/// # Safety
/// `ctrl` is null or from `flexlink_controller_new`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_controller_free(ctrl: *mut FlexlinkController) {
    if !ctrl.is_null() {
        // SAFETY: ours, by the contract, and freed once.
        guarded((), || drop(unsafe { Box::from_raw(ctrl) }));
    }
}
