//! The small dense products of the hot loops (ZOH, horizon doubling, EKF covariance),
//! written once in the `no_std` core (`flexlink_core::kernel`) and compiled twice here:
//! for baseline x86-64 (SSE2, separate multiply and add) and with AVX2 + FMA, the copy
//! chosen once per process from what the CPU has.
//!
//! Binaries stay runnable on any x86-64; on a CPU with AVX2 and FMA (Intel since 2013,
//! AMD since 2015) a 12x12 product runs about 1.7x faster (`flexlink bench`). The two
//! copies differ only in rounding (a fused multiply-add rounds once);
//! `FLEXLINK_KERNEL=portable` pins the portable copy, for results bit-identical across
//! x86-64 machines.

use std::sync::atomic::{AtomicU8, Ordering};

use flexlink_core::kernel::{mul, symmetric_sandwich};
use nalgebra::SMatrix;

/// Which compiled copy of the hot loops runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Baseline x86-64 (or any other target): separate multiply and add.
    Portable,
    /// AVX2 with fused multiply-add (x86-64 CPUs that have both).
    Avx2Fma,
}

/// The environment variable that pins a kernel: `portable` or `auto` (the default).
pub const KERNEL_ENV: &str = "FLEXLINK_KERNEL";

/// Why a kernel cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelError {
    /// `FLEXLINK_KERNEL` holds something else than `auto` or `portable`.
    #[error("{KERNEL_ENV} = {value:?}: expected \"auto\" or \"portable\"")]
    BadEnv {
        /// The variable's value.
        value: String,
    },
    /// AVX2 + FMA was asked for on a CPU without them.
    #[error("this CPU has no AVX2 + FMA")]
    Unsupported,
}

/// 0: not chosen yet; else `1 + Kernel as u8`.
static ACTIVE: AtomicU8 = AtomicU8::new(0);

impl Kernel {
    /// The fastest kernel this CPU runs.
    pub fn best_supported() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Kernel::Avx2Fma;
        }
        Kernel::Portable
    }

    /// The kernel `FLEXLINK_KERNEL` asks for (unset or `auto`: the best supported).
    pub fn from_env() -> Result<Kernel, KernelError> {
        let Some(raw) = std::env::var_os(KERNEL_ENV) else {
            return Ok(Self::best_supported());
        };
        match raw.to_str() {
            Some(v) if v.is_empty() || v.eq_ignore_ascii_case("auto") => Ok(Self::best_supported()),
            Some(v) if v.eq_ignore_ascii_case("portable") => Ok(Kernel::Portable),
            // Not UTF-8 is malformed too, not unset.
            _ => Err(KernelError::BadEnv {
                value: raw.to_string_lossy().into_owned(),
            }),
        }
    }

    /// The kernel in use: chosen on the first call (from `FLEXLINK_KERNEL`, falling back
    /// to the best supported when the variable is malformed; the CLI refuses that
    /// instead), then an atomic load. Controllers call it when they are built, so the
    /// control step itself never reads the environment.
    pub fn active() -> Kernel {
        match ACTIVE.load(Ordering::Relaxed) {
            1 => Kernel::Portable,
            2 => Kernel::Avx2Fma,
            _ => {
                let chosen = Self::from_env().unwrap_or_else(|_| Self::best_supported());
                ACTIVE.store(1 + chosen as u8, Ordering::Relaxed);
                chosen
            }
        }
    }

    /// Read `FLEXLINK_KERNEL` and use what it asks for from now on, or say why not: what
    /// each front door (CLI, Python import, FMI instantiation) calls first, so that a
    /// malformed value is refused there instead of silently replaced.
    pub fn activate_from_env() -> Result<Kernel, KernelError> {
        let kernel = Self::from_env()?;
        Self::set_active(kernel)?;
        Ok(kernel)
    }

    /// Use `kernel` from now on, process-wide (for benchmarks comparing the two).
    pub fn set_active(kernel: Kernel) -> Result<(), KernelError> {
        if kernel == Kernel::Avx2Fma && Self::best_supported() != Kernel::Avx2Fma {
            return Err(KernelError::Unsupported);
        }
        ACTIVE.store(1 + kernel as u8, Ordering::Relaxed);
        Ok(())
    }

    /// `"portable"` or `"avx2+fma"`.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2Fma => "avx2+fma",
        }
    }
}

/// A computation written once for both kernel copies: `run::<FMA>` (marked
/// `#[inline(always)]`, as everything it calls) is compiled into the portable copy and
/// into the AVX2 + FMA one, and [`dispatch`] runs the active one.
pub(crate) trait KernelWork {
    /// What the computation returns.
    type Output;
    /// The computation in kernel copy `FMA`.
    fn run<const FMA: bool>(self) -> Self::Output;
}

/// Run `work` in the active kernel's copy: the only place where the AVX2 + FMA copy is
/// entered.
#[inline(always)]
pub(crate) fn dispatch<W: KernelWork>(work: W) -> W::Output {
    #[cfg(target_arch = "x86_64")]
    if Kernel::active() == Kernel::Avx2Fma {
        #[target_feature(enable = "avx2,fma")]
        fn fused<W: KernelWork>(work: W) -> W::Output {
            work.run::<true>()
        }
        // SAFETY: `Avx2Fma` is only ever active on a CPU that has AVX2 and FMA: it is
        // chosen by `best_supported` (CPUID) or refused by `set_active`.
        return unsafe { fused(work) };
    }
    work.run::<false>()
}

/// Chains and rounds of [`peak_gflops`].
const PEAK_CHAINS: usize = 32;
const PEAK_ROUNDS: usize = 10_000;

/// The arithmetic peak of `kernel`'s instructions on this core (GFLOP/s, one run): 32
/// independent chains `x <- x b + c`, nothing loaded or stored, in the instructions the
/// copy is made of — SSE2 multiply and add for the portable one, AVX2 fused
/// multiply-adds for the other (`None` if the CPU has none). Written with intrinsics:
/// the compiler does not vectorize such a loop by itself, and a ceiling must be one.
pub fn peak_gflops(kernel: Kernel) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        use std::hint::black_box;
        // b < 1 and c > 0: every chain converges to c / (1 - b); no overflow, no
        // subnormal numbers.
        let (b, c) = (black_box(0.999_999_9), black_box(1e-7));
        #[target_feature(enable = "sse2")]
        fn sse2(b: f64, c: f64) -> f64 {
            let (b, c) = (_mm_set1_pd(b), _mm_set1_pd(c));
            let mut x = [_mm_set1_pd(1.0); PEAK_CHAINS / 2];
            for _ in 0..PEAK_ROUNDS {
                for v in x.iter_mut() {
                    *v = _mm_add_pd(_mm_mul_pd(*v, b), c);
                }
            }
            let sum = x.iter().fold(_mm_setzero_pd(), |s, v| _mm_add_pd(s, *v));
            _mm_cvtsd_f64(sum)
        }
        #[target_feature(enable = "avx2,fma")]
        fn fused(b: f64, c: f64) -> f64 {
            let (b, c) = (_mm256_set1_pd(b), _mm256_set1_pd(c));
            let mut x = [_mm256_set1_pd(1.0); PEAK_CHAINS / 4];
            for _ in 0..PEAK_ROUNDS {
                for v in x.iter_mut() {
                    *v = _mm256_fmadd_pd(*v, b, c);
                }
            }
            let sum = x
                .iter()
                .fold(_mm256_setzero_pd(), |s, v| _mm256_add_pd(s, *v));
            _mm256_cvtsd_f64(sum)
        }
        let t0 = std::time::Instant::now();
        let sum = match kernel {
            // SAFETY: SSE2 is part of every x86-64 CPU.
            Kernel::Portable => unsafe { sse2(b, c) },
            Kernel::Avx2Fma if Kernel::best_supported() == Kernel::Avx2Fma => {
                // SAFETY: checked just above (CPUID).
                unsafe { fused(b, c) }
            }
            Kernel::Avx2Fma => return None,
        };
        black_box(sum);
        Some((2 * PEAK_CHAINS * PEAK_ROUNDS) as f64 / t0.elapsed().as_secs_f64() / 1e9)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = kernel;
        None
    }
}

/// `A B` in the active kernel's copy (for the bench's per-product figure).
pub fn mul_active<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    struct Product<'a, const N: usize>(&'a SMatrix<f64, N, N>, &'a SMatrix<f64, N, N>);
    impl<const N: usize> KernelWork for Product<'_, N> {
        type Output = SMatrix<f64, N, N>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Self::Output {
            mul::<FMA, N, N, N, f64>(self.0, self.1)
        }
    }
    dispatch(Product(a, b))
}

/// [`symmetric_sandwich`] in the active kernel's copy.
pub(crate) fn symmetric_sandwich_active<const N: usize>(
    p: &SMatrix<f64, N, N>,
    g: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    struct Sandwich<'a, const N: usize>(&'a SMatrix<f64, N, N>, &'a SMatrix<f64, N, N>);
    impl<const N: usize> KernelWork for Sandwich<'_, N> {
        type Output = SMatrix<f64, N, N>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Self::Output {
            symmetric_sandwich::<FMA, N, f64>(self.0, self.1)
        }
    }
    dispatch(Sandwich(p, g))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_supported_kernel_becomes_active() {
        // (Switching kernels here would race the other tests of this binary.)
        let k = Kernel::active();
        assert!(k == Kernel::Portable || Kernel::best_supported() == Kernel::Avx2Fma);
        assert_eq!(Kernel::set_active(k), Ok(()));
        if Kernel::best_supported() == Kernel::Portable {
            assert_eq!(
                Kernel::set_active(Kernel::Avx2Fma),
                Err(KernelError::Unsupported)
            );
        }
    }
}
