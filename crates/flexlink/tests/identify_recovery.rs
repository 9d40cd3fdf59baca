//! Identification against known truth: logs simulated from a plant whose parameters
//! differ from the scenario's, with white noise of stated size, are fitted back.

use flexlink::identify::{self, ExperimentLog, IdentifySpec, SensedPlant, Window};
use flexlink::scenario::Scenario;
use flexlink::sensors::MeasurementModel;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// The paper's plant read by an encoder and a strain gauge (in rad), with the noise the
/// logs below carry declared, so that the fit weighs the channels by it.
fn scenario(
    plant_extra: &str,
    encoder_noise: f64,
    strain_noise: f64,
    strain_extra: &str,
) -> String {
    format!(
        "name = \"paper plant, encoder + strain\"\n[plant]\npreset = \"paper\"\n{plant_extra}\n\
         [sensors]\nchannels = [\"encoder\", \"strain\"]\n\
         [sensors.encoder]\nnoise_rad = {encoder_noise:e}\n\
         [sensors.strain]\nnoise = {strain_noise:e}\n{strain_extra}\n\
         [estimator]\nkind = \"differentiator\"\n"
    )
}

/// The noise-free measurements of scenario `text` under a sum of three sines.
fn clean_log(text: &str, seconds: f64) -> ExperimentLog {
    clean_log_under(text, seconds, |t| {
        0.3 * (2.0 * t).sin() + 0.2 * (9.0 * t).sin() + 0.15 * (23.0 * t).sin()
    })
}

/// The noise-free measurements of scenario `text` under the input `input(t)`.
fn clean_log_under(text: &str, seconds: f64, input: impl Fn(f64) -> f64) -> ExperimentLog {
    let s = Scenario::from_toml_str(text).unwrap();
    let channels = MeasurementModel::new(s.sensors().unwrap(), &s.plant);
    let arm = SensedPlant {
        plant: s.plant.clone(),
        channels,
        torque_noise_nm: 0.1,
    };
    let dt = 1e-3;
    let n = (seconds / dt).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let u: Vec<f64> = t.iter().map(|&t| input(t)).collect();
    let m = arm.channels.len();
    let mut y = vec![0.0; n * m];
    let x0 = s.initial_state.clone();
    identify::simulate(
        &arm,
        &Window {
            t: &t,
            u: &u,
            x0: &x0,
        },
        &mut y,
    )
    .unwrap();
    ExperimentLog {
        t,
        u,
        names: vec!["encoder".into(), "strain".into()],
        channels: (0..m)
            .map(|c| (0..n).map(|k| y[k * m + c]).collect())
            .collect(),
    }
}

fn rms_dev(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// `clean` with white noise of standard deviation `std[c]` on channel `c`.
fn noisy(clean: &ExperimentLog, std: [f64; 2], seed: u64) -> ExperimentLog {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut log = clean.clone();
    for (c, ch) in log.channels.iter_mut().enumerate() {
        for v in ch.iter_mut() {
            let e: f64 = StandardNormal.sample(&mut rng);
            *v += std[c] * e;
        }
    }
    log
}

const SIX: [&str; 6] = [
    "plant.rigid_inertia",
    "plant.viscous_friction",
    "plant.coupling",
    "plant.modal_mass",
    "plant.stiffness",
    "plant.damping_ratio",
];
/// The paper preset's values of SIX (`damping_ratio` the default 0.045).
const TRUTH: [f64; 6] = [0.13, 0.95, 0.1162, 0.2783, 22.94, 0.045];
/// A start up to 30 % off, in both directions.
const START: &str = "rigid_inertia = 0.16\nviscous_friction = 0.7\ncoupling = 0.14\n\
                     modal_mass = 0.22\nstiffness = 29.8\ndamping_ratio = 0.035";

fn fit(text: &str, log: &ExperimentLog, keys: &[&str]) -> identify::Identification {
    let table: toml::Table = toml::from_str(text).unwrap();
    let spec = IdentifySpec {
        fit: keys.iter().map(|k| k.to_string()).collect(),
        ..IdentifySpec::default()
    };
    identify::identify(&table, log, &spec).unwrap()
}

#[test]
fn the_paper_preset_is_recovered_within_one_percent_at_40_db() {
    let clean = clean_log(&scenario("", 0.0, 0.0, ""), 5.0);
    // 40 dB: noise RMS a hundredth of each channel's signal RMS.
    let std = [
        rms_dev(&clean.channels[0]) / 100.0,
        rms_dev(&clean.channels[1]) / 100.0,
    ];
    let log = noisy(&clean, std, 7);
    let id = fit(&scenario(START, std[0], std[1], ""), &log, &SIX);
    assert!(id.converged && id.identifiable(), "{:?}", id.unidentifiable);
    let se = id.std_errors.clone().unwrap();
    for i in 0..6 {
        let err = (id.estimates[i] - TRUTH[i]).abs();
        assert!(
            err < 0.01 * TRUTH[i],
            "{}: {} vs {}",
            SIX[i],
            id.estimates[i],
            TRUTH[i]
        );
        assert!(
            err < 3.0 * se[i],
            "{}: off by {err:e}, se {:e}",
            SIX[i],
            se[i]
        );
    }
}

#[test]
fn estimates_fall_within_three_standard_errors_at_20_db() {
    let clean = clean_log(&scenario("", 0.0, 0.0, ""), 5.0);
    let std = [
        rms_dev(&clean.channels[0]) / 10.0,
        rms_dev(&clean.channels[1]) / 10.0,
    ];
    let log = noisy(&clean, std, 11);
    let id = fit(&scenario(START, std[0], std[1], ""), &log, &SIX);
    let se = id.std_errors.clone().unwrap();
    for i in 0..6 {
        assert!(
            (id.estimates[i] - TRUTH[i]).abs() < 3.0 * se[i],
            "{}: {} vs {} (se {})",
            SIX[i],
            id.estimates[i],
            TRUTH[i],
            se[i]
        );
    }
}

/// Over 100 noise realizations the 95 % interval holds the truth 90–99 times for every
/// parameter. If the intervals are right the count is Binomial(100, 0.95): below 90
/// with probability 1.1 %, 100 with 0.6 %; intervals too narrow by a factor 1.5 (a
/// wrong `s^2`, a missing factor) give about 67, too wide by 1.5 give 99.8.
#[test]
fn the_95_percent_intervals_cover_the_truth_about_95_times_in_100() {
    let clean = clean_log(&scenario("", 0.0, 0.0, ""), 3.0);
    let std = [
        rms_dev(&clean.channels[0]) / 30.0,
        rms_dev(&clean.channels[1]) / 30.0,
    ];
    let keys = [
        "plant.rigid_inertia",
        "plant.stiffness",
        "plant.damping_ratio",
    ];
    let truth = [0.13, 22.94, 0.045];
    let text = scenario(
        "rigid_inertia = 0.15\nstiffness = 25.0\ndamping_ratio = 0.04",
        std[0],
        std[1],
        "",
    );
    let mut inside = [0usize; 3];
    for seed in 0..100 {
        let id = fit(&text, &noisy(&clean, std, 1000 + seed), &keys);
        let ci = id.ci95().unwrap();
        for i in 0..3 {
            if ci[i][0] <= truth[i] && truth[i] <= ci[i][1] {
                inside[i] += 1;
            }
        }
    }
    for i in 0..3 {
        assert!(
            (90..=99).contains(&inside[i]),
            "{}: {} of 100",
            keys[i],
            inside[i]
        );
    }
}

/// `(c, m, k) -> (c s, m s^2, k s^2)` with the strain gain `g -> g / s` leaves the hub
/// angle and the strain reading unchanged: a scaling family the Jacobian reveals.
#[test]
fn a_scaling_family_is_reported_and_fixing_the_gain_resolves_it() {
    let clean = clean_log(&scenario("", 0.0, 0.0, ""), 3.0);
    let std = [1e-4, 1e-5];
    let log = noisy(&clean, std, 3);
    let text = scenario(
        "coupling = 0.12\nmodal_mass = 0.25\nstiffness = 21.0",
        std[0],
        std[1],
        "gain = 1.1",
    );
    let family = [
        "plant.coupling",
        "plant.modal_mass",
        "plant.stiffness",
        "sensors.strain.gain",
    ];
    let id = fit(&text, &log, &family);
    let why = id
        .unidentifiable
        .clone()
        .expect("the family must be detected");
    for k in family {
        assert!(why.contains(k), "{k} not named in: {why}");
    }
    assert!(id.std_errors.is_none() && id.ci95().is_none());
    let id = fit(
        &text.replace("gain = 1.1", "gain = 1.0"),
        &log,
        &family[..3],
    );
    assert!(id.identifiable(), "{:?}", id.unidentifiable);
    assert!((id.estimates[2] - 22.94).abs() < 3.0 * id.std_errors.unwrap()[2]);
}

/// The sensitivities are the derivative of the simulation: compared with central
/// differences of whole simulations (the oracle, never used by the fit).
#[test]
fn forward_sensitivities_match_finite_differences_of_the_simulation() {
    use identify::Perturbed;
    let text = scenario("", 1e-4, 1e-5, "");
    let s = Scenario::from_toml_str(&text).unwrap();
    let arm_of = |k: f64| {
        let t = text.replace(
            "preset = \"paper\"",
            &format!("preset = \"paper\"\nstiffness = {k:e}"),
        );
        let s = Scenario::from_toml_str(&t).unwrap();
        let channels = MeasurementModel::new(s.sensors().unwrap(), &s.plant);
        SensedPlant {
            plant: s.plant,
            channels,
            torque_noise_nm: 0.1,
        }
    };
    let log = clean_log(&text, 1.0);
    let x0 = [0.1, 0.01, 0.5, -0.2];
    let w = Window {
        t: &log.t,
        u: &log.u,
        x0: &x0,
    };
    let k = 22.94;
    let (m, rows) = (2, log.len());
    let mut y = vec![0.0; rows * m];
    let cols = 1 + 4;
    let mut jac = vec![0.0; rows * m * cols];
    let p = Perturbed {
        plus: arm_of(k + 1e-4),
        minus: Some(arm_of(k - 1e-4)),
        delta: 2e-4,
    };
    identify::simulate_with_sensitivity(&arm_of(k), &[p], true, &w, &mut y, &mut jac).unwrap();
    let sim = |arm: &SensedPlant, x0: &[f64]| {
        let mut out = vec![0.0; rows * m];
        identify::simulate(
            arm,
            &Window {
                t: &log.t,
                u: &log.u,
                x0,
            },
            &mut out,
        )
        .unwrap();
        out
    };
    let h = 1e-3;
    let (yp, ym) = (sim(&arm_of(k + h), &x0), sim(&arm_of(k - h), &x0));
    let mut worst = 0.0f64;
    let scale = jac.iter().step_by(cols).fold(0.0f64, |a, v| a.max(v.abs()));
    for r in 0..rows * m {
        let fd = (yp[r] - ym[r]) / (2.0 * h);
        worst = worst.max((fd - jac[r * cols]).abs());
    }
    // Central differences of step h err by O(h^2 y'''): 1e-6 of the largest entry is
    // far above that and far below any wrong term.
    assert!(
        worst < 1e-6 * scale,
        "stiffness column: {worst:e} of {scale:e}"
    );
    for i in 0..4 {
        let mut xp = x0;
        let mut xm = x0;
        xp[i] += 1e-6;
        xm[i] -= 1e-6;
        let (yp, ym) = (sim(&arm_of(k), &xp), sim(&arm_of(k), &xm));
        let scale = jac
            .iter()
            .skip(1 + i)
            .step_by(cols)
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = (0..rows * m)
            .map(|r| ((yp[r] - ym[r]) / 2e-6 - jac[r * cols + 1 + i]).abs())
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-6 * scale, "x0[{i}]: {worst:e} of {scale:e}");
    }
    let _ = s;
}

/// The block-arrow solver (windows' initial states eliminated by their Schur
/// complement) and MINPACK's dense Levenberg–Marquardt solve the same windowed problem:
/// the same estimates, to a small fraction of a standard error, and the same standard
/// errors (the parameters' block of `(J'J)^-1` either way).
#[test]
fn the_block_arrow_solver_agrees_with_the_dense_one() {
    let clean = clean_log(&scenario("", 0.0, 0.0, ""), 3.0);
    let std = [
        rms_dev(&clean.channels[0]) / 50.0,
        rms_dev(&clean.channels[1]) / 50.0,
    ];
    let log = noisy(&clean, std, 5);
    let text = scenario(
        "rigid_inertia = 0.15\nstiffness = 25.0\ndamping_ratio = 0.04",
        std[0],
        std[1],
        "",
    );
    let table: toml::Table = toml::from_str(&text).unwrap();
    let run = |solver| {
        let spec = IdentifySpec {
            fit: [
                "plant.rigid_inertia",
                "plant.stiffness",
                "plant.damping_ratio",
            ]
            .map(String::from)
            .to_vec(),
            windows: 3,
            solver,
            ..IdentifySpec::default()
        };
        identify::identify(&table, &log, &spec).unwrap()
    };
    let (dense, arrow) = (run(identify::Solver::Dense), run(identify::Solver::Arrow));
    assert!(dense.converged && arrow.converged);
    let (sd, sa) = (dense.std_errors.unwrap(), arrow.std_errors.unwrap());
    for i in 0..3 {
        assert!(
            (dense.estimates[i] - arrow.estimates[i]).abs() < 0.01 * sd[i],
            "{i}"
        );
        assert!(
            (sd[i] - sa[i]).abs() < 0.01 * sd[i],
            "{i}: {} vs {}",
            sd[i],
            sa[i]
        );
    }
    assert_eq!(dense.windows.len(), 3);
}

/// The Quanser link in volts with an amplifier dead zone of `dz`, encoder and gauge.
fn quanser_with_dead_zone(dz: f64, encoder_noise: f64, strain_noise: f64) -> String {
    format!(
        "[plant]\npreset = \"quanser-rfl\"\n[actuator]\nkind = \"dc-motor\"\ndead_zone_v = {dz:?}\n\
         [sensors]\nchannels = [\"encoder\", \"strain\"]\n\
         [sensors.encoder]\ncounts_per_rev = 1000000000\nnoise_rad = {encoder_noise:e}\n\
         [sensors.strain]\nnoise = {strain_noise:e}\n\
         [estimator]\nkind = \"differentiator\"\n"
    )
}

#[test]
fn an_amplifier_dead_zone_is_recovered_as_a_key() {
    // Two volts of three sines: the dead zone eats the small part of every swing.
    let input = |t: f64| 1.2 * (3.0 * t).sin() + 0.6 * (11.0 * t).sin() + 0.3 * (29.0 * t).sin();
    let clean = clean_log_under(&quanser_with_dead_zone(0.4, 0.0, 0.0), 4.0, input);
    let std = [
        rms_dev(&clean.channels[0]) / 100.0,
        rms_dev(&clean.channels[1]) / 100.0,
    ];
    let log = noisy(&clean, std, 3);
    let keys = ["actuator.dead_zone_v", "plant.beam.ei"];
    let mut start = quanser_with_dead_zone(0.1, std[0], std[1]);
    start = start.replace(
        "preset = \"quanser-rfl\"\n",
        "preset = \"quanser-rfl\"\n[plant.beam]\nei = 0.15\n",
    );
    let id = fit(&start, &log, &keys);
    assert!(id.converged, "{}", id.termination);
    let se = id.std_errors.clone().expect("identifiable");
    for (i, truth) in [0.4, 0.1864].iter().enumerate() {
        let e = id.estimates[i];
        // Within 1 % at 40 dB, and within 3 standard errors.
        assert!((e - truth).abs() < 0.01 * truth, "{}: {e}", keys[i]);
        assert!(
            (e - truth).abs() < 3.0 * se[i],
            "{}: {e} ± {}",
            keys[i],
            se[i]
        );
    }
}

#[test]
fn an_input_delay_is_found_by_its_profile() {
    // The rig logs each command three samples before it reaches the arm.
    let d = 3;
    let input = |t: f64| 1.2 * (3.0 * t).sin() + 0.6 * (11.0 * t).sin() + 0.3 * (29.0 * t).sin();
    let mut log = clean_log_under(&quanser_with_dead_zone(0.0, 0.0, 0.0), 3.0, input);
    let felt = log.u.clone();
    log.u = (0..felt.len())
        .map(|k| felt[(k + d).min(felt.len() - 1)])
        .collect();
    let std = [
        rms_dev(&log.channels[0]) / 100.0,
        rms_dev(&log.channels[1]) / 100.0,
    ];
    let log = noisy(&log, std, 11);
    let start = quanser_with_dead_zone(0.0, std[0], std[1]).replace(
        "preset = \"quanser-rfl\"\n",
        "preset = \"quanser-rfl\"\n[plant.beam]\nei = 0.15\n",
    );
    let id = fit(&start, &log, &["controller.delay_samples", "plant.beam.ei"]);
    let (delay, profile) = id.delay.clone().expect("the delay was profiled");
    assert_eq!(delay, d, "{profile:?}");
    assert_eq!(profile.len(), identify::MAX_FIT_DELAY + 1);
    // The profile's minimum is sharp: one sample off costs more.
    assert!(profile[d - 1].1 > profile[d].1 && profile[d + 1].1 > profile[d].1);
    assert!(
        (id.estimates[0] - 0.1864).abs() < 0.01 * 0.1864,
        "{}",
        id.estimates[0]
    );
    // The identified scenario carries it, and validates with it.
    assert_eq!(
        id.table["controller"]["delay_samples"].as_integer(),
        Some(d as i64)
    );
    let spec = IdentifySpec::default();
    let with = identify::validate(&id.table, &log, &spec).unwrap();
    let mut without = id.table.clone();
    without.remove("controller");
    let worse = identify::validate(&without, &log, &spec).unwrap();
    assert!(
        with.fit_percent[1] > worse.fit_percent[1],
        "{:?} vs {:?}",
        with.fit_percent,
        worse.fit_percent
    );
    // Alone it has nothing to profile with.
    let table: toml::Table = toml::from_str(&start).unwrap();
    let only = IdentifySpec {
        fit: vec!["controller.delay_samples".into()],
        ..IdentifySpec::default()
    };
    assert!(
        identify::identify(&table, &log, &only)
            .unwrap_err()
            .to_string()
            .contains("other key")
    );
}

#[test]
fn a_fit_stuck_at_a_bound_from_its_start_says_it_did_not_converge() {
    // The arm has less hub friction than the model's fixed viscous part: the data want a
    // negative Coulomb friction, which the scenario refuses, so from a start at 0 every
    // step is refused. That is not a minimum: the fit must say so, not "converged".
    let input = |t: f64| 1.2 * (3.0 * t).sin() + 0.6 * (11.0 * t).sin();
    let truth = quanser_with_dead_zone(0.0, 0.0, 0.0).replace(
        "preset = \"quanser-rfl\"\n",
        "preset = \"quanser-rfl\"\nviscous_friction = 0.005\n",
    );
    let log = clean_log_under(&truth, 2.0, input);
    let model = quanser_with_dead_zone(0.0, 1e-4, 1e-4).replace(
        "preset = \"quanser-rfl\"\n",
        "preset = \"quanser-rfl\"\nviscous_friction = 0.03\ncoulomb_friction_nm = 0.0\n",
    );
    let table: toml::Table = toml::from_str(&model).unwrap();
    let spec = IdentifySpec {
        fit: vec!["plant.coulomb_friction_nm".into(), "plant.beam.ei".into()],
        windows: 4,
        ..IdentifySpec::default()
    };
    let id = identify::identify(&table, &log, &spec).unwrap();
    assert!(!id.converged, "{}", id.termination);
    assert_eq!(id.termination, identify::Termination::StalledAtStart);
    assert_eq!(id.estimates[0], 0.0, "the start is kept");
    // Started inside, the same fit moves (to the bound's neighbourhood) and converges.
    let inside = model.replace("coulomb_friction_nm = 0.0", "coulomb_friction_nm = 0.01");
    let table: toml::Table = toml::from_str(&inside).unwrap();
    let moved = identify::identify(&table, &log, &spec).unwrap();
    assert!(moved.iterations > 1, "{}", moved.termination);
    assert!(moved.estimates[0] < 0.01, "{:?}", moved.estimates);
}
