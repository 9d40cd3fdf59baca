//! The `[plant]` table (the simulated plant) and `[model]` (the controller's model,
//! which inherits every key it does not set from `[plant]`).

use serde::Deserialize;

use super::error::{ScenarioError, invalid, model_error};
use super::one_or_many::OneOrMany;
use crate::model::{
    BeamParameters, FlexibleLink, LinkCoefficients, ModeNormalization, PAPER_DAMPING_RATIO,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Preset {
    Paper,
    Beam,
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

    pub(super) fn build(&self, table: &str) -> Result<FlexibleLink, ScenarioError> {
        let preset = self.preset.unwrap_or(Preset::Paper);
        let mut coeffs = match preset {
            Preset::Paper => {
                if self.beam.is_some() {
                    return Err(invalid(
                        format!("{table}.beam"),
                        "a beam table needs preset = \"beam\"",
                    ));
                }
                LinkCoefficients::paper(PAPER_DAMPING_RATIO)
            }
            Preset::Beam => {
                let spec = self.beam.clone().unwrap_or_default();
                let d = BeamParameters::default();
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
        if let Some(v) = self.viscous_friction {
            coeffs.viscous_friction = v;
        }
        if let Some(v) = self.rigid_inertia {
            coeffs.rigid_inertia = v;
        }
        if let Some(v) = self.tip_mass_kg {
            coeffs.payload.mass_kg = v;
        }
        if let Some(v) = self.tip_inertia_kg_m2 {
            coeffs.payload.inertia_kg_m2 = v;
        }
        let per_mode = |key: &str, value: &Option<OneOrMany>, broadcast: bool| {
            let field = format!("{table}.{key}");
            match value {
                None => Ok(None),
                Some(OneOrMany::One(v)) if broadcast || n == 1 => Ok(Some(vec![*v; n])),
                Some(OneOrMany::One(_)) => Err(invalid(
                    field,
                    format!("the model has {n} modes: give an array of {n} values"),
                )),
                Some(OneOrMany::Many(vs)) if vs.len() == n => Ok(Some(vs.clone())),
                Some(OneOrMany::Many(vs)) => Err(invalid(
                    field,
                    format!("expected {n} values (one per mode), got {}", vs.len()),
                )),
            }
        };
        let overrides = [
            per_mode("damping_ratio", &self.damping_ratio, true)?,
            per_mode("coupling", &self.coupling, false)?,
            per_mode("modal_mass", &self.modal_mass, false)?,
            per_mode("stiffness", &self.stiffness, false)?,
        ];
        for (i, mode) in coeffs.modes.iter_mut().enumerate() {
            let slots = [
                &mut mode.damping_ratio,
                &mut mode.coupling,
                &mut mode.modal_mass,
                &mut mode.stiffness,
            ];
            for (slot, value) in slots.into_iter().zip(&overrides) {
                if let Some(vs) = value {
                    *slot = vs[i];
                }
            }
        }
        FlexibleLink::new(coeffs).map_err(|e| model_error(table, e))
    }
}
