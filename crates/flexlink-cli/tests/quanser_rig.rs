//! The shipped rig scenario, as a user runs it: Quanser's link in volts, read by an
//! encoder and the strain gauge, settles its 45° move without exceeding ±10 V.

mod common;
use common::{flexlink, stderr};

#[test]
fn the_quanser_scenario_settles_within_ten_volts() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("q");
    let scenario = format!(
        "{}/../../scenarios/quanser_rfl.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = flexlink(&[
        "run",
        &scenario,
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(" V (total variation"),
        "the input is reported in volts: {text}"
    );

    let mut r = csv::Reader::from_path(out.join("trajectory.csv")).unwrap();
    let header = r.headers().unwrap().clone();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (u, enc, theta) = (col("u_v"), col("y_encoder"), col("theta"));
    col("y_strain");
    col("hub_torque_nm");
    let delta = std::f64::consts::TAU / 4096.0;
    let mut last_theta = 0.0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let v: f64 = rec[u].parse().unwrap();
        assert!(v.abs() <= 10.0, "{v} V exceeds the amplifier's ±10 V");
        let y: f64 = rec[enc].parse().unwrap();
        assert!(((y / delta) - (y / delta).round()).abs() < 1e-9, "{y}");
        last_theta = rec[theta].parse().unwrap();
    }
    let target = std::f64::consts::FRAC_PI_4;
    // Settled: within the 5 % band of the move at the end, and metrics say when.
    assert!((last_theta - target).abs() < 0.05 * target, "{last_theta}");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert!(
        metrics["settling_time_s"].as_f64().unwrap() < 3.0,
        "{metrics}"
    );
}
