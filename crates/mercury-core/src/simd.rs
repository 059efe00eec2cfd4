//! The SIMD width of the pair kernel, chosen at run time: one binary runs on any x86-64 and
//! uses the widest vectors the CPU has (AVX-512: 8 lanes of f64; AVX2: 4; otherwise one
//! contact at a time). The kernel is generic over the number type ([`mercury_contact::Real`]),
//! so every width runs the same formulas and gives the same bits; [`SimdLevel`] can force any
//! width on any CPU that has its instructions (tests compare them).
//!
//! Dispatch goes through `pulp` (no `unsafe` here): the kernel is inlined into a function
//! compiled with the instruction set's target features, entered only after run-time
//! detection.

use mercury_contact::Lanes;

/// A lane width and the instruction set the kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimdLevel {
    /// One contact at a time (`f64`), baseline x86-64 instructions.
    Scalar,
    /// Four lanes with AVX2 (and FMA enabled, never used by the formulas).
    Avx2,
    /// Eight lanes with AVX2 (for tests of the AVX-512 width on AVX2 machines).
    Avx2x8,
    /// Eight lanes with AVX-512 (F, VL, DQ, BW, CD).
    Avx512,
}

impl SimdLevel {
    /// Every level.
    pub const ALL: [Self; 4] = [Self::Scalar, Self::Avx2, Self::Avx2x8, Self::Avx512];

    /// The widest level this CPU runs: AVX-512, AVX2 or scalar.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if pulp::x86::V4::try_new().is_some() {
                return Self::Avx512;
            }
            if pulp::x86::V3::try_new().is_some() {
                return Self::Avx2;
            }
        }
        Self::Scalar
    }

    /// Whether this CPU has the instructions of the level.
    pub fn available(self) -> bool {
        match self {
            Self::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 | Self::Avx2x8 => pulp::x86::V3::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Lanes computed side by side.
    pub fn lanes(self) -> usize {
        match self {
            Self::Scalar => 1,
            Self::Avx2 => 4,
            Self::Avx2x8 | Self::Avx512 => 8,
        }
    }

    /// Name for logs ("avx512 x8", ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2 x4",
            Self::Avx2x8 => "avx2 x8",
            Self::Avx512 => "avx512 x8",
        }
    }
}

/// Something generic over the kernel's number type, run by [`dispatch`].
pub(crate) trait WithReal {
    type Output;
    fn run<R: mercury_contact::Real>(self) -> Self::Output;
}

/// Runs `op` at `level` (which must be [`SimdLevel::available`]; an unavailable level runs
/// the scalar path).
#[inline(always)]
pub(crate) fn dispatch<Op: WithReal>(level: SimdLevel, op: Op) -> Op::Output {
    match level {
        SimdLevel::Scalar => op.run::<f64>(),
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Avx2 => match pulp::x86::V3::try_new() {
            Some(simd) => simd.vectorize(
                #[inline(always)]
                || op.run::<Lanes<4>>(),
            ),
            None => op.run::<f64>(),
        },
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Avx2x8 => match pulp::x86::V3::try_new() {
            Some(simd) => simd.vectorize(
                #[inline(always)]
                || op.run::<Lanes<8>>(),
            ),
            None => op.run::<f64>(),
        },
        #[cfg(target_arch = "x86_64")]
        SimdLevel::Avx512 => match pulp::x86::V4::try_new() {
            Some(simd) => simd.vectorize(
                #[inline(always)]
                || op.run::<Lanes<8>>(),
            ),
            None => op.run::<f64>(),
        },
        #[cfg(not(target_arch = "x86_64"))]
        _ => op.run::<f64>(),
    }
}

/// Runs `f` compiled with AVX2 when the CPU has it (for passes that are not generic over
/// lanes but vectorise by themselves, such as the drift pass); `f` must be inlined.
#[inline(always)]
pub(crate) fn with_avx2<T>(f: impl FnOnce() -> T) -> T {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(f);
    }
    f()
}

/// Runs `op` at the AVX2 x4 or AVX-512 level only (for code compiled at no other width);
/// `level` must be one of the two and available.
#[inline(always)]
pub(crate) fn dispatch_wide<Op: WithReal>(level: SimdLevel, op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    match level {
        SimdLevel::Avx2 => {
            if let Some(simd) = pulp::x86::V3::try_new() {
                return simd.vectorize(
                    #[inline(always)]
                    || op.run::<Lanes<4>>(),
                );
            }
        }
        SimdLevel::Avx512 => {
            if let Some(simd) = pulp::x86::V4::try_new() {
                return simd.vectorize(
                    #[inline(always)]
                    || op.run::<Lanes<8>>(),
                );
            }
        }
        _ => {}
    }
    unreachable!("no wide kernel at {level:?}")
}
