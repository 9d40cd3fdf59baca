//! The classic controllers flexlink compares against: LQR, PD with strain feedback, and
//! input shaping of any of them.

mod lqr;
mod pd;
mod shaper;

pub use lqr::{Lqr, LqrConfig, LqrDesign};
pub use pd::{Pd, PdConfig};
pub use shaper::{ShapedReference, Shaper, ShaperKind, Tracking};
