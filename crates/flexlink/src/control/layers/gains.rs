//! Gain guidance for the sliding-mode layer.
//!
//! With `u = u_nom + u_ism` and a matched disturbance `v`, the sliding variable obeys
//! `s_dot = F g(x) (u_ism + v)`. Written in the units of `s`, both super-twisting forms
//! are the standard algorithm `s_dot = -k1 sqrt|s| sign s + w`, `w_dot = -k2 sign s + rho_dot`:
//!
//! - Eq. (35), `u_ism = (-lambda sqrt|s| sign s + z) / (F g)`: `k1 = lambda`, `k2 = alpha`,
//!   and the perturbation `rho = F g v` has rate `C <= max|F g| max|v_dot| + max|d(F g)/dt| max|v|`.
//! - Eq. (34), `u_ism = -lambda sqrt|s| sign s + z`: `k1 = lambda min(F g)`,
//!   `k2 = alpha min(F g)` and `C <= max(F g) max|v_dot|` (the term `d(F g)/dt (z + v)`
//!   vanishes on the sliding surface, where `z = -v`, and is neglected).
//!
//! Two conditions are checked:
//! - `k2 > C`: necessary for exact sliding (on `s = 0` the integral term must follow the
//!   perturbation, `|w_dot| = k2` must cover `|rho_dot|`);
//! - Levant's (1993) sufficient condition `k1^2 >= 4 C (k2 + C) / (k2 - C)`.
//!
//! Proposed gains satisfy both with margin: `k2 = 2 C`, `k1 = 1.1 sqrt(12 C)` (12 C is
//! Levant's bound at `k2 = 2 C`), converted back to the chosen form.
//! For the sign law (Eq. 32) the condition is `v_m >= max|v|`.

use serde::Serialize;

use super::ism::{IsmLaw, SuperTwistingForm};

/// Bounds the guidance needs: on the disturbance and on `F g(x)` along a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerturbationBounds {
    /// `max |v|` (N m).
    pub disturbance_nm: f64,
    /// `max |dv/dt|` (N m/s).
    pub disturbance_rate_nm_per_s: f64,
    /// Range of `F g(x)` along the nominal run.
    pub fg_min: f64,
    /// Largest `F g(x)` along the nominal run.
    pub fg_max: f64,
    /// `max |d(F g)/dt|` along the nominal run (1/s per unit of `F g`).
    pub fg_rate_max: f64,
}

/// Super-twisting gains `alpha` (integral) and `lambda` (proportional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuperTwistingGains {
    /// Integral gain.
    pub alpha: f64,
    /// Proportional gain.
    pub lambda: f64,
}

/// The verdict on a configured sliding-mode law.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainCheck {
    /// What the run shows of the perturbation.
    pub bounds: PerturbationBounds,
    /// The law as configured, in words.
    pub law: String,
    /// Effective gains and perturbation rate in the units of `s` (super-twisting only).
    pub k1: Option<f64>,
    /// Effective integral gain in the units of `s`.
    pub k2: Option<f64>,
    /// Bound `C` on the perturbation rate seen by `s`.
    pub perturbation_rate_c: Option<f64>,
    /// `k2 > C` (super-twisting) or `v_m >= max|v|` (sign law).
    pub necessary_condition_holds: bool,
    /// Levant's sufficient condition (super-twisting only).
    pub levant_condition_holds: Option<bool>,
    /// Gains, in the configured form, that satisfy both conditions with margin.
    pub proposed: Option<SuperTwistingGains>,
}

/// Levant's bound on `k1^2` for `k2 > C`.
pub fn levant_k1_squared(k2: f64, c: f64) -> f64 {
    4.0 * c * (k2 + c) / (k2 - c)
}

impl GainCheck {
    /// Judge `law` against the perturbation bounds `b`, and propose gains if it falls short.
    pub fn assess(law: &IsmLaw, b: PerturbationBounds) -> GainCheck {
        match *law {
            IsmLaw::Sign { v_m, k } => GainCheck {
                bounds: b,
                law: format!("sign law (Eq. 32), v_m = {v_m}, k = {k}"),
                k1: None,
                k2: None,
                perturbation_rate_c: None,
                necessary_condition_holds: v_m >= b.disturbance_nm,
                levant_condition_holds: None,
                proposed: None,
            },
            IsmLaw::SuperTwisting {
                form,
                alpha,
                lambda,
            } => {
                let (scale, c) = match form {
                    SuperTwistingForm::Eq35 => (
                        1.0,
                        b.fg_max.abs() * b.disturbance_rate_nm_per_s
                            + b.fg_rate_max * b.disturbance_nm,
                    ),
                    SuperTwistingForm::Eq34 => (
                        b.fg_min.abs().min(b.fg_max.abs()),
                        b.fg_max.abs().max(b.fg_min.abs()) * b.disturbance_rate_nm_per_s,
                    ),
                };
                let (k1, k2) = (lambda * scale, alpha * scale);
                let necessary = k2 > c;
                let levant = necessary && k1 * k1 >= levant_k1_squared(k2, c);
                let proposed = SuperTwistingGains {
                    alpha: 2.0 * c / scale,
                    lambda: 1.1 * (12.0 * c).sqrt() / scale,
                };
                let name = match form {
                    SuperTwistingForm::Eq34 => "Eq. 34",
                    SuperTwistingForm::Eq35 => "Eq. 35",
                };
                GainCheck {
                    bounds: b,
                    law: format!("super-twisting ({name}), alpha = {alpha}, lambda = {lambda}"),
                    k1: Some(k1),
                    k2: Some(k2),
                    perturbation_rate_c: Some(c),
                    necessary_condition_holds: necessary,
                    levant_condition_holds: Some(levant),
                    proposed: (c > 0.0).then_some(proposed),
                }
            }
        }
    }

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        let b = &self.bounds;
        let mut s = format!(
            "  gain check           {}\n\
             \x20                      |v| <= {:.3} N m, |dv/dt| <= {:.3} N m/s, F g in [{:.3}, {:.3}]\n",
            self.law, b.disturbance_nm, b.disturbance_rate_nm_per_s, b.fg_min, b.fg_max
        );
        match (self.k1, self.k2, self.perturbation_rate_c) {
            (Some(k1), Some(k2), Some(c)) => {
                s.push_str(&format!(
                    "                       in units of s: k1 = {k1:.3}, k2 = {k2:.3}, perturbation rate C = {c:.3}\n\
                     \x20                      k2 > C (necessary for exact sliding): {}\n\
                     \x20                      Levant k1^2 >= 4C(k2+C)/(k2-C) (sufficient): {}\n",
                    yes_no(self.necessary_condition_holds),
                    yes_no(self.levant_condition_holds.unwrap_or(false)),
                ));
                if let Some(p) = self.proposed {
                    s.push_str(&format!(
                        "                       proposed gains for this form: alpha = {:.3}, lambda = {:.3}\n",
                        p.alpha, p.lambda
                    ));
                }
            }
            _ => s.push_str(&format!(
                "                       v_m >= max|v|: {}\n",
                yes_no(self.necessary_condition_holds)
            )),
        }
        s
    }
}

fn yes_no(b: bool) -> &'static str {
    if b { "holds" } else { "VIOLATED" }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_bounds() -> PerturbationBounds {
        PerturbationBounds {
            disturbance_nm: 0.4,
            disturbance_rate_nm_per_s: 0.4 * 2.0 * std::f64::consts::PI,
            fg_min: 7.15,
            fg_max: 7.15,
            fg_rate_max: 0.0,
        }
    }

    #[test]
    fn eq35_with_paper_gains_misses_the_rate_condition() {
        let law = IsmLaw::SuperTwisting {
            form: SuperTwistingForm::Eq35,
            alpha: 5.0,
            lambda: 2.0,
        };
        let check = GainCheck::assess(&law, paper_bounds());
        // C = 7.15 * 2.513 = 17.97 > alpha = 5.
        assert!((check.perturbation_rate_c.unwrap() - 17.97).abs() < 0.01);
        assert!(!check.necessary_condition_holds);
        let p = check.proposed.unwrap();
        let again = GainCheck::assess(
            &IsmLaw::SuperTwisting {
                form: SuperTwistingForm::Eq35,
                alpha: p.alpha,
                lambda: p.lambda,
            },
            paper_bounds(),
        );
        assert!(again.necessary_condition_holds && again.levant_condition_holds.unwrap());
    }

    #[test]
    fn eq34_with_paper_gains_meets_the_rate_condition() {
        let law = IsmLaw::SuperTwisting {
            form: SuperTwistingForm::Eq34,
            alpha: 5.0,
            lambda: 2.0,
        };
        let check = GainCheck::assess(&law, paper_bounds());
        // In torque units the rate bound is 0.4 * 2 pi = 2.51 < alpha = 5.
        assert!(check.necessary_condition_holds);
        // Levant needs lambda^2 >= 4 * 2.513 * 7.513 / (7.15 * 2.487) = 4.25: lambda = 2 is short.
        assert_eq!(check.levant_condition_holds, Some(false));
    }
}
