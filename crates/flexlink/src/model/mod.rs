//! Plant models: the one-link flexible manipulator with `N` assumed modes.
//!
//! Equations of motion (Lagrange, orthogonal clamped-free modes, no gravity):
//!
//! ```text
//! M(q) [theta_dd, q_dd]' + Hd [theta_d, q_d]' + h(q, theta_d, q_d) + K [theta, q]' = [tau, 0]'
//! M(q) = [[J + sum m_i q_i^2, c'], [c, diag(m)]]
//! h    = [2 theta_d sum m_i q_i q_d_i,  -m_i q_i theta_d^2]
//! K    = diag(0, k_i),  Hd = diag(alpha_m, 2 xi_i m_i omega_i),  omega_i = sqrt(k_i / m_i)
//! ```
//!
//! The state is `x = [theta, q_1..q_N, theta_dot, q_dot_1..q_dot_N]` and the
//! model is written `x_dot = f(x) + g(x) tau`. `M(q)` is an arrow matrix, so every
//! solve is a closed-form Schur complement in O(N): nothing here allocates.

mod actuator;
mod beam;
mod coefficient;
mod error;
mod flexible_link;
mod link_coefficients;
mod masses;
mod motor;

pub use actuator::ActuatorModel;
pub use beam::{
    APPENDIX_MODE_SCALE, BeamParameters, ModeNormalization, ModeShape, clamped_free_root, integrate,
};
pub use coefficient::{COEFFICIENTS, Coefficient, CoefficientInfo};
pub use error::ModelError;
pub(crate) use error::{blame, invalid, require_non_negative, require_positive};
pub use flexible_link::FlexibleLink;
pub(crate) use link_coefficients::MAX_COEFFICIENT_NUMBERS;
pub use link_coefficients::{
    COULOMB_SMOOTHING_RAD_S, LinkCoefficients, ModeCoefficients, PAPER_DAMPING_RATIO, TipPayload,
};
pub use motor::{DcMotor, PowerBalance};

/// The sizes the core's equations are fixed at: at most 5 assumed modes, 6 generalized
/// coordinates (`theta` plus the modes), 12 states.
pub use flexlink_core::link::{MAX_COORDS, MAX_MODES, MAX_STATES};

// Every state the model has fits the workspace of the core's RK4 step.
const _: () = assert!(MAX_STATES <= flexlink_core::rk4::MAX_DIM);
