//! The FMI 2.0 co-simulation C API. Each function converts its C arguments, checks the
//! instance and the phase, delegates to [`Instance`], and turns any refusal or panic into
//! `fmi2Error` with a logged message: no panic crosses the C boundary.
#![allow(non_snake_case)]
// the standard's names
// The pointer arguments are the importer's side of the FMI 2.0 contract (valid for the
// sizes given); the functions are called from C only.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::collections::BTreeSet;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use crate::ffi::{self, Boolean, CallbackFunctions, Log, Status, ValueReference};
use crate::instance::{Instance, Phase};
use crate::variables::Unit;

type Component = *mut c_void;

/// The instances `fmi2Instantiate` made and `fmi2FreeInstance` has not freed, by
/// address: a call with any other pointer (freed twice, never made) is refused instead
/// of being followed (the standard leaves it undefined; a host must not crash for it).
static LIVE: Mutex<BTreeSet<usize>> = Mutex::new(BTreeSet::new());

fn live() -> std::sync::MutexGuard<'static, BTreeSet<usize>> {
    // A panic while holding the lock cannot leave the set inconsistent (one insert or
    // remove): go on with it.
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Run `f` on the instance behind `c`, logging and mapping failures. An error moves
/// the instance to `Failed`, where only reset, terminate and free are accepted (FMI 2.0,
/// 2.1.3: after fmi2Error the simulation cannot go on with this instance).
fn with_instance(
    c: Component,
    what: &str,
    f: impl FnOnce(&mut Instance) -> Result<(), String>,
) -> Status {
    if c.is_null() || !live().contains(&(c as usize)) {
        return ffi::ERROR;
    }
    // SAFETY: `c` came from `fmi2Instantiate` and is live (checked just above; calls on
    // one instance are not concurrent, as the standard requires).
    let instance = unsafe { &mut *(c as *mut Instance) };
    let outcome = catch_unwind(AssertUnwindSafe(|| f(instance)));
    match outcome {
        Ok(Ok(())) => ffi::OK,
        Ok(Err(reason)) => {
            instance.log.log(ffi::ERROR, &format!("{what}: {reason}"));
            if !matches!(instance.phase, Phase::Terminated) {
                instance.phase = Phase::Failed;
            }
            ffi::ERROR
        }
        Err(panic) => {
            let reason = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("unknown");
            instance.log.log(
                ffi::ERROR,
                &format!("{what}: internal error (panic: {reason})"),
            );
            instance.phase = Phase::Failed;
            ffi::ERROR
        }
    }
}

fn require(instance: &Instance, allowed: &[Phase], what: &str) -> Result<(), String> {
    if allowed.contains(&instance.phase) {
        Ok(())
    } else {
        Err(format!(
            "{what} is not allowed in phase {:?}",
            instance.phase
        ))
    }
}

/// A `&str` from a C string (None for null or invalid UTF-8).
fn text<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: a NUL-terminated string from the importer.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

/// A path from `fmuResourceLocation`, a `file:` URI (`file:///a/b`, `file:/a/b`,
/// `file://localhost/a/b`), percent-decoded.
pub fn resource_path(uri: &str) -> Option<std::path::PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = rest
        .strip_prefix("//localhost")
        .or_else(|| rest.strip_prefix("//"))
        .unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let decoded = String::from_utf8(out).ok()?;
    Some(std::path::PathBuf::from(on_this_os(
        &decoded,
        cfg!(windows),
    )))
}

/// `file:///C:/a` decodes to `/C:/a`, which Windows knows as the drive path `C:/a`
/// (RFC 8089, appendix E.2); elsewhere a path is as it is.
fn on_this_os(path: &str, windows: bool) -> &str {
    let b = path.as_bytes();
    if windows && b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        &path[1..]
    } else {
        path
    }
}

fn instantiate(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resources: *const c_char,
    functions: *const CallbackFunctions,
    logging_on: Boolean,
) -> Result<Box<Instance>, (Log, String)> {
    let name = text(name).unwrap_or("flexlink");
    // SAFETY: the importer passes a valid pointer or null.
    let callbacks = unsafe { functions.as_ref() }.copied();
    let mut log = Log::new(callbacks, name);
    // Without a logger every later error would vanish: refuse the instance (FMI 2.0
    // requires the callbacks and their logger).
    if callbacks.is_none_or(|c| c.logger.is_none()) {
        return Err((
            log,
            "fmi2CallbackFunctions and its logger are required".to_string(),
        ));
    }
    log.debug = logging_on != 0;
    if fmu_type != ffi::CO_SIMULATION {
        return Err((
            log,
            "flexlink's units are co-simulation FMUs only".to_string(),
        ));
    }
    // As the CLI and Python: a malformed FLEXLINK_KERNEL is an error, not ignored.
    if let Err(e) = flexlink::numerics::kernel::Kernel::activate_from_env() {
        return Err((log, e.to_string()));
    }
    let Some(dir) = text(resources).and_then(resource_path) else {
        return Err((log, "fmuResourceLocation is not a file: URI".to_string()));
    };
    let read = |file: &str| {
        std::fs::read_to_string(dir.join(file))
            .map_err(|e| format!("cannot read resources/{file}: {e}"))
    };
    let unit = match read("unit.txt").map(|u| Unit::from_name(&u)) {
        Ok(Some(unit)) => unit,
        Ok(None) => return Err((log, "resources/unit.txt names no unit".to_string())),
        Err(e) => return Err((log, e)),
    };
    let scenario = match read("scenario.toml") {
        Ok(s) => s,
        Err(e) => return Err((log, e)),
    };
    let instance = Instance::new(unit, &scenario, log)
        .map(Box::new)
        .map_err(|reason| (Log::new(callbacks, name), reason))?;
    // The GUID ties the call to this unit's model description (another unit's, or a
    // stale one's, would describe other variables).
    let expected = instance.guid();
    match text(guid) {
        Some(given) if given == expected => Ok(instance),
        given => Err((
            Log::new(callbacks, name),
            format!(
                "fmuGUID {:?} is not this unit's ({expected}): the modelDescription.xml read \
                 is not the one packed with this library",
                given.unwrap_or("<null>")
            ),
        )),
    }
}

/// `fmi2GetTypesPlatform`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: null (and a logged reason) if the unit cannot be made.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    let made = catch_unwind(|| {
        instantiate(
            instance_name,
            fmu_type,
            guid,
            resource_location,
            functions,
            logging_on,
        )
    });
    match made {
        Ok(Ok(instance)) => {
            let c = Box::into_raw(instance) as Component;
            live().insert(c as usize);
            c
        }
        Ok(Err((log, reason))) => {
            log.log(ffi::ERROR, &format!("fmi2Instantiate: {reason}"));
            std::ptr::null_mut()
        }
        Err(_) => std::ptr::null_mut(),
    }
}

/// `fmi2FreeInstance`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeInstance(c: Component) {
    // Only a live instance is freed, once: a second free or an unknown pointer is a no-op.
    if !c.is_null() && live().remove(&(c as usize)) {
        // SAFETY: made by `Box::into_raw` in `fmi2Instantiate`, and just taken out of the
        // live set, so freed exactly once.
        let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

/// `fmi2SetDebugLogging`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(
    c: Component,
    logging_on: Boolean,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with_instance(c, "fmi2SetDebugLogging", |i| {
        i.log.debug = logging_on != 0;
        Ok(())
    })
}

/// `fmi2SetupExperiment`: the start time must be 0 (the scenario's clock).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_defined: Boolean,
    _stop_time: f64,
) -> Status {
    with_instance(c, "fmi2SetupExperiment", |i| {
        require(i, &[Phase::Instantiated], "fmi2SetupExperiment")?;
        if start_time != 0.0 {
            return Err(format!(
                "the scenario starts at t = 0, got startTime = {start_time:?}"
            ));
        }
        Ok(())
    })
}

/// `fmi2EnterInitializationMode`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    with_instance(c, "fmi2EnterInitializationMode", |i| {
        require(i, &[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        i.phase = Phase::Initialization;
        Ok(())
    })
}

/// `fmi2ExitInitializationMode`: builds the plant or controller from the parameters.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    with_instance(c, "fmi2ExitInitializationMode", |i| {
        require(i, &[Phase::Initialization], "fmi2ExitInitializationMode")?;
        match i.initialize() {
            Ok(()) => {
                i.phase = Phase::Stepping;
                Ok(())
            }
            Err(e) => {
                i.phase = Phase::Failed;
                Err(e)
            }
        }
    })
}

/// `fmi2Terminate`: after initialization only, as the FMI Reference FMUs allow it (from
/// stepping, or from an error reached while stepping); an error before initialization
/// ends with `fmi2Reset` or `fmi2FreeInstance`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    with_instance(c, "fmi2Terminate", |i| {
        if i.phase == Phase::Failed && !i.initialized() {
            return Err("fmi2Terminate: the unit failed before its initialization \
                        completed; only fmi2Reset or fmi2FreeInstance may follow"
                .to_string());
        }
        require(i, &[Phase::Stepping, Phase::Failed], "fmi2Terminate")?;
        i.phase = Phase::Terminated;
        Ok(())
    })
}

/// `fmi2Reset`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    with_instance(c, "fmi2Reset", |i| {
        i.reset();
        Ok(())
    })
}

fn slices<'a, T>(
    vr: *const ValueReference,
    n: usize,
    values: *const T,
) -> Result<(&'a [ValueReference], *const T), String> {
    if n == 0 {
        return Ok((&[], values));
    }
    if vr.is_null() || values.is_null() {
        return Err("null value-reference or value array".to_string());
    }
    if n > 1 << 20 {
        return Err(format!("{n} values in one call exceed the limit 2^20"));
    }
    // SAFETY: the importer passes `n` value references.
    Ok((unsafe { std::slice::from_raw_parts(vr, n) }, values))
}

const READABLE: [Phase; 4] = [
    Phase::Instantiated,
    Phase::Initialization,
    Phase::Stepping,
    Phase::Terminated,
];
const WRITABLE: [Phase; 3] = [Phase::Instantiated, Phase::Initialization, Phase::Stepping];

/// `fmi2GetReal`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetReal(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *mut f64,
) -> Status {
    with_instance(c, "fmi2GetReal", |i| {
        require(i, &READABLE, "fmi2GetReal")?;
        let (vrs, out) = slices(vr, n, value as *const f64)?;
        for (k, &r) in vrs.iter().enumerate() {
            // SAFETY: `value` has `n` entries.
            unsafe { *(out as *mut f64).add(k) = i.get(r, false)? };
        }
        Ok(())
    })
}

/// `fmi2GetInteger`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetInteger(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *mut c_int,
) -> Status {
    with_instance(c, "fmi2GetInteger", |i| {
        require(i, &READABLE, "fmi2GetInteger")?;
        let (vrs, out) = slices(vr, n, value as *const c_int)?;
        for (k, &r) in vrs.iter().enumerate() {
            // SAFETY: `value` has `n` entries.
            unsafe { *(out as *mut c_int).add(k) = i.get(r, true)? as c_int };
        }
        Ok(())
    })
}

/// `fmi2SetReal`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetReal(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *const f64,
) -> Status {
    with_instance(c, "fmi2SetReal", |i| {
        require(i, &WRITABLE, "fmi2SetReal")?;
        let (vrs, values) = slices(vr, n, value)?;
        for (k, &r) in vrs.iter().enumerate() {
            // SAFETY: `value` has `n` entries.
            i.set(r, false, unsafe { *values.add(k) })?;
        }
        Ok(())
    })
}

/// `fmi2SetInteger`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetInteger(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *const c_int,
) -> Status {
    with_instance(c, "fmi2SetInteger", |i| {
        require(i, &WRITABLE, "fmi2SetInteger")?;
        let (vrs, values) = slices(vr, n, value)?;
        for (k, &r) in vrs.iter().enumerate() {
            // SAFETY: `value` has `n` entries.
            i.set(r, true, f64::from(unsafe { *values.add(k) }))?;
        }
        Ok(())
    })
}

/// `fmi2GetBoolean`: flexlink's units have no Boolean variables.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBoolean(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _value: *mut Boolean,
) -> Status {
    no_variables_of_type(c, "fmi2GetBoolean", n)
}

/// `fmi2SetBoolean`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetBoolean(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _value: *const Boolean,
) -> Status {
    no_variables_of_type(c, "fmi2SetBoolean", n)
}

/// `fmi2GetString`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _value: *mut *const c_char,
) -> Status {
    no_variables_of_type(c, "fmi2GetString", n)
}

/// `fmi2SetString`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _value: *const *const c_char,
) -> Status {
    no_variables_of_type(c, "fmi2SetString", n)
}

fn no_variables_of_type(c: Component, what: &str, n: usize) -> Status {
    with_instance(c, what, |_| match n {
        0 => Ok(()),
        _ => Err("the unit has no variables of this type".to_string()),
    })
}

fn unsupported(c: Component, what: &str) -> Status {
    with_instance(c, what, |_| {
        Err("not supported (see the model description's capability flags)".to_string())
    })
}

/// `fmi2GetFMUstate`: not supported (`canGetAndSetFMUstate = false`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetFMUstate(c: Component, _state: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2GetFMUstate")
}

/// `fmi2SetFMUstate`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: Component, _state: *mut c_void) -> Status {
    unsupported(c, "fmi2SetFMUstate")
}

/// `fmi2FreeFMUstate`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeFMUstate(c: Component, _state: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2FreeFMUstate")
}

/// `fmi2SerializedFMUstateSize`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    _state: *mut c_void,
    _size: *mut usize,
) -> Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

/// `fmi2SerializeFMUstate`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    _state: *mut c_void,
    _bytes: *mut c_char,
    _size: usize,
) -> Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

/// `fmi2DeSerializeFMUstate`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    _bytes: *const c_char,
    _size: usize,
    _state: *mut *mut c_void,
) -> Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

/// `fmi2GetDirectionalDerivative`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _u: *const ValueReference,
    _nu: usize,
    _k: *const ValueReference,
    _nk: usize,
    _dk: *const f64,
    _du: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

/// `fmi2SetRealInputDerivatives`: not supported (inputs are held over a step).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

/// `fmi2GetRealOutputDerivatives`: not supported.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

/// `fmi2DoStep`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _no_set_prior: Boolean) -> Status {
    with_instance(c, "fmi2DoStep", |i| {
        require(i, &[Phase::Stepping], "fmi2DoStep")?;
        i.do_step(t, h)
    })
}

/// `fmi2CancelStep`: steps are synchronous, there is nothing to cancel.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
    unsupported(c, "fmi2CancelStep")
}

/// `fmi2GetStatus`: steps are synchronous.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStatus(c: Component, _kind: c_int, _value: *mut Status) -> Status {
    unsupported(c, "fmi2GetStatus")
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` (kind 2) is the time reached.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut f64) -> Status {
    with_instance(c, "fmi2GetRealStatus", |i| {
        if kind != 2 || value.is_null() {
            return Err(format!("status kind {kind} is not a Real status"));
        }
        // SAFETY: a valid pointer from the importer.
        unsafe { *value = i.time() };
        Ok(())
    })
}

/// `fmi2GetIntegerStatus`: none.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetIntegerStatus(c: Component, _kind: c_int, _value: *mut c_int) -> Status {
    unsupported(c, "fmi2GetIntegerStatus")
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (kind 3) is always false.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, value: *mut Boolean) -> Status {
    with_instance(c, "fmi2GetBooleanStatus", |_| {
        if kind != 3 || value.is_null() {
            return Err(format!("status kind {kind} is not a Boolean status"));
        }
        // SAFETY: a valid pointer from the importer.
        unsafe { *value = 0 };
        Ok(())
    })
}

/// `fmi2GetStringStatus`: none.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStringStatus(
    c: Component,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Status {
    unsupported(c, "fmi2GetStringStatus")
}

#[cfg(test)]
mod tests {
    use super::{on_this_os, resource_path};

    #[test]
    fn resource_uris_of_every_spelling_become_paths() {
        for uri in [
            "file:///tmp/a%20b/res",
            "file:/tmp/a%20b/res",
            "file://localhost/tmp/a%20b/res",
        ] {
            let want = std::path::Path::new("/tmp/a b/res");
            assert_eq!(resource_path(uri).unwrap(), want, "{uri}");
        }
        assert!(resource_path("http://x/y").is_none());
        assert!(resource_path("file:///bad%zz").is_none());
        assert_eq!(on_this_os("/C:/fmu/resources", true), "C:/fmu/resources");
        assert_eq!(on_this_os("/C:/fmu/resources", false), "/C:/fmu/resources");
        assert_eq!(on_this_os("/tmp/resources", true), "/tmp/resources");
    }
}
