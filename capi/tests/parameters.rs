//! The adapted keys at the C door: a rig in C closes the loop on the C plant of
//! `scenarios/quanser_rfl_payload.toml` (80 g joining at 0.5 s) and reads the EKF's
//! tip-mass estimate through `flexlink_controller_parameter`, as `flexlink run` logs it.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use flexlink_c::*;

const PAYLOAD: &str = include_str!("../../scenarios/quanser_rfl_payload.toml");

#[test]
fn a_c_rig_reads_the_tip_mass_estimate_and_its_name() {
    // SAFETY: valid text and lengths; the objects are freed at the end.
    unsafe {
        let ctrl = flexlink_controller_new(PAYLOAD.as_ptr().cast(), PAYLOAD.len(), null_mut(), 0);
        let plant = flexlink_plant_new(PAYLOAD.as_ptr().cast(), PAYLOAD.len(), null_mut(), 0);
        assert!(!ctrl.is_null() && !plant.is_null());
        assert_eq!(flexlink_controller_parameter_count(ctrl), 1);
        let name = CStr::from_ptr(flexlink_controller_parameter_name(ctrl, 0));
        assert_eq!(name.to_str().unwrap(), "plant.tip_mass_kg");
        assert!(flexlink_controller_parameter_name(ctrl, 1).is_null());
        let ny = flexlink_plant_measurement_len(plant);
        let mut y = vec![0.0; ny];
        let dt = flexlink_plant_step_s(plant);
        // Three seconds: the estimate has come near the 80 g (tests/adapt.rs: within 5 %
        // 0.5 s after the step with a fine encoder; the rig's 4096 counts leave it a few
        // percent low).
        for k in 0..1500 {
            let mut u = 0.0;
            assert_eq!(
                flexlink_plant_measure(plant, y.as_mut_ptr(), ny),
                FLEXLINK_OK
            );
            let t = k as f64 * dt;
            assert_eq!(
                flexlink_controller_step(ctrl, t, y.as_ptr(), ny, &mut u),
                FLEXLINK_OK
            );
            assert_eq!(flexlink_plant_step(plant, u), FLEXLINK_OK);
        }
        let (mut value, mut std) = (f64::NAN, f64::NAN);
        assert_eq!(
            flexlink_controller_parameter(ctrl, 0, &mut value, &mut std),
            FLEXLINK_OK
        );
        assert!((value - 0.08).abs() < 0.1 * 0.08, "{value} kg");
        assert!(std > 0.0 && std < 0.01, "{std}");
        // Either output may be skipped; an index beyond the keys and a null controller are
        // statuses.
        assert_eq!(
            flexlink_controller_parameter(ctrl, 0, null_mut(), &mut std),
            FLEXLINK_OK
        );
        assert_eq!(
            flexlink_controller_parameter(ctrl, 1, &mut value, &mut std),
            FLEXLINK_ERR_INVALID
        );
        assert_eq!(
            flexlink_controller_parameter(null(), 0, &mut value, null_mut()),
            FLEXLINK_ERR_NULL
        );
        assert_eq!(flexlink_controller_parameter_count(null()), 0);
        // A reset returns the std to its start (0.05 kg) and keeps the estimate.
        assert_eq!(flexlink_controller_reset_adaptation(ctrl), FLEXLINK_OK);
        let (mut after, mut after_std) = (f64::NAN, f64::NAN);
        flexlink_controller_parameter(ctrl, 0, &mut after, &mut after_std);
        assert_eq!((after, after_std), (value, 0.05));
        assert_eq!(
            flexlink_controller_reset_adaptation(null_mut()),
            FLEXLINK_ERR_NULL
        );
        flexlink_controller_free(ctrl);
        flexlink_plant_free(plant);
        // A controller that adapts nothing has nothing to reset.
        let plain = include_str!("../../scenarios/quanser_rfl.toml");
        let ctrl = flexlink_controller_new(plain.as_ptr().cast(), plain.len(), null_mut(), 0);
        assert_eq!(
            flexlink_controller_reset_adaptation(ctrl),
            FLEXLINK_ERR_INVALID
        );
        flexlink_controller_free(ctrl);
    }
}
