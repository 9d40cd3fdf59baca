//! The ZOH of the numerical floor on the link's own Jacobians: balancing pays off on a
//! stiff five-mode beam, and the plan matches the paper's model (tests only: the floor
//! itself knows nothing of the link).

use nalgebra::{SMatrix, SVector};

use crate::model::{BeamParameters, FlexibleLink};
use crate::numerics::discretize::{
    Discretization, ZohPlan, balance, discretize, discretize_with, inf_norm, squarings_for, zoh,
};

#[test]
fn balancing_saves_squarings_on_a_five_mode_beam_and_changes_nothing() {
    let coeffs = BeamParameters {
        modes: 5,
        ..BeamParameters::default()
    }
    .coefficients()
    .unwrap();
    let model = FlexibleLink::new(coeffs).unwrap();
    let t = 1e-3;
    // At rest and moving (the Jacobian then has the gyroscopic terms).
    let mut x = [0.0; 12];
    for state in [[0.0; 12], {
        x[1] = 0.01;
        x[6] = 2.0;
        x[7] = -0.3;
        x
    }] {
        let (mut ja, mut jb) = ([0.0; 144], [0.0; 12]);
        model.jacobian(&state, 0.1, &mut ja, &mut jb).unwrap();
        let a = SMatrix::<f64, 12, 12>::from_row_slice(&ja);
        let b = SVector::<f64, 12>::from_column_slice(&jb);
        let norm = inf_norm(&a) * t;
        let (balanced, d) = balance(&a);
        assert!(d.iter().all(|v| v.log2().fract() == 0.0), "powers of two");
        let (before, after) = (squarings_for(norm), squarings_for(inf_norm(&balanced) * t));
        assert!(after + 5 <= before, "squarings {before} -> {after}");
        let (ad, bd) = discretize(&a, &b, t, Discretization::Zoh).unwrap();
        let (ad0, bd0) = zoh::<12, false, f64>(&a, &b, t, norm);
        // Both are accurate to rounding amplified by their squarings (10 before):
        // relative 1e-12.
        assert!(
            (ad - ad0).norm() < 1e-12 * ad0.norm(),
            "{}",
            (ad - ad0).norm()
        );
        assert!(
            (bd - bd0).norm() < 1e-12 * bd0.norm(),
            "{}",
            (bd - bd0).norm()
        );
        // The two kernel copies differ only in rounding (one per fused multiply-add
        // instead of two), amplified by the same squarings: the same 1e-12.
        let (ad1, bd1) =
            discretize_with::<12, true, f64>(&a, &b, t, Discretization::Zoh, None).unwrap();
        let (ad2, bd2) =
            discretize_with::<12, false, f64>(&a, &b, t, Discretization::Zoh, None).unwrap();
        assert!((ad1 - ad2).norm() < 1e-12 * ad2.norm());
        assert!((bd1 - bd2).norm() < 1e-12 * bd2.norm());
    }
}

#[test]
fn the_plan_is_what_discretize_does() {
    // The paper's model at 1 ms: order 9, no squaring, no balancing.
    let model = FlexibleLink::paper(0.045).unwrap();
    let (mut ja, mut jb) = ([0.0; 144], [0.0; 12]);
    model.jacobian(&[0.0; 4], 0.0, &mut ja, &mut jb).unwrap();
    let a = SMatrix::<f64, 4, 4>::from_row_slice(&ja[..16]);
    let plan = ZohPlan::of(&a, 1e-3).unwrap();
    assert_eq!(
        plan,
        ZohPlan {
            squarings: 0,
            order: 9,
            balanced: false
        }
    );
    // The fast oscillator: balancing cuts 10 squarings to 5 (norm 320 -> 10).
    let w: f64 = 40.0;
    let osc = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, 0.0);
    let plan = ZohPlan::of(&osc, 0.2).unwrap();
    assert!(plan.balanced && plan.squarings == 5, "{plan:?}");
    // A product of two n x n matrices alone is 2 n^3 flops: the count is above that
    // for every product the plan makes (p - 1 + blocks + squarings).
    assert!(plan.flops(2) >= 2 * 8 * (plan.squarings as u64 + 1));
}
