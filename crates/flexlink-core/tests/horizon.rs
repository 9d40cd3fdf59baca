//! The core's horizon, on its own fixed buffers, against the textbook construction
//! (`Phi` and `F` built explicitly), and in `f32` against `f64`.

use flexlink_core::horizon::{FixedHorizon, HorizonError};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

const NX: usize = 4;
const M: usize = NX + 2;
const NC: usize = 3;

/// A marginally stable incremental model `[[Ad, 0], [C Ad, I]]` (Ad: a rotation and a
/// decaying block), `Ba = [Bd; C Bd]`, the weight on the two outputs.
fn model() -> (
    SMatrix<f64, M, M>,
    SVector<f64, M>,
    SMatrix<f64, M, M>,
    SVector<f64, M>,
) {
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let ad = SMatrix::<f64, NX, NX>::new(
        c, -s, 0.1, 0.0, s, c, 0.0, 0.2, 0.0, 0.0, 0.9, 0.05, 0.0, 0.0, -0.05, 0.8,
    );
    let bd = SVector::<f64, NX>::new(0.1, -0.2, 0.3, 0.05);
    let mut a = SMatrix::<f64, M, M>::identity();
    a.fixed_view_mut::<NX, NX>(0, 0).copy_from(&ad);
    a.fixed_view_mut::<2, NX>(NX, 0)
        .copy_from(&ad.fixed_rows::<2>(0));
    let mut b = SVector::<f64, M>::zeros();
    b.fixed_rows_mut::<NX>(0).copy_from(&bd);
    b.fixed_rows_mut::<2>(NX).copy_from(&bd.fixed_rows::<2>(0));
    let mut w = SMatrix::<f64, M, M>::zeros();
    w[(NX, NX)] = 3.0;
    w[(NX + 1, NX + 1)] = 0.5;
    let xa = SVector::<f64, M>::from_fn(|i, _| (i as f64 - 2.5) / 3.0);
    (a, b, w, xa)
}

const R: [f64; NC] = [0.1, 0.2, 0.3];

/// `Phi' Q Phi + R` and `Phi' Q F xa` from `Phi` and `F` built row by row.
fn textbook(np: usize) -> (DMatrix<f64>, DVector<f64>) {
    let (a, b, w, xa) = model();
    let c = DMatrix::<f64>::from_fn(2, M, |o, j| (j == NX + o) as u8 as f64);
    let (mut f, mut phi) = (DMatrix::zeros(2 * np, M), DMatrix::zeros(2 * np, NC));
    let (mut power, mut markov) = (a, Vec::new());
    let mut impulse = b;
    for j in 0..np {
        let ca = &c * DMatrix::from_column_slice(M, M, power.as_slice());
        f.view_mut((2 * j, 0), (2, M)).copy_from(&ca);
        markov.push(&c * DVector::from_column_slice(impulse.as_slice()));
        power *= a;
        impulse = a * impulse;
    }
    for j in 0..np {
        for i in 0..NC.min(j + 1) {
            phi.view_mut((2 * j, i), (2, 1)).copy_from(&markov[j - i]);
        }
    }
    let q = DMatrix::from_fn(2 * np, 2 * np, |i, k| {
        if i == k {
            w[(NX + i % 2, NX + i % 2)]
        } else {
            0.0
        }
    });
    let mut h = phi.transpose() * &q * &phi;
    for i in 0..NC {
        h[(i, i)] += R[i];
    }
    let g = phi.transpose() * q * f * DVector::from_column_slice(xa.as_slice());
    (h, g)
}

fn assemble<Rl: flexlink_core::Real>(np: usize, fused: bool) -> (Vec<f64>, Vec<f64>, f64) {
    let (a, b, w, xa) = model();
    let cast = |v: f64| Rl::from_f64(v);
    let (a, b, w, xa) = (a.map(cast), b.map(cast), w.map(cast), xa.map(cast));
    let r = R.map(cast);
    let mut horizon = FixedHorizon::<M, 8, Rl>::new(NC).unwrap();
    let mut work = horizon.workspace();
    if fused {
        work.assemble_incremental::<NX, true>(&a, &b, &w, &r, &xa, np);
    } else {
        work.assemble_incremental::<NX, false>(&a, &b, &w, &r, &xa, np);
    }
    let h = work.hessian().iter().map(|v| v.to_f64()).collect();
    let g = work.gradient().iter().map(|v| v.to_f64()).collect();
    let first = work.first_move().unwrap().to_f64();
    (h, g, first)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The doubling sums the same terms as the textbook in another order: about log2(Np)
/// doublings of a few roundings each, against Np terms summed in a row; relative 1e-10
/// of the largest entry at Np = 300 (the textbook's own rounding, ~Np eps, dominates).
#[test]
fn the_fixed_horizon_equals_the_textbook_construction() {
    for np in [3, 4, 50, 300] {
        let (h0, g0) = textbook(np);
        for fused in [false, true] {
            let (h, g, _) = assemble::<f64>(np, fused);
            let (hs, gs) = (h0.amax(), g0.amax());
            for i in 0..NC {
                assert!((g[i] - g0[i]).abs() <= 1e-10 * gs, "np {np} g[{i}]");
                for l in 0..NC {
                    let err = (h[i * NC + l] - h0[(i, l)]).abs();
                    assert!(err <= 1e-10 * hs, "np {np} h[{i},{l}]: {err:e}");
                }
            }
        }
    }
}

/// In `f32`, at Np = 2000, the sums round at `f32`'s epsilon where `f64` rounds at its
/// own: the Hessian and gradient within `log2(Np) x 64 eps32` of the largest entry (64
/// roundings per doubling bounds the block products of `NX = 4`), the first move within
/// the Hessian's condition number times that.
#[test]
fn the_f32_horizon_is_the_f64_one_to_single_precision() {
    let np = 2000;
    let (h, g, first) = assemble::<f64>(np, false);
    let (h32, g32, first32) = assemble::<f32>(np, false);
    let bound = 11.0 * 64.0 * f32::EPSILON as f64;
    let diff =
        |x: &[f64], y: &[f64]| max_abs(&x.iter().zip(y).map(|(p, q)| p - q).collect::<Vec<_>>());
    assert!(
        diff(&h32, &h) <= bound * max_abs(&h),
        "{:e}",
        diff(&h32, &h)
    );
    assert!(
        diff(&g32, &g) <= bound * max_abs(&g),
        "{:e}",
        diff(&g32, &g)
    );
    let hm = DMatrix::from_row_slice(NC, NC, &h);
    let sv = hm.singular_values();
    let condition = sv.max() / sv.min();
    assert!((first32 - first).abs() <= condition * bound * first.abs().max(1e-300));
}

#[test]
fn a_fixed_horizon_takes_only_the_control_horizons_it_has_room_for() {
    assert!(FixedHorizon::<M, 8, f64>::new(0).is_none());
    assert!(FixedHorizon::<M, 8, f64>::new(9).is_none());
    assert!(FixedHorizon::<M, 8, f64>::new(8).is_some());
    // The memory is the type's, the same for any Np: its buffers' numbers (each of
    // the nc-long lists of vectors, MAX_BITS matrices and MAX_BITS x nc vectors, the
    // Hessian and gradient) and the count.
    use flexlink_core::horizon::MAX_BITS;
    let numbers = (3 * 8 + MAX_BITS * 8) * M + MAX_BITS * M * M + 8 * 8 + 8;
    let size = core::mem::size_of::<FixedHorizon<M, 8, f32>>();
    assert_eq!(size, numbers * 4 + core::mem::size_of::<usize>());
}

#[test]
fn a_non_finite_or_indefinite_hessian_is_refused() {
    let mut h = [4.0f64, 2.0, 2.0, 3.0];
    let mut g = [2.0f64, 1.0];
    flexlink_core::horizon::solve_spd_in_place(&mut h, &mut g, 2).unwrap();
    assert!((g[0] - 0.5).abs() < 1e-15 && g[1].abs() < 1e-15);
    let mut bad = [1.0, 2.0, 2.0, 1.0];
    assert!(matches!(
        flexlink_core::horizon::solve_spd_in_place(&mut bad, &mut [0.0, 0.0], 2),
        Err(HorizonError::NotPositiveDefinite { row: 1, .. })
    ));
    let mut nan = [f32::NAN, 0.0, 0.0, 1.0];
    assert_eq!(
        flexlink_core::horizon::solve_spd_in_place(&mut nan, &mut [0.0f32, 0.0], 2),
        Err(HorizonError::NonFinite)
    );
}
