//! The lane types of the AVX-512 and AVX2 pack loops: one x86 vector register each, every
//! operation one instruction (`core::arch` intrinsics), the transcendental functions the
//! portable polynomials of `model::num::math` over the register's lanes (a loop LLVM
//! vectorises).
//!
//! Why not [`Lanes`](crate::model::num::Lanes) here too: its operations are loops over lanes,
//! and LLVM unrolls a loop of 8 before it vectorises, then vectorises the physics' own loops
//! (drag stations, 6x6 products) across the wrong axis, with gathers (measured: 816 gathers in
//! the AVX-512 pack loop, 4.0e6 planar instance-steps/s). A register type leaves it nothing
//! to re-vectorise.
//!
//! # Safety
//!
//! The types are private to the SIMD runner, and a value of one is made only inside the pack
//! loop compiled for its instruction set, which runs only after `Isa::best` found that set on
//! this CPU. Their operations are `#[inline(always)]` so the intrinsics inline into that loop.

#![allow(unsafe_code, reason = "x86 intrinsics; see the module's safety note")]

use crate::model::num::{Mask, Real, math};
use std::arch::x86_64::*;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// A lane's element type and its own sin/cos and atan2 (`math`'s f64 or f32 polynomials).
trait Elem: Sized {
    /// Whether the lane type takes `math`'s lane forms (`sin_cos_lanes`, `atan2_lanes`)
    /// rather than a loop of the scalar functions over its lanes: the f64 ones, whose integer
    /// steps AVX2 has no 64-bit lanes for (LLVM leaves such a loop scalar there). f32 loops
    /// vectorise on both sets.
    const LANE_FORMS: bool;
    fn sin_cos(x: Self) -> (Self, Self);
    fn atan2(y: Self, x: Self) -> Self;
}

impl Elem for f64 {
    const LANE_FORMS: bool = true;
    #[inline(always)]
    fn sin_cos(x: f64) -> (f64, f64) {
        math::sin_cos(x)
    }
    #[inline(always)]
    fn atan2(y: f64, x: f64) -> f64 {
        math::atan2(y, x)
    }
}

impl Elem for f32 {
    const LANE_FORMS: bool = false;
    #[inline(always)]
    fn sin_cos(x: f32) -> (f32, f32) {
        math::sin_cos_f32(x)
    }
    #[inline(always)]
    fn atan2(y: f32, x: f32) -> f32 {
        math::atan2_f32(y, x)
    }
}

macro_rules! lane_type {
    ($t:ident, $e:ident, $m:ident, $reg:ty, $n:literal, $set1:ident, $load:ident, $add:ident,
     $sub:ident, $mul:ident, $div:ident, $sqrt:ident, $min:ident, $max:ident, $xor:ident,
     $andnot:ident) => {
        /// One vector register of lanes (f64, or f32 for the sweeps' f32 path: every value
        /// enters and leaves as an f64, the arithmetic is the register's own; sin/cos and
        /// atan2 are `math`'s polynomials in the lanes' own type, exp and ln its f64 ones).
        #[derive(Clone, Copy)]
        #[repr(transparent)]
        pub(crate) struct $t(pub(crate) $reg);

        impl $t {
            #[inline(always)]
            fn to_array(self) -> [$e; $n] {
                // SAFETY: the register and the array have the same size, every bit pattern is
                // a float.
                unsafe { std::mem::transmute::<$reg, [$e; $n]>(self.0) }
            }
            #[inline(always)]
            fn from_array(a: [$e; $n]) -> Self {
                // SAFETY: see the module note; an unaligned load of a local array.
                $t(unsafe { $load(a.as_ptr()) })
            }
            #[inline(always)]
            fn splat(x: f64) -> $reg {
                // SAFETY: see the module note.
                unsafe { $set1(x as $e) }
            }
            #[inline(always)]
            fn map(self, f: impl Fn(f64) -> f64) -> Self {
                let a = self.to_array();
                let mut o = [0.0; $n];
                for i in 0..$n {
                    o[i] = f(a[i] as f64) as $e;
                }
                Self::from_array(o)
            }
        }

        impl std::fmt::Debug for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                self.to_array().fmt(f)
            }
        }

        impl Default for $t {
            #[inline(always)]
            fn default() -> Self {
                $t(Self::splat(0.0))
            }
        }

        impl PartialEq for $t {
            fn eq(&self, o: &Self) -> bool {
                self.to_array() == o.to_array()
            }
        }

        lane_type!(@op $t, Add, add, AddAssign, add_assign, $add);
        lane_type!(@op $t, Sub, sub, SubAssign, sub_assign, $sub);
        lane_type!(@op $t, Mul, mul, MulAssign, mul_assign, $mul);
        lane_type!(@op $t, Div, div, DivAssign, div_assign, $div);

        impl Neg for $t {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $xor(self.0, Self::splat(-0.0)) })
            }
        }

        impl Real for $t {
            type Mask = $m;
            const LANES: usize = $n;
            const EPSILON: f64 = $e::EPSILON as f64;

            #[inline(always)]
            fn c(x: f64) -> Self {
                $t(Self::splat(x))
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.to_array()[i] as f64
            }
            #[inline(always)]
            fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
                Self::from_array(std::array::from_fn(|i| f(i) as $e))
            }
            #[inline(always)]
            fn abs(self) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $andnot(Self::splat(-0.0), self.0) })
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $sqrt(self.0) })
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                if <$e as Elem>::LANE_FORMS {
                    return math::sin_cos_lanes(self);
                }
                let a = self.to_array();
                let (mut s, mut c) = ([0.0; $n], [0.0; $n]);
                for i in 0..$n {
                    (s[i], c[i]) = <$e as Elem>::sin_cos(a[i]);
                }
                (Self::from_array(s), Self::from_array(c))
            }
            #[inline(always)]
            fn atan2(self, x: Self) -> Self {
                if <$e as Elem>::LANE_FORMS {
                    return math::atan2_lanes(self, x);
                }
                let (a, b) = (self.to_array(), x.to_array());
                let mut o = [0.0; $n];
                for i in 0..$n {
                    o[i] = <$e as Elem>::atan2(a[i], b[i]);
                }
                Self::from_array(o)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                self.map(math::exp)
            }
            #[inline(always)]
            fn ln(self) -> Self {
                self.map(math::ln)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                // min_pd(o, self) is self unless o < self.
                // SAFETY: see the module note.
                $t(unsafe { $min(o.0, self.0) })
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $max(o.0, self.0) })
            }
            #[inline(always)]
            fn lt(self, o: Self) -> $m {
                $m::cmp_lt(self.0, o.0)
            }
            #[inline(always)]
            fn gt(self, o: Self) -> $m {
                $m::cmp_lt(o.0, self.0)
            }
            #[inline(always)]
            fn select(m: $m, a: Self, b: Self) -> Self {
                $t(m.blend(a.0, b.0))
            }
            #[inline(always)]
            fn is_finite(self) -> $m {
                $m::cmp_lt(self.abs().0, Self::splat(f64::INFINITY))
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                // |self| xor the sign bit alone of `sign` (sign xor |sign|).
                let s = sign.0;
                // SAFETY: see the module note.
                $t(unsafe { $xor(self.abs().0, $xor(s, sign.abs().0)) })
            }
        }
    };
    (@op $t:ident, $tr:ident, $f:ident, $tra:ident, $fa:ident, $intr:ident) => {
        impl $tr for $t {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $intr(self.0, o.0) })
            }
        }
        impl $tr<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                // SAFETY: see the module note.
                $t(unsafe { $intr(self.0, Self::splat(o)) })
            }
        }
        impl $tra for $t {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = $tr::$f(*self, o);
            }
        }
    };
}

lane_type!(
    F64x8,
    f64,
    M8,
    __m512d,
    8,
    _mm512_set1_pd,
    _mm512_loadu_pd,
    _mm512_add_pd,
    _mm512_sub_pd,
    _mm512_mul_pd,
    _mm512_div_pd,
    _mm512_sqrt_pd,
    _mm512_min_pd,
    _mm512_max_pd,
    _mm512_xor_pd,
    _mm512_andnot_pd
);
lane_type!(
    F64x4,
    f64,
    M4,
    __m256d,
    4,
    _mm256_set1_pd,
    _mm256_loadu_pd,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_sqrt_pd,
    _mm256_min_pd,
    _mm256_max_pd,
    _mm256_xor_pd,
    _mm256_andnot_pd
);
lane_type!(
    F32x16,
    f32,
    M16,
    __m512,
    16,
    _mm512_set1_ps,
    _mm512_loadu_ps,
    _mm512_add_ps,
    _mm512_sub_ps,
    _mm512_mul_ps,
    _mm512_div_ps,
    _mm512_sqrt_ps,
    _mm512_min_ps,
    _mm512_max_ps,
    _mm512_xor_ps,
    _mm512_andnot_ps
);
lane_type!(
    F32x8,
    f32,
    M8s,
    __m256,
    8,
    _mm256_set1_ps,
    _mm256_loadu_ps,
    _mm256_add_ps,
    _mm256_sub_ps,
    _mm256_mul_ps,
    _mm256_div_ps,
    _mm256_sqrt_ps,
    _mm256_min_ps,
    _mm256_max_ps,
    _mm256_xor_ps,
    _mm256_andnot_ps
);

/// An AVX-512 mask register type: one bit a lane.
macro_rules! k_mask {
    ($m:ident, $k:ty, $n:literal, $reg:ty, $cmp:ident, $blend:ident) => {
        /// AVX-512's lane mask: one bit a lane.
        #[derive(Clone, Copy, PartialEq, Eq, Debug)]
        pub(crate) struct $m($k);

        impl $m {
            #[inline(always)]
            fn cmp_lt(a: $reg, b: $reg) -> Self {
                // SAFETY: see the module note.
                $m(unsafe { $cmp::<_CMP_LT_OQ>(a, b) })
            }
            #[inline(always)]
            fn blend(self, a: $reg, b: $reg) -> $reg {
                // SAFETY: see the module note (mask_blend takes its second operand where set).
                unsafe { $blend(self.0, b, a) }
            }
        }

        impl BitAnd for $m {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, o: Self) -> Self {
                $m(self.0 & o.0)
            }
        }

        impl BitOr for $m {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, o: Self) -> Self {
                $m(self.0 | o.0)
            }
        }

        impl Not for $m {
            type Output = Self;
            #[inline(always)]
            fn not(self) -> Self {
                $m(!self.0)
            }
        }

        impl Mask for $m {
            #[inline(always)]
            fn splat(b: bool) -> Self {
                $m(if b { <$k>::MAX } else { 0 })
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
                $m((0..$n).fold(0, |m, i| m | ((f(i) as $k) << i)))
            }
            #[inline(always)]
            fn any(self) -> bool {
                self.0 != 0
            }
            #[inline(always)]
            fn lane(self, i: usize) -> bool {
                (self.0 >> i) & 1 == 1
            }
        }
    };
}

/// An AVX2 mask in a vector register: all ones or all zeros a lane (`$int` the lane's width
/// as an integer).
macro_rules! vector_mask {
    ($m:ident, $reg:ty, $int:ty, $n:literal, $cmp:ident, $blendv:ident, $movemask:ident,
     $and:ident, $or:ident, $xor:ident) => {
        /// AVX2's lane mask: all ones or all zeros a lane.
        #[derive(Clone, Copy, Debug)]
        pub(crate) struct $m($reg);

        impl $m {
            #[inline(always)]
            fn cmp_lt(a: $reg, b: $reg) -> Self {
                // SAFETY: see the module note.
                $m(unsafe { $cmp::<_CMP_LT_OQ>(a, b) })
            }
            #[inline(always)]
            fn blend(self, a: $reg, b: $reg) -> $reg {
                // SAFETY: see the module note (blendv takes its second operand where set).
                unsafe { $blendv(b, a, self.0) }
            }
            #[inline(always)]
            fn bits(self) -> i32 {
                // SAFETY: see the module note.
                unsafe { $movemask(self.0) }
            }
            #[inline(always)]
            fn of_bits(b: i32) -> Self {
                let lanes: [$int; $n] =
                    std::array::from_fn(|i| if (b >> i) & 1 == 1 { -1 } else { 0 });
                // SAFETY: the array and the register have the same size; all-ones or zero lanes
                // are the masks blendv and movemask read.
                $m(unsafe { std::mem::transmute::<[$int; $n], $reg>(lanes) })
            }
        }

        impl BitAnd for $m {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, o: Self) -> Self {
                // SAFETY: see the module note.
                $m(unsafe { $and(self.0, o.0) })
            }
        }

        impl BitOr for $m {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, o: Self) -> Self {
                // SAFETY: see the module note.
                $m(unsafe { $or(self.0, o.0) })
            }
        }

        impl Not for $m {
            type Output = Self;
            #[inline(always)]
            fn not(self) -> Self {
                // SAFETY: see the module note.
                $m(unsafe { $xor(self.0, Self::splat(true).0) })
            }
        }

        impl Mask for $m {
            #[inline(always)]
            fn splat(b: bool) -> Self {
                Self::of_bits(if b { (1 << $n) - 1 } else { 0 })
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
                Self::of_bits((0..$n).fold(0, |m, i| m | ((f(i) as i32) << i)))
            }
            #[inline(always)]
            fn any(self) -> bool {
                self.bits() != 0
            }
            #[inline(always)]
            fn lane(self, i: usize) -> bool {
                (self.bits() >> i) & 1 == 1
            }
        }
    };
}

k_mask!(
    M8,
    __mmask8,
    8,
    __m512d,
    _mm512_cmp_pd_mask,
    _mm512_mask_blend_pd
);
k_mask!(
    M16,
    __mmask16,
    16,
    __m512,
    _mm512_cmp_ps_mask,
    _mm512_mask_blend_ps
);
vector_mask!(
    M4,
    __m256d,
    i64,
    4,
    _mm256_cmp_pd,
    _mm256_blendv_pd,
    _mm256_movemask_pd,
    _mm256_and_pd,
    _mm256_or_pd,
    _mm256_xor_pd
);
vector_mask!(
    M8s,
    __m256,
    i32,
    8,
    _mm256_cmp_ps,
    _mm256_blendv_ps,
    _mm256_movemask_ps,
    _mm256_and_ps,
    _mm256_or_ps,
    _mm256_xor_ps
);
