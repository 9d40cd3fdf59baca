//! Dense Cholesky factorization and solves for the small symmetric positive definite
//! systems of the MPC move: the `no_std` core's (`flexlink_core::cholesky`), here in
//! `f64`.

pub use flexlink_core::cholesky::{cholesky_in_place, cholesky_solve};
