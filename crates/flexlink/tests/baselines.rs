//! The baseline controllers against independent truths: the Riccati equation, the
//! AMPC's own infinite-horizon limit, the closed form of ZV/ZVD shapers, and the
//! residual vibration that shaping is for.

use nalgebra::{Complex, DMatrix, DVector};

use flexlink::control::linear::{SampledLink, close_loop, sampled_modes};
use flexlink::control::{Ampc, AmpcConfig, LqrConfig, LqrDesign, ShaperKind};
use flexlink::model::{FlexibleLink, PAPER_DAMPING_RATIO};
use flexlink::numerics::spectral_radius;
use flexlink::numerics::{lqr_gain, relative_residual, solve_dare};
use flexlink::scenario::{ControllerKind, Scenario};
use flexlink::sim::Trajectory;

fn paper() -> FlexibleLink {
    FlexibleLink::paper(PAPER_DAMPING_RATIO).unwrap()
}

fn three_modes() -> FlexibleLink {
    Scenario::from_toml_str("[plant]\npreset = \"beam\"\nbeam = { modes = 3 }\n")
        .unwrap()
        .model
}

#[test]
fn lqr_gain_satisfies_the_riccati_equation() {
    for model in [paper(), three_modes()] {
        let n = model.n_states();
        for integral in [None, Some(10.0)] {
            let mut q = vec![0.0; n];
            q[0] = 10.0;
            q[1] = 5000.0;
            let cfg = LqrConfig {
                q_weights: q,
                r_weight: 10.0,
                integral_weight: integral,
                theta_ref: 1.0,
                sample_time_s: 0.001,
            };
            let LqrDesign { a, b, q: qm } = cfg.design(&model).unwrap();
            let p = solve_dare(&a, &b, &qm, cfg.r_weight).unwrap();
            let residual = relative_residual(&a, &b, &qm, cfg.r_weight, &p);
            assert!(
                residual < 1e-10,
                "{} modes: residual {residual:e}",
                model.n_modes()
            );
            // The stabilizing solution: the closed loop is stable.
            let k = lqr_gain(&a, &b, cfg.r_weight, &p);
            let radius = spectral_radius(&close_loop(&a, &b, &k));
            assert!(radius < 1.0, "spectral radius {radius}");
        }
    }
}

#[test]
fn lqr_is_the_unconstrained_ampc_over_an_infinite_horizon() {
    // The AMPC's cost, sum |y - r|_Q^2 + R du^2 over Nc = Np samples, is a finite-horizon
    // LQ problem on its incremental model; as Np grows its first move tends to the LQR
    // gain of the same model and weights. A coarse sample (50 ms) lets Np = Nc = 200
    // cover 10 s, far beyond the slowest closed-loop time constant.
    let model = paper();
    let t = 0.05;
    let cfg = AmpcConfig {
        np: 200,
        nc: 200,
        sample_time_s: t,
        ..AmpcConfig::default()
    };
    let ampc = Ampc::new(model.clone(), cfg.clone()).unwrap();
    let law = ampc.linear_feedback(&[0.3, 0.0, 0.0, 0.0]).unwrap();
    let na = law.a.nrows();
    let mut q = DMatrix::zeros(na, na);
    q[(na - 2, na - 2)] = cfg.q_weights[0];
    q[(na - 1, na - 1)] = cfg.q_weights[1];
    // The incremental state [x(k) - x(k-1); y(k)] has one dimension more than the
    // plant's (x, u) has: one unit-circle mode no move reaches, so no stabilizing LQR
    // exists on the whole of it. States that real increments produce stay in the
    // reachable subspace, and there the limit is the LQR of the restricted system.
    let v = reachable_basis(&law.a, &law.b);
    assert_eq!(v.ncols(), na - 1, "one unreachable mode");
    let (a, b, qr) = (
        v.transpose() * &law.a * &v,
        v.transpose() * &law.b,
        v.transpose() * &q * &v,
    );
    let p = solve_dare(&a, &b, &qr, cfg.r_weights[0]).unwrap();
    assert!(relative_residual(&a, &b, &qr, cfg.r_weights[0], &p) < 1e-10);
    let k = lqr_gain(&a, &b, cfg.r_weights[0], &p);
    let on_reachable = v.transpose() * &law.gain;
    let rel = (&on_reachable - &k).norm() / k.norm();
    assert!(rel < 1e-6, "AMPC gain {on_reachable} vs LQR {k}: {rel:e}");
    // And the check can fail: a short horizon is far from the limit.
    let short = Ampc::new(
        model,
        AmpcConfig {
            np: 5,
            nc: 5,
            ..cfg
        },
    )
    .unwrap()
    .linear_feedback(&[0.3, 0.0, 0.0, 0.0])
    .unwrap();
    assert!((v.transpose() * &short.gain - &k).norm() / k.norm() > 1e-3);
}

/// An orthonormal basis of the subspace `b, a b, a^2 b, ...` reaches (Arnoldi with
/// twice-repeated Gram-Schmidt; a direction shorter than 1e-9 of the step's norm ends it).
fn reachable_basis(a: &DMatrix<f64>, b: &DVector<f64>) -> DMatrix<f64> {
    let mut basis: Vec<DVector<f64>> = vec![b.normalize()];
    while basis.len() < a.nrows() {
        let mut w = a * basis.last().unwrap();
        let scale = w.norm();
        for _ in 0..2 {
            for u in &basis {
                w -= u * u.dot(&w);
            }
        }
        if w.norm() < 1e-9 * scale {
            break;
        }
        basis.push(w.normalize());
    }
    DMatrix::from_columns(&basis)
}

/// The scenario of a PD-type controller on the paper's plant.
fn pd_scenario(kind: &str, extra: &str) -> Scenario {
    Scenario::from_toml_str(&format!(
        "duration_s = 6.0\n[plant]\npreset = \"paper\"\ndamping_ratio = 0.045\n\
         [controller]\nkind = \"{kind}\"\n{extra}"
    ))
    .unwrap()
}

/// `det(z I - m)`'s smallest singular value relative to the largest: 0 at an eigenvalue.
fn distance_to_eigenvalue(m: &DMatrix<f64>, z: Complex<f64>) -> f64 {
    let n = m.nrows();
    let shifted = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        let d = if i == j { z } else { Complex::new(0.0, 0.0) };
        d - Complex::new(m[(i, j)], 0.0)
    });
    let s = shifted.singular_values();
    s.min() / s.max()
}

#[test]
fn shapers_are_the_closed_forms_for_the_closed_loops_flexible_mode() {
    for (name, kind) in [("zv", ShaperKind::Zv), ("zvd", ShaperKind::Zvd)] {
        let s = pd_scenario("shaped-pd", &format!("shaper = \"{name}\"\n"));
        let shaper = s.controller_choice.shaper.unwrap();
        assert_eq!(shaper.kind, kind);
        let (w, z) = (shaper.frequency_rad_s, shaper.damping_ratio);
        // The mode is a pole of the sampled PD loop: z = exp(s T).
        let ControllerKind::ShapedPd(cfg) = &s.controller_choice.kind else {
            panic!("kind")
        };
        let link = SampledLink::at_rest(&s.model, s.settings.step_s).unwrap();
        let closed = close_loop(&link.a, &link.b, &cfg.state_gain(&s.model).unwrap());
        let pole = Complex::new(-z * w, w * (1.0 - z * z).sqrt()) * s.settings.step_s;
        assert!(distance_to_eigenvalue(&closed, pole.exp()) < 1e-10);
        // Singer & Seering's closed forms.
        let k = (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        let half = std::f64::consts::PI / (w * (1.0 - z * z).sqrt());
        let (amplitudes, times): (Vec<f64>, Vec<f64>) = match kind {
            ShaperKind::Zv => (vec![1.0 / (1.0 + k), k / (1.0 + k)], vec![0.0, half]),
            ShaperKind::Zvd => {
                let d = (1.0 + k) * (1.0 + k);
                (
                    vec![1.0 / d, 2.0 * k / d, k * k / d],
                    vec![0.0, half, 2.0 * half],
                )
            }
        };
        for (a, b) in shaper.amplitudes().iter().zip(&amplitudes) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        for (a, b) in shaper.times_s().iter().zip(&times) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        assert_eq!(shaper.amplitudes().len(), amplitudes.len());
    }
}

#[test]
fn the_ampcs_optional_shaper_is_tuned_to_its_own_closed_loop() {
    let s = Scenario::from_toml_str("[controller]\nkind = \"ampc\"\nshaper = \"zv\"\n").unwrap();
    let shaper = s.controller_choice.shaper.unwrap();
    let (w, z) = (shaper.frequency_rad_s, shaper.damping_ratio);
    // A pole of the unconstrained AMPC's loop at rest, Aa - Ba K.
    let law = Ampc::new(s.model.clone(), s.ampc.clone())
        .unwrap()
        .linear_feedback(&[0.0; 4])
        .unwrap();
    let closed = close_loop(&law.a, &law.b, &law.gain);
    let pole = Complex::new(-z * w, w * (1.0 - z * z).sqrt()) * s.settings.step_s;
    assert!(distance_to_eigenvalue(&closed, pole.exp()) < 1e-10);
    // And it runs: the shaped AMPC reaches the setpoint.
    let run = s.run(&mut |_| {}).unwrap();
    let last = *run.theta().last().unwrap();
    assert!((last - s.reference.theta_rad).abs() < 0.01, "{last}");
}

/// The amplitude of the closed loop's flexible mode in the tip deflection from `t0` on:
/// a least-squares fit of the tip signal on the loop's own modes (each real pole
/// `e^{s t}`, each oscillatory pair `e^{-zeta w t} cos / sin(w_d t)`), the flexible
/// pair being the fastest oscillatory one.
fn flexible_amplitude(run: &Trajectory, closed: &DMatrix<f64>, step_s: f64, t0: f64) -> f64 {
    let modes = sampled_modes(closed, step_s).unwrap();
    let flexible = modes
        .iter()
        .filter(|m| m.damped_frequency_rad_s > 0.0)
        .max_by(|a, b| {
            a.damped_frequency_rad_s
                .total_cmp(&b.damped_frequency_rad_s)
        })
        .copied()
        .unwrap();
    let samples: Vec<(f64, f64)> = run
        .t
        .iter()
        .zip(&run.tip_deflection)
        .filter(|(t, _)| **t >= t0 && **t <= t0 + 3.0)
        .map(|(t, w)| (t - t0, *w))
        .collect();
    let mut columns: Vec<Box<dyn Fn(f64) -> f64>> = Vec::new();
    for m in &modes {
        let sigma = -m.damping_ratio * m.natural_frequency_rad_s;
        let wd = m.damped_frequency_rad_s;
        if wd > 0.0 {
            columns.push(Box::new(move |t: f64| (sigma * t).exp() * (wd * t).cos()));
            columns.push(Box::new(move |t: f64| (sigma * t).exp() * (wd * t).sin()));
        } else {
            columns.push(Box::new(move |t: f64| (sigma * t).exp()));
        }
    }
    let basis = DMatrix::from_fn(samples.len(), columns.len(), |i, j| {
        columns[j](samples[i].0)
    });
    let y = DVector::from_iterator(samples.len(), samples.iter().map(|s| s.1));
    let coef = basis.clone().svd(true, true).solve(&y, 1e-12).unwrap();
    let at = modes
        .iter()
        .take_while(|m| **m != flexible)
        .map(|m| if m.damped_frequency_rad_s > 0.0 { 2 } else { 1 })
        .sum::<usize>();
    coef[at].hypot(coef[at + 1])
}

#[test]
fn shaping_leaves_a_tenth_of_the_unshaped_residual_vibration() {
    let shaped = pd_scenario("shaped-pd", "shaper = \"zvd\"\n");
    let ControllerKind::ShapedPd(cfg) = shaped.controller_choice.kind.clone() else {
        panic!("kind")
    };
    // The same PD without the shaper.
    let unshaped = pd_scenario(
        "pd",
        &format!("kp = {:?}\nkd = {:?}\nk_strain = 0.0\n", cfg.kp, cfg.kd),
    );
    let link = SampledLink::at_rest(&shaped.model, shaped.settings.step_s).unwrap();
    let closed = close_loop(&link.a, &link.b, &cfg.state_gain(&shaped.model).unwrap());
    let t_end = *shaped
        .controller_choice
        .shaper
        .unwrap()
        .times_s()
        .last()
        .unwrap();
    let amplitude = |s: &Scenario| {
        let run = s.run(&mut |_| {}).unwrap();
        flexible_amplitude(&run, &closed, s.settings.step_s, t_end + 0.01)
    };
    let (a_shaped, a_unshaped) = (amplitude(&shaped), amplitude(&unshaped));
    assert!(
        a_unshaped > 1e-4,
        "the unshaped PD vibrates: {a_unshaped:e} m"
    );
    assert!(
        a_shaped * 10.0 <= a_unshaped,
        "shaped {a_shaped:e} m vs unshaped {a_unshaped:e} m"
    );
}

#[test]
fn an_actuator_limit_does_not_change_the_baselines_tuning() {
    // The rules measure the unconstrained AMPC: a condition limiting the torque must
    // compare the same PD, not one retuned to a slower AMPC.
    let gains = |extra: &str| {
        let s = Scenario::from_toml_str(&format!("{extra}[controller]\nkind = \"pd\"\n")).unwrap();
        match s.controller_choice.kind {
            ControllerKind::Pd(c) => (c.kp, c.kd, c.k_strain),
            _ => panic!("kind"),
        }
    };
    assert_eq!(gains(""), gains("[actuator]\ntorque_limit_nm = 1.0\n"));
}

#[test]
fn the_actuator_limit_holds_for_every_kind() {
    for kind in ["ampc", "lqr", "pd", "shaped-pd"] {
        let s = Scenario::from_toml_str(&format!(
            "duration_s = 3.0\n[actuator]\ntorque_limit_nm = 0.5\n[controller]\nkind = \"{kind}\"\n\
             [ism]\nkind = \"super-twisting\"\n"
        ))
        .unwrap();
        let run = s.run(&mut |_| {}).unwrap();
        let peak = run.u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
        assert!(peak <= 0.5, "{kind}: {peak}");
        assert!(peak > 0.49, "{kind}: the limit binds ({peak})");
    }
}
