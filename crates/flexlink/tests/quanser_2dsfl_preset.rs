//! The preset of Quanser's 2 DOF Serial Flexible Link's inner stage against closed
//! forms: its strip's stiffness is Quanser's lumped spring, one assumed mode is the
//! cantilever's `(beta1 L)^4 / 12` times stiffer statically, and with the outer stage at
//! the tip the clamped frequencies bound the exact tip-loaded cantilever's from above,
//! closing on it as modes are added (Rayleigh–Ritz).

use flexlink::model::{BeamParameters, FlexibleLink};

/// First root of 1 + cos x cosh x = 0.
const BETA1_L: f64 = 1.875_104_068_711_961;

fn link(modes: usize) -> FlexibleLink {
    let beam = BeamParameters {
        modes,
        // The exact equation below has no rotary inertia of the strip's sections.
        rho_i: 0.0,
        ..BeamParameters::quanser_2dsfl_stage1()
    };
    FlexibleLink::new(beam.coefficients().unwrap()).unwrap()
}

#[test]
fn the_strip_is_quanser_s_lumped_spring() {
    let b = BeamParameters::quanser_2dsfl_stage1();
    // config_2dslf.m: Ks1 = Me X1 T1^3 / (4 L1), "= 40.0".
    let (x1, t1): (f64, f64) = (3.0 * 0.0254, 0.050 * 0.0254);
    let ks1 = 2.068427e11 * x1 * t1.powi(3) / (4.0 * b.length_m);
    let lumped = 3.0 * b.ei / b.length_m;
    assert!((lumped - ks1).abs() < 1e-12 * ks1, "{lumped} vs {ks1}");
    assert!((ks1 - 40.0).abs() < 0.05, "{ks1} N m/rad");
    // One unit-tip mode: k1 = EI (beta1 L)^4 / (4 L^3), so k1 L^2 / (3 EI / L) is
    // (beta1 L)^4 / 12 = 1.0302 (the quadrature's 1e-9 is far above its rounding).
    let k1 = link(1).coefficients().modes[0].stiffness;
    let ratio = k1 * b.length_m.powi(2) / lumped;
    let want = BETA1_L.powi(4) / 12.0;
    assert!((ratio - want).abs() < 1e-9 * want, "{ratio} vs {want}");
    // The outer stage: 1.578 kg, 0.17043 kg m^2 about the joint (CAD), so about the tip
    // once M L^2 is off; the hub is the rotor through 100:1 plus the fixture.
    assert!((b.tip_inertia_kg_m2 + 1.578 * 0.202f64.powi(2) - 0.17043).abs() < 1e-15);
    assert!((b.hub_inertia - (1e4 * 6.28e-6 + 0.00073616)).abs() < 1e-15);
}

/// The clamped cantilever with a tip mass `M` and a tip rotary inertia `J` at
/// `beta`: `Y = a (cos - cosh) + b (sin - sinh)` of `beta x` is clamped at the hub; at
/// the tip the moment turns the inertia (`EI Y'' = J w^2 Y'`) and the shear moves the
/// mass (`EI Y''' = -M w^2 Y`), `w^2 = EI beta^4 / rhoA`. The 2x2 determinant in (a, b).
fn tip_loaded_determinant(b: &BeamParameters, beta: f64) -> f64 {
    let x = beta * b.length_m;
    let (c, s, ch, sh) = (x.cos(), x.sin(), x.cosh(), x.sinh());
    let (m, j) = (
        b.tip_mass_kg * beta / b.rho_a,
        b.tip_inertia_kg_m2 * beta.powi(3) / b.rho_a,
    );
    // Each shape's value, slope, moment and shear over beta^0..beta^3.
    let u = [
        (c - ch, -s - sh, -c - ch, s - sh),
        (s - sh, c - ch, -s - sh, -c - ch),
    ];
    let moment = |(_, d1, d2, _): (f64, f64, f64, f64)| d2 - j * d1;
    let shear = |(d0, _, _, d3): (f64, f64, f64, f64)| d3 + m * d0;
    moment(u[0]) * shear(u[1]) - moment(u[1]) * shear(u[0])
}

/// The first root of the determinant above 0 (bisection on a fine bracket).
fn exact_first_frequency(b: &BeamParameters) -> f64 {
    let step = 1e-4 / b.length_m;
    let (mut lo, mut hi) = (step, 2.0 * step);
    let f0 = tip_loaded_determinant(b, lo);
    while tip_loaded_determinant(b, hi).signum() == f0.signum() {
        lo = hi;
        hi += step;
        assert!(
            hi * b.length_m < 2.0 * BETA1_L,
            "no root below twice the bare cantilever's"
        );
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if tip_loaded_determinant(b, mid).signum() == f0.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let beta = 0.5 * (lo + hi);
    beta * beta * (b.ei / b.rho_a).sqrt()
}

#[test]
fn the_clamped_frequencies_bound_the_tip_loaded_cantilever_from_above() {
    let b = BeamParameters {
        rho_i: 0.0,
        ..BeamParameters::quanser_2dsfl_stage1()
    };
    let exact = exact_first_frequency(&b);
    let models: Vec<f64> = (1..=4)
        .map(|n| link(n).clamped_frequencies_rad_s()[0])
        .collect();
    for (n, w) in models.iter().enumerate() {
        // An upper bound up to the quadrature's rounding.
        assert!(*w >= exact * (1.0 - 1e-9), "{} modes: {w} < {exact}", n + 1);
    }
    for pair in models.windows(2) {
        assert!(pair[1] <= pair[0] * (1.0 + 1e-12), "{models:?} must fall");
    }
    // Without the load the equation is the bare cantilever's.
    let bare = BeamParameters {
        tip_mass_kg: 0.0,
        tip_inertia_kg_m2: 0.0,
        ..b
    };
    let want = BETA1_L.powi(2) * (b.ei / (b.rho_a * b.length_m.powi(4))).sqrt();
    let got = exact_first_frequency(&bare);
    assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    println!(
        "exact {:.4} Hz, assumed modes 1..4: {:?} Hz",
        exact / std::f64::consts::TAU,
        models
            .iter()
            .map(|w| w / std::f64::consts::TAU)
            .collect::<Vec<_>>()
    );
}
