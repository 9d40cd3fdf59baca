//! The Quanser Rotary Flexible Link preset against the Euler–Bernoulli beam: its clamped
//! frequency in closed form, and its free-hub frequency from the exact hub–beam
//! frequency equation, which the assumed modes approach from above (Rayleigh–Ritz).

use flexlink::model::{BeamParameters, FlexibleLink};
use nalgebra::DMatrix;

/// First root of 1 + cos x cosh x = 0.
const BETA1_L: f64 = 1.875_104_068_711_961;

fn link(modes: usize, rho_i: f64) -> FlexibleLink {
    let beam = BeamParameters {
        modes,
        rho_i,
        ..BeamParameters::quanser_rfl()
    };
    FlexibleLink::new(beam.coefficients().unwrap()).unwrap()
}

#[test]
fn the_clamped_frequency_is_the_euler_bernoulli_one() {
    let b = BeamParameters::quanser_rfl();
    // EI = 200 GPa x 9.32e-13 m^4, rhoA = 0.065 kg / 0.419 m.
    assert!((b.ei - 0.1864).abs() < 1e-12 && (b.rho_a - 0.065 / 0.419).abs() < 1e-15);
    let exact = BETA1_L * BETA1_L * (b.ei / (b.rho_a * b.length_m.powi(4))).sqrt();
    let model = link(1, 0.0).clamped_frequencies_rad_s()[0];
    // The modal integrals by quadrature: 1e-9 relative is far above their rounding.
    assert!((model - exact).abs() < 1e-9 * exact, "{model} vs {exact}");
    let hz = exact / std::f64::consts::TAU;
    assert!((hz - 3.494).abs() < 5e-4, "{hz} Hz"); // DESIGN.md: 3.49 Hz clamped
}

/// The hub–beam frequency equation at `beta` (no rotary inertia): the beam
/// `Y = A cos + B sin + C cosh + D sinh (beta x)` pinned at the hub (`Y(0) = 0`), the hub's
/// inertia `J` balancing the root moment (`-J w^2 Y'(0) = EI Y''(0)`), a free tip
/// (second and third derivatives 0), `w^2 = EI beta^4 / rhoA`. The 2x2 determinant in
/// (B, D), expanded (its kappa^2 terms cancel exactly), over `1 + kappa`:
/// `2 kappa (1 + cos cosh) + (sin cosh - cos sinh) = 0`, `kappa = J beta^3 / (2 rhoA)` —
/// the clamped-free equation for an immovable hub, the pinned-free one without a hub.
fn hub_beam_determinant(b: &BeamParameters, beta: f64) -> f64 {
    let x = beta * b.length_m;
    let (c, s, ch, sh) = (x.cos(), x.sin(), x.cosh(), x.sinh());
    let kappa = b.hub_inertia * beta.powi(3) / (2.0 * b.rho_a);
    (2.0 * kappa * (1.0 + c * ch) + (s * ch - c * sh)) / (1.0 + kappa)
}

/// The first root of the determinant above 0 (bisection on a fine bracket).
fn first_hub_beam_beta(b: &BeamParameters) -> f64 {
    let (mut lo, step) = (1e-3 / b.length_m, 1e-3 / b.length_m);
    let f0 = hub_beam_determinant(b, lo);
    let mut hi = lo + step;
    while hub_beam_determinant(b, hi).signum() == f0.signum() {
        lo = hi;
        hi += step;
        assert!(hi * b.length_m < 10.0, "no root below beta L = 10");
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hub_beam_determinant(b, mid).signum() == f0.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The first flexible frequency of the undamped link at rest, free hub (rad/s).
fn first_free_frequency(link: &FlexibleLink) -> f64 {
    let link = link.undamped();
    let n = link.n_states();
    let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n]);
    link.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b).unwrap();
    DMatrix::from_row_slice(n, n, &a)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.im.abs())
        .filter(|w| *w > 1e-6)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_free_hub_frequency_approaches_the_exact_one_from_above() {
    let b = BeamParameters {
        rho_i: 0.0,
        ..BeamParameters::quanser_rfl()
    };
    // The equation's oracle first: an immovable hub gives the clamped root back.
    let clamped = BeamParameters {
        hub_inertia: 1e12,
        ..b
    };
    assert!((first_hub_beam_beta(&clamped) * b.length_m - BETA1_L).abs() < 1e-6);
    let no_hub = BeamParameters {
        hub_inertia: 0.0,
        ..b
    };
    // Pinned-free: tan x = tanh x, first root 3.926602 (its rigid-body mode aside).
    assert!((first_hub_beam_beta(&no_hub) * b.length_m - 3.926_602_312_047_6).abs() < 1e-6);
    let beta = first_hub_beam_beta(&b);
    let exact = beta * beta * (b.ei / b.rho_a).sqrt();
    let mut previous = f64::INFINITY;
    for modes in 1..=5 {
        let w = first_free_frequency(&link(modes, 0.0));
        // Rayleigh–Ritz: never below the exact frequency (to the eigen-solver's
        // rounding), and never rising as modes are added.
        assert!(
            w >= exact * (1.0 - 1e-9),
            "{modes} modes: {w} < exact {exact}"
        );
        assert!(
            w <= previous * (1.0 + 1e-9),
            "{modes} modes: {w} > {previous}"
        );
        previous = w;
    }
    // Clamped-free shapes on a free hub converge slowly; five modes are within 1 %.
    assert!(previous < 1.01 * exact, "{previous} vs exact {exact}");
    let hz = exact / std::f64::consts::TAU;
    assert!(
        hz > 3.494,
        "a free hub vibrates faster than a held one: {hz} Hz"
    );
    println!("Quanser RFL: first flexible mode {hz:.3} Hz free hub (exact), 3.494 Hz clamped");
}

#[test]
fn a_scenario_takes_the_preset_and_overrides_its_keys() {
    use flexlink::scenario::Scenario;
    let s = Scenario::from_toml_str(
        "name = \"rfl\"\nduration_s = 0.1\n[plant]\npreset = \"quanser-rfl\"\n\
         damping_ratio = 0.03\n[plant.beam]\nmodes = 2\n",
    )
    .unwrap();
    let c = s.plant.coefficients();
    assert_eq!(c.modes.len(), 2);
    assert!(c.modes.iter().all(|m| m.damping_ratio == 0.03));
    assert_eq!(c.viscous_friction, 0.015);
    // Unit-tip shapes: q_i is mode i's tip deflection.
    assert!(c.modes.iter().all(|m| (m.tip_shape - 1.0).abs() < 1e-12));
}

/// The flexible frequencies of the undamped link at rest, free hub, ascending (rad/s).
fn free_frequencies(link: &FlexibleLink) -> Vec<f64> {
    let link = link.undamped();
    let n = link.n_states();
    let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n]);
    link.jacobian(&vec![0.0; n], 0.0, &mut a, &mut b).unwrap();
    let mut w: Vec<f64> = DMatrix::from_row_slice(n, n, &a)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.im)
        .filter(|w| *w > 1e-6)
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

#[test]
fn with_the_full_rotary_inertia_the_frequencies_interlace_for_any_rho_i() {
    // Rayleigh–Ritz on nested bases (1..5 clamped-free shapes) with the consistent mass
    // matrix: adding a shape never raises the k-th frequency (Cauchy interlacing), so
    // each is an upper bound of the exact one. That needs every rho I term, the
    // off-diagonal rho I ∫ phi_i' phi_j' included; a rotary inertia 1e3 and 1e5 times
    // the steel strip's makes the terms matter.
    for scale in [1.0, 1e3, 1e5] {
        let rho_i = BeamParameters::quanser_rfl().rho_i * scale;
        let mut previous: Vec<f64> = Vec::new();
        for modes in 1..=5 {
            let link = link(modes, rho_i);
            if modes > 1 {
                assert!(link.coefficients().rotary_cross[1][0] != 0.0);
            }
            let w = free_frequencies(&link);
            assert_eq!(w.len(), modes);
            for (k, (now, before)) in w.iter().zip(&previous).enumerate() {
                assert!(
                    *now <= before * (1.0 + 1e-9),
                    "rho I x {scale}: mode {} rose from {before} to {now} with {modes} shapes",
                    k + 1
                );
            }
            previous = w;
        }
    }
}

/// The first flexible frequency (rad/s) of the hub + Rayleigh beam (rotary inertia
/// included) by `n` Hermite-cubic finite elements: an independent oracle, itself an
/// upper bound that converges as h^4. Kinetic energy 1/2 I_H th'^2 + 1/2 ∫ rhoA (r th' +
/// w')^2 + 1/2 ∫ rhoI (th' + w'_r')^2, potential 1/2 ∫ EI w''^2, w clamped in the rotating
/// frame at the hub.
fn fe_frequencies(b: &BeamParameters, n: usize) -> Vec<f64> {
    let h = b.length_m / n as f64;
    let dofs = 1 + 2 * n; // theta, then (w, w') at nodes 1..=n
    let mut m = DMatrix::<f64>::zeros(dofs, dofs);
    let mut k = DMatrix::<f64>::zeros(dofs, dofs);
    m[(0, 0)] = b.hub_inertia + b.rho_a * b.length_m.powi(3) / 3.0 + b.rho_i * b.length_m;
    let ke = [
        [12.0, 6.0 * h, -12.0, 6.0 * h],
        [6.0 * h, 4.0 * h * h, -6.0 * h, 2.0 * h * h],
        [-12.0, -6.0 * h, 12.0, -6.0 * h],
        [6.0 * h, 2.0 * h * h, -6.0 * h, 4.0 * h * h],
    ];
    let mt = [
        [156.0, 22.0 * h, 54.0, -13.0 * h],
        [22.0 * h, 4.0 * h * h, 13.0 * h, -3.0 * h * h],
        [54.0, 13.0 * h, 156.0, -22.0 * h],
        [-13.0 * h, -3.0 * h * h, -22.0 * h, 4.0 * h * h],
    ];
    let mr = [
        [36.0, 3.0 * h, -36.0, 3.0 * h],
        [3.0 * h, 4.0 * h * h, -3.0 * h, -h * h],
        [-36.0, -3.0 * h, 36.0, -3.0 * h],
        [3.0 * h, -h * h, -3.0 * h, 4.0 * h * h],
    ];
    // Hermite shapes on xi in [0, 1] and their r-derivatives.
    let shapes = |xi: f64| {
        [
            1.0 - 3.0 * xi * xi + 2.0 * xi.powi(3),
            h * (xi - 2.0 * xi * xi + xi.powi(3)),
            3.0 * xi * xi - 2.0 * xi.powi(3),
            h * (-xi * xi + xi.powi(3)),
        ]
    };
    let slopes = |xi: f64| {
        [
            (-6.0 * xi + 6.0 * xi * xi) / h,
            1.0 - 4.0 * xi + 3.0 * xi * xi,
            (6.0 * xi - 6.0 * xi * xi) / h,
            -2.0 * xi + 3.0 * xi * xi,
        ]
    };
    // 3-point Gauss–Legendre on [0, 1]: exact for the quartic r N(r).
    let g = (0.6f64).sqrt() / 2.0;
    let gauss = [
        (0.5 - g, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.5 + g, 5.0 / 18.0),
    ];
    for e in 0..n {
        // Global index of the element's local dof a (node e: a = 0, 1; node e + 1: 2, 3).
        let index = |a: usize| {
            let node = e + a / 2;
            (node > 0).then(|| 1 + 2 * (node - 1) + a % 2)
        };
        for a in 0..4 {
            let Some(i) = index(a) else { continue };
            for c in 0..4 {
                let Some(j) = index(c) else { continue };
                k[(i, j)] += b.ei / h.powi(3) * ke[a][c];
                m[(i, j)] += b.rho_a * h / 420.0 * mt[a][c] + b.rho_i / (30.0 * h) * mr[a][c];
            }
            let coupling: f64 = gauss
                .iter()
                .map(|&(xi, wt)| {
                    let r = (e as f64 + xi) * h;
                    wt * h * (b.rho_a * r * shapes(xi)[a] + b.rho_i * slopes(xi)[a])
                })
                .sum();
            m[(0, i)] += coupling;
            m[(i, 0)] += coupling;
        }
    }
    let l = m.cholesky().expect("positive definite mass").l();
    let l_inv = l.clone().try_inverse().unwrap();
    let a = &l_inv * k * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let mut w: Vec<f64> = a
        .symmetric_eigenvalues()
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w.remove(0); // the rigid-body mode
    w
}

#[test]
fn the_assumed_modes_bound_the_rayleigh_beam_from_above_for_any_rho_i() {
    // The oracle first: without rotary inertia it is the exact hub-beam frequency.
    let b0 = BeamParameters {
        rho_i: 0.0,
        ..BeamParameters::quanser_rfl()
    };
    let beta = first_hub_beam_beta(&b0);
    let exact = beta * beta * (b0.ei / b0.rho_a).sqrt();
    let fe = fe_frequencies(&b0, 100)[0];
    // 100 elements: an error of order (h / L)^4 = 1e-8 times a modest constant.
    assert!(
        fe >= exact && fe - exact < 1e-6 * exact,
        "FE {fe} vs exact {exact}"
    );
    for scale in [1.0, 1e3, 1e4, 1e5] {
        let b = BeamParameters {
            rho_i: BeamParameters::quanser_rfl().rho_i * scale,
            ..BeamParameters::quanser_rfl()
        };
        let (coarse, fine) = (fe_frequencies(&b, 50), fe_frequencies(&b, 100));
        for modes in 1..=5 {
            let w = free_frequencies(&link(modes, b.rho_i));
            // Every Ritz frequency bounds the same-numbered exact one from above. The
            // FE's own error at 100 elements is below its change from 50 (h^4: 1/15).
            for (i, w) in w.iter().enumerate() {
                let truth_floor = fine[i] - (coarse[i] - fine[i]).abs();
                assert!(
                    *w >= truth_floor * (1.0 - 1e-10),
                    "rho I x {scale}, {modes} modes: mode {} at {w} below the Rayleigh beam's {}",
                    i + 1,
                    fine[i]
                );
            }
        }
    }
}
