//! The unit of a numeric scenario key, for reports of fitted or tuned values: the
//! units docs/scenario.md gives, one entry per key (no guessing from names).

/// Every numeric key `identify` and `tune` may move, with its unit (`"1"`: a pure
/// number). `[model]` keys have the `[plant]` key's unit.
const UNITS: &[(&str, &str)] = &[
    ("duration_s", "s"),
    ("step_s", "s"),
    ("plant.damping_ratio", "1"),
    ("plant.viscous_friction", "N m s/rad"),
    ("plant.coulomb_friction_nm", "N m"),
    ("plant.rigid_inertia", "kg m^2"),
    ("plant.coupling", "kg m"),
    ("plant.modal_mass", "kg"),
    ("plant.stiffness", "N/m"),
    ("plant.tip_mass_kg", "kg"),
    ("plant.tip_inertia_kg_m2", "kg m^2"),
    ("plant.beam.rho_a", "kg/m"),
    ("plant.beam.length_m", "m"),
    ("plant.beam.ei", "N m^2"),
    ("plant.beam.rho_i", "kg m"),
    ("plant.beam.hub_inertia", "kg m^2"),
    ("actuator.torque_limit_nm", "N m"),
    ("actuator.resistance_ohm", "ohm"),
    ("actuator.torque_constant_nm_per_a", "N m/A"),
    ("actuator.back_emf_v_s_per_rad", "V s/rad"),
    ("actuator.gear_ratio", "1"),
    ("actuator.gear_efficiency", "1"),
    ("actuator.motor_efficiency", "1"),
    ("actuator.rotor_inertia_kg_m2", "kg m^2"),
    ("actuator.voltage_limit_v", "V"),
    ("actuator.dead_zone_v", "V"),
    ("sensors.encoder.noise_rad", "rad"),
    ("sensors.strain.thickness_m", "m"),
    ("sensors.tip.noise_m", "m"),
    ("sensors.tachometer.noise_rad_s", "rad/s"),
    ("estimator.torque_noise_nm", "N m"),
    ("estimator.cutoff_hz", "Hz"),
    ("estimator.damping", "1"),
    ("ampc.np", "samples"),
    ("ampc.nc", "samples"),
    ("ampc.q_weights", "1"),
    ("ampc.r_weight", "1"),
    ("ampc.u_min_nm", "N m"),
    ("ampc.u_max_nm", "N m"),
    ("ampc.du_max_nm", "N m"),
    ("controller.delay_samples", "samples"),
    ("controller.command_filter_hz", "Hz"),
    ("controller.kp", "N m/rad"),
    ("controller.kd", "N m s/rad"),
    ("controller.k_strain", "N m/m"),
    ("controller.bandwidth_rad_s", "rad/s"),
    ("ism.alpha", "1"),
    ("ism.lambda", "1"),
    ("ism.v_m", "N m"),
    ("ism.k", "1"),
];

/// The unit of `key` (`plant.stiffness[0]`, `model.beam.ei`), if it is a known numeric
/// key. The strain gauge's gain, offset and noise are in the reading's unit, which
/// `sensors.strain.units` chooses: they have none here.
pub fn unit_of_key(key: &str) -> Option<&'static str> {
    let base = key.split('[').next().unwrap_or(key);
    let base = match base.strip_prefix("model.") {
        Some(rest) => format!("plant.{rest}"),
        None => base.to_string(),
    };
    UNITS.iter().find(|(k, _)| *k == base).map(|(_, u)| *u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_with_indices_and_model_keys_have_the_plant_units() {
        assert_eq!(unit_of_key("plant.stiffness[1]"), Some("N/m"));
        assert_eq!(unit_of_key("model.beam.ei"), Some("N m^2"));
        assert_eq!(unit_of_key("sensors.strain.gain"), None);
        assert_eq!(unit_of_key("plant.nonsense"), None);
    }

    #[test]
    fn every_unit_is_the_one_docs_scenario_gives() {
        // The scenario reference states each key's unit in its row; a key listed here
        // must appear there (its unit in parentheses, or a pure number).
        let doc = include_str!("../../../../docs/scenario.md");
        for (key, unit) in UNITS {
            let leaf = key.rsplit('.').next().unwrap();
            // The key's own row: its name in the first or second cell (tables of
            // sub-tables put the table's name first; `kp`, `kd` share one).
            let own = format!("`{leaf}`");
            let row = doc
                .lines()
                .find(|l| {
                    l.split('|')
                        .skip(1)
                        .take(2)
                        .any(|c| c.trim().split(", ").any(|name| name == own))
                })
                .unwrap_or_else(|| panic!("{key}: no row in docs/scenario.md"));
            let stated = row.contains(&format!("({unit})"))
                || row.contains(&format!("({unit},"))
                || ["1", "samples"].contains(unit)
                || row.contains(&format!(" {unit}"));
            assert!(stated, "{key}: `{unit}` not in its row: {row}");
        }
    }
}
