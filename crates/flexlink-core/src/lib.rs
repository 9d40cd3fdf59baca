//! flexlink's `no_std` core: what the controller needs at every sample, without `std`
//! or an allocator, generic over the scalar ([`Real`]: `f32` or `f64`), so that the
//! same code runs in `flexlink` on a PC and in firmware on a Cortex-M.
//!
//! This is the floor the rest moves onto (issue 35): the scalar, the small dense
//! products and their two roundings, the ZOH discretization, the MPC horizon in memory
//! that does not grow with `Np`, the Cholesky solves of the MPC move and the RK4 step (of the plant, the EKF and the sliding-mode layer)
//! so far. The `flexlink` crate calls these, so its outputs are
//! the core's.

#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod ampc;
pub mod cholesky;
pub mod discretize;
pub mod horizon;
pub mod kernel;
pub mod link;
mod real;
pub mod rk4;
pub mod selfcheck;

pub use real::{Real, sum};
