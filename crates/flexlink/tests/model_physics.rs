//! The plant against independent truths: energy conservation, analytic frequencies,
//! the paper's appendix, finite differences, and the order of the integrator.

use flexlink::model::{
    BeamParameters, FlexibleLink, LinkCoefficients, ModeNormalization, ModelError,
    clamped_free_root,
};
use flexlink::numerics::Rk4;
use nalgebra::DMatrix;
use proptest::prelude::*;

fn beam(modes: usize) -> BeamParameters {
    BeamParameters {
        modes,
        ..BeamParameters::default()
    }
}

fn beam_link(modes: usize) -> FlexibleLink {
    FlexibleLink::new(beam(modes).coefficients().unwrap()).unwrap()
}

/// Integrate `x_dot = f(x) + g(x) tau` with constant `tau`, returning every state.
fn integrate(link: &FlexibleLink, x0: &[f64], tau: f64, dt: f64, steps: usize) -> Vec<Vec<f64>> {
    let mut rk = Rk4::new(link.n_states());
    let mut x = x0.to_vec();
    let mut out = vec![x.clone()];
    for _ in 0..steps {
        rk.step(&mut x, dt, |s, d| link.dynamics(s, tau, d))
            .unwrap();
        out.push(x.clone());
    }
    out
}

/// A non-trivial initial state: spinning hub, deflected first mode.
fn spinning(link: &FlexibleLink) -> Vec<f64> {
    let mut x = vec![0.0; link.n_states()];
    let p = link.n_coords();
    x[1] = 0.05;
    x[p] = 2.0;
    if link.n_modes() > 1 {
        x[2] = -0.004;
        x[p + 2] = 0.1;
    }
    x
}

/// Largest relative change of `T + V` over `duration` s of free motion from `spinning`.
fn max_energy_drift(link: &FlexibleLink, dt: f64, duration: f64) -> f64 {
    let x0 = spinning(link);
    let e0 = link.energy(&x0);
    integrate(link, &x0, 0.0, dt, (duration / dt) as usize)
        .iter()
        .map(|x| (link.energy(x) - e0).abs() / e0)
        .fold(0.0, f64::max)
}

#[test]
fn energy_is_conserved_without_damping_or_input() {
    // RK4 loses energy at about (w dt)^6 / 72 per step on a mode of frequency w. The
    // paper model (w = 11.5 rad/s) at dt = 1e-3: ~3e-14 per step, far below 1e-8 over
    // 10 s. Three beam modes reach w3 = 159 rad/s, ~2e-7 per step at dt = 1e-3, so
    // they are checked at dt = 2.5e-4 (4096 times less).
    for (link, dt) in [
        (FlexibleLink::paper(0.045).unwrap().undamped(), 1e-3),
        (beam_link(3).undamped(), 2.5e-4),
    ] {
        let drift = max_energy_drift(&link, dt, 10.0);
        assert!(
            drift < 1e-8,
            "{} modes: relative drift {drift:e}",
            link.n_modes()
        );
    }
}

#[test]
fn energy_never_increases_with_damping() {
    for link in [FlexibleLink::paper(0.045).unwrap(), beam_link(3)] {
        let x0 = spinning(&link);
        let traj = integrate(&link, &x0, 0.0, 1e-3, 10_000);
        let e0 = link.energy(&x0);
        for w in traj.windows(2) {
            // Allow only rounding (1e-14 relative), not integration gain.
            assert!(link.energy(&w[1]) <= link.energy(&w[0]) + 1e-14 * e0);
        }
        // And it does dissipate: dE/dt = -power at the start.
        assert!(link.dissipated_power(&x0) > 0.0);
        assert!(link.energy(traj.last().unwrap()) < 0.5 * e0);
    }
}

#[test]
fn energy_balance_with_input_matches_work_done() {
    // dE/dt = tau theta_dot - dissipated power, checked by the trapezoidal rule over a
    // 2 s torque step (quadrature error ~ dt^2 * |d^2/dt^2| ~ 1e-7 J).
    let link = FlexibleLink::paper(0.045).unwrap();
    let (_, de, work) = energy_balance(&link, 0.3, 1e-3, 2000);
    assert!((de - work).abs() < 1e-6, "dE {de} vs work {work}");
}

/// A torque step `tau` from rest over `steps` of `dt`: the run, its energy change, and
/// the net work `∫ (tau theta_dot - dissipated power) dt` by the trapezoidal rule.
fn energy_balance(
    link: &FlexibleLink,
    tau: f64,
    dt: f64,
    steps: usize,
) -> (Vec<Vec<f64>>, f64, f64) {
    let traj = integrate(link, &[0.0; 4], tau, dt, steps);
    let rate = |x: &Vec<f64>| tau * x[2] - link.dissipated_power(x);
    let work: f64 = traj
        .windows(2)
        .map(|w| 0.5 * dt * (rate(&w[0]) + rate(&w[1])))
        .sum();
    let de = link.energy(traj.last().unwrap()) - link.energy(&traj[0]);
    (traj, de, work)
}

fn jacobian_dense(link: &FlexibleLink, x: &[f64], tau: f64) -> (DMatrix<f64>, Vec<f64>) {
    let n = link.n_states();
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    link.jacobian(x, tau, &mut a, &mut b).unwrap();
    (DMatrix::from_row_slice(n, n, &a), b)
}

#[test]
fn paper_preset_frequencies_at_rest() {
    // Undamped linearization at rest: a rigid-body double integrator (two zero
    // eigenvalues) and the pinned-hub frequency sqrt(k / (m - c^2/J)) = 11.47 rad/s.
    let link = FlexibleLink::paper(0.0).unwrap().undamped();
    let (a, _) = jacobian_dense(&link, &[0.0; 4], 0.0);
    let eig = a.complex_eigenvalues();
    let expected = (22.94f64 / (0.2783 - 0.1162f64.powi(2) / 0.13)).sqrt();
    assert!((expected - 11.47).abs() < 0.01);
    let mut imag: Vec<f64> = eig.iter().map(|c| c.im.abs()).collect();
    imag.sort_by(f64::total_cmp);
    assert!(eig.iter().all(|c| c.re.abs() < 1e-9));
    assert!(imag[0] < 1e-6 && imag[1] < 1e-6);
    assert!((imag[3] - expected).abs() < 1e-9 * expected, "{imag:?}");
}

#[test]
fn beam_modes_have_clamped_free_frequencies() {
    // sqrt(k_i / m_i) = (b_i L)^2 sqrt(EI / (rhoA L^4)) for the Euler–Bernoulli beam
    // (rotary inertia removed: it is not part of the classical result).
    let tabulated = [1.8751, 4.6941, 7.8548, 10.9955];
    for normalization in [
        ModeNormalization::Appendix,
        ModeNormalization::Classical,
        ModeNormalization::UnitTip,
    ] {
        let params = BeamParameters {
            modes: 4,
            rho_i: 0.0,
            length_m: 0.9,
            normalization,
            ..BeamParameters::default()
        };
        let coeffs = params.coefficients().unwrap();
        for (i, mode) in coeffs.modes.iter().enumerate() {
            let bl = clamped_free_root(i);
            assert!((bl - tabulated[i]).abs() < 1e-4);
            let analytic = bl * bl * (params.ei / (params.rho_a * params.length_m.powi(4))).sqrt();
            let rel = (mode.natural_frequency_rad_s() / analytic - 1.0).abs();
            assert!(rel < 1e-9, "mode {i} {normalization:?}: {rel:e}");
        }
    }
}

#[test]
fn table1_beam_reproduces_the_appendix() {
    // The appendix prints 4 significant digits: J = 0.1300, c = 0.1162, m = 0.2783,
    // k = 22.94. Each must round to the printed value: within half a unit of its last digit.
    let c = beam(1).coefficients().unwrap();
    let m = c.modes[0];
    for (name, got, printed, half_unit) in [
        ("J", c.rigid_inertia, 0.1300, 0.5e-4),
        ("c", m.coupling, 0.1162, 0.5e-4),
        ("m", m.modal_mass, 0.2783, 0.5e-4),
        ("k", m.stiffness, 22.94, 0.5e-2),
    ] {
        assert!(
            (got - printed).abs() <= half_unit,
            "{name} = {got}, printed {printed}"
        );
    }
    // And the tip value of the appendix shape, 2 * 1.3621.
    assert!((m.tip_shape - 2.7242).abs() < 1e-4);
}

fn check_jacobian(link: &FlexibleLink, x: &[f64], tau: f64) -> Result<(), TestCaseError> {
    let n = link.n_states();
    let (a, b) = jacobian_dense(link, x, tau);
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    for j in 0..n {
        // Central differences: truncation ~h^2 |f'''|, rounding ~eps |f| / h; h = 1e-5
        // keeps both near 1e-9, well inside the 1e-6 relative bound.
        let h = 1e-5 * (1.0 + x[j].abs());
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[j] += h;
        xm[j] -= h;
        link.dynamics(&xp, tau, &mut fp).unwrap();
        link.dynamics(&xm, tau, &mut fm).unwrap();
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let scale = a.column(j).amax().max(1.0);
            prop_assert!(
                (a[(i, j)] - fd).abs() < 1e-6 * scale,
                "d f{i} / d x{j}: analytic {} vs fd {fd}",
                a[(i, j)]
            );
        }
    }
    // g(x) = d f / d tau (f is affine in tau).
    link.dynamics(x, tau + 1.0, &mut fp).unwrap();
    link.dynamics(x, tau, &mut fm).unwrap();
    for i in 0..n {
        prop_assert!((b[i] - (fp[i] - fm[i])).abs() < 1e-9 * (1.0 + b[i].abs()));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_matches_finite_differences_one_mode(
        x in prop::collection::vec(-1.0f64..1.0, 4),
        tau in -3.0f64..3.0,
    ) {
        let link = FlexibleLink::paper(0.045).unwrap();
        let x = [x[0] * 3.0, x[1] * 0.1, x[2] * 5.0, x[3]];
        check_jacobian(&link, &x, tau)?;
    }

    #[test]
    fn jacobian_matches_finite_differences_three_modes(
        x in prop::collection::vec(-1.0f64..1.0, 8),
        tau in -3.0f64..3.0,
    ) {
        let link = beam_link(3);
        let scale = [3.0, 0.1, 0.02, 0.005, 5.0, 1.0, 0.5, 0.2];
        let x: Vec<f64> = x.iter().zip(scale).map(|(v, s)| v * s).collect();
        check_jacobian(&link, &x, tau)?;
    }
}

/// Error of RK4 at `dt` against a fine reference (`dt_ref`), over 2 s with tau = 0.4:
/// at the end state, and the largest over the samples of the coarse grid.
fn rk4_errors(link: &FlexibleLink, dt: f64, dt_ref: f64) -> (f64, f64) {
    let x0 = spinning(link);
    let ratio = (dt / dt_ref).round() as usize;
    let steps = (2.0 / dt).round() as usize;
    let coarse = integrate(link, &x0, 0.4, dt, steps);
    let fine = integrate(link, &x0, 0.4, dt_ref, steps * ratio);
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let end = dist(coarse.last().unwrap(), fine.last().unwrap());
    let sup = (0..=steps)
        .map(|k| dist(&coarse[k], &fine[k * ratio]))
        .fold(0.0, f64::max);
    (end, sup)
}

#[test]
fn rk4_converges_at_fourth_order() {
    // Halving dt must cut the error by about 2^4 = 16 (13..19 allows for the
    // next-order term). The end state of the paper model; for two modes the end-state
    // error of a single oscillatory sample can cancel by chance, so the largest error
    // over the run is used there.
    let paper = FlexibleLink::paper(0.045).unwrap();
    let (e1, _) = rk4_errors(&paper, 0.01, 0.01 / 32.0);
    let (e2, _) = rk4_errors(&paper, 0.005, 0.01 / 32.0);
    assert!(
        (13.0..19.0).contains(&(e1 / e2)),
        "paper end-state ratio {}",
        e1 / e2
    );
    let two = beam_link(2);
    let (_, s1) = rk4_errors(&two, 0.004, 0.004 / 32.0);
    let (_, s2) = rk4_errors(&two, 0.002, 0.004 / 32.0);
    assert!(
        (13.0..19.0).contains(&(s1 / s2)),
        "two-mode sup ratio {}",
        s1 / s2
    );
}

fn field_of(e: ModelError) -> String {
    match e {
        ModelError::InvalidParameter { name, .. } => name,
        other => panic!("expected an invalid parameter, got {other}"),
    }
}

#[test]
fn bad_physical_input_is_a_typed_error_naming_the_parameter() {
    let beam_err = |f: &dyn Fn(&mut BeamParameters)| {
        let mut p = BeamParameters::default();
        f(&mut p);
        field_of(p.coefficients().unwrap_err())
    };
    assert_eq!(beam_err(&|p| p.length_m = 0.0), "length_m");
    assert_eq!(beam_err(&|p| p.length_m = -1.0), "length_m");
    assert_eq!(beam_err(&|p| p.rho_a = -0.15), "rho_a");
    assert_eq!(beam_err(&|p| p.ei = 0.0), "ei");
    assert_eq!(beam_err(&|p| p.hub_inertia = f64::NAN), "hub_inertia");
    assert_eq!(beam_err(&|p| p.damping_ratio = -0.01), "damping_ratio");
    assert_eq!(
        beam_err(&|p| p.viscous_friction = f64::INFINITY),
        "viscous_friction"
    );
    assert_eq!(beam_err(&|p| p.modes = 0), "modes");
    assert_eq!(beam_err(&|p| p.modes = 6), "modes");

    let link_err = |f: &dyn Fn(&mut LinkCoefficients)| {
        let mut c = LinkCoefficients::paper(0.045);
        f(&mut c);
        field_of(FlexibleLink::new(c).unwrap_err())
    };
    assert_eq!(link_err(&|c| c.rigid_inertia = 0.0), "rigid_inertia");
    assert_eq!(link_err(&|c| c.modes[0].modal_mass = -1.0), "modal_mass");
    assert_eq!(link_err(&|c| c.modes[0].stiffness = 0.0), "stiffness");
    assert_eq!(link_err(&|c| c.modes[0].coupling = f64::NAN), "coupling");
    assert_eq!(
        link_err(&|c| c.modes[0].damping_ratio = -0.1),
        "damping_ratio"
    );
    // A mass matrix that is singular somewhere: J = c^2 / m exactly.
    assert_eq!(
        link_err(&|c| c.rigid_inertia = 0.1162f64.powi(2) / 0.2783),
        "rigid_inertia"
    );
    assert_eq!(link_err(&|c| c.modes.clear()), "modes");

    let link = FlexibleLink::paper(0.045).unwrap();
    let mut out = [0.0; 4];
    assert_eq!(
        link.dynamics(&[0.0, f64::NAN, 0.0, 0.0], 0.0, &mut out),
        Err(ModelError::NonFiniteState { index: 1 })
    );
    assert!(matches!(
        link.dynamics(&[0.0; 3], 0.0, &mut out),
        Err(ModelError::StateLength {
            got: 3,
            expected: 4
        })
    ));
}

#[test]
fn tip_deflection_follows_the_mode_shapes() {
    let link = beam_link(2);
    let c = link.coefficients();
    let x = [0.0, 0.01, -0.002, 0.0, 0.0, 0.0];
    let expected = c.modes[0].tip_shape * 0.01 + c.modes[1].tip_shape * -0.002;
    assert!((link.tip_deflection(&x) - expected).abs() < 1e-15);
    // Classical shapes alternate in sign at the tip with magnitude 2 (scaled).
    assert!(c.modes[0].tip_shape > 0.0 && c.modes[1].tip_shape < 0.0);
}

fn with_payload(modes: usize, mass: f64, inertia: f64) -> FlexibleLink {
    FlexibleLink::new(
        BeamParameters {
            modes,
            tip_mass_kg: mass,
            tip_inertia_kg_m2: inertia,
            ..BeamParameters::default()
        }
        .coefficients()
        .unwrap(),
    )
    .unwrap()
}

#[test]
fn tip_mass_frequencies_converge_to_the_exact_root_from_above() {
    // Clamped beam with a tip mass M_t: exact first root of
    // 1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0, mu = M_t / (rhoA L).
    // The assumed clamped-free modes are a Rayleigh–Ritz basis: the estimates are upper
    // bounds that decrease with N (measured: 6.8e-3 at N = 1, 7.4e-5 at N = 5).
    let mu = 0.5;
    let f = |l: f64| 1.0 + l.cos() * l.cosh() + mu * l * (l.cos() * l.sinh() - l.sin() * l.cosh());
    let (mut lo, mut hi) = (0.5f64, 3.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == f(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let exact = lo * lo * (1.0f64 / 0.15).sqrt();
    let mut previous = f64::INFINITY;
    for modes in 1..=5 {
        let link = FlexibleLink::new(
            BeamParameters {
                modes,
                rho_i: 0.0,
                tip_mass_kg: mu * 0.15,
                ..BeamParameters::default()
            }
            .coefficients()
            .unwrap(),
        )
        .unwrap();
        let w1 = link.clamped_frequencies_rad_s()[0];
        assert!(
            w1 >= exact * (1.0 - 1e-12),
            "N = {modes}: {w1} below the exact {exact}"
        );
        assert!(w1 < previous, "N = {modes}: not decreasing");
        previous = w1;
    }
    assert!(
        previous / exact - 1.0 < 2e-4,
        "N = 5: {previous} vs {exact}"
    );
}

#[test]
fn payload_keeps_energy_conserved_and_jacobians_exact() {
    for link in [with_payload(1, 0.1, 0.002), with_payload(3, 0.05, 0.001)] {
        let drift = max_energy_drift(&link.undamped(), 2.5e-4, 5.0);
        assert!(
            drift < 1e-8,
            "{} modes with payload: drift {drift:e}",
            link.n_modes()
        );
        let mut x = spinning(&link);
        x[1] = 0.03;
        check_jacobian(&link, &x, 0.7).unwrap();
    }
}

#[test]
fn payload_lowers_the_frequency_and_adds_inertia() {
    let bare = beam_link(1);
    let loaded = with_payload(1, 0.1, 0.0);
    assert!(loaded.clamped_frequencies_rad_s()[0] < bare.clamped_frequencies_rad_s()[0]);
    // At rest the hub sees J + M_t L^2 for a rigid rotation: compare the energies of a
    // pure spin.
    let spin = [0.0, 0.0, 1.0, 0.0];
    let added = loaded.energy(&spin) - bare.energy(&spin);
    assert!((added - 0.5 * 0.1 * 1.0).abs() < 1e-12, "{added}");
    // A negative payload is rejected by name.
    let beam_err = BeamParameters {
        tip_mass_kg: -0.1,
        ..BeamParameters::default()
    }
    .coefficients()
    .unwrap_err();
    assert_eq!(field_of(beam_err), "tip_mass_kg");
    let mut c = LinkCoefficients::paper(0.045);
    c.payload.inertia_kg_m2 = f64::NAN;
    assert_eq!(
        field_of(FlexibleLink::new(c).unwrap_err()),
        "tip_inertia_kg_m2"
    );
}

#[test]
fn an_absurd_payload_or_damping_is_blamed_on_its_own_key() {
    use flexlink::model::{FlexibleLink, LinkCoefficients, ModelError};
    let name_of = |c: LinkCoefficients| match FlexibleLink::new(c) {
        Err(ModelError::InvalidParameter { name, .. }) => name,
        other => panic!("expected an invalid parameter, got {other:?}"),
    };
    // A 1e300 kg payload makes the mass matrix singular to rounding: its key is named,
    // not rigid_inertia or modal_mass (as it once was).
    let mut c = LinkCoefficients::paper(0.045);
    c.payload.mass_kg = 1e300;
    assert_eq!(name_of(c), "tip_mass_kg");
    let mut c = LinkCoefficients::paper(0.045);
    c.payload.inertia_kg_m2 = 1e300;
    assert_eq!(name_of(c), "tip_inertia_kg_m2");
    // A damping ratio whose damping 2 xi sqrt(k m) overflows.
    assert_eq!(name_of(LinkCoefficients::paper(1e308)), "damping_ratio");
    // A heavy but sane payload is still a valid link.
    let mut c = LinkCoefficients::paper(0.045);
    c.payload.mass_kg = 0.5;
    assert!(FlexibleLink::new(c).is_ok());
}

/// The paper's link with Coulomb friction at the hub.
fn with_coulomb(tau_c: f64) -> FlexibleLink {
    let mut c = flexlink::model::LinkCoefficients::paper(0.045);
    c.coulomb_friction_nm = tau_c;
    FlexibleLink::new(c).unwrap()
}

#[test]
fn coulomb_friction_dissipates_what_the_energy_balance_says() {
    // dE/dt = tau theta_dot - (viscous + Coulomb + modal) power, by the trapezoidal rule
    // over 2 s (quadrature error ~ dt^2 |d^2/dt^2|, ~1e-7 J; the tanh's curvature near
    // theta_dot = 0 is crossed once, with |d2P/dt2| bounded by tau_c (a/eps)^2 ~ 1e-1).
    let link = with_coulomb(0.05);
    let (tau, dt) = (0.3, 1e-3);
    let (traj, de, work) = energy_balance(&link, tau, dt, 2000);
    assert!((de - work).abs() < 1e-5, "dE {de} vs work {work}");
    // It is a dissipation: never negative, and the hub turns less than without it.
    assert!(traj.iter().all(|x| link.dissipated_power(x) >= 0.0));
    let free = integrate(
        &FlexibleLink::paper(0.045).unwrap(),
        &[0.0; 4],
        tau,
        dt,
        2000,
    );
    assert!(traj.last().unwrap()[0] < free.last().unwrap()[0]);
}

#[test]
fn coulomb_friction_holds_the_hub_against_a_smaller_torque() {
    // A torque below tau_c cannot keep the hub turning: from rest it creeps at the rate
    // where the smoothed law balances it (tanh(w / eps) = tau / tau_c), far below the
    // speed the same torque reaches without friction.
    let (tau_c, tau, dt) = (0.2, 0.1, 1e-3);
    let traj = integrate(&with_coulomb(tau_c), &[0.0; 4], tau, dt, 3000);
    let creep = flexlink::model::COULOMB_SMOOTHING_RAD_S * (tau / tau_c).atanh();
    let rate = traj.last().unwrap()[2];
    // The viscous term takes part of the torque as well: the creep is at most that rate.
    assert!(rate > 0.0 && rate <= creep * 1.001, "{rate} vs {creep}");
    let unheld = integrate(
        &FlexibleLink::paper(0.045).unwrap(),
        &[0.0; 4],
        tau,
        dt,
        3000,
    );
    assert!(unheld.last().unwrap()[2] > 10.0 * rate);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_with_coulomb_friction_matches_finite_differences(
        x in prop::collection::vec(-1.0f64..1.0, 4),
        tau in -3.0f64..3.0,
    ) {
        // Hub rates across the smoothing band (|theta_dot| up to 5 eps) and beyond.
        let link = with_coulomb(0.05);
        let x = [x[0] * 3.0, x[1] * 0.1, x[2] * 0.05, x[3]];
        check_jacobian(&link, &x, tau)?;
    }
}
