//! The link's coefficients by name: one table (scenario key, unit, meaning, per mode or
//! not) that the scenario format, the FMI parameters and the docs read, and access to
//! each by that name.

use super::LinkCoefficients;

/// One settable coefficient of the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coefficient {
    /// `J` (kg m^2).
    RigidInertia,
    /// `alpha_m` (N m s/rad).
    ViscousFriction,
    /// Coulomb friction at the hub `tau_c` (N m).
    CoulombFriction,
    /// A mode's coupling `c_i` (kg m).
    Coupling,
    /// A mode's modal mass `m_i` (kg).
    ModalMass,
    /// A mode's stiffness `k_i` (N/m).
    Stiffness,
    /// A mode's damping ratio `xi_i`.
    DampingRatio,
    /// The tip payload's mass (kg).
    TipMass,
    /// The tip payload's rotary inertia (kg m^2).
    TipInertia,
}

/// What the table says of a coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoefficientInfo {
    /// The coefficient.
    pub coefficient: Coefficient,
    /// Its key in `[plant]` / `[model]` and its FMI parameter's name (suffixed per mode).
    pub key: &'static str,
    /// Its unit, as FMI writes units (`kg.m2`), or `""` for a pure number.
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
    /// One value per mode (an array key), or one for the link.
    pub per_mode: bool,
}

/// Every coefficient, in the order the FMI unit and `flexlink check` list them.
pub const COEFFICIENTS: [CoefficientInfo; 9] = [
    CoefficientInfo {
        coefficient: Coefficient::RigidInertia,
        key: "rigid_inertia",
        unit: "kg.m2",
        meaning: "rigid-body inertia J",
        per_mode: false,
    },
    CoefficientInfo {
        coefficient: Coefficient::ViscousFriction,
        key: "viscous_friction",
        unit: "N.m.s/rad",
        meaning: "motor viscous friction alpha_m",
        per_mode: false,
    },
    CoefficientInfo {
        coefficient: Coefficient::Coupling,
        key: "coupling",
        unit: "kg.m",
        meaning: "rigid/flexible coupling",
        per_mode: true,
    },
    CoefficientInfo {
        coefficient: Coefficient::ModalMass,
        key: "modal_mass",
        unit: "kg",
        meaning: "modal mass",
        per_mode: true,
    },
    CoefficientInfo {
        coefficient: Coefficient::Stiffness,
        key: "stiffness",
        unit: "N/m",
        meaning: "modal stiffness",
        per_mode: true,
    },
    CoefficientInfo {
        coefficient: Coefficient::DampingRatio,
        key: "damping_ratio",
        unit: "",
        meaning: "modal damping ratio",
        per_mode: true,
    },
    CoefficientInfo {
        coefficient: Coefficient::TipMass,
        key: "tip_mass_kg",
        unit: "kg",
        meaning: "tip payload mass",
        per_mode: false,
    },
    CoefficientInfo {
        coefficient: Coefficient::TipInertia,
        key: "tip_inertia_kg_m2",
        unit: "kg.m2",
        meaning: "tip payload rotary inertia",
        per_mode: false,
    },
    CoefficientInfo {
        coefficient: Coefficient::CoulombFriction,
        key: "coulomb_friction_nm",
        unit: "N.m",
        meaning: "Coulomb friction at the hub",
        per_mode: false,
    },
];

impl Coefficient {
    /// Its row of [`COEFFICIENTS`].
    pub fn info(self) -> &'static CoefficientInfo {
        COEFFICIENTS
            .iter()
            .find(|c| c.coefficient == self)
            .expect("every coefficient has a row")
    }
}

impl LinkCoefficients {
    /// A mutable reference to coefficient `c` (of mode `mode`, 0-based, for the
    /// per-mode ones); `None` for a mode the link does not have.
    pub fn slot(&mut self, c: Coefficient, mode: usize) -> Option<&mut f64> {
        Some(match c {
            Coefficient::RigidInertia => &mut self.rigid_inertia,
            Coefficient::ViscousFriction => &mut self.viscous_friction,
            Coefficient::CoulombFriction => &mut self.coulomb_friction_nm,
            Coefficient::TipMass => &mut self.payload.mass_kg,
            Coefficient::TipInertia => &mut self.payload.inertia_kg_m2,
            Coefficient::Coupling => &mut self.modes.get_mut(mode)?.coupling,
            Coefficient::ModalMass => &mut self.modes.get_mut(mode)?.modal_mass,
            Coefficient::Stiffness => &mut self.modes.get_mut(mode)?.stiffness,
            Coefficient::DampingRatio => &mut self.modes.get_mut(mode)?.damping_ratio,
        })
    }

    /// Coefficient `c` (of mode `mode` for the per-mode ones).
    pub fn value(&self, c: Coefficient, mode: usize) -> Option<f64> {
        Some(match c {
            Coefficient::RigidInertia => self.rigid_inertia,
            Coefficient::ViscousFriction => self.viscous_friction,
            Coefficient::CoulombFriction => self.coulomb_friction_nm,
            Coefficient::TipMass => self.payload.mass_kg,
            Coefficient::TipInertia => self.payload.inertia_kg_m2,
            Coefficient::Coupling => self.modes.get(mode)?.coupling,
            Coefficient::ModalMass => self.modes.get(mode)?.modal_mass,
            Coefficient::Stiffness => self.modes.get(mode)?.stiffness,
            Coefficient::DampingRatio => self.modes.get(mode)?.damping_ratio,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_coefficient_reads_and_writes_its_own_field() {
        let base = LinkCoefficients::paper(0.045);
        for info in COEFFICIENTS {
            let mut c = base.clone();
            let before = c.value(info.coefficient, 0).unwrap();
            *c.slot(info.coefficient, 0).unwrap() = before + 1.0;
            // Exactly one field changed, by one.
            let changed: Vec<&str> = COEFFICIENTS
                .iter()
                .filter(|o| c.value(o.coefficient, 0) != base.value(o.coefficient, 0))
                .map(|o| o.key)
                .collect();
            assert_eq!(changed, [info.key]);
            assert_eq!(info.coefficient.info().key, info.key);
        }
        assert_eq!(base.value(Coefficient::Stiffness, 1), None);
        assert_eq!(
            base.value(Coefficient::RigidInertia, 7),
            Some(base.rigid_inertia)
        );
    }
}
