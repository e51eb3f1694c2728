//! Four `f64` lanes for the contact kernel ([`crate::physics::contact::hertz_mindlin_x4`])
//! and the basal rule ([`crate::physics::basal::literal_mean_x4`]), in whichever instruction
//! set the CPU running the step has.
//!
//! The kernel is written once over [`Lanes`]. [`wide::f64x4`] is the portable form: two
//! SSE2 halves in a default x86-64 build, whatever the CPU (the `wide` crate picks its width
//! when it is compiled). On x86-64 CPUs with AVX2 the step runs the kernel on [`Avx`], one
//! 256-bit register, chosen at run time through [`pulp`]'s x86-64-v3 token, whose `unsafe`
//! stays inside that crate (this one forbids it). Where the CPU also has AVX-512 the same
//! code runs in a region compiled for x86-64-v4: the kernel keeps its four lanes, and the
//! plain loops beside it (a span's chain of square roots, `world::forces`) are laid by the
//! compiler into eight. Every operation used is an IEEE one
//! rounded once (add, subtract, multiply, divide, square root) or exact (abs, compare,
//! select, transpose), and no multiply and add are fused, so both forms give the scalar
//! kernel's bits lane by lane: the artefact ids do not depend on the CPU (DECISIONS.md D27).

use std::ops::{Add, Div, Mul, Neg, Sub, SubAssign};

/// Four `f64` lanes and the operations the contact kernel needs. A mask is a value of the
/// same type whose lanes are all ones (true) or all zeros (false), as SIMD compares give.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + SubAssign
{
    /// The token that proves the instruction set is there (`()` for the portable form).
    type Isa: Copy;
    /// The token of this value's instruction set.
    fn isa(self) -> Self::Isa;
    /// Every lane `x`.
    fn splat(isa: Self::Isa, x: f64) -> Self;
    /// Lane k from `a[k]`.
    fn from_array(isa: Self::Isa, a: [f64; 4]) -> Self;
    /// The lanes, lane k at index k.
    fn to_array(self) -> [f64; 4];
    /// √ per lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// |x| per lane (the sign bit cleared).
    fn abs(self) -> Self;
    /// Mask of `self < other` (false where either is NaN).
    fn lt(self, other: Self) -> Self;
    /// Mask of `self > other` (false where either is NaN).
    fn gt(self, other: Self) -> Self;
    /// Mask of `self <= other` (false where either is NaN).
    fn le(self, other: Self) -> Self;
    /// Mask of `self == other` (false where either is NaN).
    fn eq(self, other: Self) -> Self;
    /// Mask of the lanes that are NaN.
    fn is_nan(self) -> Self;
    /// Per lane, either mask set.
    fn or(self, other: Self) -> Self;
    /// Per lane, `if_true` where this mask is set, else `if_false`.
    fn select(self, if_true: Self, if_false: Self) -> Self;
    /// Whether any lane of this mask is set.
    fn any(self) -> bool;
    /// Whether every lane of this mask is set.
    fn all(self) -> bool;
    /// The 4 × 4 transpose: lane k of output l is lane l of `rows[k]` (values moved, not
    /// computed).
    fn transpose(rows: [Self; 4]) -> [Self; 4];
}

impl Lanes for wide::f64x4 {
    type Isa = ();
    #[inline(always)]
    fn isa(self) {}
    #[inline(always)]
    fn splat(_: (), x: f64) -> Self {
        wide::f64x4::splat(x)
    }
    #[inline(always)]
    fn from_array(_: (), a: [f64; 4]) -> Self {
        wide::f64x4::from(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        wide::f64x4::to_array(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        wide::f64x4::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        wide::f64x4::abs(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Self {
        wide::f64x4::simd_lt(self, other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Self {
        wide::f64x4::simd_gt(self, other)
    }
    #[inline(always)]
    fn le(self, other: Self) -> Self {
        wide::f64x4::simd_le(self, other)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Self {
        wide::f64x4::simd_eq(self, other)
    }
    #[inline(always)]
    fn is_nan(self) -> Self {
        wide::f64x4::is_nan(self)
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        self | other
    }
    #[inline(always)]
    fn select(self, if_true: Self, if_false: Self) -> Self {
        wide::f64x4::select(self, if_true, if_false)
    }
    #[inline(always)]
    fn any(self) -> bool {
        wide::f64x4::any(self)
    }
    #[inline(always)]
    fn all(self) -> bool {
        wide::f64x4::all(self)
    }
    #[inline(always)]
    fn transpose(rows: [Self; 4]) -> [Self; 4] {
        let r = rows.map(wide::f64x4::to_array);
        std::array::from_fn(|l| wide::f64x4::from([r[0][l], r[1][l], r[2][l], r[3][l]]))
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx::Avx;

/// The environment variable that forces the portable lanes (`DRAGNET_LANES=portable`) or the
/// x86-64-v3 region on a CPU with AVX-512 (`avx2`), so that one binary on one machine can
/// show that every form computes the same bits, or time them side by side. Unset or `auto`:
/// the CPU's best.
pub const LANES_ENV: &str = "DRAGNET_LANES";

/// Which lanes the step uses, from [`LANES_ENV`]; the error names the value and what is
/// allowed (the CLI checks it before any work, so the step itself never meets a bad one).
pub fn lanes_from_env() -> Result<LaneChoice, LaneChoiceError> {
    match std::env::var(LANES_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(LaneChoice::Auto),
        Ok(v) if v == "auto" => Ok(LaneChoice::Auto),
        Ok(v) if v == "avx2" => Ok(LaneChoice::Avx2),
        Ok(v) if v == "portable" => Ok(LaneChoice::Portable),
        Ok(v) => Err(LaneChoiceError { value: v }),
        Err(std::env::VarError::NotUnicode(v)) => Err(LaneChoiceError {
            value: v.to_string_lossy().into_owned(),
        }),
    }
}

/// A value of [`LANES_ENV`] that names no lane choice.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{LANES_ENV} = {value:?} is not a lane choice: allowed are \"auto\" (the CPU's best), \
     \"avx2\" (x86-64-v3 even where the CPU has AVX-512) and \"portable\""
)]
pub struct LaneChoiceError {
    /// The value found.
    pub value: String,
}

/// The lanes asked for: the CPU's best, or the portable form everywhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneChoice {
    /// [`Avx`] where the CPU has x86-64-v3, in an x86-64-v4 region where it has AVX-512,
    /// else portable.
    Auto,
    /// [`Avx`] in an x86-64-v3 region where the CPU has it (never x86-64-v4), else portable.
    Avx2,
    /// [`wide::f64x4`] whatever the CPU.
    Portable,
}

/// The lane choice of [`LANES_ENV`], read once (a value the CLI would refuse counts as
/// `auto`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn lane_choice() -> LaneChoice {
    static CHOICE: std::sync::OnceLock<LaneChoice> = std::sync::OnceLock::new();
    *CHOICE.get_or_init(|| lanes_from_env().unwrap_or(LaneChoice::Auto))
}

/// The x86-64-v3 token if the step is to use it: the CPU has it and [`LANES_ENV`] does not
/// ask for the portable lanes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx_token() -> Option<pulp::x86::V3> {
    match lane_choice() {
        LaneChoice::Portable => None,
        _ => pulp::x86::V3::try_new(),
    }
}

/// The x86-64-v4 token if the step is to use it: the CPU has AVX-512 and [`LANES_ENV`] asks
/// for the CPU's best.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx512_token() -> Option<pulp::x86::V4> {
    match lane_choice() {
        LaneChoice::Auto => pulp::x86::V4::try_new(),
        _ => None,
    }
}

/// Runs `f` with the best [`Lanes`] this CPU has: [`Avx`] inside a region compiled for
/// x86-64-v4 where the CPU has AVX-512, for x86-64-v3 where it has that (detected once, then
/// a load), else [`wide::f64x4`].
/// `f` must be `#[inline(always)]` down to the kernel for the AVX region to cover it.
#[inline(always)]
pub fn with_best_lanes<R>(f: impl WithLanes<Output = R>) -> R {
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = avx_token() {
        if let Some(v4) = avx512_token() {
            return v4.vectorize(avx::Region { v3, f });
        }
        return v3.vectorize(avx::Region { v3, f });
    }
    f.run::<wide::f64x4>(())
}

/// The lanes the step runs on here, for the record of a benchmark.
pub fn lanes_in_use() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if avx_token().is_some() {
        return if avx512_token().is_some() {
            "avx (x86-64-v4 region)"
        } else {
            "avx (x86-64-v3)"
        };
    }
    "portable (wide)"
}

/// Code generic over the lane type, which [`with_best_lanes`] runs with the CPU's best.
pub trait WithLanes {
    /// What the code returns.
    type Output;
    /// The code, with `isa` the token of the chosen lanes.
    fn run<L: Lanes>(self, isa: L::Isa) -> Self::Output;
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Lanes, WithLanes};
    use pulp::x86::V3;
    use std::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ, _CMP_UNORD_Q,
    };
    use std::ops::{Add, Div, Mul, Neg, Sub, SubAssign};

    /// Four lanes in one AVX register, with the token that proves the CPU has x86-64-v3.
    #[derive(Clone, Copy)]
    pub struct Avx {
        v3: V3,
        v: __m256d,
    }

    impl std::fmt::Debug for Avx {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.debug_tuple("Avx").field(&self.to_array()).finish()
        }
    }

    impl Avx {
        #[inline(always)]
        fn with(self, v: __m256d) -> Self {
            Avx { v3: self.v3, v }
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $method(self, rhs: Avx) -> Avx {
                    self.with(self.v3.avx.$intrinsic(self.v, rhs.v))
                }
            }
        };
    }
    binary!(Add, add, _mm256_add_pd);
    binary!(Sub, sub, _mm256_sub_pd);
    binary!(Mul, mul, _mm256_mul_pd);
    binary!(Div, div, _mm256_div_pd);

    impl Neg for Avx {
        type Output = Avx;
        /// The sign bit flipped, as `-x` does on a scalar.
        #[inline(always)]
        fn neg(self) -> Avx {
            let sign = self.v3.avx._mm256_set1_pd(-0.0);
            self.with(self.v3.avx._mm256_xor_pd(self.v, sign))
        }
    }

    impl SubAssign for Avx {
        #[inline(always)]
        fn sub_assign(&mut self, rhs: Avx) {
            *self = *self - rhs;
        }
    }

    impl Lanes for Avx {
        type Isa = V3;
        #[inline(always)]
        fn isa(self) -> V3 {
            self.v3
        }
        #[inline(always)]
        fn splat(v3: V3, x: f64) -> Self {
            Avx {
                v3,
                v: v3.avx._mm256_set1_pd(x),
            }
        }
        #[inline(always)]
        fn from_array(v3: V3, a: [f64; 4]) -> Self {
            Avx {
                v3,
                v: v3.avx._mm256_setr_pd(a[0], a[1], a[2], a[3]),
            }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            pulp::bytemuck::cast(self.v)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            self.with(self.v3.avx._mm256_sqrt_pd(self.v))
        }
        #[inline(always)]
        fn abs(self) -> Self {
            let sign = self.v3.avx._mm256_set1_pd(-0.0);
            self.with(self.v3.avx._mm256_andnot_pd(sign, self.v))
        }
        #[inline(always)]
        fn lt(self, other: Self) -> Self {
            self.with(self.v3.avx._mm256_cmp_pd::<_CMP_LT_OQ>(self.v, other.v))
        }
        #[inline(always)]
        fn gt(self, other: Self) -> Self {
            self.with(self.v3.avx._mm256_cmp_pd::<_CMP_GT_OQ>(self.v, other.v))
        }
        #[inline(always)]
        fn le(self, other: Self) -> Self {
            self.with(self.v3.avx._mm256_cmp_pd::<_CMP_LE_OQ>(self.v, other.v))
        }
        #[inline(always)]
        fn eq(self, other: Self) -> Self {
            self.with(self.v3.avx._mm256_cmp_pd::<_CMP_EQ_OQ>(self.v, other.v))
        }
        #[inline(always)]
        fn is_nan(self) -> Self {
            self.with(self.v3.avx._mm256_cmp_pd::<_CMP_UNORD_Q>(self.v, self.v))
        }
        #[inline(always)]
        fn or(self, other: Self) -> Self {
            self.with(self.v3.avx._mm256_or_pd(self.v, other.v))
        }
        #[inline(always)]
        fn select(self, if_true: Self, if_false: Self) -> Self {
            self.with(self.v3.avx._mm256_blendv_pd(if_false.v, if_true.v, self.v))
        }
        #[inline(always)]
        fn any(self) -> bool {
            self.v3.avx._mm256_movemask_pd(self.v) != 0
        }
        #[inline(always)]
        fn all(self) -> bool {
            self.v3.avx._mm256_movemask_pd(self.v) == 0b1111
        }
        #[inline(always)]
        fn transpose(rows: [Self; 4]) -> [Self; 4] {
            let avx = rows[0].v3.avx;
            let [r0, r1, r2, r3] = [rows[0].v, rows[1].v, rows[2].v, rows[3].v];
            let t0 = avx._mm256_unpacklo_pd(r0, r1);
            let t1 = avx._mm256_unpackhi_pd(r0, r1);
            let t2 = avx._mm256_unpacklo_pd(r2, r3);
            let t3 = avx._mm256_unpackhi_pd(r2, r3);
            [
                rows[0].with(avx._mm256_permute2f128_pd::<0x20>(t0, t2)),
                rows[0].with(avx._mm256_permute2f128_pd::<0x20>(t1, t3)),
                rows[0].with(avx._mm256_permute2f128_pd::<0x31>(t0, t2)),
                rows[0].with(avx._mm256_permute2f128_pd::<0x31>(t1, t3)),
            ]
        }
    }

    /// A [`WithLanes`] run inside pulp's x86-64-v3 region.
    pub(super) struct Region<F> {
        pub(super) v3: V3,
        pub(super) f: F,
    }

    impl<F: WithLanes> pulp::NullaryFnOnce for Region<F> {
        type Output = F::Output;
        #[inline(always)]
        fn call(self) -> F::Output {
            self.f.run::<Avx>(self.v3)
        }
    }
}
