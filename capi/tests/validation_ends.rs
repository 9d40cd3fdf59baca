//! Validation always ends at the C door (issue 38): `flexlink_controller_new` and
//! `flexlink_plant_new` of every numeric key of every shipped scenario at ±1e-300,
//! ±1e300, ±f64::MAX and 5e-324 return within the time limit — a controller (which then
//! steps once with a status, never a crash), or null with a reason that names the key.

#[path = "../../crates/flexlink/tests/support/hostile.rs"]
mod hostile;

use std::ffi::c_char;

use flexlink_c::{
    flexlink_controller_free, flexlink_controller_measurement_len, flexlink_controller_new,
    flexlink_controller_step, flexlink_plant_free, flexlink_plant_new,
};
use hostile::Ended;

/// A constructor of the C door: the object made (as an address), or the reason.
fn construct(
    new: unsafe extern "C" fn(*const c_char, usize, *mut c_char, usize) -> usize,
    text: &str,
) -> Result<usize, String> {
    let mut err = vec![0 as c_char; 4096];
    // SAFETY: the text and the error buffer are valid for the lengths given.
    let made = unsafe {
        new(
            text.as_ptr().cast(),
            text.len(),
            err.as_mut_ptr(),
            err.len(),
        )
    };
    if made != 0 {
        return Ok(made);
    }
    // SAFETY: the door writes a NUL-terminated reason into the buffer.
    let reason = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) };
    Err(reason.to_string_lossy().into_owned())
}

unsafe extern "C" fn controller_new(t: *const c_char, n: usize, e: *mut c_char, l: usize) -> usize {
    // SAFETY: forwarded.
    unsafe { flexlink_controller_new(t, n, e, l) as usize }
}

unsafe extern "C" fn plant_new(t: *const c_char, n: usize, e: *mut c_char, l: usize) -> usize {
    // SAFETY: forwarded.
    unsafe { flexlink_plant_new(t, n, e, l) as usize }
}

#[test]
fn the_constructors_end_with_a_named_refusal_or_an_object_for_every_hostile_value() {
    let cases = hostile::cases();
    assert!(cases.len() > 1500, "only {} cases", cases.len());
    let mut failures = Vec::new();
    let (mut refused, mut made) = (0, 0);
    for case in &cases {
        let what = format!("{} {} = {:e}", case.scenario, case.key, case.value);
        let text = case.toml();
        let ended = hostile::within_limit(move || {
            let controller = construct(controller_new, &text).map(|c| {
                let c = c as *mut flexlink_c::FlexlinkController;
                // SAFETY: a live controller; y has its measurement's length.
                unsafe {
                    let y = vec![0.0; flexlink_controller_measurement_len(c)];
                    let mut u = 0.0;
                    let status = flexlink_controller_step(c, 0.0, y.as_ptr(), y.len(), &mut u);
                    flexlink_controller_free(c);
                    status
                }
            });
            let plant = construct(plant_new, &text).map(|p| {
                // SAFETY: a live plant, freed once.
                unsafe { flexlink_plant_free(p as *mut flexlink_c::FlexlinkPlant) }
            });
            (controller, plant.err())
        });
        match ended {
            Ended::Hung => failures.push(format!("{what}: still constructing after the limit")),
            Ended::Panicked => failures.push(format!("{what}: panicked")),
            Ended::Done((Err(reason), _)) => {
                refused += 1;
                if !case.named_in(&reason) {
                    failures.push(format!("{what}: the refusal does not name it: {reason}"));
                }
            }
            // The step returned a status (any: a hostile scenario may fail its step).
            Ended::Done((Ok(_status), plant)) => {
                made += 1;
                if let Some(reason) = plant.filter(|r| !case.named_in(r)) {
                    failures.push(format!(
                        "{what}: the plant's refusal does not name it: {reason}"
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(refused > 0 && made > 0, "{refused} refused, {made} made");
}
