//! Fixed-step classical Runge–Kutta (RK4) with a zero-order-held input: the `no_std`
//! core's (`flexlink_core::rk4`), here in `f64`.

/// RK4 workspace for a state of at most `flexlink_core::rk4::MAX_DIM` entries, in fixed
/// arrays (`model` checks at compile time that its largest state fits).
pub type Rk4 = flexlink_core::rk4::Rk4<f64>;
