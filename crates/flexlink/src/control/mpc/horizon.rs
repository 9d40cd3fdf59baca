//! The MPC horizon: the Hessian `Phi' Qbar Phi + Rbar` and gradient `Phi' Qbar F xa`
//! of the unconstrained incremental MPC, without ever building `Phi` or `F`.
//!
//! For the augmented model `xa+ = Aa xa + Ba du`, `y = Ca xa`, with `W = Ca' Q Ca`,
//! `v_d = Aa^d Ba` and the finite Lyapunov sum `L_N = sum_{p<N} (Aa')^p W Aa^p`:
//!
//! ```text
//! H[i][l] = v_{l-i}' L_{Np-l} v_0 + R_i delta_il      (i <= l)
//! g[i]    = v_0' L_{Np-i} Aa^(i+1) xa
//! ```
//!
//! `L_{Np-Nc+1}` comes from binary doubling, `L_{a+b} = L_a + (Aa^a)' L_b Aa^a`, in
//! O(log Np) small products; the other `Nc - 1` sums from `L_{N+1} = W + Aa' L_N Aa`.
//! The setpoint is folded into `xa` (its output part is `y - r`), which is exact because
//! `Aa [0; r] = [0; r]` for the incremental model.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::numerics::kernel::{KernelWork, dispatch, mul, mul_vec, sandwich_transposed};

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

/// The Lyapunov sum `L_n` of an incremental model `Aa = [[Ad, 0], [M_1, I]]` with output
/// weight `W = [[0, 0], [0, Q]]`, kept in blocks: with `M_k = C sum_{p=1..k} Ad^p` (the
/// output part of `Aa^k`), `L_n = [[G_n, SM_n' Q], [Q SM_n, n Q]]`, `G_n = sum_{k<n} M_k' Q
/// M_k`, `SM_n = sum_{k<n} M_k`. Doubling a run of terms costs three `NX x NX` products
/// instead of six `(NX + 2)`-sized ones: the structure the generic doubling ignores.
/// `M_n` and `SM_n` are kept transposed (`NX x 2`), so that every product has `NX` rows
/// and vectorizes.
#[derive(Debug, Clone, Copy)]
struct IncrementalSum<const NX: usize> {
    /// `Ad^n`.
    power: SMatrix<f64, NX, NX>,
    /// `M_n'`.
    m_t: SMatrix<f64, NX, 2>,
    /// `SM_n'`.
    sm_t: SMatrix<f64, NX, 2>,
    /// `G_n`.
    g: SMatrix<f64, NX, NX>,
    /// `n`.
    n: f64,
}

impl<const NX: usize> IncrementalSum<NX> {
    /// The first term, `L_1 = W`, of the model `Ad`, `M_1 = C Ad`.
    fn one(ad: &SMatrix<f64, NX, NX>, c_ad: &SMatrix<f64, 2, NX>) -> Self {
        IncrementalSum {
            power: *ad,
            m_t: c_ad.transpose(),
            sm_t: SMatrix::zeros(),
            g: SMatrix::zeros(),
            n: 1.0,
        }
    }

    /// The terms of `self` twice over: `L_2n = L_n + (Aa^n)' L_n Aa^n`, with `M_{n+k} =
    /// M_n + M_k Ad^n`; `q` is the output weight (symmetric).
    #[inline(always)] // compiled into each kernel's copy (see `kernel`)
    fn doubled<const FMA: bool>(&self, q: &SMatrix<f64, 2, 2>) -> Self {
        let p = &self.power;
        let p_t = p.transpose();
        let qm_t = mul::<FMA, NX, 2, 2>(&self.m_t, q); // (Q M)'
        let shifted_sm_t = mul::<FMA, NX, NX, 2>(&p_t, &self.sm_t); // (SM Ad^n)'
        let cross = mul::<FMA, NX, 2, NX>(&qm_t, &shifted_sm_t.transpose());
        let own = mul::<FMA, NX, 2, NX>(&self.m_t, &(qm_t * self.n).transpose());
        IncrementalSum {
            power: mul::<FMA, NX, NX, NX>(p, p),
            m_t: self.m_t + mul::<FMA, NX, NX, 2>(&p_t, &self.m_t),
            sm_t: self.sm_t + self.m_t * self.n + shifted_sm_t,
            g: self.g
                + own
                + cross
                + cross.transpose()
                + sandwich_transposed::<FMA, NX>(&p_t, p, &self.g),
            n: 2.0 * self.n,
        }
    }

    /// `L_n x` for `x = [x_top; x_out]` (state increment and outputs).
    #[inline(always)]
    fn apply<const FMA: bool, const NA: usize>(
        &self,
        x: &SVector<f64, NA>,
        q: &SMatrix<f64, 2, 2>,
    ) -> SVector<f64, NA> {
        let top: SVector<f64, NX> = x.fixed_rows::<NX>(0).into_owned();
        let q_out = q * x.fixed_rows::<2>(NX);
        let mut out = SVector::<f64, NA>::zeros();
        out.fixed_rows_mut::<NX>(0).copy_from(
            &(mul_vec::<FMA, NX, NX>(&self.g, &top) + mul_vec::<FMA, NX, 2>(&self.sm_t, &q_out)),
        );
        out.fixed_rows_mut::<2>(NX)
            .copy_from(&(q * self.sm_t.tr_mul(&top) + q_out * self.n));
        out
    }

    /// `Aa^n x = [Ad^n x_top; M_n x_top + x_out]`, by blocks.
    #[inline(always)]
    fn shift<const FMA: bool, const NA: usize>(&self, x: &SVector<f64, NA>) -> SVector<f64, NA> {
        let top: SVector<f64, NX> = x.fixed_rows::<NX>(0).into_owned();
        let mut out = *x;
        out.fixed_rows_mut::<NX>(0)
            .copy_from(&mul_vec::<FMA, NX, NX>(&self.power, &top));
        let outputs = self.m_t.tr_mul(&top) + x.fixed_rows::<2>(NX);
        out.fixed_rows_mut::<2>(NX).copy_from(&outputs);
        out
    }

    /// `Aa^n` as a matrix, `[[Ad^n, 0], [M_n, I]]`.
    fn power_matrix<const NA: usize>(&self) -> SMatrix<f64, NA, NA> {
        let mut p = SMatrix::<f64, NA, NA>::identity();
        p.fixed_view_mut::<NX, NX>(0, 0).copy_from(&self.power);
        p.fixed_view_mut::<2, NX>(NX, 0)
            .copy_from(&self.m_t.transpose());
        p
    }
}

/// `(Aa^n)' x = [(Ad^n)' x_top + M_n' x_out; x_out]` from `Aa^n` stored whole, by blocks.
fn shift_back<const NX: usize, const M: usize>(
    power: &SMatrix<f64, M, M>,
    x: &SVector<f64, M>,
) -> SVector<f64, M> {
    let top = power
        .fixed_view::<NX, NX>(0, 0)
        .tr_mul(&x.fixed_rows::<NX>(0))
        + power
            .fixed_view::<2, NX>(NX, 0)
            .tr_mul(&x.fixed_rows::<2>(NX));
    let mut out = *x;
    out.fixed_rows_mut::<NX>(0).copy_from(&top);
    out
}

/// Most binary digits of a prediction horizon (`MAX_NP` < 2^20).
const MAX_BITS: usize = 21;

/// Why a horizon problem has no solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HorizonError {
    /// The Hessian is not numerically positive definite (pivot `pivot` at row `row`).
    NotPositiveDefinite {
        /// Row of the failing pivot.
        row: usize,
        /// The pivot.
        pivot: f64,
    },
    /// An entry of the Hessian or the gradient is NaN or infinite.
    NonFinite,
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
    /// Incremental path: per binary chunk of the horizon, `Aa^b` and `L_b` applied to the
    /// shifted moves (`MAX_BITS x nc`); the moves shifted so far.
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
        for (weighted, sum) in self.weighted.iter_mut().zip(&self.sums) {
            *weighted = sum * b;
        }
        self.fill_moves(a, b);
        self.products(a, r, xa);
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
        debug_assert_eq!(NX + 2, M);
        let nc = self.nc;
        let ad: SMatrix<f64, NX, NX> = a.fixed_view::<NX, NX>(0, 0).into_owned();
        let c_ad: SMatrix<f64, 2, NX> = a.fixed_view::<2, NX>(NX, 0).into_owned();
        let q: SMatrix<f64, 2, 2> = w.fixed_view::<2, 2>(NX, NX).into_owned();
        // Only L_N applied to vectors is needed. With N0 = np - nc + 1 split into binary
        // chunks b_1, b_2, ... (low bits first), L_N0 x = sum_i (Aa^s_i)' L_b_i Aa^s_i x,
        // s_i the chunks before i: a forward pass of vectors through the chunks and a
        // Horner pass back. Only the chunk blocks themselves are squared as matrices.
        self.fill_moves(a, b);
        self.shifted.copy_from_slice(&self.moves);
        let n0 = np - nc + 1;
        let (mut block, mut rest, mut chunks) = (IncrementalSum::one(&ad, &c_ad), n0, 0);
        while rest > 0 {
            if rest & 1 == 1 {
                for d in 0..nc {
                    self.chunk_w[chunks * nc + d] = block.apply::<FMA, M>(&self.shifted[d], &q);
                }
                for x in self.shifted.iter_mut() {
                    *x = block.shift::<FMA, M>(x);
                }
                self.chunk_powers[chunks] = block.power_matrix::<M>();
                chunks += 1;
            }
            rest >>= 1;
            if rest > 0 {
                block = block.doubled::<FMA>(&q);
            }
        }
        // shifted[d] <- L_N0 moves[d], by Horner from the last chunk back.
        for d in 0..nc {
            let mut acc = self.chunk_w[(chunks - 1) * nc + d];
            for i in (0..chunks - 1).rev() {
                acc = self.chunk_w[i * nc + d] + shift_back::<NX, M>(&self.chunk_powers[i], &acc);
            }
            self.shifted[d] = acc;
        }
        // L_{N0+d} Ba = L_d Ba + (Aa^d)' L_N0 Aa^d Ba, with L_d Ba = sum_{k<d} (Aa^k)' W
        // Aa^k Ba.
        let mut power = SMatrix::<f64, M, M>::identity();
        let mut short = SVector::<f64, M>::zeros();
        for d in 0..nc {
            self.weighted[nc - 1 - d] = short + power.tr_mul(&self.shifted[d]);
            if d + 1 == nc {
                break; // the last move needs neither the next sum nor the next power
            }
            short += power.tr_mul(&(w * self.moves[d]));
            power *= a;
        }
        self.products(a, r, xa);
    }

    /// `moves[d] = Aa^d Ba`.
    fn fill_moves(&mut self, a: &SMatrix<f64, M, M>, b: &SVector<f64, M>) {
        self.moves[0] = *b;
        for d in 1..self.nc {
            self.moves[d] = a * self.moves[d - 1];
        }
    }

    /// Hessian and gradient from `moves` and `weighted[l] = L_{Np-l} Ba`.
    fn products(&mut self, a: &SMatrix<f64, M, M>, r: &[f64], xa: &SVector<f64, M>) {
        let nc = self.nc;
        let mut propagated = a * xa; // Aa^(i+1) xa
        for (i, r_i) in r.iter().enumerate() {
            self.gradient[i] = self.weighted[i].dot(&propagated);
            propagated = a * propagated;
            for l in i..nc {
                let value = self.moves[l - i].dot(&self.weighted[l]);
                self.hessian[i * nc + l] = value;
                self.hessian[l * nc + i] = value;
            }
            self.hessian[i * nc + i] += r_i;
        }
    }

    /// First move of `dU = -H^-1 g` (Cholesky in place; destroys `hessian` and `gradient`).
    pub fn first_move(&mut self) -> Result<f64, HorizonError> {
        solve_spd_in_place(&mut self.hessian, &mut self.gradient, self.nc)?;
        Ok(-self.gradient[0])
    }
}

/// Solve `H z = g` for symmetric positive definite `H` (row-major `n x n`), in place:
/// `H` is overwritten by its Cholesky factor and `g` by `z`.
// Public for the bench and the horizon's tests, not part of the API.
#[doc(hidden)]
pub fn solve_spd_in_place(h: &mut [f64], g: &mut [f64], n: usize) -> Result<(), HorizonError> {
    if !(h[..n * n].iter().all(|v| v.is_finite()) && g[..n].iter().all(|v| v.is_finite())) {
        return Err(HorizonError::NonFinite);
    }
    crate::numerics::cholesky::cholesky_in_place(h, n)
        .map_err(|(row, pivot)| HorizonError::NotPositiveDefinite { row, pivot })?;
    crate::numerics::cholesky::cholesky_solve(h, n, g);
    Ok(())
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

    #[test]
    fn cholesky_solves_spd_system() {
        let mut h = vec![4.0, 2.0, 2.0, 3.0];
        let mut g = vec![2.0, 1.0];
        solve_spd_in_place(&mut h, &mut g, 2).unwrap();
        // [[4,2],[2,3]] z = [2,1]  =>  z = [0.5, 0]
        assert!((g[0] - 0.5).abs() < 1e-15 && g[1].abs() < 1e-15);
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(solve_spd_in_place(&mut bad, &mut [0.0, 0.0], 2).is_err());
    }
}
