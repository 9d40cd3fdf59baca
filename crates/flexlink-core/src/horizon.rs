//! The MPC horizon: the Hessian `Phi' Qbar Phi + Rbar` and gradient `Phi' Qbar F xa`
//! of the unconstrained incremental MPC, without ever building `Phi` or `F`, in memory
//! that does not grow with the prediction horizon `Np`.
//!
//! For the augmented model `xa+ = Aa xa + Ba du`, `y = Ca xa`, with `W = Ca' Q Ca`,
//! `v_d = Aa^d Ba` and the finite Lyapunov sum `L_N = sum_{p<N} (Aa')^p W Aa^p`:
//!
//! ```text
//! H[i][l] = v_{l-i}' L_{Np-l} v_0 + R_i delta_il      (i <= l)
//! g[i]    = v_0' L_{Np-i} Aa^(i+1) xa
//! ```
//!
//! `L_{Np-Nc+1}` is applied to vectors through binary doubling, `L_{a+b} = L_a + (Aa^a)'
//! L_b Aa^a`, in O(log Np) small products; the other `Nc - 1` sums from `L_{N+1} = W +
//! Aa' L_N Aa`. The setpoint is folded into `xa` (its output part is `y - r`), which is
//! exact because `Aa [0; r] = [0; r]` for the incremental model.
//!
//! The computation runs on a [`Workspace`] of borrowed buffers: `flexlink` lends it
//! vectors sized for its control horizon, a firmware a [`FixedHorizon`] of fixed
//! capacity.

use nalgebra::{SMatrix, SVector};

use crate::Real;
use crate::cholesky::{cholesky_in_place, cholesky_solve};
use crate::kernel::{mul, mul_vec, sandwich_transposed};

/// Longest prediction horizon (`MAX_BITS` binary digits hold it).
pub const MAX_NP: usize = 1_000_000;

/// Most binary digits of a prediction horizon (`MAX_NP` < 2^20).
pub const MAX_BITS: usize = 21;

const _: () = assert!(MAX_NP < 1 << (MAX_BITS - 1));

/// Outputs the incremental model weighs (the hub angle and the tip deflection).
const OUTPUTS: usize = 2;

/// The Lyapunov sum `L_n` of an incremental model `Aa = [[Ad, 0], [M_1, I]]` with output
/// weight `W = [[0, 0], [0, Q]]`, kept in blocks: with `M_k = C sum_{p=1..k} Ad^p` (the
/// output part of `Aa^k`), `L_n = [[G_n, SM_n' Q], [Q SM_n, n Q]]`, `G_n = sum_{k<n} M_k' Q
/// M_k`, `SM_n = sum_{k<n} M_k`. Doubling a run of terms costs three `NX x NX` products
/// instead of six `(NX + 2)`-sized ones: the structure the generic doubling ignores.
/// `M_n` and `SM_n` are kept transposed (`NX x 2`), so that every product has `NX` rows
/// and vectorizes.
#[derive(Debug, Clone, Copy)]
struct IncrementalSum<const NX: usize, R> {
    /// `Ad^n`.
    power: SMatrix<R, NX, NX>,
    /// `M_n'`.
    m_t: SMatrix<R, NX, OUTPUTS>,
    /// `SM_n'`.
    sm_t: SMatrix<R, NX, OUTPUTS>,
    /// `G_n`.
    g: SMatrix<R, NX, NX>,
    /// `n`.
    n: R,
}

impl<const NX: usize, R: Real> IncrementalSum<NX, R> {
    /// The first term, `L_1 = W`, of the model `Ad`, `M_1 = C Ad`.
    fn one(ad: &SMatrix<R, NX, NX>, c_ad: &SMatrix<R, OUTPUTS, NX>) -> Self {
        IncrementalSum {
            power: *ad,
            m_t: c_ad.transpose(),
            sm_t: SMatrix::zeros(),
            g: SMatrix::zeros(),
            n: R::ONE,
        }
    }

    /// The terms of `self` twice over: `L_2n = L_n + (Aa^n)' L_n Aa^n`, with `M_{n+k} =
    /// M_n + M_k Ad^n`; `q` is the output weight (symmetric).
    #[inline(always)] // compiled into each kernel's copy (see `kernel`)
    fn doubled<const FMA: bool>(&self, q: &SMatrix<R, OUTPUTS, OUTPUTS>) -> Self {
        let p = &self.power;
        let p_t = p.transpose();
        let qm_t = mul::<FMA, NX, OUTPUTS, OUTPUTS, R>(&self.m_t, q); // (Q M)'
        let shifted_sm_t = mul::<FMA, NX, NX, OUTPUTS, R>(&p_t, &self.sm_t); // (SM Ad^n)'
        let cross = mul::<FMA, NX, OUTPUTS, NX, R>(&qm_t, &shifted_sm_t.transpose());
        let own = mul::<FMA, NX, OUTPUTS, NX, R>(&self.m_t, &(qm_t * self.n).transpose());
        IncrementalSum {
            power: mul::<FMA, NX, NX, NX, R>(p, p),
            m_t: self.m_t + mul::<FMA, NX, NX, OUTPUTS, R>(&p_t, &self.m_t),
            sm_t: self.sm_t + self.m_t * self.n + shifted_sm_t,
            g: self.g
                + own
                + cross
                + cross.transpose()
                + sandwich_transposed::<FMA, NX, R>(&p_t, p, &self.g),
            n: R::from_f64(2.0) * self.n,
        }
    }

    /// `L_n x` for `x = [x_top; x_out]` (state increment and outputs).
    #[inline(always)]
    fn apply<const FMA: bool, const NA: usize>(
        &self,
        x: &SVector<R, NA>,
        q: &SMatrix<R, OUTPUTS, OUTPUTS>,
    ) -> SVector<R, NA> {
        let top: SVector<R, NX> = x.fixed_rows::<NX>(0).into_owned();
        let q_out = q * x.fixed_rows::<OUTPUTS>(NX);
        let mut out = SVector::<R, NA>::zeros();
        out.fixed_rows_mut::<NX>(0).copy_from(
            &(mul_vec::<FMA, NX, NX, R>(&self.g, &top)
                + mul_vec::<FMA, NX, OUTPUTS, R>(&self.sm_t, &q_out)),
        );
        out.fixed_rows_mut::<OUTPUTS>(NX)
            .copy_from(&(q * self.sm_t.tr_mul(&top) + q_out * self.n));
        out
    }

    /// `Aa^n x = [Ad^n x_top; M_n x_top + x_out]`, by blocks.
    #[inline(always)]
    fn shift<const FMA: bool, const NA: usize>(&self, x: &SVector<R, NA>) -> SVector<R, NA> {
        let top: SVector<R, NX> = x.fixed_rows::<NX>(0).into_owned();
        let mut out = *x;
        out.fixed_rows_mut::<NX>(0)
            .copy_from(&mul_vec::<FMA, NX, NX, R>(&self.power, &top));
        let outputs = self.m_t.tr_mul(&top) + x.fixed_rows::<OUTPUTS>(NX);
        out.fixed_rows_mut::<OUTPUTS>(NX).copy_from(&outputs);
        out
    }

    /// `Aa^n` as a matrix, `[[Ad^n, 0], [M_n, I]]`.
    fn power_matrix<const NA: usize>(&self) -> SMatrix<R, NA, NA> {
        let mut p = SMatrix::<R, NA, NA>::identity();
        p.fixed_view_mut::<NX, NX>(0, 0).copy_from(&self.power);
        p.fixed_view_mut::<OUTPUTS, NX>(NX, 0)
            .copy_from(&self.m_t.transpose());
        p
    }
}

/// `(Aa^n)' x = [(Ad^n)' x_top + M_n' x_out; x_out]` from `Aa^n` stored whole, by blocks.
fn shift_back<const NX: usize, const M: usize, R: Real>(
    power: &SMatrix<R, M, M>,
    x: &SVector<R, M>,
) -> SVector<R, M> {
    let top = power
        .fixed_view::<NX, NX>(0, 0)
        .tr_mul(&x.fixed_rows::<NX>(0))
        + power
            .fixed_view::<OUTPUTS, NX>(NX, 0)
            .tr_mul(&x.fixed_rows::<OUTPUTS>(NX));
    let mut out = *x;
    out.fixed_rows_mut::<NX>(0).copy_from(&top);
    out
}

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

/// Solve `H z = g` for symmetric positive definite `H` (row-major `n x n`), in place:
/// `H` is overwritten by its Cholesky factor and `g` by `z`.
pub fn solve_spd_in_place<R: Real>(h: &mut [R], g: &mut [R], n: usize) -> Result<(), HorizonError> {
    if !(h[..n * n].iter().all(|v| v.is_finite()) && g[..n].iter().all(|v| v.is_finite())) {
        return Err(HorizonError::NonFinite);
    }
    cholesky_in_place(h, n).map_err(|(row, pivot)| HorizonError::NotPositiveDefinite {
        row,
        pivot: pivot.to_f64(),
    })?;
    cholesky_solve(h, n, g);
    Ok(())
}

/// The buffers of one horizon computation for control horizon `nc`, borrowed from
/// whoever owns them (a [`FixedHorizon`], or `flexlink`'s vectors).
#[derive(Debug)]
pub struct Workspace<'a, const M: usize, R> {
    nc: usize,
    /// `moves[d] = Aa^d Ba` (`nc`).
    moves: &'a mut [SVector<R, M>],
    /// `weighted[l] = L_{Np-l} Ba`, shared by a row of the Hessian and the gradient (`nc`).
    weighted: &'a mut [SVector<R, M>],
    /// Per binary chunk of the horizon, `Aa^b` (`MAX_BITS`) and `L_b` applied to the
    /// shifted moves (`MAX_BITS x nc`); the moves shifted so far (`nc`).
    chunk_powers: &'a mut [SMatrix<R, M, M>],
    chunk_w: &'a mut [SVector<R, M>],
    shifted: &'a mut [SVector<R, M>],
    /// `Phi' Qbar Phi + Rbar`, row-major `nc x nc`.
    hessian: &'a mut [R],
    /// `Phi' Qbar F xa` (`nc`).
    gradient: &'a mut [R],
}

/// The buffers a [`Workspace`] is made of, each of its own length.
#[derive(Debug)]
pub struct Buffers<'a, const M: usize, R> {
    /// `nc` vectors.
    pub moves: &'a mut [SVector<R, M>],
    /// `nc` vectors.
    pub weighted: &'a mut [SVector<R, M>],
    /// `MAX_BITS` matrices.
    pub chunk_powers: &'a mut [SMatrix<R, M, M>],
    /// `MAX_BITS * nc` vectors.
    pub chunk_w: &'a mut [SVector<R, M>],
    /// `nc` vectors.
    pub shifted: &'a mut [SVector<R, M>],
    /// `nc * nc` numbers.
    pub hessian: &'a mut [R],
    /// `nc` numbers.
    pub gradient: &'a mut [R],
}

impl<'a, const M: usize, R: Real> Workspace<'a, M, R> {
    /// A workspace for control horizon `nc >= 1` on `buffers`, each cut to its length;
    /// `None` if `nc` is 0 or a buffer is too short.
    pub fn new(nc: usize, buffers: Buffers<'a, M, R>) -> Option<Self> {
        let Buffers {
            moves,
            weighted,
            chunk_powers,
            chunk_w,
            shifted,
            hessian,
            gradient,
        } = buffers;
        if nc == 0 {
            return None;
        }
        Some(Workspace {
            nc,
            moves: moves.get_mut(..nc)?,
            weighted: weighted.get_mut(..nc)?,
            chunk_powers: chunk_powers.get_mut(..MAX_BITS)?,
            chunk_w: chunk_w.get_mut(..MAX_BITS * nc)?,
            shifted: shifted.get_mut(..nc)?,
            hessian: hessian.get_mut(..nc * nc)?,
            gradient: gradient.get_mut(..nc)?,
        })
    }

    /// The control horizon.
    pub fn nc(&self) -> usize {
        self.nc
    }

    /// The Hessian, row-major `nc x nc`.
    pub fn hessian(&self) -> &[R] {
        self.hessian
    }

    /// The gradient.
    pub fn gradient(&self) -> &[R] {
        self.gradient
    }

    /// Fill the Hessian and gradient for prediction horizon `np >= nc`, per-move weights
    /// `r` (length `nc`) and an incremental model `Aa = [[Ad, 0], [C Ad, I]]`, `Ba = [Bd;
    /// C Bd]` with the weight on the two outputs only, `W = [[0, 0], [0, Q]]` (the
    /// AMPC's); `M = NX + 2`. The sums are kept in blocks of the `NX`-state model (see
    /// `IncrementalSum`) and applied to vectors only, in the kernel copy `FMA`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the model's blocks, one argument each
    pub fn assemble_incremental<const NX: usize, const FMA: bool>(
        &mut self,
        a: &SMatrix<R, M, M>,
        b: &SVector<R, M>,
        w: &SMatrix<R, M, M>,
        r: &[R],
        xa: &SVector<R, M>,
        np: usize,
    ) {
        debug_assert_eq!(NX + OUTPUTS, M);
        let nc = self.nc;
        let ad: SMatrix<R, NX, NX> = a.fixed_view::<NX, NX>(0, 0).into_owned();
        let c_ad: SMatrix<R, OUTPUTS, NX> = a.fixed_view::<OUTPUTS, NX>(NX, 0).into_owned();
        let q: SMatrix<R, OUTPUTS, OUTPUTS> = w.fixed_view::<OUTPUTS, OUTPUTS>(NX, NX).into_owned();
        // Only L_N applied to vectors is needed. With N0 = np - nc + 1 split into binary
        // chunks b_1, b_2, ... (low bits first), L_N0 x = sum_i (Aa^s_i)' L_b_i Aa^s_i x,
        // s_i the chunks before i: a forward pass of vectors through the chunks and a
        // Horner pass back. Only the chunk blocks themselves are squared as matrices.
        self.fill_moves(a, b);
        self.shifted.copy_from_slice(self.moves);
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
                acc =
                    self.chunk_w[i * nc + d] + shift_back::<NX, M, R>(&self.chunk_powers[i], &acc);
            }
            self.shifted[d] = acc;
        }
        // L_{N0+d} Ba = L_d Ba + (Aa^d)' L_N0 Aa^d Ba, with L_d Ba = sum_{k<d} (Aa^k)' W
        // Aa^k Ba.
        let mut power = SMatrix::<R, M, M>::identity();
        let mut short = SVector::<R, M>::zeros();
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
    pub fn fill_moves(&mut self, a: &SMatrix<R, M, M>, b: &SVector<R, M>) {
        self.moves[0] = *b;
        for d in 1..self.nc {
            self.moves[d] = a * self.moves[d - 1];
        }
    }

    /// `weighted[l] = sums[l] Ba` from sums `L_{Np-l}` computed elsewhere (the generic
    /// doubling's path).
    pub fn weigh(&mut self, sums: &[SMatrix<R, M, M>], b: &SVector<R, M>) {
        for (weighted, sum) in self.weighted.iter_mut().zip(sums) {
            *weighted = sum * b;
        }
    }

    /// Hessian and gradient from `moves` and `weighted[l] = L_{Np-l} Ba`.
    pub fn products(&mut self, a: &SMatrix<R, M, M>, r: &[R], xa: &SVector<R, M>) {
        let nc = self.nc;
        let mut propagated = a * xa; // Aa^(i+1) xa
        for (i, r_i) in r.iter().enumerate().take(nc) {
            self.gradient[i] = self.weighted[i].dot(&propagated);
            propagated = a * propagated;
            for l in i..nc {
                let value = self.moves[l - i].dot(&self.weighted[l]);
                self.hessian[i * nc + l] = value;
                self.hessian[l * nc + i] = value;
            }
            self.hessian[i * nc + i] += *r_i;
        }
    }

    /// First move of `dU = -H^-1 g` (Cholesky in place; destroys the Hessian and the
    /// gradient).
    pub fn first_move(&mut self) -> Result<R, HorizonError> {
        solve_spd_in_place(self.hessian, self.gradient, self.nc)?;
        Ok(-self.gradient[0])
    }
}

/// A horizon workspace of fixed capacity `NC` (control horizon `1..=NC`, any `Np` up to
/// [`MAX_NP`] in the same memory), for a firmware's static memory.
#[derive(Debug, Clone)]
pub struct FixedHorizon<const M: usize, const NC: usize, R> {
    nc: usize,
    moves: [SVector<R, M>; NC],
    weighted: [SVector<R, M>; NC],
    chunk_powers: [SMatrix<R, M, M>; MAX_BITS],
    chunk_w: [[SVector<R, M>; NC]; MAX_BITS],
    shifted: [SVector<R, M>; NC],
    hessian: [[R; NC]; NC],
    gradient: [R; NC],
}

impl<const M: usize, const NC: usize, R: Real> FixedHorizon<M, NC, R> {
    /// Room for control horizon `nc`; `None` unless `1 <= nc <= NC`.
    pub fn new(nc: usize) -> Option<Self> {
        (1..=NC).contains(&nc).then(|| FixedHorizon {
            nc,
            moves: [SVector::zeros(); NC],
            weighted: [SVector::zeros(); NC],
            chunk_powers: [SMatrix::zeros(); MAX_BITS],
            chunk_w: [[SVector::zeros(); NC]; MAX_BITS],
            shifted: [SVector::zeros(); NC],
            hessian: [[R::ZERO; NC]; NC],
            gradient: [R::ZERO; NC],
        })
    }

    /// The workspace on these buffers.
    pub fn workspace(&mut self) -> Workspace<'_, M, R> {
        let nc = self.nc; // 1..=NC, checked by `new`
        Workspace {
            nc,
            moves: &mut self.moves[..nc],
            weighted: &mut self.weighted[..nc],
            chunk_powers: &mut self.chunk_powers,
            chunk_w: &mut self.chunk_w.as_flattened_mut()[..MAX_BITS * nc],
            shifted: &mut self.shifted[..nc],
            hessian: &mut self.hessian.as_flattened_mut()[..nc * nc],
            gradient: &mut self.gradient[..nc],
        }
    }
}
