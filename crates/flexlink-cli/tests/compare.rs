//! `flexlink compare` and the `[controller]` table as a user meets them: the matrix's
//! files, its determinism, and the errors of bad controller settings.

use std::path::Path;

mod common;
use common::{flexlink, listing, stderr};

fn compare(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["compare", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    flexlink(&args)
}

#[test]
fn the_default_matrix_writes_every_row_the_same_way_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for out in [&a, &b] {
        let o = compare(out, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Same bytes, figures included.
    let files = listing(&a);
    assert_eq!(files, listing(&b));
    for f in &files {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between two runs"
        );
    }
    for f in ["compare.md", "compare.json", "compare.csv", "report.html"] {
        assert!(files.contains(&f.to_string()), "{f} missing: {files:?}");
    }
    assert!(
        files.contains(&"01_nominal_theta.png".to_string()),
        "{files:?}"
    );
    assert!(
        files.contains(&"06_noisy-sensors-ekf_tip.svg".to_string()),
        "{files:?}"
    );

    let rows: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("compare.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 7 * 6, "7 controllers × 6 conditions");
    let kinds: std::collections::BTreeSet<&str> = rows
        .iter()
        .map(|r| r["controller"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds.into_iter().collect::<Vec<_>>(),
        ["ampc", "lqr", "pd", "shaped-pd"]
    );
    for r in rows {
        assert!(r["condition"].is_string());
        assert!(r["error"].is_null(), "{r}");
        for key in [
            "overshoot_pct",
            "settling_time_s",
            "max_abs_q",
            "max_abs_tip_m",
            "rmse_q",
            "max_abs_u",
            "u_total_variation_nm",
            "input_energy_n2m2s",
        ] {
            assert!(r.get(key).is_some(), "{key} missing in {r}");
        }
    }
    // The torque-limited condition holds for every controller.
    for r in rows.iter().filter(|r| r["condition"] == "torque ±1 N m") {
        assert!(r["max_abs_u"].as_f64().unwrap() <= 1.0, "{r}");
    }
    let csv = std::fs::read_to_string(a.join("compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 7 * 6);
    let md = std::fs::read_to_string(a.join("compare.md")).unwrap();
    assert!(md.contains("How each controller was tuned"), "{md}");
}

#[test]
fn user_files_add_rows_and_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let controller = tmp.path().join("my_lqr.toml");
    std::fs::write(
        &controller,
        "name = \"lqr, integral\"\n[controller]\nkind = \"lqr\"\nintegral = true\n",
    )
    .unwrap();
    let condition = tmp.path().join("short.toml");
    std::fs::write(&condition, "name = \"short\"\nduration_s = 1.0\n").unwrap();
    let out = tmp.path().join("out");
    let o = compare(
        &out,
        &[
            "--only",
            "--controller",
            controller.to_str().unwrap(),
            "--condition",
            condition.to_str().unwrap(),
            "--no-plots",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rows: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["label"], "lqr, integral");
    assert_eq!(rows[0]["controller"], "lqr");
    assert_eq!(rows[0]["condition"], "short");
}

#[test]
fn bad_controller_settings_exit_2_naming_the_key() {
    let cases = [
        ("[controller]\nkind = \"mpc\"\n", "controller.kind"),
        ("[controller]\nkind = \"lqr\"\nkp = 1.0\n", "controller.kp"),
        (
            "[controller]\nkind = \"pd\"\nr_weight = 1.0\n",
            "controller.r_weight",
        ),
        (
            "[controller]\nkind = \"pd\"\nshaper = \"zv\"\n",
            "controller.shaper",
        ),
        (
            "[controller]\nkind = \"shaped-pd\"\nshaper = \"zz\"\n",
            "controller.shaper",
        ),
        ("[controller]\nkind = \"pd\"\nkp = 1.0\n", "controller.kd"),
        (
            "[controller]\nkind = \"lqr\"\nq_weights = [1.0, 2.0]\n",
            "controller.q_weights",
        ),
        (
            "[controller]\nkind = \"lqr\"\nq_integral = 3.0\n",
            "controller.q_integral",
        ),
        ("[controller]\nkind = \"lqr\"\n[ampc]\nnp = 100\n", "ampc"),
        (
            "[actuator]\ntorque_limit_nm = 0.0\n",
            "actuator.torque_limit_nm",
        ),
        // Overdamped modes: nothing oscillates, so there is nothing to shape for.
        (
            "[plant]\ndamping_ratio = 3.0\n[controller]\nkind = \"shaped-pd\"\n",
            "controller.shaper",
        ),
    ];
    for (text, key) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let out = tmp.path().join("out");
        let o = flexlink(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(key),
            "{text}: `{}` lacks `{key}`",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"));
        assert!(listing(&out).is_empty());
        // compare refuses the same file as a controller, naming it.
        let o = compare(&out, &["--only", "--controller", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(key),
            "{text}: `{}` lacks `{key}`",
            stderr(&o)
        );
        assert!(listing(&out).is_empty());
    }
}
