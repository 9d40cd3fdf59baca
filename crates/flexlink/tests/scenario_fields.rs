//! Every validation error names the dotted key the user wrote, exactly: the controller
//! layers report keys relative to their own table or as scenario keys (`ConfigKey`), and
//! the scenario places them, with no guessing from the spelling (which once gave
//! `estimator.estimator.theta_noise_rad` and `ism.ism.alpha`).

use flexlink::scenario::{Scenario, ScenarioError};

fn field_of(text: &str) -> String {
    match Scenario::from_toml_str(text) {
        Err(ScenarioError::Invalid { field, .. }) => field,
        other => panic!("{text}: expected an invalid field, got {other:?}"),
    }
}

#[test]
fn each_table_names_its_own_keys() {
    let cases = [
        (
            "[estimator]\nkind = \"ekf\"\ntheta_noise_rad = -1.0\n",
            "estimator.theta_noise_rad",
        ),
        (
            "[estimator]\nkind = \"ekf\"\ntorque_noise_nm = 0.0\n",
            "estimator.torque_noise_nm",
        ),
        (
            "[ism]\nkind = \"super-twisting\"\nalpha = -1.0\n",
            "ism.alpha",
        ),
        ("[ism]\nkind = \"sign\"\nk = -1.0\n", "ism.k"),
        (
            "[ism]\nkind = \"super-twisting\"\nf = [0.0, 0.0]\n",
            "ism.f",
        ),
        ("[ism]\nkind = \"sign\"\nalpha = 1.0\n", "ism.alpha"),
        ("[ampc]\nnp = 1\nnc = 2\n", "ampc.np"),
        ("[ampc]\nq_weights = [10.0, -1.0]\n", "ampc.q_weights[1]"),
        ("[ampc]\nr_weight = [1.0, 2.0, 3.0]\n", "ampc.r_weight"),
        ("[reference]\ntheta_rad = nan\n", "reference.theta_rad"),
        ("step_s = 0.0\n", "step_s"),
        ("duration_s = 1e9\n", "duration_s"),
        (
            "initial_state = [2000.0, 0.0, 0.0, 0.0]\n",
            "initial_state[0]",
        ),
        ("[plant]\nmodal_mass = -0.3\n", "plant.modal_mass"),
        ("[model]\nstiffness = -1.0\n", "model.stiffness"),
        ("[controller]\nkind = \"mpc\"\n", "controller.kind"),
        ("[controller]\nkind = \"lqr\"\nkp = 1.0\n", "controller.kp"),
        ("[controller]\nkind = \"pd\"\n[ampc]\nnp = 10\n", "ampc"),
        (
            "[actuator]\ntorque_limit_nm = 0.0\n",
            "actuator.torque_limit_nm",
        ),
        (
            "[[disturbance]]\nkind = \"sine\"\namplitude_nm = 1.0\nfrequency_hz = 1e6\n",
            "disturbance[0].frequency_hz",
        ),
        (
            "[[ampc.constraint]]\noutput = \"tip\"\nmin = 1.0\nmax = 0.0\n",
            "ampc.constraint[0].min",
        ),
    ];
    for (text, want) in cases {
        assert_eq!(field_of(text), want, "{text}");
    }
}

#[test]
fn a_kind_is_one_of_the_listed_kinds() {
    use flexlink::scenario::{ControllerName, KINDS};
    for (kind, name) in ControllerName::ALL.into_iter().zip(KINDS) {
        assert_eq!(kind.name(), name);
        assert_eq!(name.parse::<ControllerName>(), Ok(kind));
    }
    assert!(
        "mpc"
            .parse::<ControllerName>()
            .unwrap_err()
            .contains("\"shaped-pd\"")
    );
}

#[test]
fn parse_errors_speak_of_tables_and_numbers_not_rust_types() {
    let message = |text: &str| match Scenario::from_toml_str(text) {
        Err(ScenarioError::Parse(m)) => m,
        other => panic!("{text}: expected a parse error, got {other:?}"),
    };
    for (text, says) in [
        (
            "[disturbance]\nkind = \"sine\"\namplitude_nm = 1.0\nfrequency_hz = 1.0\n",
            "[[table]]",
        ),
        ("[ampc]\nnp = \"x\"\n", "a whole number"),
        ("[ampc]\nnp = 1.5\n", "a whole number"),
        ("plant = 3\n", "expected a table"),
        ("duration_s = \"a\"\n", "expected a number"),
        ("[ampc]\nq_weights = 3\n", "expected an array"),
    ] {
        let m = message(text);
        assert!(m.contains(says), "{text}: {m}");
        for rust in ["usize", "f64", "struct", "Spec", "sequence", "map,"] {
            assert!(!m.contains(rust), "{text}: `{rust}` in {m}");
        }
    }
}
