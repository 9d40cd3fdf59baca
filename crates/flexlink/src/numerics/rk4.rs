//! Fixed-step classical Runge–Kutta (RK4) with a zero-order-held input.

/// Workspace for RK4 steps of one state dimension; allocated once, reused every step.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    /// Workspace for an `n`-dimensional state.
    pub fn new(n: usize) -> Self {
        Rk4 {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            stage: vec![0.0; n],
        }
    }

    /// The state dimension.
    pub fn dim(&self) -> usize {
        self.k1.len()
    }

    /// Advance `x` by `dt` under `x_dot = rhs(x)`. The input is held by the caller's
    /// closure (zero-order hold): `rhs` sees the same input at all four stages.
    pub fn step<E>(
        &mut self,
        x: &mut [f64],
        dt: f64,
        mut rhs: impl FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        debug_assert_eq!(x.len(), self.dim());
        fn stage(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
            for ((o, xi), ki) in out.iter_mut().zip(x).zip(k) {
                *o = xi + h * ki;
            }
        }
        rhs(x, &mut self.k1)?;
        stage(&mut self.stage, x, 0.5 * dt, &self.k1);
        rhs(&self.stage, &mut self.k2)?;
        stage(&mut self.stage, x, 0.5 * dt, &self.k2);
        rhs(&self.stage, &mut self.k3)?;
        stage(&mut self.stage, x, dt, &self.k3);
        rhs(&self.stage, &mut self.k4)?;
        let ks = self
            .k1
            .iter()
            .zip(&self.k2)
            .zip(self.k3.iter().zip(&self.k4));
        for (xi, ((a, b), (c, d))) in x.iter_mut().zip(ks) {
            *xi += dt / 6.0 * (a + 2.0 * b + 2.0 * c + d);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_harmonic_oscillator_to_fourth_order() {
        // x'' = -x from (1, 0): exact solution cos t. Error ~ C dt^4.
        let run = |dt: f64| {
            let mut rk = Rk4::new(2);
            let mut x = [1.0, 0.0];
            let steps = (1.0 / dt).round() as usize;
            for _ in 0..steps {
                rk.step(&mut x, dt, |s, d| {
                    d[0] = s[1];
                    d[1] = -s[0];
                    Ok::<(), ()>(())
                })
                .unwrap();
            }
            (x[0] - 1f64.cos()).abs()
        };
        let ratio = run(0.02) / run(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
