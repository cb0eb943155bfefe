//! N f64 lanes, one instance each: every operation a loop over the lanes, which LLVM turns
//! into vector instructions of whatever width the enclosing function is compiled for (the
//! batch runner compiles its pack loop for AVX-512, AVX2 or the x86-64 baseline and picks one
//! at run time, `engine::simd`). No crate: `wide` and its kin pick the instruction set when
//! they are compiled, so a generic x86-64 build would never use AVX2.

use super::{Mask, Real, math};
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// N values, one per instance.
#[derive(Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes<const N: usize>(pub [f64; N]);

/// N bools.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct LaneMask<const N: usize>(pub [bool; N]);

impl<const N: usize> std::fmt::Debug for Lanes<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl<const N: usize> Default for Lanes<N> {
    #[inline(always)]
    fn default() -> Self {
        Self([0.0; N])
    }
}

#[inline(always)]
fn map<const N: usize>(a: Lanes<N>, f: impl Fn(f64) -> f64) -> Lanes<N> {
    Lanes(a.0.map(f))
}

#[inline(always)]
fn zip<const N: usize>(a: Lanes<N>, b: Lanes<N>, f: impl Fn(f64, f64) -> f64) -> Lanes<N> {
    Lanes(std::array::from_fn(|i| f(a.0[i], b.0[i])))
}

#[inline(always)]
fn cmp<const N: usize>(a: Lanes<N>, b: Lanes<N>, f: impl Fn(f64, f64) -> bool) -> LaneMask<N> {
    LaneMask(std::array::from_fn(|i| f(a.0[i], b.0[i])))
}

macro_rules! binop {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                zip(self, o, |a, b| a $op b)
            }
        }
        impl<const N: usize> $tr<f64> for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                map(self, |a| a $op o)
            }
        }
        impl<const N: usize> $tra for Lanes<N> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

binop!(Add, add, AddAssign, add_assign, +);
binop!(Sub, sub, SubAssign, sub_assign, -);
binop!(Mul, mul, MulAssign, mul_assign, *);
binop!(Div, div, DivAssign, div_assign, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        map(self, |a| -a)
    }
}

impl<const N: usize> BitAnd for LaneMask<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl<const N: usize> BitOr for LaneMask<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl<const N: usize> Not for LaneMask<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(std::array::from_fn(|i| !self.0[i]))
    }
}

impl<const N: usize> Mask for LaneMask<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([b; N])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self {
        Self(std::array::from_fn(f))
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i]
    }
}

impl<const N: usize> Real for Lanes<N> {
    type Mask = LaneMask<N>;
    const LANES: usize = N;

    #[inline(always)]
    fn c(x: f64) -> Self {
        Self([x; N])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        map(self, f64::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        map(self, f64::sqrt)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (mut s, mut c) = ([0.0; N], [0.0; N]);
        for i in 0..N {
            (s[i], c[i]) = math::sin_cos(self.0[i]);
        }
        (Self(s), Self(c))
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        zip(self, x, math::atan2)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        map(self, math::exp)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        map(self, math::ln)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        zip(self, o, |a, b| if b < a { b } else { a })
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        zip(self, o, |a, b| if b > a { b } else { a })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<N> {
        cmp(self, o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<N> {
        cmp(self, o, |a, b| a > b)
    }
    #[inline(always)]
    fn select(m: LaneMask<N>, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    fn is_finite(self) -> LaneMask<N> {
        LaneMask(self.0.map(f64::is_finite))
    }
}
