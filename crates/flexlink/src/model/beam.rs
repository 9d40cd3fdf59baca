//! Assumed-mode coefficients from the physical parameters of a clamped-free
//! Euler–Bernoulli beam on a rigid hub (the paper's Table 1).
//!
//! Mode shapes: `phi_i(r) = s [cosh(b r) - cos(b r) - sigma (sinh(b r) - sin(b r))]`,
//! `sigma = (cosh bL + cos bL) / (sinh bL + sin bL)`, where `b_i L` are the roots of
//! `1 + cos(bL) cosh(bL) = 0`. With `s = 1` ("classical"), `∫ phi^2 dr = L` and
//! `|phi(L)| = 2`. The integrals are computed by Gauss–Legendre quadrature.

use serde::{Deserialize, Serialize};

use super::{
    ActuatorModel, LinkCoefficients, MAX_MODES, ModeCoefficients, ModelError, TipPayload, invalid,
    require_non_negative, require_positive,
};

/// The scale of the classical mode shape that reproduces the paper's appendix
/// (`rhoA ∫ phi^2 = 0.15 * 1.3621^2 = 0.2783` kg).
pub const APPENDIX_MODE_SCALE: f64 = 1.3621;

/// How the mode shapes are scaled; it changes the meaning (units) of `q_i`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ModeNormalization {
    /// Classical shape times 1.3621: reproduces the paper's appendix.
    #[default]
    Appendix,
    /// Classical shape: `∫ phi^2 dr = L`, tip value `±2`.
    Classical,
    /// `phi_i(L) = 1`: `q_i` is mode `i`'s contribution to the tip deflection (m).
    UnitTip,
}

/// Physical parameters of the link (Table 1 of the paper by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamParameters {
    /// Mass per unit length `rhoA` (kg/m).
    pub rho_a: f64,
    /// Beam length `L` (m).
    pub length_m: f64,
    /// Flexural rigidity `EI` (N m^2).
    pub ei: f64,
    /// Rotary inertia per unit length `rho I` (kg m); kept in `J`, `c_i` and `m_i`.
    pub rho_i: f64,
    /// Motor and hub inertia `I_H` (kg m^2).
    pub hub_inertia: f64,
    /// Motor viscous friction `alpha_m` (N m s/rad).
    pub viscous_friction: f64,
    /// Modal damping ratio, the same for every mode.
    pub damping_ratio: f64,
    /// Number of assumed modes.
    pub modes: usize,
    /// How the mode shapes are scaled.
    pub normalization: ModeNormalization,
    /// Tip payload mass (kg); 0 = none.
    pub tip_mass_kg: f64,
    /// Tip payload rotary inertia about its centre (kg m^2).
    pub tip_inertia_kg_m2: f64,
}

impl Default for BeamParameters {
    fn default() -> Self {
        BeamParameters {
            rho_a: 0.15,
            length_m: 1.0,
            ei: 1.0,
            rho_i: 2700.0 * 1.451e-11,
            hub_inertia: 0.08,
            viscous_friction: 0.95,
            damping_ratio: super::PAPER_DAMPING_RATIO,
            modes: 1,
            normalization: ModeNormalization::Appendix,
            tip_mass_kg: 0.0,
            tip_inertia_kg_m2: 0.0,
        }
    }
}

impl BeamParameters {
    /// Quanser's Rotary Flexible Link (FLEXGAGE) on the SRV02 servo in high gear, from
    /// Quanser's published lab material: a steel link of 0.419 m, 0.065 kg, 20.83 x 0.8128
    /// mm (E = 200 GPa, I = 9.32e-13 m^4, so EI = 0.1864 N m^2), on a hub of
    /// J_eq = 2.08e-3 kg m^2 with B_eq = 0.015 N m s/rad viscous friction, with the
    /// torque at the hub as the input. Its first clamped frequency is 3.49 Hz (the
    /// material reports "about 3 Hz" measured with the hub held); the modal damping ratio
    /// is not published (0.02 here, a light steel strip's order of magnitude: identify it
    /// from the rig's logs). Unit-tip mode shapes: `q_i` is mode i's tip deflection (m).
    pub fn quanser_rfl() -> BeamParameters {
        let (length_m, mass_kg) = (0.419, 0.065);
        let (width_m, thickness_m) = (20.83e-3, 0.8128e-3);
        let second_moment_m4 = 9.32e-13;
        let density = mass_kg / (length_m * width_m * thickness_m);
        BeamParameters {
            rho_a: mass_kg / length_m,
            length_m,
            ei: 200e9 * second_moment_m4,
            rho_i: density * second_moment_m4,
            hub_inertia: 2.08e-3,
            viscous_friction: 0.015,
            damping_ratio: 0.02,
            modes: 1,
            normalization: ModeNormalization::UnitTip,
            tip_mass_kg: 0.0,
            tip_inertia_kg_m2: 0.0,
        }
    }
}

impl BeamParameters {
    /// The inner link (stage 1) of Quanser's 2 DOF Serial Flexible Link, with the
    /// outer stage as its tip load, from Quanser's `config_2dslf.m` (2DSFL courseware,
    /// 2011): a steel strip (E = 30e6 psi = 206.8 GPa) of 3.0 x 0.050 in
    /// (76.2 x 1.27 mm) and 0.202 m from the hub to the load, so EI = 2.690 N m^2 and
    /// Quanser's lumped torsional spring `Ks1 = E w t^3 / (4 L) = 3 EI / L` = 39.96 N
    /// m/rad (their "40"); a harmonic drive of ratio 100 reflects the motor's rotor
    /// (6.28e-6 kg m^2) as 0.0628 kg m^2, with the fixture's 7.36e-4 kg m^2 a hub of
    /// 0.0635 kg m^2, and B11 = 4.0 N m s/rad viscous friction at the drive's output
    /// ("adjusted from open-loop step response"). The outer stage is a 1.578 kg load
    /// of 0.17043 kg m^2 about the joint axis (CAD): 0.1060 kg m^2 about the tip once
    /// its `M L^2` is taken off. Not published: the strip's density (steel's 7850
    /// kg/m^3 here: 0.154 kg of strip) and the modal damping (0.02, as for the RFL).
    /// The input is the torque at the drive's output (the rig's current amplifier
    /// gives `0.75 Kt Kg` = 6.69 N m/A). Unit-tip mode shapes.
    pub fn quanser_2dsfl_stage1() -> BeamParameters {
        let (length_m, width_m, thickness_m): (f64, f64, f64) =
            (0.202, 3.0 * 0.0254, 0.050 * 0.0254);
        let (young_pa, density) = (2.068427e11, 7850.0);
        let second_moment_m4 = width_m * thickness_m.powi(3) / 12.0;
        let (load_kg, load_about_joint_kg_m2) = (1.578, 0.17043);
        BeamParameters {
            rho_a: density * width_m * thickness_m,
            length_m,
            ei: young_pa * second_moment_m4,
            rho_i: density * second_moment_m4,
            hub_inertia: 100.0_f64.powi(2) * 6.28e-6 + 0.00073616,
            viscous_friction: 4.0,
            damping_ratio: 0.02,
            modes: 1,
            normalization: ModeNormalization::UnitTip,
            tip_mass_kg: load_kg,
            tip_inertia_kg_m2: load_about_joint_kg_m2 - load_kg * length_m.powi(2),
        }
    }
}

/// The `i`-th root (0-based) of `1 + cos(x) cosh(x) = 0`.
///
/// Written as `cos x + 1/cosh x = 0`, which has exactly one root in `[i pi, (i+1) pi]`;
/// bisection to full precision.
pub fn clamped_free_root(i: usize) -> f64 {
    let f = |x: f64| x.cos() + 1.0 / x.cosh();
    let pi = std::f64::consts::PI;
    let (mut lo, mut hi) = (i as f64 * pi, (i as f64 + 1.0) * pi);
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == f_lo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The classical clamped-free mode shape with root `bl` on a beam of length `len`.
#[derive(Debug, Clone, Copy)]
pub struct ModeShape {
    beta: f64,
    sigma: f64,
}

impl ModeShape {
    /// The clamped-free mode of eigenvalue `bl = beta L` for a link of length `len`.
    pub fn new(bl: f64, len: f64) -> Self {
        let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
        ModeShape {
            beta: bl / len,
            sigma,
        }
    }

    /// `phi(r)`.
    pub fn value(&self, r: f64) -> f64 {
        let x = self.beta * r;
        x.cosh() - x.cos() - self.sigma * (x.sinh() - x.sin())
    }

    /// `phi'(r)`.
    pub fn slope(&self, r: f64) -> f64 {
        let x = self.beta * r;
        self.beta * (x.sinh() + x.sin() - self.sigma * (x.cosh() - x.cos()))
    }

    /// `phi''(r)`.
    pub fn curvature(&self, r: f64) -> f64 {
        let x = self.beta * r;
        self.beta * self.beta * (x.cosh() + x.cos() - self.sigma * (x.sinh() + x.sin()))
    }
}

/// `∫_0^len f(r) dr` by 8-point Gauss–Legendre on 64 panels (exact far below 1e-12
/// for the smooth, at most `cosh(11 r)`-sized integrands used here).
pub fn integrate(len: f64, f: impl Fn(f64) -> f64) -> f64 {
    const NODES: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const WEIGHTS: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    const PANELS: usize = 64;
    let h = len / PANELS as f64;
    let mut total = 0.0;
    for p in 0..PANELS {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in NODES.iter().zip(WEIGHTS) {
            let d = 0.5 * h * x;
            total += w * (f(mid - d) + f(mid + d));
        }
    }
    0.5 * h * total
}

impl BeamParameters {
    /// Check every parameter is physical (positive, finite).
    pub fn validate(&self) -> Result<(), ModelError> {
        require_positive("rho_a", self.rho_a)?;
        require_positive("length_m", self.length_m)?;
        require_positive("ei", self.ei)?;
        require_non_negative("rho_i", self.rho_i)?;
        require_positive("hub_inertia", self.hub_inertia)?;
        require_non_negative("viscous_friction", self.viscous_friction)?;
        require_non_negative("damping_ratio", self.damping_ratio)?;
        require_non_negative("tip_mass_kg", self.tip_mass_kg)?;
        require_non_negative("tip_inertia_kg_m2", self.tip_inertia_kg_m2)?;
        if self.modes == 0 || self.modes > MAX_MODES {
            return Err(invalid(
                "modes",
                format!(
                    "number of modes must be between 1 and {MAX_MODES}, got {}",
                    self.modes
                ),
            ));
        }
        Ok(())
    }

    /// The parameter whose size overflows the derived coefficients, if any: `J` scales
    /// with `rhoA L^3`, the stiffnesses with `EI / L^3`, the couplings with `rhoA L^2`.
    fn overflowing_parameter(&self) -> Option<&'static str> {
        let l = self.length_m;
        let finite = |v: f64| v.is_finite() && v != 0.0;
        if !(finite(l.powi(5)) && finite(l.powi(-5))) {
            Some("length_m")
        } else if !finite(self.rho_a * l.powi(3)) || !finite(self.rho_a * l.powi(-1)) {
            Some("rho_a")
        } else if !finite(self.ei * l.powi(-5)) || !finite(self.ei * l.powi(3)) {
            Some("ei")
        } else if !(self.rho_i * l.powi(3)).is_finite() {
            Some("rho_i")
        } else {
            None
        }
    }

    /// Clamped-free natural frequency of mode `i` (0-based), `(b_i L)^2 sqrt(EI / (rhoA L^4))`.
    pub fn modal_frequency_rad_s(&self, i: usize) -> f64 {
        let bl = clamped_free_root(i);
        bl * bl * (self.ei / (self.rho_a * self.length_m.powi(4))).sqrt()
    }

    /// Assumed-mode coefficients of this beam.
    pub fn coefficients(&self) -> Result<LinkCoefficients, ModelError> {
        self.validate()?;
        if let Some(name) = self.overflowing_parameter() {
            return Err(invalid(
                name,
                "out of range: the beam's derived inertia, mass or stiffness overflows",
            ));
        }
        let len = self.length_m;
        let scale_of = |shape: &ModeShape| match self.normalization {
            ModeNormalization::Appendix => APPENDIX_MODE_SCALE,
            ModeNormalization::Classical => 1.0,
            ModeNormalization::UnitTip => 1.0 / shape.value(len),
        };
        let shapes: Vec<ModeShape> = (0..self.modes)
            .map(|i| ModeShape::new(clamped_free_root(i), len))
            .collect();
        let mut rotary_cross = [[0.0; MAX_MODES]; MAX_MODES];
        for i in 0..self.modes {
            for j in 0..i {
                let (a, b) = (&shapes[i], &shapes[j]);
                let v = self.rho_i
                    * scale_of(a)
                    * scale_of(b)
                    * integrate(len, |r| a.slope(r) * b.slope(r));
                rotary_cross[i][j] = v;
                rotary_cross[j][i] = v;
            }
        }
        let modes = (0..self.modes)
            .map(|i| {
                let shape = ModeShape::new(clamped_free_root(i), len);
                let tip = shape.value(len);
                let scale = match self.normalization {
                    ModeNormalization::Appendix => APPENDIX_MODE_SCALE,
                    ModeNormalization::Classical => 1.0,
                    ModeNormalization::UnitTip => 1.0 / tip,
                };
                let int_phi2 = integrate(len, |r| shape.value(r).powi(2));
                let int_slope2 = integrate(len, |r| shape.slope(r).powi(2));
                let int_curv2 = integrate(len, |r| shape.curvature(r).powi(2));
                let int_r_phi = integrate(len, |r| r * shape.value(r));
                ModeCoefficients {
                    coupling: scale * (self.rho_a * int_r_phi + self.rho_i * tip),
                    modal_mass: scale * scale * (self.rho_a * int_phi2 + self.rho_i * int_slope2),
                    stiffness: scale * scale * self.ei * int_curv2,
                    damping_ratio: self.damping_ratio,
                    tip_shape: scale * tip,
                    tip_slope: scale * shape.slope(len),
                    base_curvature: scale * shape.curvature(0.0),
                }
            })
            .collect();
        Ok(LinkCoefficients {
            rigid_inertia: self.hub_inertia + self.rho_a * len.powi(3) / 3.0 + self.rho_i * len,
            viscous_friction: self.viscous_friction,
            coulomb_friction_nm: 0.0,
            modes,
            payload: TipPayload {
                mass_kg: self.tip_mass_kg,
                inertia_kg_m2: self.tip_inertia_kg_m2,
                lever_m: len,
            },
            actuator: super::ActuatorModel::TORQUE,
            rotary_cross,
        })
    }
}

impl LinkCoefficients {
    /// The paper's appendix (one mode), with the symmetric mass matrix
    /// (`M12 = M21 = 0.1162`; the printed 0.1163 is a rounding slip) and the
    /// modal damping ratio `damping_ratio`, which the paper does not give.
    pub fn paper(damping_ratio: f64) -> Self {
        // The appendix shape is the classical clamped-free mode times 1.3621 on L = 1 m.
        let shape = ModeShape::new(clamped_free_root(0), 1.0);
        let scale = APPENDIX_MODE_SCALE;
        LinkCoefficients {
            rigid_inertia: 0.13,
            viscous_friction: 0.95,
            coulomb_friction_nm: 0.0,
            modes: vec![ModeCoefficients {
                coupling: 0.1162,
                modal_mass: 0.2783,
                stiffness: 22.94,
                damping_ratio,
                tip_shape: scale * shape.value(1.0),
                tip_slope: scale * shape.slope(1.0),
                base_curvature: scale * shape.curvature(0.0),
            }],
            payload: TipPayload {
                lever_m: 1.0,
                ..TipPayload::default()
            },
            actuator: ActuatorModel::TORQUE,
            rotary_cross: [[0.0; MAX_MODES]; MAX_MODES],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_match_tabulated_values() {
        // Tabulated clamped-free eigenvalues (e.g. Blevins, Formulas for natural frequency).
        let table = [
            1.875_104_07,
            4.694_091_13,
            7.854_757_44,
            10.995_540_7,
            14.137_168_4,
        ];
        for (i, b) in table.iter().enumerate() {
            assert!((clamped_free_root(i) - b).abs() < 1e-7, "root {i}");
        }
    }

    #[test]
    fn classical_shape_integrals_are_analytic() {
        // For the classical shape: ∫phi^2 = L and, since phi'''' = b^4 phi with
        // clamped-free boundary terms vanishing, ∫phi''^2 = b^4 L.
        for i in 0..MAX_MODES {
            let len = 0.8;
            let bl = clamped_free_root(i);
            let s = ModeShape::new(bl, len);
            let beta = bl / len;
            let phi2 = integrate(len, |r| s.value(r).powi(2));
            let curv2 = integrate(len, |r| s.curvature(r).powi(2));
            assert!((phi2 - len).abs() < 1e-9 * len, "mode {i}: {phi2}");
            assert!(
                (curv2 / (beta.powi(4) * len) - 1.0).abs() < 1e-9,
                "mode {i}"
            );
            assert!((s.value(len).abs() - 2.0).abs() < 1e-9, "mode {i} tip");
        }
    }
}
