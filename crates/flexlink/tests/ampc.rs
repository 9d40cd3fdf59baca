//! The AMPC against independent truths: the dense textbook construction of `Phi` and
//! `F`, and the paper's Table 3.

use flexlink::control::incremental_model;
use flexlink::control::{Ampc, AmpcConfig, HorizonMethod};
use flexlink::control::{FastHorizon, dense_hessian_gradient};
use flexlink::metrics::Metrics;
use flexlink::model::FlexibleLink;
use flexlink::numerics::Discretization;
use flexlink::scenario::{PAPER_SCENARIOS, Scenario};
use flexlink::studies::paper::TABLE3;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use proptest::prelude::*;

const NX: usize = 3;
const NA: usize = NX + 2;

/// The spectral radius of a square matrix (the library's, from a Schur decomposition).
fn spectral_radius<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    flexlink::numerics::spectral_radius(&DMatrix::from_column_slice(N, N, a.as_slice()))
}

/// An incremental augmented model `[[A, 0], [C A, I]]` of a random `A` scaled to the
/// given spectral radius (1.0: marginally stable plant; the augmentation adds
/// integrators either way), or, with `plain`, a random stable `Aa` itself.
fn system(entries: &[f64], radius: f64, plain: bool) -> (SMatrix<f64, NA, NA>, SVector<f64, NA>) {
    if plain {
        let a = SMatrix::<f64, NA, NA>::from_iterator(entries.iter().copied().take(NA * NA));
        let rho = spectral_radius(&a);
        let b = SVector::<f64, NA>::from_iterator(entries.iter().rev().copied().take(NA));
        return (a * (radius / rho.max(1e-9)), b);
    }
    let a = SMatrix::<f64, NX, NX>::from_iterator(entries.iter().copied().take(NX * NX));
    let a = a * (radius / spectral_radius(&a).max(1e-9));
    let b = SVector::<f64, NX>::from_iterator(entries.iter().rev().copied().take(NX));
    augment::<NX, NA>(&a, &b)
}

/// The AMPC's incremental model `[[A, 0], [C A, I]]`, `[B; C B]` of `(A, B)` with
/// outputs the first two states (`C = [I 0]`).
fn augment<const NX: usize, const NA: usize>(
    a: &SMatrix<f64, NX, NX>,
    b: &SVector<f64, NX>,
) -> (SMatrix<f64, NA, NA>, SVector<f64, NA>) {
    let c = SMatrix::<f64, 2, NX>::from_fn(|o, j| (o == j) as u8 as f64);
    incremental_model::<NX, NA, f64>(a, b, &c)
}

/// The output weight `W = diag(0, .., 0, q_0, q_1)` of the augmented model.
fn output_weight<const NX: usize, const NA: usize>(q: &[f64]) -> SMatrix<f64, NA, NA> {
    let mut w = SMatrix::<f64, NA, NA>::zeros();
    w[(NX, NX)] = q[0];
    w[(NX + 1, NX + 1)] = q[1];
    w
}

/// The dense oracle's Hessian (row-major) and gradient for outputs `y = xa[NX..]`.
fn dense<const NX: usize, const NA: usize>(
    a: &SMatrix<f64, NA, NA>,
    b: &SVector<f64, NA>,
    q: &[f64],
    rs: &[f64],
    xa: &SVector<f64, NA>,
    np: usize,
    nc: usize,
) -> (Vec<f64>, Vec<f64>) {
    let c = DMatrix::from_fn(2, NA, |o, j| if j == NX + o { 1.0 } else { 0.0 });
    let (h, g) = dense_hessian_gradient(
        &DMatrix::from_column_slice(NA, NA, a.as_slice()),
        &DVector::from_column_slice(b.as_slice()),
        &c,
        q,
        rs,
        &DVector::from_column_slice(xa.as_slice()),
        np,
        nc,
    );
    (h.transpose().as_slice().to_vec(), g.as_slice().to_vec())
}

fn rel_err(fast: &[f64], dense: &[f64]) -> f64 {
    // Relative to the largest entry (absolute when all vanish, e.g. a zero model).
    let scale = dense.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    fast.iter()
        .zip(dense)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn fast_horizon_sums_equal_the_dense_oracle(
        entries in prop::collection::vec(-1.0f64..1.0, NA * NA),
        xa in prop::collection::vec(-1.0f64..1.0, NA),
        q in prop::collection::vec(0.1f64..100.0, 2),
        r in 0.01f64..10.0,
        kind in 0usize..3,
        nc in 1usize..5,
        extra in 0usize..500,
    ) {
        // kind 0: stable Aa; 1: stable plant, augmented; 2: marginally stable plant, augmented.
        let (a, b) = match kind {
            0 => system(&entries, 0.97, true),
            1 => system(&entries, 0.97, false),
            _ => system(&entries, 1.0, false),
        };
        let np = (nc + extra).min(500);
        let xa = SVector::<f64, NA>::from_column_slice(&xa);
        let w = output_weight::<NX, NA>(&q);
        let rs = vec![r; nc];
        let mut fast = FastHorizon::<NA>::new(nc);
        fast.assemble(&a, &b, &w, &rs, &xa, np);

        let (dense_h, dense_g) = dense::<NX, NA>(&a, &b, &q, &rs, &xa, np, nc);
        // Both sum the same O(Np) terms in different orders: rounding is ~Np * eps
        // relative, below 1e-12 at Np = 500.
        prop_assert!(rel_err(&fast.hessian, &dense_h) < 1e-9, "hessian {}", rel_err(&fast.hessian, &dense_h));
        prop_assert!(rel_err(&fast.gradient, &dense_g) < 1e-9, "gradient {}", rel_err(&fast.gradient, &dense_g));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn incremental_horizon_sums_equal_the_dense_oracle(
        entries in prop::collection::vec(-1.0f64..1.0, NA * NA),
        xa in prop::collection::vec(-1.0f64..1.0, NA),
        q in prop::collection::vec(0.1f64..100.0, 2),
        r in 0.01f64..10.0,
        marginal: bool,
        nc in 1usize..6,
        extra in prop_oneof![Just(0usize), 0usize..40, 0usize..700],
    ) {
        // Augmented models only (the block structure the incremental doubling uses):
        // stable and marginally stable plants, Np = Nc included.
        let (a, b) = system(&entries, if marginal { 1.0 } else { 0.97 }, false);
        let np = nc + extra;
        let xa = SVector::<f64, NA>::from_column_slice(&xa);
        let w = output_weight::<NX, NA>(&q);
        let rs = vec![r; nc];
        let mut fast = FastHorizon::<NA>::new(nc);
        fast.assemble_incremental::<NX>(&a, &b, &w, &rs, &xa, np);
        let (dense_h, dense_g) = dense::<NX, NA>(&a, &b, &q, &rs, &xa, np, nc);
        // The same O(Np) terms summed in other orders: ~Np eps relative (Np <= 705).
        prop_assert!(rel_err(&fast.hessian, &dense_h) < 1e-9, "hessian {}", rel_err(&fast.hessian, &dense_h));
        prop_assert!(rel_err(&fast.gradient, &dense_g) < 1e-9, "gradient {}", rel_err(&fast.gradient, &dense_g));
        // And the generic doubling agrees to rounding as well.
        let mut generic = FastHorizon::<NA>::new(nc);
        generic.assemble(&a, &b, &w, &rs, &xa, np);
        prop_assert!(rel_err(&fast.hessian, &generic.hessian) < 1e-9);
        prop_assert!(rel_err(&fast.gradient, &generic.gradient) < 1e-9);
    }
}

/// The incremental horizon of a random `NX`-state plant (spectral radius `radius`)
/// against the dense oracle: the relative errors of the Hessian and the gradient.
fn incremental_vs_dense<const NX: usize, const NA: usize>(
    seed: &[f64],
    radius: f64,
    q: &[f64],
    r: f64,
    nc: usize,
    np: usize,
) -> (f64, f64) {
    let at = |k: usize| seed[k % seed.len()] * (1.0 + (k / seed.len()) as f64 * 0.37).sin();
    let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| at(i * NX + j));
    let a = a * (radius / spectral_radius(&a).max(1e-9));
    let b = SVector::<f64, NX>::from_fn(|i, _| at(7 * i + 3));
    let (aa, ba) = augment::<NX, NA>(&a, &b);
    let xa = SVector::<f64, NA>::from_fn(|i, _| at(5 * i + 1));
    let w = output_weight::<NX, NA>(q);
    let rs = vec![r; nc];
    let mut fast = FastHorizon::<NA>::new(nc);
    fast.assemble_incremental::<NX>(&aa, &ba, &w, &rs, &xa, np);
    let (h, g) = dense::<NX, NA>(&aa, &ba, q, &rs, &xa, np, nc);
    (rel_err(&fast.hessian, &h), rel_err(&fast.gradient, &g))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn incremental_horizon_equals_the_dense_oracle_at_every_mode_count(
        seed in prop::collection::vec(-1.0f64..1.0, 16),
        q in prop::collection::vec(0.1f64..100.0, 2),
        r in 0.01f64..10.0,
        marginal: bool,
        modes in 1usize..=5,
        nc in 1usize..5,
        extra in prop_oneof![Just(0usize), 0usize..300],
    ) {
        // The state sizes the AMPC runs (4..12 states, 6..14 augmented), so that every
        // shape of the kernels' products is checked on the copy this machine runs.
        let radius = if marginal { 1.0 } else { 0.97 };
        let np = nc + extra;
        let (h, g) = match modes {
            1 => incremental_vs_dense::<4, 6>(&seed, radius, &q, r, nc, np),
            2 => incremental_vs_dense::<6, 8>(&seed, radius, &q, r, nc, np),
            3 => incremental_vs_dense::<8, 10>(&seed, radius, &q, r, nc, np),
            4 => incremental_vs_dense::<10, 12>(&seed, radius, &q, r, nc, np),
            _ => incremental_vs_dense::<12, 14>(&seed, radius, &q, r, nc, np),
        };
        // As above: the same O(Np) terms in other orders, ~Np eps relative (Np <= 304).
        prop_assert!(h < 1e-9, "hessian {h}");
        prop_assert!(g < 1e-9, "gradient {g}");
    }
}

#[test]
fn fast_and_dense_controllers_apply_the_same_torque() {
    // The whole step, through the public controller, along a closed loop.
    let scenario = Scenario::from_toml_str(PAPER_SCENARIOS[1].1).unwrap();
    let traj = scenario.run(&mut |_| {}).unwrap();
    let make = |horizon| {
        Ampc::new(
            scenario.model.clone(),
            AmpcConfig {
                horizon,
                ..scenario.ampc.clone()
            },
        )
        .unwrap()
    };
    let (mut fast, mut dense) = (make(HorizonMethod::Fast), make(HorizonMethod::Dense));
    for k in (0..traj.len()).take(300) {
        let (uf, ud) = (
            fast.step(traj.state(k)).unwrap(),
            dense.step(traj.state(k)).unwrap(),
        );
        // The move solves a 2x2 system whose condition number reaches ~1e6 at Np = 500.
        assert!(
            (uf - ud).abs() < 1e-7 * (1.0 + ud.abs()),
            "k = {k}: {uf} vs {ud}"
        );
        assert!((uf - traj.u_nom[k]).abs() < 1e-12 * (1.0 + ud.abs()));
    }
}

fn paper_results() -> Vec<Metrics> {
    PAPER_SCENARIOS
        .iter()
        .map(|(_, text)| {
            let s = Scenario::from_toml_str(text).unwrap();
            Metrics::of(&s.run(&mut |_| {}).unwrap(), s.reference.theta_rad)
        })
        .collect()
}

/// Relative tolerance for Table 3: the paper does not give the modal damping ratio;
/// over xi in [0.04, 0.05] (around the default 0.045) overshoot, settling time and
/// max |q| move by up to 1.6 % (case 2's overshoot: 9.38 to 9.68), and the paper's
/// own rounding is below 0.2 %. 2 % covers both.
const TABLE3_TOL: f64 = 0.02;

fn close(ours: f64, paper: f64) -> bool {
    (ours - paper).abs() <= TABLE3_TOL * paper.abs()
}

#[test]
fn table3_is_reproduced() {
    let m = paper_results();
    // The trend: longer horizon, less overshoot and faster settling.
    assert!(m[0].paper_overshoot_pct > m[1].paper_overshoot_pct);
    assert!(m[1].paper_overshoot_pct > m[2].paper_overshoot_pct);
    assert_eq!(m[0].settling_time_s, None, "case 1 never settles (>> 10 s)");
    assert!(m[1].settling_time_s.unwrap() > m[2].settling_time_s.unwrap());
    // Np = 2000: no overshoot at all, settling near 2.2189 s.
    assert_eq!(m[2].overshoot_pct, Some(0.0));
    for (ours, paper) in m.iter().zip(TABLE3) {
        // Overshoot in the paper's convention, (max theta - theta_ref) / (2 pi).
        if paper.overshoot_pct > 0.0 {
            assert!(
                close(ours.paper_overshoot_pct, paper.overshoot_pct),
                "Np {}: overshoot {} vs {}",
                paper.np,
                ours.paper_overshoot_pct,
                paper.overshoot_pct
            );
            // The standard convention would be 4 times larger: not the paper's.
            let standard = ours.overshoot_pct.unwrap();
            assert!((standard / ours.paper_overshoot_pct - 4.0).abs() < 1e-9);
        }
        if let (Some(a), Some(b)) = (ours.settling_time_s, paper.settling_time_s) {
            assert!(close(a, b), "Np {}: settling {a} vs {b}", paper.np);
        }
        assert!(
            close(ours.max_abs_q, paper.max_abs_q),
            "Np {}: max|q| {} vs {}",
            paper.np,
            ours.max_abs_q,
            paper.max_abs_q
        );
    }
    // RMSE: case 1 matches the corrected 0.0058 (the printed 0.0580 exceeds the maximum).
    assert!(close(m[0].rmse_q, TABLE3[0].rmse_q_corrected()));
    // Cases 2 and 3 are 31-38 % below the paper in every variant tried (README,
    // "What does not match"): held here so that a change in it is noticed.
    for (ours, paper) in m[1..].iter().zip(&TABLE3[1..]) {
        let ratio = ours.rmse_q / paper.rmse_q;
        assert!(
            (0.55..0.75).contains(&ratio),
            "Np {}: RMSE ratio {ratio}",
            paper.np
        );
    }
}

#[test]
fn euler_discretization_is_close_to_zoh_at_one_millisecond() {
    // Forward Euler differs from ZOH by O(T^2 |A|^2) ~ 1e-2 relative per step at
    // T = 1 ms; over the closed loop that changes the settling time by well under 1 %.
    let mut s = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).unwrap();
    let zoh = Metrics::of(&s.run(&mut |_| {}).unwrap(), s.reference.theta_rad);
    s.ampc.discretization = Discretization::Euler;
    let euler = Metrics::of(&s.run(&mut |_| {}).unwrap(), s.reference.theta_rad);
    let (a, b) = (zoh.settling_time_s.unwrap(), euler.settling_time_s.unwrap());
    assert!((a - b).abs() < 0.01 * a, "{a} vs {b}");
}

/// Run a scenario given as text; the scenario and its metrics.
fn run_text(text: &str) -> (Scenario, Metrics) {
    let s = Scenario::from_toml_str(text).unwrap();
    let m = Metrics::of(&s.run(&mut |_| {}).unwrap(), s.reference.theta_rad);
    (s, m)
}

#[test]
fn ampc_controls_a_three_mode_beam() {
    // For N > 1 the outputs stay theta and q_1; the loop must still settle.
    let text = r#"
        duration_s = 6.0
        [plant]
        preset = "beam"
        [plant.beam]
        modes = 3
        [ampc]
        np = 2000
    "#;
    let (_, m) = run_text(text);
    assert!(m.settling_time_s.unwrap() < 4.0, "{m:?}");
}

#[test]
fn reduced_order_controller_on_a_richer_plant() {
    // A one-mode controller on a three-mode plant (spillover): stable and settled.
    let text = r#"
        duration_s = 6.0
        [plant]
        preset = "beam"
        [plant.beam]
        modes = 3
        [model]
        [model.beam]
        modes = 1
    "#;
    let (s, m) = run_text(text);
    assert_eq!((s.plant.n_modes(), s.model.n_modes()), (3, 1));
    assert!(m.settling_time_s.unwrap() < 4.0, "{m:?}");
}

#[test]
fn controller_rejects_a_bad_horizon() {
    let model = FlexibleLink::paper(0.045).unwrap();
    let bad = |cfg: AmpcConfig| Ampc::new(model.clone(), cfg).unwrap_err().to_string();
    let d = AmpcConfig::default();
    assert!(bad(AmpcConfig { nc: 0, ..d.clone() }).contains("`nc`"));
    assert!(bad(AmpcConfig { np: 1, ..d.clone() }).contains("`np`"));
    assert!(bad(AmpcConfig { np: 0, ..d.clone() }).contains("`np`"));
    assert!(
        bad(AmpcConfig {
            q_weights: [0.0, 1.0],
            ..d.clone()
        })
        .contains("q_weights[0]")
    );
    assert!(
        bad(AmpcConfig {
            r_weights: vec![f64::NAN],
            ..d.clone()
        })
        .contains("r_weight")
    );
    assert!(
        bad(AmpcConfig {
            r_weights: vec![1.0; 3],
            ..d
        })
        .contains("r_weight")
    );
}

#[test]
fn eq23_taken_literally_diverges() {
    // The paper's Eq. (23) has (Phi' Phi + R) as Hessian but Phi' Q on the right. Build
    // that move with the dense oracle (Q = I for the Hessian) and close the loop on the
    // paper plant: the state explodes within milliseconds, so Eq. (26), with Q in both,
    // is the intended controller.
    use flexlink::numerics::Rk4;
    use flexlink::numerics::discretize;
    let model = FlexibleLink::paper(0.045).unwrap();
    let (np, nc, ts) = (2000, 2, 1e-3);
    let (mut x, mut x_prev, mut u) = (vec![0.0; 4], vec![0.0; 4], 0.0);
    let mut rk = Rk4::new(4);
    let c = DMatrix::from_fn(2, 6, |o, j| if j == 4 + o { 1.0 } else { 0.0 });
    let mut exploded_at = None;
    for k in 0..100 {
        let (mut ja, mut jb) = ([0.0; 16], [0.0; 4]);
        model.jacobian(&x, u, &mut ja, &mut jb).unwrap();
        let (ad, bd) = discretize(
            &SMatrix::<f64, 4, 4>::from_row_slice(&ja),
            &SVector::<f64, 4>::from_column_slice(&jb),
            ts,
            Discretization::Zoh,
        )
        .unwrap();
        let (mut aa, mut ba, mut xa) = (DMatrix::zeros(6, 6), DVector::zeros(6), DVector::zeros(6));
        for i in 0..4 {
            for j in 0..4 {
                aa[(i, j)] = ad[(i, j)];
            }
            ba[i] = bd[i];
            xa[i] = x[i] - x_prev[i];
        }
        let reference = [std::f64::consts::FRAC_PI_2, 0.0];
        for o in 0..2 {
            for j in 0..4 {
                aa[(4 + o, j)] = ad[(o, j)];
            }
            aa[(4 + o, 4 + o)] = 1.0;
            ba[4 + o] = bd[o];
            xa[4 + o] = x[o] - reference[o];
        }
        let r = [10.0; 2];
        let (h, _) = dense_hessian_gradient(&aa, &ba, &c, &[1.0, 1.0], &r, &xa, np, nc);
        let (_, g) = dense_hessian_gradient(&aa, &ba, &c, &[10.0, 5000.0], &r, &xa, np, nc);
        u -= h.lu().solve(&g).unwrap()[0];
        x_prev.clone_from(&x);
        rk.step(&mut x, ts, |s, d| model.dynamics(s, u, d)).unwrap();
        if x.iter().any(|v| !v.is_finite() || v.abs() > 1e3) {
            exploded_at = Some(k);
            break;
        }
    }
    let k = exploded_at.expect("Eq. (23) as printed should not give a working loop");
    assert!(k < 20, "exploded only after {k} ms");
}

/// Exact solution of `min 1/2 z'Hz + g'z` s.t. `A z <= b` by enumerating active sets:
/// for every subset of independent rows, solve the equality-constrained KKT system
/// (nalgebra LU) and keep the point that is feasible with non-negative multipliers — the
/// unique optimum of a strictly convex QP. Slow and independent of the active-set solver.
fn qp_oracle(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> DVector<f64> {
    qp_oracle_or_infeasible(h, g, a, b).expect("a strictly convex feasible QP has an optimum")
}

/// [`qp_oracle`], or `None` when no active set gives a feasible point with non-negative
/// multipliers: a feasible strictly convex QP always has one, so the rows are infeasible.
fn qp_oracle_or_infeasible(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> Option<DVector<f64>> {
    let (n, m) = (h.nrows(), a.nrows());
    let mut best: Option<(f64, DVector<f64>)> = None;
    for mask in 0u32..(1 << m) {
        let rows: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
        let k = rows.len();
        if k > n {
            continue;
        }
        let mut kkt = DMatrix::zeros(n + k, n + k);
        let mut rhs = DVector::zeros(n + k);
        kkt.view_mut((0, 0), (n, n)).copy_from(h);
        rhs.rows_mut(0, n).copy_from(&(-g));
        for (j, &r) in rows.iter().enumerate() {
            for c in 0..n {
                kkt[(n + j, c)] = a[(r, c)];
                kkt[(c, n + j)] = a[(r, c)];
            }
            rhs[n + j] = b[r];
        }
        let Some(sol) = kkt.lu().solve(&rhs) else {
            continue;
        };
        if !sol.iter().all(|v| v.is_finite()) {
            continue;
        }
        let z = sol.rows(0, n).into_owned();
        let feasible = (0..m).all(|i| (a.row(i) * &z)[0] <= b[i] + 1e-9 * (1.0 + b[i].abs()));
        let dual_ok = (0..k).all(|j| sol[n + j] >= -1e-9);
        if feasible && dual_ok {
            let cost = (0.5 * z.transpose() * h * &z + g.transpose() * &z)[0];
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, z));
            }
        }
    }
    best.map(|(_, z)| z)
}

/// A random QP of the constrained move with one output constraint at two instants:
/// `nc` moves, torque limits +-1 from `u_prev`, output rows `z_j = free_j + m_j . dU`
/// with bounds `[lo, hi]`; with `soft`, a slack column with weight `penalty`.
#[derive(Debug, Clone)]
struct OutputQp {
    nc: usize,
    h: DMatrix<f64>,
    g: DVector<f64>,
    u_prev: f64,
    free: [f64; 2],
    m: [Vec<f64>; 2],
    lo: f64,
    hi: f64,
}

impl OutputQp {
    /// The full QP in `(dU, eps)` as the oracle sees it.
    fn dense(
        &self,
        soft: bool,
        penalty: f64,
    ) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>) {
        let nc = self.nc;
        let nv = nc + soft as usize;
        let mut h = DMatrix::zeros(nv, nv);
        h.view_mut((0, 0), (nc, nc)).copy_from(&self.h);
        let mut g = DVector::zeros(nv);
        g.rows_mut(0, nc).copy_from(&self.g);
        if soft {
            h[(nc, nc)] = penalty;
            g[nc] = penalty;
        }
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for i in 0..nc {
            let mut cum: Vec<f64> = (0..nv).map(|l| if l <= i { 1.0 } else { 0.0 }).collect();
            if soft {
                cum[nc] = 0.0;
            }
            rows.push((cum.clone(), 1.0 - self.u_prev));
            rows.push((cum.iter().map(|v| -v).collect(), self.u_prev + 1.0));
        }
        for j in 0..2 {
            let mut up: Vec<f64> = self.m[j].clone();
            let mut down: Vec<f64> = self.m[j].iter().map(|v| -v).collect();
            if soft {
                up.push(-1.0);
                down.push(-1.0);
            }
            rows.push((up, self.hi - self.free[j]));
            rows.push((down, self.free[j] - self.lo));
        }
        if soft {
            let mut s = vec![0.0; nv];
            s[nc] = -1.0;
            rows.push((s, 0.0));
        }
        let a = DMatrix::from_fn(rows.len(), nv, |r, c| rows[r].0[c]);
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        (h, g, a, b)
    }

    /// The controller's QP for the same problem: its next torque, or its error.
    fn solve(
        &self,
        soft: bool,
        penalty: f64,
    ) -> (
        Result<f64, flexlink::control::ControlError>,
        flexlink::control::ConstrainedMove,
    ) {
        use flexlink::control::ConstrainedMove;
        use flexlink::control::PredictionSink;
        use flexlink::control::{InputConstraints, Instants, Output, OutputConstraint};
        let constraint = OutputConstraint {
            output: Output::Tip,
            min: Some(self.lo),
            max: Some(self.hi),
            instants: Instants::At(vec![1, 2]),
            soft,
            penalty: soft.then_some(penalty),
        };
        let limits = InputConstraints {
            u_min_nm: Some(-1.0),
            u_max_nm: Some(1.0),
            du_max_nm: None,
        };
        let mut qp = ConstrainedMove::with_outputs(self.nc, limits, &[constraint], 2, 1.0).unwrap();
        for j in 0..2 {
            qp.set_prediction(0, j, self.free[j], &self.m[j]);
        }
        let h_rows: Vec<f64> = (0..self.nc * self.nc)
            .map(|k| self.h[(k / self.nc, k % self.nc)])
            .collect();
        let u = qp.next_torque(&h_rows, self.g.as_slice(), self.u_prev);
        (u, qp)
    }
}

fn output_qp() -> impl Strategy<Value = OutputQp> {
    (
        1usize..=3,
        prop::collection::vec(1.0f64..1e4, 3),
        -0.95f64..0.95,
        prop::collection::vec(-1e4f64..1e4, 3),
        prop_oneof![Just(1.0), -0.9f64..0.9],
        prop::collection::vec(-1.0f64..1.0, 8),
        (-1.0f64..1.0, 0.0f64..1.0),
    )
        .prop_map(|(nc, diag, corr, g, u_prev, coeffs, (lo, width))| {
            let c = corr / (nc.max(2) - 1) as f64;
            let h = DMatrix::from_fn(nc, nc, |i, j| {
                (diag[i] * diag[j]).sqrt() * if i == j { 1.0 } else { c }
            });
            OutputQp {
                nc,
                h,
                g: DVector::from_column_slice(&g[..nc]),
                u_prev,
                free: [coeffs[0], coeffs[1]],
                m: [coeffs[2..2 + nc].to_vec(), coeffs[5..5 + nc].to_vec()],
                lo,
                // A zero width is an equality band: the degenerate case.
                hi: lo + if width < 0.1 { 0.0 } else { width },
            }
        })
}

/// The rows of the input-constrained move for `nc` moves, as the controller builds them.
fn input_rows(nc: usize, u_prev: f64, du_max: f64) -> (DMatrix<f64>, DVector<f64>) {
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..nc {
        let cum: Vec<f64> = (0..nc).map(|l| if l <= i { 1.0 } else { 0.0 }).collect();
        let unit: Vec<f64> = (0..nc).map(|l| if l == i { 1.0 } else { 0.0 }).collect();
        rows.push((cum.clone(), 1.0 - u_prev));
        rows.push((cum.iter().map(|v| -v).collect(), u_prev + 1.0));
        rows.push((unit.clone(), du_max));
        rows.push((unit.iter().map(|v| -v).collect(), du_max));
    }
    let a = DMatrix::from_fn(rows.len(), nc, |r, c| rows[r].0[c]);
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    (a, b)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn constrained_move_is_the_exact_qp_solution(
        nc in 1usize..=3,
        diag in prop::collection::vec(1.0f64..1e4, 3),
        corr in -0.95f64..0.95,
        g in prop::collection::vec(-1e4f64..1e4, 3),
        // Starting on the bound exactly is the degenerate case that matters.
        u_prev in prop_oneof![Just(1.0), Just(-1.0), -0.9f64..0.9],
        du_max in prop_oneof![Just(2.0), 0.01f64..2.0],
    ) {
        use flexlink::control::InputConstraints;
        use flexlink::control::ConstrainedMove;
        // H = D C D with C a correlation matrix (positive definite for |corr| < 1 / (nc - 1)).
        let c = corr / (nc.max(2) - 1) as f64;
        let h = DMatrix::from_fn(nc, nc, |i, j| {
            (diag[i] * diag[j]).sqrt() * if i == j { 1.0 } else { c }
        });
        let g = DVector::from_column_slice(&g[..nc]);
        let limits = InputConstraints { u_min_nm: Some(-1.0), u_max_nm: Some(1.0), du_max_nm: Some(du_max) };
        let mut qp = ConstrainedMove::new(nc, limits).unwrap();
        let h_rows: Vec<f64> = (0..nc * nc).map(|k| h[(k / nc, k % nc)]).collect();
        let u = qp.next_torque(&h_rows, g.as_slice(), u_prev).unwrap();
        let got = u - u_prev;
        let (a, b) = input_rows(nc, u_prev, du_max);
        let want = qp_oracle(&h, &g, &a, &b);
        // Both exact: they differ by rounding only (moves of at most 2 N m).
        prop_assert!((got - want[0]).abs() < 1e-10, "qp {} vs oracle {}", got, want[0]);
        // Hard limits hold to the last bit, not to a solver tolerance.
        prop_assert!(u.abs() <= 1.0, "u = {}", u);
        // The rate is a difference of torques of size <= 1: exact to its rounding (2 ulp).
        prop_assert!(got.abs() <= du_max + 4.0 * f64::EPSILON, "du = {}", got);
    }

    #[test]
    fn qp_optimum_satisfies_kkt_to_rounding(
        diag in prop::collection::vec(1.0f64..1e4, 2),
        corr in -0.99f64..0.99,
        g in prop::collection::vec(-1e4f64..1e4, 2),
        // Parallel rows (the same constraint twice, scaled) and rows through the start.
        scale in 0.5f64..2.0,
        b1 in prop_oneof![Just(0.0), 0.0f64..1.0],
    ) {
        use flexlink::numerics::ActiveSetQp;
        let h12 = corr * (diag[0] * diag[1]).sqrt();
        let h = [diag[0], h12, h12, diag[1]];
        let a = [1.0, 1.0, scale, scale, -1.0, 0.0, 0.0, -1.0, 1.0, -1.0];
        let b = [b1, scale * b1, 1.0, 1.0, 0.5];
        let mut qp = ActiveSetQp::new(2, 5);
        let mut z = [0.0, 0.0];
        qp.solve(&h, &g, &a, &b, &mut z).unwrap();
        let hm = DMatrix::from_row_slice(2, 2, &h);
        let want = qp_oracle(&hm, &DVector::from_column_slice(&g), &DMatrix::from_row_slice(5, 2, &a), &DVector::from_column_slice(&b));
        let size = 1.0 + want.amax();
        prop_assert!((z[0] - want[0]).abs() < 1e-10 * size && (z[1] - want[1]).abs() < 1e-10 * size,
            "{:?} vs {:?}", z, want);
        for i in 0..5 {
            let ax = a[2 * i] * z[0] + a[2 * i + 1] * z[1];
            prop_assert!(ax <= b[i] + 1e-12 * (1.0 + b[i].abs()), "row {} exceeded by {}", i, ax - b[i]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn output_constrained_move_is_the_exact_qp_solution(p in output_qp(), soft: bool, penalty in 1.0f64..1e6) {
        let (h, g, a, b) = p.dense(soft, penalty);
        let want = qp_oracle_or_infeasible(&h, &g, &a, &b);
        let (got, qp) = p.solve(soft, penalty);
        match (want, got) {
            (None, Err(flexlink::control::ControlError::Infeasible { .. })) => prop_assert!(!soft),
            (Some(want), Ok(u)) => {
                // Both exact: rounding of moves of size <= 2 and of the slack.
                let size = 1.0 + want.amax();
                prop_assert!((u - p.u_prev - want[0]).abs() < 1e-10 * size, "du {} vs {}", u - p.u_prev, want[0]);
                let slack = if soft { want[p.nc] } else { 0.0 };
                prop_assert!((qp.largest_slack() - slack).abs() < 1e-10 * size, "slack {} vs {}", qp.largest_slack(), slack);
            }
            (want, got) => prop_assert!(false, "oracle {:?}, solver {:?}", want, got),
        }
    }

    #[test]
    fn soft_equals_hard_above_the_multipliers(p in output_qp()) {
        let (hard, hard_qp) = p.solve(false, 0.0);
        let Ok(hard) = hard else { return Ok(()) };
        let lambda = hard_qp.multiplier_sum(0);
        // Degenerate hard problems (more active rows than moves) have no unique
        // multipliers and the solver may report one of 1e20; a penalty that large is
        // beyond what rounding at |H| <= 1e4 can resolve, so those draws prove nothing.
        if lambda > 1e8 {
            return Ok(());
        }
        // Exact penalty: above the multipliers the slack is zero and the move the same.
        let (soft, soft_qp) = p.solve(true, 2.0 * lambda + 1.0);
        let soft = soft.unwrap();
        // Zero up to the rounding of the steps that reached it (data of size <= 1e4).
        prop_assert!(soft_qp.largest_slack() < 1e-12, "slack {}", soft_qp.largest_slack());
        // Different active-set paths to the same point: rounding of solves with |g| <= 1e4
        // on Hessians whose eigenvalues are >= 0.1 (1e5 eps ~ 1e-11), as for the oracle.
        prop_assert!((soft - hard).abs() < 1e-10, "soft {} vs hard {}", soft, hard);
        // Below them the slack opens: the threshold is real, not a tolerance. (For
        // nearly dependent rows the multipliers reach 1e19 and the slack a weak penalty
        // opens falls below rounding: checked for multipliers of everyday size.)
        if lambda > 1e-3 && lambda < 1e6 {
            let (_, weak) = p.solve(true, 0.5 * lambda);
            prop_assert!(weak.largest_slack() > 1e-12, "lambda {}", lambda);
        }
    }
}

#[test]
fn hard_tip_bound_holds_on_the_plant() {
    let text = format!(
        "{}\n[[ampc.constraint]]\noutput = \"tip\"\nmin = -0.05\nmax = 0.05\nsoft = false\n",
        PAPER_SCENARIOS[2].1
    );
    let bounded = Scenario::from_toml_str(&text).unwrap();
    let free = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).unwrap();
    let tip = |s: &Scenario| {
        let t = s.run(&mut |_| {}).unwrap();
        (max_abs(t.tip_deflection.iter().copied()), t)
    };
    let (free_tip, _) = tip(&free);
    assert!(
        free_tip > 0.09,
        "the unconstrained run must cross the bound: {free_tip}"
    );
    let (bounded_tip, t) = tip(&bounded);
    // The first instant of the 20 is the next sample, so only the linearization error
    // of one 1 ms step separates plant and prediction (about 1e-9 m here).
    assert!(bounded_tip <= 0.05 + 1e-6, "tip {bounded_tip}");
    let m = Metrics::of(&t, free.reference.theta_rad);
    assert!(m.settling_time_s.unwrap() < 4.0, "{m:?}");
}

#[test]
fn constrained_loop_respects_limits_and_matches_unconstrained_when_inactive() {
    use flexlink::control::InputConstraints;
    let s = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).unwrap();
    let run = |c: InputConstraints| {
        let mut s = s.clone();
        s.ampc.constraints = c;
        s.run(&mut |_| {}).unwrap()
    };
    let free = run(InputConstraints::default());
    // Limits far outside what the loop uses: the same torques, to solver accuracy.
    let loose = run(InputConstraints {
        u_min_nm: Some(-100.0),
        u_max_nm: Some(100.0),
        du_max_nm: Some(100.0),
    });
    let gap = max_abs(free.u_nom.iter().zip(&loose.u_nom).map(|(a, b)| a - b));
    // The same Cholesky solve on the same data: rounding differences only.
    assert!(gap < 1e-12, "inactive constraints changed u by {gap}");
    // Limits that can never bind behave exactly like none (once: a QP failure at 2 ms).
    let huge = run(InputConstraints {
        u_min_nm: Some(-1e22),
        u_max_nm: Some(1e22),
        du_max_nm: None,
    });
    let gap = max_abs(free.u_nom.iter().zip(&huge.u_nom).map(|(a, b)| a - b));
    assert!(gap < 1e-12, "huge limits changed u by {gap}");
    // Active limits: respected at every sample, and the loop still settles.
    let tight = InputConstraints {
        u_min_nm: Some(-1.0),
        u_max_nm: Some(1.0),
        du_max_nm: Some(0.05),
    };
    let t = run(tight);
    let peak = max_abs(t.u_nom.iter().copied());
    let rate = max_abs(t.u_nom.windows(2).map(|w| w[1] - w[0]));
    // Exact: never beyond the limits (the rate to the rounding of a difference).
    assert!(peak <= 1.0 && peak > 0.99, "peak {peak}");
    assert!(rate <= 0.05 + 1e-15, "rate {rate}");
    let m = Metrics::of(&t, s.reference.theta_rad);
    assert!(m.settling_time_s.unwrap() < 4.0, "{m:?}");
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn tip_output_with_rescaled_weight_is_the_same_controller() {
    // y2 = w(L) = phi_1(L) q_1 for one mode, so weighting the tip with
    // q_q1 / phi_1(L)^2 is the same cost as weighting q_1: the same torques.
    let base = Scenario::from_toml_str(PAPER_SCENARIOS[2].1).unwrap();
    let phi = base.model.coefficients().modes[0].tip_shape;
    let text = format!(
        "{}\n",
        PAPER_SCENARIOS[2].1.replace(
            "q_weights = [10.0, 5000.0]",
            &format!(
                "q_weights = [10.0, {}]\noutputs = [\"theta\", \"tip\"]",
                5000.0 / (phi * phi)
            ),
        )
    );
    let tip = Scenario::from_toml_str(&text).unwrap();
    let (a, b) = (
        base.run(&mut |_| {}).unwrap(),
        tip.run(&mut |_| {}).unwrap(),
    );
    let gap = max_abs(a.u_nom.iter().zip(&b.u_nom).map(|(x, y)| x - y));
    // Rescaling the weight changes rounding only.
    assert!(gap < 1e-9, "torques differ by {gap}");
    let err = Scenario::from_toml_str("[ampc]\noutputs = [\"theta\", \"q3\"]\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("ampc.outputs") && err.contains("mode 3"),
        "{err}"
    );
    let err = Scenario::from_toml_str("[ampc]\noutputs = [\"theta\", \"speed\"]\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("ampc.outputs"), "{err}");
}
