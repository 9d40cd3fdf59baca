//! The scalar the core computes in: `f64` on a PC or a Cortex-M7's double-precision
//! unit, `f32` on a Cortex-M4F's single-precision one.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use nalgebra::{ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign, Scalar};
use num_traits::{One, Zero};

/// A floating-point scalar: its arithmetic, and the few functions the core calls (from
/// the host's library with the `std` feature, from `libm` without it; `sqrt` is
/// correctly rounded in both). Also what nalgebra's fixed-size matrices ask of their
/// entries, so that the core's products run on them.
pub trait Real:
    Copy
    + Scalar
    + Zero
    + One
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + ClosedDivAssign
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The machine epsilon.
    const EPSILON: Self;

    /// `v` rounded to this precision.
    fn from_f64(v: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// The square root.
    fn sqrt(self) -> Self;
    /// The absolute value.
    fn abs(self) -> Self;
    /// Whether it is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// Whether it is NaN.
    fn is_nan(self) -> bool;
    /// `self a + b` with one rounding.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// The base-2 logarithm.
    fn log2(self) -> Self;
    /// The smallest integer not below it.
    fn ceil(self) -> Self;
    /// The larger of the two (the other if one is NaN).
    fn max(self, other: Self) -> Self;
    /// The hyperbolic tangent.
    fn tanh(self) -> Self;
    /// 1 with the sign of `self` (of a zero too), NaN for NaN.
    fn signum(self) -> Self;
}

/// The sum of `terms` from the left, starting as `std`'s float sum does (from -0, so
/// that a sum of negative zeros keeps its sign): the same number, bit for bit.
#[inline]
pub fn sum<R: Real>(terms: impl Iterator<Item = R>) -> R {
    terms.fold(-R::ZERO, |acc, v| acc + v)
}

/// `$t`'s method with the `std` feature, else `$libm` (which computes the same
/// correctly rounded or exact result for sqrt, fma, ceil and fmax; log2 only feeds
/// integer counts that agree away from exact powers of two; tanh may differ from the
/// host's library in the last place).
macro_rules! host_or_libm {
    ($t:ty, $method:ident, $libm:path, $($arg:expr),+) => {{
        #[cfg(feature = "std")]
        {
            <$t>::$method($($arg),+)
        }
        #[cfg(not(feature = "std"))]
        {
            $libm($($arg),+)
        }
    }};
}

macro_rules! real {
    (
        $t:ty, $sqrt:path, $abs:path, $fma:path, $log2:path, $ceil:path, $max:path,
        $tanh:path, $copysign:path
    ) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const EPSILON: Self = <$t>::EPSILON;

            #[inline]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn sqrt(self) -> Self {
                host_or_libm!($t, sqrt, $sqrt, self)
            }
            #[inline]
            fn abs(self) -> Self {
                $abs(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn is_nan(self) -> bool {
                <$t>::is_nan(self)
            }
            #[inline]
            fn mul_add(self, a: Self, b: Self) -> Self {
                host_or_libm!($t, mul_add, $fma, self, a, b)
            }
            #[inline]
            fn log2(self) -> Self {
                host_or_libm!($t, log2, $log2, self)
            }
            #[inline]
            fn ceil(self) -> Self {
                host_or_libm!($t, ceil, $ceil, self)
            }
            #[inline]
            fn max(self, other: Self) -> Self {
                host_or_libm!($t, max, $max, self, other)
            }
            #[inline]
            fn tanh(self) -> Self {
                host_or_libm!($t, tanh, $tanh, self)
            }
            #[inline]
            fn signum(self) -> Self {
                if self.is_nan() {
                    self
                } else {
                    $copysign(1.0, self)
                }
            }
        }
    };
}

real!(
    f64,
    libm::sqrt,
    libm::fabs,
    libm::fma,
    libm::log2,
    libm::ceil,
    libm::fmax,
    libm::tanh,
    libm::copysign
);
real!(
    f32,
    libm::sqrtf,
    libm::fabsf,
    libm::fmaf,
    libm::log2f,
    libm::ceilf,
    libm::fmaxf,
    libm::tanhf,
    libm::copysignf
);
