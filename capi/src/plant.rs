//! `flexlink_plant_*`: the scenario's true plant, its disturbances and its simulated
//! sensors, stepped one sample at a time: the rig to rehearse a C loop on. The loop
//! `y = measure; u = controller_step(k step_s, y); plant_step(u)` is `flexlink run`'s.

use std::ffi::{CString, c_char, c_int};

use flexlink::scenario::Scenario;
use flexlink::sensors::{MAX_CHANNELS, SensorSet};
use flexlink::sim::{DisturbanceSignal, PlantStepper};

use crate::status::*;

/// The plant of a scenario with its sensors. Opaque to C.
pub struct FlexlinkPlant {
    stepper: PlantStepper,
    sensors: Option<SensorSet>,
    disturbance: DisturbanceSignal,
    step_s: f64,
    n_steps: usize,
    torque_per_input: f64,
    k: usize,
    y: [f64; MAX_CHANNELS],
    failed: bool,
    last_error: CString,
}

impl FlexlinkPlant {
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

    fn measurement_len(&self) -> usize {
        self.sensors
            .as_ref()
            .map_or(self.stepper.state().len(), SensorSet::len)
    }
}

/// The plant of a scenario's TOML text, at its initial state; null on failure (reason
/// in `err`, as `flexlink_controller_new`).
///
/// # Safety
/// As `flexlink_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_new(
    toml: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut FlexlinkPlant {
    // SAFETY: forwarded from the caller.
    unsafe {
        construct(toml, len, err, err_len, |s: Scenario| {
            let stepper = PlantStepper::new(
                s.plant.clone(),
                &s.initial_state,
                s.settings.divergence_bound,
            )
            .and_then(|p| p.with_changes(&s.plant_changes))
            .map_err(|e| e.to_string())?;
            Ok(FlexlinkPlant {
                stepper,
                // The rig's channels when declared; else the full state is what it measures.
                sensors: s
                    .sensors()
                    .filter(|_| s.sensors_declared)
                    .map(|cfg| SensorSet::new(cfg, &s.plant)),
                disturbance: s.disturbance_signal(),
                step_s: s.settings.step_s,
                n_steps: s.settings.n_steps(),
                torque_per_input: s.plant.coefficients().actuator.torque_per_input,
                k: 0,
                y: [0.0; MAX_CHANNELS],
                failed: false,
                last_error: CString::default(),
            })
        })
    }
}

/// Read the sensors at the current state into `y` (`ny` values: the scenario's
/// channels, or the full state without `[sensors]`). Call once per sample, before
/// `flexlink_plant_step` (noisy channels draw their noise here).
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`; `y` points to `ny` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_measure(
    plant: *mut FlexlinkPlant,
    y: *mut f64,
    ny: usize,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(p) = (unsafe { plant.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    guarded(FLEXLINK_ERR_INTERNAL, || {
        let n = p.measurement_len();
        if y.is_null() {
            return p.fail(FLEXLINK_ERR_NULL, "`y` is null".into());
        }
        if ny != n {
            return p.fail(
                FLEXLINK_ERR_LENGTH,
                format!("`y` has {ny} values, expected {n}"),
            );
        }
        // SAFETY: ny writable doubles at y, by the contract.
        let out = unsafe { std::slice::from_raw_parts_mut(y, ny) };
        match &mut p.sensors {
            Some(s) => {
                s.measure(p.stepper.state(), &mut p.y);
                out.copy_from_slice(&p.y[..n]);
            }
            None => out.copy_from_slice(p.stepper.state()),
        }
        p.ok()
    })
}

/// Advance one `step_s` under the input `u` (the plant's unit) held, plus the
/// scenario's disturbance torque.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_step(plant: *mut FlexlinkPlant, u: f64) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(p) = (unsafe { plant.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    guarded(FLEXLINK_ERR_INTERNAL, || {
        if p.failed {
            return p.fail(FLEXLINK_ERR_POISONED, "the plant failed earlier".into());
        }
        if !u.is_finite() {
            return p.fail(FLEXLINK_ERR_INVALID, format!("`u` is not finite ({u})"));
        }
        let (k, dt) = (p.k, p.step_s);
        let d = p.disturbance.sample(k);
        let held = u + d / p.torque_per_input;
        match p.stepper.step(held, dt, k as f64 * dt, (k + 1) as f64 * dt) {
            Ok(()) => {
                p.k += 1;
                p.ok()
            }
            Err(e) => {
                p.failed = true;
                p.fail(FLEXLINK_ERR_FAILED, e.to_string())
            }
        }
    })
}

/// Copy the true state (`nx` values, the plant's state layout) into `x`.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`; `x` points to `nx` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_state(
    plant: *mut FlexlinkPlant,
    x: *mut f64,
    nx: usize,
) -> c_int {
    // SAFETY: null or ours, by the contract.
    let Some(p) = (unsafe { plant.as_mut() }) else {
        return FLEXLINK_ERR_NULL;
    };
    let state = p.stepper.state();
    if x.is_null() {
        return p.fail(FLEXLINK_ERR_NULL, "`x` is null".into());
    }
    if nx != state.len() {
        let n = state.len();
        return p.fail(
            FLEXLINK_ERR_LENGTH,
            format!("`x` has {nx} values, expected {n}"),
        );
    }
    // SAFETY: nx writable doubles at x, by the contract.
    unsafe { std::slice::from_raw_parts_mut(x, nx) }.copy_from_slice(state);
    p.ok()
}

/// How many values `flexlink_plant_measure` writes; 0 for a null `plant`.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_measurement_len(plant: *const FlexlinkPlant) -> usize {
    // SAFETY: null or ours, by the contract.
    unsafe { plant.as_ref() }.map_or(0, FlexlinkPlant::measurement_len)
}

/// The number of state values; 0 for a null `plant`.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_state_len(plant: *const FlexlinkPlant) -> usize {
    // SAFETY: null or ours, by the contract.
    unsafe { plant.as_ref() }.map_or(0, |p| p.stepper.state().len())
}

/// The scenario's sample time (s); 0 for a null `plant`.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_step_s(plant: *const FlexlinkPlant) -> f64 {
    // SAFETY: null or ours, by the contract.
    unsafe { plant.as_ref() }.map_or(0.0, |p| p.step_s)
}

/// The scenario's number of steps (`duration_s / step_s`); a run has one more sample.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_n_steps(plant: *const FlexlinkPlant) -> usize {
    // SAFETY: null or ours, by the contract.
    unsafe { plant.as_ref() }.map_or(0, |p| p.n_steps)
}

/// Why the last call on `plant` failed (empty if none), owned by `plant`.
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_last_error(plant: *const FlexlinkPlant) -> *const c_char {
    // SAFETY: null or ours, by the contract.
    unsafe { plant.as_ref() }.map_or(std::ptr::null(), |p| p.last_error.as_ptr())
}

/// Free a plant (null is ignored).
///
/// # Safety
/// `plant` is null or from `flexlink_plant_new`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexlink_plant_free(plant: *mut FlexlinkPlant) {
    if !plant.is_null() {
        // SAFETY: ours, by the contract, and freed once.
        guarded((), || drop(unsafe { Box::from_raw(plant) }));
    }
}
