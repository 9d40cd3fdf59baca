//! What the C door refuses and what it forgets (issue 34): a sample stamped at or before
//! the last one is refused with `FLEXLINK_ERR_INVALID` naming both times — the
//! controller is not poisoned, the next sample steps — and `last_error` is empty again
//! after a call that succeeds, as the header promises.

use std::ffi::{CStr, c_char};

use flexlink_c::{
    FLEXLINK_ERR_INVALID, FLEXLINK_ERR_LENGTH, FLEXLINK_OK, FlexlinkController,
    flexlink_controller_free, flexlink_controller_last_error, flexlink_controller_measurement_len,
    flexlink_controller_new, flexlink_controller_step,
};

fn controller() -> *mut FlexlinkController {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/quanser_rfl.toml"
    ))
    .unwrap();
    let mut err = [0 as c_char; 512];
    // SAFETY: text and buffer valid for their lengths.
    let c =
        unsafe { flexlink_controller_new(text.as_ptr().cast(), text.len(), err.as_mut_ptr(), 512) };
    assert!(!c.is_null());
    c
}

fn last_error(c: *mut FlexlinkController) -> String {
    // SAFETY: c is live; the door returns a NUL-terminated string it owns.
    unsafe { CStr::from_ptr(flexlink_controller_last_error(c)) }
        .to_string_lossy()
        .into_owned()
}

fn step(c: *mut FlexlinkController, t: f64, y: &[f64]) -> i32 {
    let mut u = 0.0;
    // SAFETY: y holds y.len() doubles, u is writable.
    unsafe { flexlink_controller_step(c, t, y.as_ptr(), y.len(), &mut u) }
}

#[test]
fn time_going_back_is_refused_and_a_success_clears_the_last_error() {
    let c = controller();
    // SAFETY: c is live.
    let m = unsafe { flexlink_controller_measurement_len(c) };
    let y = vec![0.0; m];
    assert_eq!(step(c, 0.0, &y), FLEXLINK_OK);
    assert_eq!(step(c, 0.2, &y), FLEXLINK_OK);
    for t in [0.1, 0.2] {
        assert_eq!(step(c, t, &y), FLEXLINK_ERR_INVALID, "t = {t} after 0.2");
        let e = last_error(c);
        assert!(
            e.contains(&format!("t = {t} s")) && e.contains("t = 0.2 s"),
            "{e}"
        );
    }
    // Not poisoned: the next sample steps, and the old reason is gone.
    assert_eq!(step(c, 0.202, &y), FLEXLINK_OK);
    assert_eq!(last_error(c), "");
    // Any refusal, then a success: empty again.
    assert_eq!(step(c, 0.204, &y[..m - 1]), FLEXLINK_ERR_LENGTH);
    assert!(!last_error(c).is_empty());
    assert_eq!(step(c, 0.204, &y), FLEXLINK_OK);
    assert_eq!(last_error(c), "");
    // SAFETY: c is live and not used afterwards.
    unsafe { flexlink_controller_free(c) };
}
