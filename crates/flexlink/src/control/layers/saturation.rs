//! An actuator that can give at most `±limit` N m: every controller's command clipped,
//! the nominal part first (so that the log shows what each layer got).

use crate::control::{Command, ControlError, Controller};

/// `inner`'s command clipped to the actuator's limit.
#[derive(Debug, Clone)]
pub struct Saturated<C> {
    inner: C,
    limit_nm: f64,
}

impl<C> Saturated<C> {
    /// `limit_nm > 0`: the largest torque magnitude.
    pub fn new(inner: C, limit_nm: f64) -> Self {
        Saturated { inner, limit_nm }
    }
}

impl<C: Controller> Controller for Saturated<C> {
    fn control(&mut self, t_s: f64, x: &[f64]) -> Result<Command, ControlError> {
        let cmd = self.inner.control(t_s, x)?;
        let l = self.limit_nm;
        let applied = cmd.torque().clamp(-l, l);
        let u_nom = cmd.u_nom.clamp(-l, l);
        Ok(Command {
            u_nom,
            u_ism: applied - u_nom,
            ..cmd
        })
    }

    fn estimate(&self) -> Option<&[f64]> {
        self.inner.estimate()
    }

    fn follow(&mut self, model: &crate::model::FlexibleLink, input_bias: f64) {
        self.inner.follow(model, input_bias)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::OpenLoop;

    #[test]
    fn the_applied_torque_never_exceeds_the_limit() {
        for u in [-5.0, -1.0, -0.3, 0.0, 0.7, 1.0, 3.0] {
            let mut c = Saturated::new(OpenLoop(move |_| u), 1.0);
            let cmd = c.control(0.0, &[0.0; 4]).unwrap();
            assert_eq!(cmd.torque(), u.clamp(-1.0, 1.0));
            assert_eq!(cmd.u_nom, u.clamp(-1.0, 1.0));
        }
    }
}
