//! The adaptive MPC: the linearize-discretize-predict-solve step of the paper's Sec. 3,
//! its fast horizon sums, and its input and output constraints.

mod ampc;
mod constrained;
mod horizon;
mod output_constraint;
mod prediction;

pub use ampc::{
    Ampc, AmpcConfig, HorizonMethod, LinearFeedback, MAX_NC, MAX_NP, MAX_NP_DENSE, N_OUTPUTS,
    incremental_model,
};
pub use constrained::{ConstrainedMove, InputConstraints};
pub use horizon::{
    FastHorizon, HorizonError, dense_hessian_gradient, incremental_flops, lyapunov_sum,
    solve_flops, solve_spd_in_place,
};
pub use output_constraint::{
    DEFAULT_POINTS, Instants, MAX_CONSTRAINT_INSTANTS, MAX_OUTPUT_CONSTRAINTS, OutputConstraint,
    PENALTY_FACTOR,
};
pub use prediction::{OutputPrediction, PredictionSink};
