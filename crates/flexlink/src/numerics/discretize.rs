//! Discretization of `x_dot = A x + B u` with the input held over one sample: the
//! `no_std` core's (`flexlink_core::discretize`), in `f64`, in the active kernel's copy.

use nalgebra::{SMatrix, SVector};

pub use flexlink_core::discretize::{
    Balancing, Discretization, DiscretizeError, MAX_SQUARINGS, ZohPlan,
};
#[cfg(test)]
pub(crate) use flexlink_core::discretize::{
    balance, discretize_with, inf_norm, squarings_for, zoh,
};

use super::kernel::{KernelWork, dispatch};

/// Discretize `(A, B)` with sample time `t` (see `flexlink_core::discretize::discretize_with`:
/// scaling and squaring of a Taylor series, balancing `A` first when that saves
/// squarings).
pub fn discretize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    discretize_dispatched(a, b, t, method, None)
}

/// [`discretize`] with a scaling found beforehand instead of balancing `a` anew.
pub fn discretize_balanced<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
    balancing: &Balancing<N>,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    discretize_dispatched(a, b, t, method, Some(balancing.diagonal()))
}

/// `discretize_with` in the active kernel's copy.
#[inline(always)] // so that each caller keeps its own specialized copy
fn discretize_dispatched<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    t: f64,
    method: Discretization,
    scaling: Option<&[f64; N]>,
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError> {
    struct Zoh<'a, const N: usize> {
        a: &'a SMatrix<f64, N, N>,
        b: &'a SVector<f64, N>,
        t: f64,
        method: Discretization,
        scaling: Option<&'a [f64; N]>,
    }
    impl<const N: usize> KernelWork for Zoh<'_, N> {
        type Output = Result<(SMatrix<f64, N, N>, SVector<f64, N>), DiscretizeError>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Self::Output {
            flexlink_core::discretize::discretize_with::<N, FMA, f64>(
                self.a,
                self.b,
                self.t,
                self.method,
                self.scaling,
            )
        }
    }
    dispatch(Zoh {
        a,
        b,
        t,
        method,
        scaling,
    })
}
