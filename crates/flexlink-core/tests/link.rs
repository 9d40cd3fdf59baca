//! The core's equations of a hand-built two-mode link: the Jacobian against central
//! differences of the dynamics, `g` against the Jacobian's input column, and `f32`
//! against `f64`.

use flexlink_core::link::{LinkDynamics, LinkError, MAX_MODES};

fn two_modes<R: flexlink_core::Real>() -> LinkDynamics<R> {
    let r = R::from_f64;
    let mut m = [[R::ZERO; MAX_MODES]; MAX_MODES];
    let mut inv = m;
    // G = Mq = diag(0.28, 0.31) (no payload); c' = (0.116, -0.05).
    let (masses, coupling) = ([0.28, 0.31], [0.116, -0.05]);
    let mut inv_c = [R::ZERO; MAX_MODES];
    let mut schur = 0.13;
    for i in 0..2 {
        m[i][i] = r(masses[i]);
        inv[i][i] = r(1.0 / masses[i]);
        inv_c[i] = r(coupling[i] / masses[i]);
        schur -= coupling[i] * coupling[i] / masses[i];
    }
    let mut damping = [R::ZERO; MAX_MODES];
    let mut stiffness = [R::ZERO; MAX_MODES];
    (damping[0], damping[1]) = (r(0.02), r(0.3));
    (stiffness[0], stiffness[1]) = (r(45.0), r(1800.0));
    LinkDynamics {
        n_modes: 2,
        transverse: m,
        modal_inverse: inv,
        modal_inverse_c: inv_c,
        damping,
        stiffness,
        schur_at_rest: r(schur),
        hub_damping: r(0.004),
        coulomb_friction_nm: r(0.01),
        coulomb_smoothing_rad_s: r(0.01),
        torque_per_input: r(1.0),
        dead_zone: R::ZERO,
    }
}

const X: [f64; 6] = [0.3, 0.02, -0.004, 0.8, -0.5, 1.2];

/// Central differences err by `h^2 f''' / 6` plus rounding `eps |f| / h`; at
/// `h = 1e-6` both are below 1e-7 of the entries' scale for this smooth model (the
/// Coulomb term's `tanh` included, whose rate 1/0.01 keeps its third derivative ~1e6
/// away from theta_dot = 0.8).
#[test]
fn the_jacobian_is_the_derivative_of_the_dynamics() {
    let link = two_modes::<f64>();
    let (mut a, mut b) = ([0.0; 36], [0.0; 6]);
    link.jacobian(&X, 0.4, &mut a, &mut b).unwrap();
    let h = 1e-6;
    for j in 0..6 {
        let (mut plus, mut minus) = (X, X);
        plus[j] += h;
        minus[j] -= h;
        let (mut fp, mut fm) = ([0.0; 6], [0.0; 6]);
        link.dynamics(&plus, 0.4, &mut fp).unwrap();
        link.dynamics(&minus, 0.4, &mut fm).unwrap();
        for i in 0..6 {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let scale = 1.0 + a[i * 6 + j].abs();
            assert!(
                (fd - a[i * 6 + j]).abs() < 1e-5 * scale,
                "d f{i} / d x{j}: {fd} vs {}",
                a[i * 6 + j]
            );
        }
    }
    let mut g = [0.0; 6];
    link.input_vector(&X, &mut g).unwrap();
    assert_eq!(g, b);
    // f is affine in u: f(u + 1) - f(u) = g.
    let (mut f0, mut f1) = ([0.0; 6], [0.0; 6]);
    link.dynamics(&X, 0.4, &mut f0).unwrap();
    link.dynamics(&X, 1.4, &mut f1).unwrap();
    for i in 0..6 {
        assert!((f1[i] - f0[i] - g[i]).abs() < 1e-12 * (1.0 + f0[i].abs()));
    }
}

/// In `f32` every number rounds at `f32`'s epsilon: the accelerations of this
/// well-conditioned mass matrix (Schur complement 0.08 against entries ~0.3) are within
/// a few hundred eps32 of the largest.
#[test]
fn the_f32_equations_are_the_f64_ones_to_single_precision() {
    let (l64, l32) = (two_modes::<f64>(), two_modes::<f32>());
    let x32 = X.map(|v| v as f32);
    let (mut f64s, mut f32s) = ([0.0f64; 6], [0.0f32; 6]);
    l64.dynamics(&X, 0.4, &mut f64s).unwrap();
    l32.dynamics(&x32, 0.4, &mut f32s).unwrap();
    let scale = f64s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..6 {
        assert!((f32s[i] as f64 - f64s[i]).abs() <= 300.0 * f32::EPSILON as f64 * scale);
    }
}

#[test]
fn bad_states_are_refused_by_name() {
    let link = two_modes::<f64>();
    let mut out = [0.0; 6];
    assert_eq!(
        link.dynamics(&X[..4], 0.0, &mut out),
        Err(LinkError::StateLength {
            got: 4,
            expected: 6
        })
    );
    let mut nan = X;
    nan[4] = f64::NAN;
    assert_eq!(
        link.dynamics(&nan, 0.0, &mut out),
        Err(LinkError::NonFiniteState { index: 4 })
    );
    // A mass matrix whose Schur complement is negative cannot be solved.
    let mut singular = two_modes::<f64>();
    singular.schur_at_rest = -1.0;
    assert!(matches!(
        singular.dynamics(&[0.0; 6], 0.0, &mut out),
        Err(LinkError::SingularMassMatrix { .. })
    ));
}
