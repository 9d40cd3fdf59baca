//! Fixed-step classical Runge–Kutta (RK4) with a zero-order-held input, in fixed
//! arrays: no allocation, on a PC or a Cortex-M.

use crate::Real;

/// Largest state dimension a step takes (`2 (1 + 5)`: the hub and five modes, with
/// their rates).
pub const MAX_DIM: usize = 12;

/// Workspace for RK4 steps of one state dimension, reused every step.
#[derive(Debug, Clone)]
pub struct Rk4<R> {
    n: usize,
    k1: [R; MAX_DIM],
    k2: [R; MAX_DIM],
    k3: [R; MAX_DIM],
    k4: [R; MAX_DIM],
    stage: [R; MAX_DIM],
}

impl<R: Real> Rk4<R> {
    /// Workspace for an `n`-dimensional state, `n` at most [`MAX_DIM`] (a larger `n` is
    /// taken as `MAX_DIM`; `flexlink` checks at compile time that its states fit).
    pub fn new(n: usize) -> Self {
        Rk4 {
            n: n.min(MAX_DIM),
            k1: [R::ZERO; MAX_DIM],
            k2: [R::ZERO; MAX_DIM],
            k3: [R::ZERO; MAX_DIM],
            k4: [R::ZERO; MAX_DIM],
            stage: [R::ZERO; MAX_DIM],
        }
    }

    /// The state dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Advance `x` (of [`Rk4::dim`] entries) by `dt` under `x_dot = rhs(x)`. The input is
    /// held by the caller's closure (zero-order hold): `rhs` sees the same input at all
    /// four stages.
    pub fn step<E>(
        &mut self,
        x: &mut [R],
        dt: R,
        mut rhs: impl FnMut(&[R], &mut [R]) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = self.n.min(x.len());
        let x = &mut x[..n];
        fn stage<R: Real>(out: &mut [R], x: &[R], h: R, k: &[R]) {
            for ((o, xi), ki) in out.iter_mut().zip(x).zip(k) {
                *o = *xi + h * *ki;
            }
        }
        let (half, two, six) = (R::from_f64(0.5), R::from_f64(2.0), R::from_f64(6.0));
        rhs(x, &mut self.k1[..n])?;
        stage(&mut self.stage[..n], x, half * dt, &self.k1[..n]);
        rhs(&self.stage[..n], &mut self.k2[..n])?;
        stage(&mut self.stage[..n], x, half * dt, &self.k2[..n]);
        rhs(&self.stage[..n], &mut self.k3[..n])?;
        stage(&mut self.stage[..n], x, dt, &self.k3[..n]);
        rhs(&self.stage[..n], &mut self.k4[..n])?;
        let ks = self.k1[..n]
            .iter()
            .zip(&self.k2[..n])
            .zip(self.k3[..n].iter().zip(&self.k4[..n]));
        for (xi, ((a, b), (c, d))) in x.iter_mut().zip(ks) {
            *xi += dt / six * (*a + two * *b + two * *c + *d);
        }
        Ok(())
    }
}
