//! Studies: many runs of scenarios at once — sweeps, Monte Carlo, the controller
//! comparison, the paper's horizon and robustness study.

pub mod compare;
pub mod paper;
pub mod run;
pub mod sweep;
