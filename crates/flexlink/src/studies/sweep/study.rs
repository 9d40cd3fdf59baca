//! Running a study: every point is validated before any run starts (so that a typo or a
//! wrong type is an input error, not a table of failures), then the points are built
//! from their index and simulated in parallel, streamed rather than built up front.

use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use thiserror::Error;

use super::{RandomAxis, SweepAxis, SweepPoint};
use crate::scenario::{Scenario, ScenarioError};

/// Most runs one study may have (points × scenarios); each row of the table is kept.
pub const MAX_STUDY_RUNS: usize = 100_000;

/// Why a study cannot start: its input is invalid (exit code 2 in the CLI).
#[derive(Debug, Error)]
pub enum StudyError {
    /// A scenario file does not parse or validate.
    #[error("scenario `{name}`: {source}")]
    Scenario {
        /// The scenario's file name.
        name: String,
        /// What is wrong with it.
        source: ScenarioError,
    },
    /// An axis names no valid key, or sets it to a value of the wrong type or range.
    #[error("`{axis}` (scenario `{scenario}`): {reason}")]
    Axis {
        /// The axis as `KEY=VALUE`.
        axis: String,
        /// The scenario it was applied to.
        scenario: String,
        /// The validation error.
        reason: String,
    },
    /// A shard of draws outside the study.
    #[error("draws {start}..{end} are not a part of the study's 0..{samples}")]
    Shard {
        /// First draw.
        start: usize,
        /// One past the last draw.
        end: usize,
        /// The study's draws.
        samples: usize,
    },
    /// Too many runs.
    #[error("the study has {runs} runs, more than the limit {MAX_STUDY_RUNS}: {hint}")]
    TooLarge {
        /// The number of runs asked for (saturating).
        runs: u128,
        /// Which flag to reduce.
        hint: &'static str,
    },
}

/// One combination of values: `(key, value)` per axis.
type GridPoint = Vec<(String, toml::Value)>;

/// The scenario with the point's values set, validated.
fn scenario_at(table: &toml::Table, point: &GridPoint) -> Result<Scenario, String> {
    let mut table = table.clone();
    for (k, v) in point {
        crate::scenario::set_dotted(&mut table, k, v.clone())?;
    }
    Scenario::from_table(table).map_err(|e| e.to_string())
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn describe(point: &GridPoint) -> String {
    let parts: Vec<String> = point.iter().map(|(k, v)| format!("{k}={v}")).collect();
    parts.join(" ")
}

fn parse_tables(scenarios: &[(String, String)]) -> Result<Vec<(String, toml::Table)>, StudyError> {
    scenarios
        .iter()
        .map(|(name, text)| {
            toml::from_str::<toml::Table>(text)
                .map(|t| (name.clone(), t))
                .map_err(|e| StudyError::Scenario {
                    name: name.clone(),
                    source: crate::scenario::parse_error(e),
                })
        })
        .collect()
}

/// The run of one point: its metrics or why it failed.
fn run_point(name: &str, table: &toml::Table, point: GridPoint) -> SweepPoint {
    let settings = point
        .iter()
        .map(|(k, v)| (k.clone(), v.to_string()))
        .collect();
    let metrics = scenario_at(table, &point).and_then(|s| {
        s.run(&mut |_| {})
            .map(|t| s.metrics_of(&t))
            .map_err(|e| e.to_string())
    });
    SweepPoint {
        scenario: name.to_string(),
        settings,
        metrics: metrics.map_err(|e| one_line(&e)),
    }
}

/// Validate then run `count` points per scenario, point `i` built by `point_of(i)`.
fn run_study(
    tables: &[(String, toml::Table)],
    count: usize,
    point_of: &(dyn Fn(usize) -> GridPoint + Sync),
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, StudyError> {
    let total = tables.len().saturating_mul(count);
    let invalid = (0..total).into_par_iter().find_map_first(|job| {
        let (name, table) = &tables[job / count];
        let point = point_of(job % count);
        scenario_at(table, &point)
            .err()
            .map(|reason| StudyError::Axis {
                axis: describe(&point),
                scenario: name.clone(),
                reason: one_line(&reason),
            })
    });
    if let Some(e) = invalid {
        return Err(e);
    }
    Ok((0..total)
        .into_par_iter()
        .map(|job| {
            let (name, table) = &tables[job / count];
            let p = run_point(name, table, point_of(job % count));
            tick();
            p
        })
        .collect())
}

fn check_size(runs: u128, hint: &'static str) -> Result<usize, StudyError> {
    if runs > MAX_STUDY_RUNS as u128 {
        return Err(StudyError::TooLarge { runs, hint });
    }
    Ok(runs as usize)
}

/// The number of runs of a sweep, checked against [`MAX_STUDY_RUNS`].
pub fn sweep_runs(n_scenarios: usize, axes: &[SweepAxis]) -> Result<usize, StudyError> {
    let runs = axes.iter().fold(n_scenarios as u128, |acc, a| {
        acc.saturating_mul(a.values.len() as u128)
    });
    check_size(runs, "fewer values per setting or scenarios")
}

/// Run the sweep over `(name, toml text)` scenarios: every combination of the axes'
/// values (row-major: the last axis varies fastest). `tick` counts finished points.
pub fn run(
    scenarios: &[(String, String)],
    axes: &[SweepAxis],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, StudyError> {
    let per_scenario = sweep_runs(1, axes)?;
    sweep_runs(scenarios.len(), axes)?;
    let tables = parse_tables(scenarios)?;
    let point_of = |mut i: usize| {
        let mut point: GridPoint = Vec::with_capacity(axes.len());
        for axis in axes.iter().rev() {
            let n = axis.values.len();
            point.push((axis.key.clone(), axis.values[i % n].clone()));
            i /= n;
        }
        point.reverse();
        point
    };
    run_study(&tables, per_scenario, &point_of, tick)
}

/// How a random axis is drawn: as a float, or as an integer for integer keys.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Draw {
    Float,
    Integer { lo: i64, hi: i64 },
}

/// Decide from the scenario schema whether `axis` takes floats or integers, by
/// validating its endpoints; an endpoint that is invalid either way is an input error.
fn draw_kind(name: &str, table: &toml::Table, axis: &RandomAxis) -> Result<Draw, StudyError> {
    let probe = |v: toml::Value| scenario_at(table, &vec![(axis.key.clone(), v)]);
    let error = |value: String, reason: String| StudyError::Axis {
        axis: format!("{}={value}", axis.key),
        scenario: name.to_string(),
        reason: one_line(&reason),
    };
    let float_errors: Vec<(f64, String)> = [axis.lo, axis.hi]
        .into_iter()
        .filter_map(|v| probe(toml::Value::Float(v)).err().map(|e| (v, e)))
        .collect();
    let Some((value, float_error)) = float_errors.first().cloned() else {
        return Ok(Draw::Float);
    };
    // An integer key refuses floats: draw integers from the range instead.
    let (lo, hi) = (axis.lo.ceil(), axis.hi.floor());
    let fits = |v: f64| v.abs() < 9.0e15;
    if lo <= hi && fits(lo) && fits(hi) {
        let (lo, hi) = (lo as i64, hi as i64);
        let ints: Vec<Result<Scenario, String>> = [lo, hi]
            .into_iter()
            .map(|v| probe(toml::Value::Integer(v)))
            .collect();
        match ints.iter().position(|r| r.is_err()) {
            None => return Ok(Draw::Integer { lo, hi }),
            Some(i) if float_errors.len() == 2 => {
                // Floats fail at both ends, integers at one: the key takes integers.
                let bad = [lo, hi][i];
                let reason = ints[i].as_ref().err().cloned().unwrap_or_default();
                return Err(error(bad.to_string(), reason));
            }
            Some(_) => {}
        }
    }
    Err(error(format!("{value:?}"), float_error))
}

/// `samples` random variants of each scenario, the uncertain keys drawn independently and
/// uniformly (integer keys as integers); reproducible for a given `seed` whatever the
/// thread count or the order in which draws are made: draw `i` comes from its own
/// ChaCha8 stream `i` of the seed.
///
/// A robustness study: the controller's model is frozen at the scenario's nominal
/// values (its `[model]` is rewritten with every coefficient explicit before the draws),
/// so varying `plant.*` makes the true plant differ from the model; `model.*` keys can
/// still be varied on purpose.
pub fn monte_carlo(
    scenarios: &[(String, String)],
    axes: &[RandomAxis],
    samples: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, StudyError> {
    monte_carlo_shard(scenarios, axes, samples, seed, 0..samples, tick)
}

/// The draws `draws` (a part of `0..samples`) of [`monte_carlo`], per scenario: the same
/// points, the same values, whichever machine runs which shard. Concatenating the shards
/// of a partition of `0..samples` gives `monte_carlo`'s table for one scenario.
pub fn monte_carlo_shard(
    scenarios: &[(String, String)],
    axes: &[RandomAxis],
    samples: usize,
    seed: u64,
    draws: std::ops::Range<usize>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, StudyError> {
    if draws.start > draws.end || draws.end > samples {
        return Err(StudyError::Shard {
            start: draws.start,
            end: draws.end,
            samples,
        });
    }
    check_size(
        (scenarios.len() as u128).saturating_mul(samples as u128),
        "fewer samples or scenarios",
    )?;
    let frozen = parse_tables(scenarios)?
        .into_iter()
        .map(|(name, mut table)| {
            let nominal =
                Scenario::from_table(table.clone()).map_err(|source| StudyError::Scenario {
                    name: name.clone(),
                    source,
                })?;
            let model = nominal.frozen_model_table(&table);
            table.insert("model".to_string(), toml::Value::Table(model));
            Ok((name, table))
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    // The same kind of draw for every scenario: decided on the first one.
    let kinds = match frozen.first() {
        None => Vec::new(),
        Some((name, table)) => axes
            .iter()
            .map(|a| draw_kind(name, table, a))
            .collect::<Result<Vec<_>, _>>()?,
    };
    let point_of = |i: usize| draw(axes, &kinds, seed, (draws.start + i) as u64);
    run_study(&frozen, draws.len(), &point_of, tick)
}

/// Draw `index` of the study with `seed`.
fn draw(axes: &[RandomAxis], kinds: &[Draw], seed: u64, index: u64) -> GridPoint {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    axes.iter()
        .zip(kinds)
        .map(|(a, kind)| {
            let value = match *kind {
                Draw::Float => toml::Value::Float(a.at(rng.random::<f64>())),
                Draw::Integer { lo, hi } => toml::Value::Integer(rng.random_range(lo..=hi)),
            };
            (a.key.clone(), value)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::sweep::summary_markdown;

    #[test]
    fn shards_of_a_study_are_its_table() {
        let scenario = vec![(
            "s".to_string(),
            "duration_s = 0.05\n[ampc]\nnp = 100\n".to_string(),
        )];
        let axes: Vec<RandomAxis> = vec![
            "plant.rigid_inertia=0.12..0.14".parse().unwrap(),
            "ampc.np=50..150".parse().unwrap(),
        ];
        let whole = monte_carlo(&scenario, &axes, 7, 3, &|| {}).unwrap();
        let mut parts = Vec::new();
        for range in [0..3, 3..3, 3..7] {
            parts.extend(monte_carlo_shard(&scenario, &axes, 7, 3, range, &|| {}).unwrap());
        }
        let text =
            |p: &[SweepPoint]| String::from_utf8(crate::studies::sweep::csv(p).unwrap()).unwrap();
        assert_eq!(text(&whole), text(&parts));
        assert!(matches!(
            monte_carlo_shard(&scenario, &axes, 7, 3, 5..8, &|| {}),
            Err(StudyError::Shard { .. })
        ));
    }

    #[test]
    fn monte_carlo_is_reproducible_and_stays_in_range() {
        let scenario = vec![(
            "s".to_string(),
            "duration_s = 0.2\n[ampc]\nnp = 100\n".to_string(),
        )];
        let axes: Vec<RandomAxis> = vec!["plant.rigid_inertia=0.12..0.14".parse().unwrap()];
        let a = monte_carlo(&scenario, &axes, 6, 42, &|| {}).unwrap();
        let b = monte_carlo(&scenario, &axes, 6, 42, &|| {}).unwrap();
        assert_eq!(a.len(), 6);
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.settings, q.settings);
            let v: f64 = p.settings[0].1.parse().unwrap();
            assert!((0.12..=0.14).contains(&v));
            assert!(p.metrics.is_ok());
        }
        let md = summary_markdown(&a);
        assert!(md.contains("| s | max abs q | 6 |"), "{md}");
        // The model stays nominal while the plant varies: the runs differ.
        let q: Vec<f64> = a
            .iter()
            .map(|p| p.metrics.as_ref().unwrap().max_abs_q)
            .collect();
        assert!(q.iter().any(|v| (v - q[0]).abs() > 1e-9));
    }

    #[test]
    fn monte_carlo_freezes_the_model_at_the_nominal_plant() {
        // Varying only the plant's stiffness far from nominal must change the outcome
        // relative to a run whose model tracks the plant.
        let text = "duration_s = 2.0\n[ampc]\nnp = 500\n".to_string();
        let scenario = vec![("s".to_string(), text.clone())];
        let axes: Vec<RandomAxis> = vec!["plant.stiffness=40..40".parse().unwrap()];
        let mc = monte_carlo(&scenario, &axes, 1, 0, &|| {}).unwrap();
        let both: SweepAxis = "plant.stiffness=40".parse().unwrap();
        let tracked = run(&scenario, &[both], &|| {}).unwrap();
        let (a, b) = (
            mc[0].metrics.as_ref().unwrap().max_abs_q,
            tracked[0].metrics.as_ref().unwrap().max_abs_q,
        );
        assert!((a - b).abs() > 1e-6, "{a} vs {b}");
    }

    #[test]
    fn sweep_points_are_the_cartesian_product_last_axis_fastest() {
        let scenario = vec![(
            "s".to_string(),
            "duration_s = 0.01\n[ampc]\nnp = 10\n".to_string(),
        )];
        let axes: Vec<SweepAxis> = vec![
            "plant.damping_ratio=0.01,0.02".parse().unwrap(),
            "ampc.np=10,20,30".parse().unwrap(),
        ];
        let points = run(&scenario, &axes, &|| {}).unwrap();
        let cells: Vec<(String, String)> = points
            .iter()
            .map(|p| (p.settings[0].1.clone(), p.settings[1].1.clone()))
            .collect();
        assert_eq!(cells.len(), 6);
        assert_eq!(cells[1], ("0.01".to_string(), "20".to_string()));
        assert_eq!(cells[3], ("0.02".to_string(), "10".to_string()));
    }
}
