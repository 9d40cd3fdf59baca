//! A tuning whose runs are handed out in batches (as the Python door does to a Dask
//! cluster) is the same search as the local one: the same history, best and tuned
//! scenario for the same seed, whichever order the batch's runs are computed in; a
//! runner that loses runs stops the search with an error instead of a wrong answer.

use flexlink::tune::{Problem, Run, TuneError, TuneSpec, run_condition, tune, tune_batched};

fn problem() -> Problem {
    let path = format!(
        "{}/../../scenarios/paper_case3.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = format!(
        r#"
scenario = {path:?}
[[param]]
key = "ampc.q_weights[1]"
range = [10.0, 1e6]
scale = "log"
[[param]]
key = "ampc.np"
range = [20, 200]
[[objective]]
metric = "max_abs_tip_m"
over = "max"
[[constraint]]
metric = "overshoot_pct"
max = 1.0
[conditions]
builtin = ["nominal", "torque-limit"]
"#
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tune.toml");
    std::fs::write(&file, text).unwrap();
    let mut spec = TuneSpec::read(&file).unwrap();
    // Shorter runs: the equality does not need the paper's 10 s.
    spec.scenario_table
        .insert("duration_s".into(), toml::Value::Float(1.5));
    Problem::new(spec).unwrap()
}

#[test]
fn batches_computed_backwards_give_the_local_search() {
    let p = problem();
    let local = tune(&p, 18, 7, &|| {}).unwrap();
    let backwards = |ts: &[toml::Table]| -> Result<Vec<Run>, String> {
        let mut m: Vec<Run> = ts.iter().rev().map(run_condition).collect();
        m.reverse();
        Ok(m)
    };
    let batched = tune_batched(&p, 18, 7, &backwards, &|| {}).unwrap();
    assert_eq!(local.history.len(), 18, "three generations of 6");
    let key = |h: &[flexlink::tune::Evaluation]| {
        h.iter()
            .map(|e| (e.params.clone(), e.objective.to_bits(), e.feasible))
            .collect::<Vec<_>>()
    };
    assert_eq!(key(&local.history), key(&batched.history));
    assert_eq!(local.best.evaluation.params, batched.best.evaluation.params);
    assert_eq!(local.table, batched.table);
    assert_eq!(local.nearby, batched.nearby);
    // A smooth problem: the points a part in a billion beside the best are as feasible
    // and as good (the tip moves by ~1e-8 of itself there; 1e-6 leaves a hundredfold).
    let n = &local.nearby;
    assert_eq!(n.points, flexlink::tune::NEARBY_POINTS);
    if local.best.evaluation.feasible {
        assert_eq!(n.feasible, n.points, "{:?}", n.reasons);
    }
    let best = local.best.evaluation.objective;
    for o in [n.objective_min, n.objective_max] {
        assert!((o - best).abs() <= 1e-6 * best.abs(), "{o} vs {best}");
    }
    // The search moved: not every candidate is the start.
    assert!(
        local
            .history
            .iter()
            .any(|e| e.params != local.start.evaluation.params)
    );
}

/// A stand-in for a closed loop whose metrics scatter between runs a few ulps apart (a
/// stuck hub, a quantized encoder): the overshoot and the tip are pseudo-random in the
/// bits of the parameters, and one run in eight meets the overshoot bound.
fn scattering_runner(ts: &[toml::Table]) -> Result<Vec<Run>, String> {
    let base = run_condition(&ts[0])?;
    Ok(ts
        .iter()
        .map(|t| {
            let q = t["ampc"]["q_weights"][1].as_float().unwrap_or(0.0);
            // SplitMix64 of the parameter's bits: neighbours get unrelated values.
            let mut z = q.to_bits().wrapping_add(0x9e37_79b9_7f4a_7c15);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            let uniform = |bits: u64| (bits >> 11) as f64 / (1u64 << 53) as f64;
            let mut m = base;
            m.overshoot_pct = Some(8.0 * uniform(z));
            m.max_abs_tip_m = 0.01 + 0.01 * uniform(z.rotate_left(17));
            Ok(m)
        })
        .collect())
}

#[test]
fn a_lucky_best_is_told_apart_by_its_neighbours() {
    let p = problem();
    let tuned = tune_batched(&p, 60, 3, &scattering_runner, &|| {}).unwrap();
    // Among 60 candidates some met the bound by luck, and the best is one of them...
    assert!(
        tuned.best.evaluation.feasible,
        "{:?}",
        tuned.best.evaluation
    );
    // ...which its neighbours, a few ulps away, do not share (each is feasible with
    // probability 1/8: all four by chance once in 4096).
    let n = &tuned.nearby;
    assert!(n.feasible < n.points, "{n:?}");
    assert!(
        n.reasons.iter().all(|r| r.contains("overshoot_pct")),
        "{n:?}"
    );
}

#[test]
fn a_runner_that_loses_runs_stops_the_search() {
    let p = problem();
    let lossy = |ts: &[toml::Table]| -> Result<Vec<Run>, String> {
        Ok(ts.iter().skip(1).map(run_condition).collect())
    };
    match tune_batched(&p, 6, 1, &lossy, &|| {}) {
        Err(TuneError::Evaluation(m)) => assert!(m.contains("results for"), "{m}"),
        other => panic!(
            "expected an evaluation error, got {:?}",
            other.map(|t| t.best.evaluation)
        ),
    }
    let failing = |_: &[toml::Table]| -> Result<Vec<Run>, String> { Err("cluster gone".into()) };
    assert!(matches!(
        tune_batched(&p, 6, 1, &failing, &|| {}),
        Err(TuneError::Evaluation(m)) if m == "cluster gone"
    ));
}

fn one_parameter(objectives: &str) -> Problem {
    let path = format!(
        "{}/../../scenarios/paper_case3.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = format!(
        "scenario = {path:?}\nduration_s = 0\n[[param]]\nkey = \"ampc.r_weight\"\nrange = [0.01, 100.0]\nscale = \"log\"\n{objectives}"
    );
    let text = text.replace("duration_s = 0\n", "");
    let mut spec = TuneSpec::parse(&text, None, "spec").unwrap();
    spec.scenario_table
        .insert("duration_s".into(), toml::Value::Float(4.0));
    Problem::new(spec).unwrap()
}

/// R against the worst tip plus 0.02 s⁻¹ times the settling time: an interior optimum
/// near R = 4 (vibration against speed); below R = 0.2 the loop does not settle in 4 s
/// and every candidate fails.
#[test]
fn a_one_parameter_search_finds_the_fine_grids_optimum() {
    let p = one_parameter(
        "[[objective]]\nmetric = \"max_abs_tip_m\"\n[[objective]]\nmetric = \"settling_time_s\"\nweight = 0.02\n",
    );
    let n = 200;
    let grid: Vec<f64> = (0..=n)
        .map(|i| p.judge(&[i as f64 / n as f64], 0.0).evaluation.objective)
        .collect();
    let (k, f_grid) = grid
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    // The grid knows its optimum only to within a cell: the change to a neighbour.
    let cell = [k.saturating_sub(1), (k + 1).min(n)]
        .iter()
        .map(|&j| (grid[j] - f_grid).abs())
        .fold(0.0, f64::max);
    let tuned = tune(&p, 80, 1, &|| {}).unwrap();
    let best = tuned.best.evaluation.objective;
    assert!(
        best <= f_grid + cell,
        "tuned {best}, grid {f_grid} ± {cell}"
    );
    let r = tuned.best.evaluation.params[0].1;
    let u = (r / 0.01).ln() / (100.0f64 / 0.01).ln();
    assert!(
        (u - k as f64 / n as f64).abs() <= 2.0 / n as f64,
        "R = {r} is not within two cells of the grid's R"
    );
    // The candidates that did not settle are recorded as failed, with why.
    let failed: Vec<_> = tuned.history.iter().filter(|e| !e.feasible).collect();
    for e in &failed {
        let why = e.reason.as_deref().unwrap_or("");
        assert!(
            why.contains("settling_time_s") || why.contains("outside"),
            "{why}"
        );
    }
}

#[test]
fn failing_and_infeasible_candidates_are_recorded_with_their_reason() {
    // A negative damping ratio is an invalid scenario, for half the range.
    let p = one_parameter(
        "[[param]]\nkey = \"plant.damping_ratio\"\nrange = [-0.5, 0.5]\n[[objective]]\nmetric = \"max_abs_tip_m\"\n[[constraint]]\nmetric = \"settling_time_s\"\nmax = 0.01\n",
    );
    let tuned = tune(&p, 24, 2, &|| {}).unwrap();
    assert_eq!(tuned.history.len(), 24);
    let reasons: Vec<&str> = tuned
        .history
        .iter()
        .map(|e| {
            assert!(!e.feasible, "a settling time of 0.01 s cannot be met");
            e.reason
                .as_deref()
                .expect("an infeasible candidate says why")
        })
        .collect();
    assert!(
        reasons.iter().any(|r| r.contains("damping_ratio")),
        "{reasons:?}"
    );
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("settling_time_s = ") && r.contains("> 0.01")),
        "{reasons:?}"
    );
    assert!(!tuned.best.evaluation.feasible && tuned.best.evaluation.reason.is_some());
}
