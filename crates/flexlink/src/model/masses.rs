//! The payload's share of a flexible link's mass matrices, from its coefficients.

use super::MAX_MODES;
use super::link_coefficients::LinkCoefficients;

type ModeMatrix = [[f64; MAX_MODES]; MAX_MODES];

/// The payload's share of the mass matrices: `c'`, `G` and `Mq`.
pub(super) struct Masses {
    pub(super) coupling: [f64; MAX_MODES],
    pub(super) transverse: ModeMatrix,
    pub(super) modal_mass: ModeMatrix,
}

impl Masses {
    pub(super) fn of(coeffs: &LinkCoefficients) -> Masses {
        let payload = coeffs.payload;
        let (mt, jt, lever) = (payload.mass_kg, payload.inertia_kg_m2, payload.lever_m);
        let modes = &coeffs.modes;
        let n = modes.len();
        let mut coupling = [0.0; MAX_MODES];
        let mut transverse = [[0.0; MAX_MODES]; MAX_MODES];
        let mut modal_mass = [[0.0; MAX_MODES]; MAX_MODES];
        for i in 0..n {
            coupling[i] =
                modes[i].coupling + mt * lever * modes[i].tip_shape + jt * modes[i].tip_slope;
            for j in 0..n {
                let diagonal = if i == j { modes[i].modal_mass } else { 0.0 };
                transverse[i][j] = diagonal + mt * modes[i].tip_shape * modes[j].tip_shape;
                // The rotary inertia moves with the slope, not the deflection: Mq, not G.
                let rotary = if i == j {
                    0.0
                } else {
                    coeffs.rotary_cross[i][j]
                };
                modal_mass[i][j] =
                    transverse[i][j] + jt * modes[i].tip_slope * modes[j].tip_slope + rotary;
            }
        }
        Masses {
            coupling,
            transverse,
            modal_mass,
        }
    }
}

impl Masses {
    /// `Mq^-1 c'` and `c' Mq^-1 c'` (the coupling's share of the hub inertia).
    pub(super) fn coupling_through(
        &self,
        modal_inverse: &ModeMatrix,
        n: usize,
    ) -> ([f64; MAX_MODES], f64) {
        let mut inverse_c = [0.0; MAX_MODES];
        let mut share = 0.0;
        for i in 0..n {
            inverse_c[i] = (0..n).map(|j| modal_inverse[i][j] * self.coupling[j]).sum();
            share += self.coupling[i] * inverse_c[i];
        }
        (inverse_c, share)
    }
}
