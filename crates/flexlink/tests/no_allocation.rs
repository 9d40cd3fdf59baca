//! The control step allocates nothing, and the fast path's memory does not grow with
//! the horizon: counted by a global allocator that tallies every allocation made by the
//! current thread (the test harness allocates on its own threads meanwhile).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use flexlink::control::{Ampc, AmpcConfig, Controller, HorizonMethod, IsmConfig, IsmLaw};
use flexlink::control::{SlidingModeLayer, SuperTwistingForm};
use flexlink::model::FlexibleLink;

struct Counting;

thread_local! {
    /// (allocations, bytes) of this thread; const-initialized, so reading it never allocates.
    static COUNTS: Cell<(usize, usize)> = const { Cell::new((0, 0)) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNTS.try_with(|c| {
            let (n, b) = c.get();
            c.set((n + 1, b + layout.size()));
        });
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations and bytes allocated by this thread while running `f`.
fn counted(f: impl FnOnce()) -> (usize, usize) {
    let (a0, b0) = COUNTS.with(Cell::get);
    f();
    let (a1, b1) = COUNTS.with(Cell::get);
    (a1 - a0, b1 - b0)
}

fn states() -> Vec<[f64; 4]> {
    (0..200)
        .map(|k| {
            let t = k as f64 * 1e-3;
            [0.5 * t, 0.01 * t.sin(), 0.5, 0.01 * t.cos()]
        })
        .collect()
}

#[test]
fn ampc_step_allocates_nothing_at_any_horizon() {
    let model = FlexibleLink::paper(0.045).unwrap();
    let xs = states();
    for np in [2usize, 100, 2000, 20000] {
        let mut ampc = Ampc::new(
            model.clone(),
            AmpcConfig {
                np,
                ..AmpcConfig::default()
            },
        )
        .unwrap();
        let (n, bytes) = counted(|| {
            for x in &xs {
                std::hint::black_box(ampc.step(x).unwrap());
            }
        });
        assert_eq!((n, bytes), (0, 0), "Np = {np}");
    }
}

#[test]
fn construction_memory_does_not_grow_with_the_horizon() {
    let model = FlexibleLink::paper(0.045).unwrap();
    let build = |np: usize| {
        counted(|| {
            std::hint::black_box(
                Ampc::new(
                    model.clone(),
                    AmpcConfig {
                        np,
                        ..AmpcConfig::default()
                    },
                )
                .unwrap(),
            );
        })
        .1
    };
    assert_eq!(build(100), build(20000));
    // The dense baseline, by contrast, allocates O(Np) every step.
    let mut dense = Ampc::new(
        model.clone(),
        AmpcConfig {
            np: 2000,
            horizon: HorizonMethod::Dense,
            ..AmpcConfig::default()
        },
    )
    .unwrap();
    let (_, bytes) = counted(|| {
        dense.step(&[0.0; 4]).unwrap();
    });
    assert!(
        bytes > 2000 * 2 * 8,
        "dense step allocated only {bytes} bytes"
    );
}

#[test]
fn sliding_mode_step_allocates_nothing() {
    let model = FlexibleLink::paper(0.045).unwrap();
    let ampc = Ampc::new(model.clone(), AmpcConfig::default()).unwrap();
    let cfg = IsmConfig {
        law: IsmLaw::SuperTwisting {
            form: SuperTwistingForm::Eq35,
            alpha: 5.0,
            lambda: 2.0,
        },
        f: vec![0.0, 0.0, 1.0, 1.0],
        sample_time_s: 1e-3,
    };
    let mut layer = SlidingModeLayer::new(ampc, model, cfg).unwrap();
    let xs = states();
    let (n, _) = counted(|| {
        for (k, x) in xs.iter().enumerate() {
            std::hint::black_box(layer.control(k as f64 * 1e-3, x).unwrap());
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn constrained_step_allocates_nothing() {
    use flexlink::control::InputConstraints;
    let model = FlexibleLink::paper(0.045).unwrap();
    let mut ampc = Ampc::new(
        model,
        AmpcConfig {
            constraints: InputConstraints {
                u_min_nm: Some(-1.0),
                u_max_nm: Some(1.0),
                du_max_nm: Some(0.05),
            },
            ..AmpcConfig::default()
        },
    )
    .unwrap();
    let xs = states();
    let (n, bytes) = counted(|| {
        for x in &xs {
            std::hint::black_box(ampc.step(x).unwrap());
        }
    });
    assert_eq!(
        n,
        0,
        "{n} allocations ({bytes} bytes) over {} steps",
        xs.len()
    );
}

#[test]
fn output_constrained_step_allocates_nothing() {
    use flexlink::control::{InputConstraints, Output, OutputConstraint};
    let model = FlexibleLink::paper(0.045).unwrap();
    let mut ampc = Ampc::new(
        model,
        AmpcConfig {
            constraints: InputConstraints {
                u_min_nm: Some(-1.0),
                u_max_nm: Some(1.0),
                du_max_nm: None,
            },
            // A tip bound the test states' deflection (up to 1e-3 m) crosses: active.
            output_constraints: vec![
                OutputConstraint::soft(Output::Tip, Some(-1e-4), Some(1e-4)),
                OutputConstraint::soft(Output::ThetaDot, None, Some(10.0)),
            ],
            ..AmpcConfig::default()
        },
    )
    .unwrap();
    let xs = states();
    let mut active = 0;
    let (n, bytes) = counted(|| {
        for (k, x) in xs.iter().enumerate() {
            std::hint::black_box(ampc.control(k as f64 * 1e-3, x).unwrap());
            active += ampc.constrained_move().unwrap().any_active() as usize;
        }
    });
    assert!(
        active > 0,
        "the bound never bound: the test would prove nothing"
    );
    assert_eq!(
        n,
        0,
        "{n} allocations ({bytes} bytes) over {} steps",
        xs.len()
    );
}

#[test]
fn estimator_step_allocates_nothing() {
    // The legacy [estimator] (encoder + tip), the EKF on a quantized encoder + strain
    // gauge with a motor in volts, and the differentiator: simulated sensors in front.
    let sensors =
        "[sensors]\nchannels = [\"encoder\", \"strain\"]\n[sensors.strain]\nnoise = 1e-4\n";
    for text in [
        "[estimator]\nkind = \"ekf\"\n".to_string(),
        format!("{sensors}[estimator]\nkind = \"ekf\"\n[actuator]\nkind = \"dc-motor\"\n"),
        format!("{sensors}[estimator]\nkind = \"differentiator\"\n"),
    ] {
        let scenario = flexlink::scenario::Scenario::from_toml_str(&text).unwrap();
        let mut observed = scenario.controller().unwrap();
        let xs = states();
        let (n, _) = counted(|| {
            for (k, x) in xs.iter().enumerate() {
                std::hint::black_box(observed.control(k as f64 * 1e-3, x).unwrap());
            }
        });
        assert_eq!(n, 0, "{text}");
    }
}

#[test]
fn the_measured_step_allocates_nothing() {
    let text = "[sensors]\nchannels = [\"encoder\", \"strain\"]\n[sensors.strain]\nnoise = 1e-4\n\
                [estimator]\nkind = \"ekf\"\n[controller]\ndelay_samples = 1\n";
    let scenario = flexlink::scenario::Scenario::from_toml_str(text).unwrap();
    let mut measured = scenario.measured_controller().unwrap();
    let xs = states();
    let (n, _) = counted(|| {
        for (k, x) in xs.iter().enumerate() {
            let y = [x[0], 0.1 * x[1]];
            std::hint::black_box(measured.step_measured(k as f64 * 1e-3, &y).unwrap());
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn the_rig_protocol_allocates_nothing_per_sample() {
    use flexlink::control::Command;
    use flexlink::rig::protocol::{MeasurementDecoder, Status, encode_command, encode_measurement};
    let mut decoder = MeasurementDecoder::new(2).unwrap();
    let (mut buf, mut y) = ([0u8; 32], [0.0; 2]);
    let (allocs, _) = counted(|| {
        for k in 0..1000u64 {
            let n = encode_measurement(k as f64, k as f64 * 1e-3, &[0.1, 0.2], &mut buf).unwrap();
            let _ = decoder.decode(&buf[..n], &mut y).unwrap();
            let _ = decoder.decode(&buf[..n], &mut y); // a repeat, counted
            std::hint::black_box(encode_command(k, &Command::default(), Status::Running));
        }
    });
    assert_eq!(allocs, 0);
    assert_eq!(decoder.repeated, 1000);
}
