//! The MPC horizon: the Hessian and gradient of the unconstrained incremental MPC
//! without ever building `Phi` or `F`, computed by the `no_std` core
//! (`flexlink_core::horizon`, where the method is written down) on vectors sized for
//! the control horizon, in the active kernel's copy; plus the generic doubling and the
//! dense textbook construction, as test oracles and benchmark baselines.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use flexlink_core::horizon::{Buffers, MAX_BITS, Workspace};
pub use flexlink_core::horizon::{HorizonError, solve_spd_in_place};

use crate::numerics::kernel::{KernelWork, dispatch};

/// `L_n = sum_{k<n} (A')^k W A^k` by binary doubling.
pub fn lyapunov_sum<const M: usize>(
    a: &SMatrix<f64, M, M>,
    w: &SMatrix<f64, M, M>,
    n: usize,
) -> SMatrix<f64, M, M> {
    let mut acc_power = SMatrix::<f64, M, M>::identity();
    let mut acc_sum = SMatrix::<f64, M, M>::zeros();
    let mut block_power = *a;
    let mut block_sum = *w;
    let mut rest = n;
    while rest > 0 {
        if rest & 1 == 1 {
            acc_sum += acc_power.transpose() * block_sum * acc_power;
            acc_power *= block_power;
        }
        rest >>= 1;
        if rest > 0 {
            block_sum += block_power.transpose() * block_sum * block_power;
            block_power = block_power * block_power;
        }
    }
    acc_sum
}

/// Floating-point operations of [`FastHorizon::assemble_incremental`] for `nx` model
/// states, control horizon `nc` and prediction horizon `np` (a multiply-add counts 2),
/// counted operation by operation from the code below: for the bench's GFLOP/s.
// Public for the bench and the horizon's tests, not part of the API.
#[doc(hidden)]
pub fn incremental_flops(nx: usize, nc: usize, np: usize) -> u64 {
    let (x, c, m) = (nx as u64, nc as u64, nx as u64 + 2);
    let matvec = 2 * m * m;
    let apply = 2 * x * x + 9 * x + 20;
    let doubled = 6 * x * x * x + 20 * x * x + 18 * x; // P^2, and the sandwich's two products
    let n0 = np - nc + 1;
    let chunks = n0.count_ones() as u64;
    let doublings = (usize::BITS - n0.leading_zeros()) as u64 - 1;
    let moves = (c - 1) * matvec;
    let shift = 2 * x * x + 4 * x + 2;
    let chunk_pass = chunks * c * (apply + shift) + doublings * doubled;
    let horner = c * (chunks - 1) * (shift + x + m);
    let weighted = c * (matvec + m) + (c - 1) * (2 * m * m * m + 2 * matvec + m);
    let products = matvec + c * (2 * m + matvec) + c * (c + 1) * m;
    moves + chunk_pass + horner + weighted + products
}

/// Floating-point operations of [`FastHorizon::first_move`]'s Cholesky solve.
// Public for the bench and the horizon's tests, not part of the API.
#[doc(hidden)]
pub fn solve_flops(nc: usize) -> u64 {
    let c = nc as u64;
    (2 * c * c * c).div_ceil(3) + 2 * c * c
}

/// Workspace of the fast horizon for control horizon `nc`; sized once, reused.
// Public for the bench and the horizon's tests, not part of the API.
#[doc(hidden)]
#[derive(Debug, Clone)]
pub struct FastHorizon<const M: usize> {
    nc: usize,
    /// `sums[l] = L_{Np-l}`.
    sums: Vec<SMatrix<f64, M, M>>,
    /// `moves[d] = Aa^d Ba`.
    moves: Vec<SVector<f64, M>>,
    /// `weighted[l] = L_{Np-l} Ba`, shared by a row of the Hessian and the gradient.
    weighted: Vec<SVector<f64, M>>,
    /// The core's incremental path: per binary chunk of the horizon, `Aa^b` and `L_b`
    /// applied to the shifted moves (`MAX_BITS x nc`); the moves shifted so far.
    chunk_powers: Vec<SMatrix<f64, M, M>>,
    chunk_w: Vec<SVector<f64, M>>,
    shifted: Vec<SVector<f64, M>>,
    /// `Phi' Qbar Phi + Rbar`, row-major `nc x nc`.
    pub hessian: Vec<f64>,
    /// `Phi' Qbar F xa`.
    pub gradient: Vec<f64>,
}

impl<const M: usize> FastHorizon<M> {
    /// Workspace for a control horizon of `nc` moves.
    pub fn new(nc: usize) -> Self {
        FastHorizon {
            nc,
            sums: vec![SMatrix::zeros(); nc],
            moves: vec![SVector::zeros(); nc],
            weighted: vec![SVector::zeros(); nc],
            chunk_powers: vec![SMatrix::zeros(); MAX_BITS],
            chunk_w: vec![SVector::zeros(); MAX_BITS * nc],
            shifted: vec![SVector::zeros(); nc],
            hessian: vec![0.0; nc * nc],
            gradient: vec![0.0; nc],
        }
    }

    /// The control horizon.
    pub fn nc(&self) -> usize {
        self.nc
    }

    /// Fill `hessian` and `gradient` for prediction horizon `np >= nc` and per-move
    /// weights `r` (length `nc`).
    pub fn assemble(
        &mut self,
        a: &SMatrix<f64, M, M>,
        b: &SVector<f64, M>,
        w: &SMatrix<f64, M, M>,
        r: &[f64],
        xa: &SVector<f64, M>,
        np: usize,
    ) {
        let nc = self.nc;
        debug_assert!(np >= nc && nc >= 1 && r.len() == nc);
        // sums[nc-1] = L_{np-nc+1}; then walk up to sums[0] = L_np.
        self.sums[nc - 1] = lyapunov_sum(a, w, np - nc + 1);
        for l in (0..nc - 1).rev() {
            self.sums[l] = w + a.transpose() * self.sums[l + 1] * a;
        }
        let sums = std::mem::take(&mut self.sums); // (lent to the workspace's borrow)
        let mut work = self.workspace();
        work.weigh(&sums, b);
        work.fill_moves(a, b);
        work.products(a, r, xa);
        self.sums = sums;
    }

    /// [`FastHorizon::assemble`] for an incremental model `Aa = [[Ad, 0], [C Ad, I]]`,
    /// `Ba = [Bd; C Bd]` with the weight on the two outputs only, `W = [[0, 0], [0, Q]]`
    /// (the AMPC's): the same Hessian and gradient, the sums kept in blocks of the
    /// `NX`-state model (see `IncrementalSum`) and applied to vectors only.
    #[allow(clippy::too_many_arguments)] // the model's blocks, one argument each
    pub fn assemble_incremental<const NX: usize>(
        &mut self,
        a: &SMatrix<f64, M, M>,
        b: &SVector<f64, M>,
        w: &SMatrix<f64, M, M>,
        r: &[f64],
        xa: &SVector<f64, M>,
        np: usize,
    ) {
        struct Assemble<'a, const M: usize, const NX: usize> {
            horizon: &'a mut FastHorizon<M>,
            a: &'a SMatrix<f64, M, M>,
            b: &'a SVector<f64, M>,
            w: &'a SMatrix<f64, M, M>,
            r: &'a [f64],
            xa: &'a SVector<f64, M>,
            np: usize,
        }
        impl<const M: usize, const NX: usize> KernelWork for Assemble<'_, M, NX> {
            type Output = ();
            #[inline(always)]
            fn run<const FMA: bool>(self) {
                let Assemble {
                    horizon,
                    a,
                    b,
                    w,
                    r,
                    xa,
                    np,
                } = self;
                horizon.assemble_incremental_with::<NX, FMA>(a, b, w, r, xa, np)
            }
        }
        dispatch(Assemble::<M, NX> {
            horizon: self,
            a,
            b,
            w,
            r,
            xa,
            np,
        })
    }

    /// [`FastHorizon::assemble_incremental`] in the kernel copy `FMA` (see `kernel`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble_incremental_with<const NX: usize, const FMA: bool>(
        &mut self,
        a: &SMatrix<f64, M, M>,
        b: &SVector<f64, M>,
        w: &SMatrix<f64, M, M>,
        r: &[f64],
        xa: &SVector<f64, M>,
        np: usize,
    ) {
        self.workspace()
            .assemble_incremental::<NX, FMA>(a, b, w, r, xa, np);
    }

    /// First move of `dU = -H^-1 g` (Cholesky in place; destroys `hessian` and `gradient`).
    pub fn first_move(&mut self) -> Result<f64, HorizonError> {
        self.workspace().first_move()
    }

    /// The core's workspace on these vectors.
    fn workspace(&mut self) -> Workspace<'_, M, f64> {
        let buffers = Buffers {
            moves: &mut self.moves,
            weighted: &mut self.weighted,
            chunk_powers: &mut self.chunk_powers,
            chunk_w: &mut self.chunk_w,
            shifted: &mut self.shifted,
            hessian: &mut self.hessian,
            gradient: &mut self.gradient,
        };
        // `new` sized every vector for `nc >= 1` (the AMPC's configuration checks it).
        Workspace::new(self.nc, buffers).expect("the horizon's vectors fit its nc")
    }
}

/// The dense textbook construction (test oracle and benchmark baseline): builds
/// `F = [Ca Aa; Ca Aa^2; ...]` and the block-Toeplitz `Phi` explicitly and returns
/// `(Phi' Qbar Phi + Rbar, Phi' Qbar F xa)`. Allocates `O(Np)` memory.
#[allow(clippy::too_many_arguments)]
// the textbook's symbols, one argument each
// Public for the bench and the horizon's tests, not part of the API.
#[doc(hidden)]
pub fn dense_hessian_gradient(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &DMatrix<f64>,
    q: &[f64],
    r: &[f64],
    xa: &DVector<f64>,
    np: usize,
    nc: usize,
) -> (DMatrix<f64>, DVector<f64>) {
    let ny = c.nrows();
    let m = a.nrows();
    let mut f = DMatrix::<f64>::zeros(np * ny, m);
    let mut phi = DMatrix::<f64>::zeros(np * ny, nc);
    // markov[j] = Ca Aa^j Ba
    let mut power = a.clone();
    let mut impulse = b.clone();
    let mut markov = Vec::with_capacity(np);
    for j in 0..np {
        f.view_mut((j * ny, 0), (ny, m)).copy_from(&(c * &power));
        markov.push(c * &impulse);
        power = &power * a;
        impulse = a * impulse;
    }
    for j in 0..np {
        for i in 0..nc.min(j + 1) {
            phi.view_mut((j * ny, i), (ny, 1)).copy_from(&markov[j - i]);
        }
    }
    let qbar = DVector::from_fn(np * ny, |k, _| q[k % ny]);
    let qphi = DMatrix::from_fn(np * ny, nc, |k, i| qbar[k] * phi[(k, i)]);
    let mut hessian = phi.transpose() * &qphi;
    for i in 0..nc {
        hessian[(i, i)] += r[i];
    }
    let gradient = qphi.transpose() * (f * xa);
    (hessian, gradient)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubling_equals_plain_sum() {
        let a = SMatrix::<f64, 3, 3>::new(0.9, 0.1, 0.0, -0.2, 0.8, 0.3, 0.0, 0.05, 1.0);
        let w = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(1.0, 0.0, 2.0));
        for n in [0usize, 1, 2, 3, 7, 64, 100] {
            let mut plain = SMatrix::<f64, 3, 3>::zeros();
            let mut p = SMatrix::<f64, 3, 3>::identity();
            for _ in 0..n {
                plain += p.transpose() * w * p;
                p *= a;
            }
            let fast = lyapunov_sum(&a, &w, n);
            assert!(
                (fast - plain).norm() <= 1e-12 * (1.0 + plain.norm()),
                "n = {n}"
            );
        }
    }

    #[test]
    fn both_kernel_copies_assemble_the_same_horizon() {
        // A marginally stable incremental model [[Ad, 0], [C Ad, I]] (Ad: a rotation
        // and a decaying block), Np = 2000: the copies differ only in rounding (fused
        // multiply-adds), ~ log2(Np) doublings x 6 ulps, far below 1e-12 relative.
        const NX: usize = 4;
        const M: usize = NX + 2;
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
        let r = [0.1, 0.2, 0.3];
        let (mut fused, mut portable) = (FastHorizon::<M>::new(3), FastHorizon::<M>::new(3));
        fused.assemble_incremental_with::<NX, true>(&a, &b, &w, &r, &xa, 2000);
        portable.assemble_incremental_with::<NX, false>(&a, &b, &w, &r, &xa, 2000);
        let close = |x: &[f64], y: &[f64]| {
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-12 * scale)
        };
        assert!(close(&fused.hessian, &portable.hessian));
        assert!(close(&fused.gradient, &portable.gradient));
        assert_ne!(portable.hessian, vec![0.0; 9]);
    }
}
