//! The `[plant]` table (the simulated plant) and `[model]` (the controller's model,
//! which inherits every key it does not set from `[plant]`).

use serde::Deserialize;

use super::error::{ScenarioError, invalid, model_error};
use super::one_or_many::OneOrMany;
use crate::model::{
    BeamParameters, COEFFICIENTS, Coefficient, FlexibleLink, LinkCoefficients, ModeNormalization,
    PAPER_DAMPING_RATIO,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Preset {
    /// The paper's appendix (one mode).
    Paper,
    /// Table 1's beam, any number of modes.
    Beam,
    /// Quanser's Rotary Flexible Link on the SRV02 (`BeamParameters::quanser_rfl`).
    QuanserRfl,
    /// The inner link of Quanser's 2 DOF Serial Flexible Link, the outer stage its
    /// tip load (`BeamParameters::quanser_2dsfl_stage1`).
    #[serde(rename = "quanser-2dsfl-stage1")]
    Quanser2dsflStage1,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct BeamSpec {
    pub(super) rho_a: Option<f64>,
    pub(super) length_m: Option<f64>,
    pub(super) ei: Option<f64>,
    pub(super) rho_i: Option<f64>,
    pub(super) hub_inertia: Option<f64>,
    pub(super) modes: Option<usize>,
    pub(super) normalization: Option<ModeNormalization>,
}

impl BeamSpec {
    pub(super) fn overlay(self, base: BeamSpec) -> BeamSpec {
        BeamSpec {
            rho_a: self.rho_a.or(base.rho_a),
            length_m: self.length_m.or(base.length_m),
            ei: self.ei.or(base.ei),
            rho_i: self.rho_i.or(base.rho_i),
            hub_inertia: self.hub_inertia.or(base.hub_inertia),
            modes: self.modes.or(base.modes),
            normalization: self.normalization.or(base.normalization),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlantSpec {
    pub(super) preset: Option<Preset>,
    pub(super) damping_ratio: Option<OneOrMany>,
    pub(super) viscous_friction: Option<f64>,
    pub(super) coulomb_friction_nm: Option<f64>,
    pub(super) rigid_inertia: Option<f64>,
    pub(super) coupling: Option<OneOrMany>,
    pub(super) modal_mass: Option<OneOrMany>,
    pub(super) stiffness: Option<OneOrMany>,
    pub(super) tip_mass_kg: Option<f64>,
    tip_inertia_kg_m2: Option<f64>,
    pub(super) beam: Option<BeamSpec>,
}

impl PlantSpec {
    /// `self`'s keys over `base`'s: how `[model]` inherits from `[plant]`.
    pub(super) fn overlay(self, base: &PlantSpec) -> PlantSpec {
        let base = base.clone();
        PlantSpec {
            preset: self.preset.or(base.preset),
            damping_ratio: self.damping_ratio.or(base.damping_ratio),
            viscous_friction: self.viscous_friction.or(base.viscous_friction),
            coulomb_friction_nm: self.coulomb_friction_nm.or(base.coulomb_friction_nm),
            rigid_inertia: self.rigid_inertia.or(base.rigid_inertia),
            coupling: self.coupling.or(base.coupling),
            modal_mass: self.modal_mass.or(base.modal_mass),
            stiffness: self.stiffness.or(base.stiffness),
            tip_mass_kg: self.tip_mass_kg.or(base.tip_mass_kg),
            tip_inertia_kg_m2: self.tip_inertia_kg_m2.or(base.tip_inertia_kg_m2),
            beam: match (self.beam, base.beam) {
                (Some(own), Some(inherited)) => Some(own.overlay(inherited)),
                (own, inherited) => own.or(inherited),
            },
        }
    }

    /// The value the table gives coefficient `c`, if any.
    fn given(&self, c: Coefficient) -> Option<OneOrMany> {
        let one = |v: Option<f64>| v.map(OneOrMany::One);
        match c {
            Coefficient::RigidInertia => one(self.rigid_inertia),
            Coefficient::ViscousFriction => one(self.viscous_friction),
            Coefficient::CoulombFriction => one(self.coulomb_friction_nm),
            Coefficient::TipMass => one(self.tip_mass_kg),
            Coefficient::TipInertia => one(self.tip_inertia_kg_m2),
            Coefficient::Coupling => self.coupling.clone(),
            Coefficient::ModalMass => self.modal_mass.clone(),
            Coefficient::Stiffness => self.stiffness.clone(),
            Coefficient::DampingRatio => self.damping_ratio.clone(),
        }
    }

    pub(super) fn build(&self, table: &str) -> Result<FlexibleLink, ScenarioError> {
        let preset = self.preset.unwrap_or(Preset::Paper);
        let mut coeffs = match preset {
            Preset::Paper => {
                if self.beam.is_some() {
                    return Err(invalid(
                        format!("{table}.beam"),
                        "a beam table needs preset = \"beam\", \"quanser-rfl\" or \
                         \"quanser-2dsfl-stage1\"",
                    ));
                }
                LinkCoefficients::paper(PAPER_DAMPING_RATIO)
            }
            Preset::Beam | Preset::QuanserRfl | Preset::Quanser2dsflStage1 => {
                let spec = self.beam.clone().unwrap_or_default();
                let d = match preset {
                    Preset::QuanserRfl => BeamParameters::quanser_rfl(),
                    Preset::Quanser2dsflStage1 => BeamParameters::quanser_2dsfl_stage1(),
                    _ => BeamParameters::default(),
                };
                let beam = BeamParameters {
                    rho_a: spec.rho_a.unwrap_or(d.rho_a),
                    length_m: spec.length_m.unwrap_or(d.length_m),
                    ei: spec.ei.unwrap_or(d.ei),
                    rho_i: spec.rho_i.unwrap_or(d.rho_i),
                    hub_inertia: spec.hub_inertia.unwrap_or(d.hub_inertia),
                    modes: spec.modes.unwrap_or(d.modes),
                    normalization: spec.normalization.unwrap_or(d.normalization),
                    ..d
                };
                beam.coefficients()
                    .map_err(|e| model_error(&format!("{table}.beam"), e))?
            }
        };
        let n = coeffs.modes.len();
        for info in COEFFICIENTS {
            let field = || format!("{table}.{}", info.key);
            // A per-mode key takes one value per mode; one value is broadcast for the
            // damping ratio (the same for every mode is the usual assumption) or a
            // one-mode link only.
            let values = match self.given(info.coefficient) {
                None => continue,
                Some(OneOrMany::One(v)) if !info.per_mode => vec![v],
                Some(OneOrMany::One(v))
                    if info.coefficient == Coefficient::DampingRatio || n == 1 =>
                {
                    vec![v; n]
                }
                Some(OneOrMany::One(_)) => {
                    return Err(invalid(
                        field(),
                        format!("the model has {n} modes: give an array of {n} values"),
                    ));
                }
                Some(OneOrMany::Many(vs)) if info.per_mode && vs.len() == n => vs,
                Some(OneOrMany::Many(vs)) => {
                    return Err(invalid(
                        field(),
                        format!("expected {n} values (one per mode), got {}", vs.len()),
                    ));
                }
            };
            for (mode, v) in values.into_iter().enumerate() {
                if let Some(slot) = coeffs.slot(info.coefficient, mode) {
                    *slot = v;
                }
            }
        }
        FlexibleLink::new(coeffs).map_err(|e| model_error(table, e))
    }
}
