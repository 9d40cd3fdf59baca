//! flexlink: robust adaptive model predictive control of a one-link flexible manipulator.
//!
//! Data flows one way: a [`scenario`] file is validated into a true plant, the
//! controller's nominal model, a controller stack and disturbances; [`sim`] runs the
//! closed loop into a trajectory; [`metrics`] measures it; [`studies`] run many of them.
//! Below them all, [`numerics`] holds the solvers and steppers. Writing files is the
//! `flexlink-report` crate's, except the one output-directory writer, [`output`].
//!
//! ```
//! use flexlink::control::{Ampc, AmpcConfig};
//! use flexlink::model::FlexibleLink;
//! use flexlink::sim::{simulate, DisturbanceSignal, SimSettings};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let plant = FlexibleLink::paper(0.045)?; // the simulated plant
//! let model = plant.clone(); // the controller's model: a separate value
//! let mut ampc = Ampc::new(model, AmpcConfig::default())?; // Table 2, Np = 2000
//! let settings = SimSettings { step_s: 1e-3, duration_s: 10.0, divergence_bound: 1e3 };
//! let traj = simulate(&plant, &mut ampc, &mut DisturbanceSignal::none(),
//!                     &[0.0; 4], &settings, &mut |_| {})?;
//! let metrics = flexlink::metrics::Metrics::of(&traj, std::f64::consts::FRAC_PI_2);
//! assert_eq!(metrics.overshoot_pct, Some(0.0));
//! assert!((metrics.settling_time_s.unwrap() - 2.2189).abs() < 0.05); // Table 3, case 3
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

// Each item has one path: a module's `mod.rs` re-exports its files' public items and
// keeps the files private. The submodules that stay public are namespaces of their
// own, not re-exported: `control::linear` (the linear-model helpers), `numerics::kernel`
// (the SIMD kernel choice), `rig::protocol` (the datagram layout), `sim::interrupt`
// (the process-wide stop request) and `studies::{compare, paper, run, sweep}`.

/// The `no_std` core the controller is moving onto (numerics generic over `f32` and
/// `f64`, for microcontrollers).
pub use flexlink_core;

pub mod control;
pub mod firmware;
pub mod identify;
pub mod metrics;
pub mod model;
pub mod names;
pub mod numerics;
pub mod output;
pub mod rig;
pub mod scenario;
pub mod sensors;
pub mod sim;
pub mod studies;
pub mod tune;
