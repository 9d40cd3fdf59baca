//! Status codes, error text and the panic guard every entry point shares.

use std::ffi::{CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use flexlink::scenario::{MAX_SCENARIO_BYTES, Scenario};

/// Success.
pub const FLEXLINK_OK: c_int = 0;
/// A pointer argument was null.
pub const FLEXLINK_ERR_NULL: c_int = 1;
/// An array argument has the wrong length (`ny`, `nx`).
pub const FLEXLINK_ERR_LENGTH: c_int = 2;
/// A value is not usable: not finite, not UTF-8, too long, or an invalid scenario.
pub const FLEXLINK_ERR_INVALID: c_int = 3;
/// The controller's step or the plant's step failed (see `last_error`); the object
/// refuses to step again until `reset` (controller) or is to be freed (plant).
pub const FLEXLINK_ERR_FAILED: c_int = 4;
/// An earlier step failed: call `flexlink_controller_reset` first.
pub const FLEXLINK_ERR_POISONED: c_int = 5;
/// A bug in flexlink (a caught panic); the object should be freed.
pub const FLEXLINK_ERR_INTERNAL: c_int = 6;

/// Run `f`, turning a panic into `on_panic`.
pub(crate) fn guarded<T>(on_panic: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(on_panic)
}

/// A message as a C string (interior NULs replaced).
pub(crate) fn c_string(msg: impl Into<String>) -> CString {
    let msg: String = msg.into();
    CString::new(msg.replace('\0', " ")).unwrap_or_default()
}

/// Write `msg` into the caller's buffer `err` of `err_len` bytes, cut to fit and
/// NUL-terminated; nothing when the buffer is null or empty.
///
/// # Safety
/// `err` is null or points to `err_len` writable bytes.
pub(crate) unsafe fn write_error(err: *mut c_char, err_len: usize, msg: &str) {
    if err.is_null() || err_len == 0 {
        return;
    }
    let bytes = msg.as_bytes();
    let mut n = bytes.len().min(err_len - 1);
    while n > 0 && !msg.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: the caller gives err_len writable bytes; n + 1 <= err_len.
    unsafe {
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), err.cast::<u8>(), n);
        *err.add(n) = 0;
    }
}

/// The scenario in the caller's `len` bytes of TOML at `toml`.
///
/// # Safety
/// `toml` is null or points to `len` readable bytes.
pub(crate) unsafe fn scenario_from(toml: *const c_char, len: usize) -> Result<Scenario, String> {
    if toml.is_null() {
        return Err("`toml` is null".into());
    }
    if len as u64 > MAX_SCENARIO_BYTES {
        return Err(format!(
            "`len` = {len} bytes exceeds the scenario limit of {MAX_SCENARIO_BYTES} bytes"
        ));
    }
    // SAFETY: the caller gives len readable bytes at toml.
    let bytes = unsafe { std::slice::from_raw_parts(toml.cast::<u8>(), len) };
    let text = std::str::from_utf8(bytes).map_err(|e| format!("`toml` is not UTF-8: {e}"))?;
    Scenario::from_toml_str(text).map_err(|e| e.to_string())
}

/// The `n` doubles at `p`, or the status that refuses them.
///
/// # Safety
/// `p` is null or points to `n` readable doubles.
pub(crate) unsafe fn doubles<'a>(
    p: *const f64,
    n: usize,
    expected: usize,
    name: &str,
) -> Result<&'a [f64], (c_int, String)> {
    if p.is_null() {
        return Err((FLEXLINK_ERR_NULL, format!("`{name}` is null")));
    }
    if n != expected {
        return Err((
            FLEXLINK_ERR_LENGTH,
            format!("`{name}` has {n} values, expected {expected}"),
        ));
    }
    // SAFETY: the caller gives n readable doubles at p.
    let v = unsafe { std::slice::from_raw_parts(p, n) };
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err((
            FLEXLINK_ERR_INVALID,
            format!("`{name}[{i}]` is not finite ({})", v[i]),
        )),
        None => Ok(v),
    }
}

/// A constructor's whole contract: the scenario from the caller's `len` bytes at `toml`,
/// `build` on it, a boxed object or null with the reason written into `err`.
///
/// # Safety
/// As `scenario_from` and `write_error`.
pub(crate) unsafe fn construct<T>(
    toml: *const c_char,
    len: usize,
    err: *mut c_char,
    err_len: usize,
    build: impl FnOnce(Scenario) -> Result<T, String>,
) -> *mut T {
    let built = guarded(
        Err("internal error (panic) while building".to_string()),
        || {
            // SAFETY: forwarded from the caller.
            build(unsafe { scenario_from(toml, len) }?)
        },
    );
    match built {
        Ok(object) => Box::into_raw(Box::new(object)),
        Err(msg) => {
            // SAFETY: forwarded from the caller.
            unsafe { write_error(err, err_len, &msg) };
            std::ptr::null_mut()
        }
    }
}
