//! The numerical floor: generic solvers and steppers that know nothing of the link, the
//! controllers or the scenarios, and import nothing else of the crate.
//!
//! Every layer above may use these; none of them may use a layer above (the layering test,
//! `tests/layering.rs`, checks it).

pub(crate) mod cholesky;
pub(crate) mod discretize;
mod expm;
pub mod kernel;
mod qp;
mod riccati;
mod rk4;
mod spectral;

pub use discretize::{
    Balancing, Discretization, DiscretizeError, ZohPlan, discretize, discretize_balanced,
};
pub use expm::checked_exp;
pub use qp::{ActiveSetQp, QpError};
pub use riccati::{RiccatiError, lqr_gain, relative_residual, solve_dare};
pub use rk4::Rk4;
pub use spectral::{eigenvalues, singular_values, spectral_radius, svd, symmetric_eigen};
