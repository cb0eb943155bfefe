//! The number type the per-step physics is written in, once.
//!
//! Every load term, the rigid body, the added mass and the RK4 step are generic over
//! [`Real`]. Three types implement it:
//!
//! - `f64`: the scalar reference, what the tests trust (std's libm for sin, atan2, exp, ln).
//! - [`Lanes<N>`](lanes::Lanes): N instances side by side, structure of arrays. Every operation
//!   is a loop over the N lanes that LLVM turns into vector instructions; the transcendental
//!   functions are branch-free polynomials ([`math`]) so that they vectorise too. Branches on
//!   values are lane selects ([`Real::select`]); branches on the design's structure (is the
//!   fin's stall on, has it pectoral fins) stay branches, because a pack only holds instances
//!   of one structure ([`Gather`]).
//! - [`Counted`]: an f64 that counts what it does, for the roofline of one
//!   step (`caudal bench --roofline`).
//!
//! Constants enter as `x * 2.0` or `T::c(2.0)`: the trait has the mixed operators with an f64
//! on the right.

pub mod count;
pub mod lanes;
pub mod math;

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

pub use count::Counted;
pub use lanes::Lanes;

/// The most lanes a [`Real`] may hold (AVX-512's 16 f32; checked at compile time where a lane
/// buffer is kept on the stack).
pub const MAX_LANES: usize = 16;

/// A lane mask: one bool per lane.
pub trait Mask: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// `b` in every lane.
    fn splat(b: bool) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    #[inline(always)]
    fn all(self) -> bool {
        !(!self).any()
    }
    /// Lane `i`.
    fn lane(self, i: usize) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        f(0)
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

/// A real number, or N of them in lanes.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// One bool per lane.
    type Mask: Mask;
    /// How many instances a value holds.
    const LANES: usize;
    /// The lanes' machine epsilon (f64's, or f32's for the sweeps' f32 lanes).
    const EPSILON: f64 = f64::EPSILON;

    /// `x` in every lane.
    fn c(x: f64) -> Self;
    /// Lane `i` (`i < LANES`).
    fn lane(self, i: usize) -> f64;
    /// From each lane's value.
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self;

    /// |x|.
    fn abs(self) -> Self;
    /// √x.
    fn sqrt(self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x).
    fn atan2(self, x: Self) -> Self;
    /// eˣ.
    fn exp(self) -> Self;
    /// ln x.
    fn ln(self) -> Self;
    /// The smaller (either where one is NaN).
    fn min(self, o: Self) -> Self;
    /// The larger (either where one is NaN).
    fn max(self, o: Self) -> Self;
    /// self < o, per lane.
    fn lt(self, o: Self) -> Self::Mask;
    /// self > o, per lane.
    fn gt(self, o: Self) -> Self::Mask;
    /// Where `m`, `a`, else `b` (a true select: the other side's NaN does not leak).
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Whether finite, per lane.
    fn is_finite(self) -> Self::Mask;
    /// |self| with the sign of `sign`, per lane.
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Self::from_lanes(|i| self.lane(i).copysign(sign.lane(i)))
    }

    /// sin x.
    #[inline(always)]
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    /// xᵖ for x > 0.
    #[inline(always)]
    fn powf(self, p: f64) -> Self {
        (self.ln() * p).exp()
    }
    /// Zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::c(0.0)
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
}

/// A design constant that packs into lanes: N instances' values become one value of N lanes.
/// A struct of the design's constants gathers field by field; an `Option` gathers only when
/// every instance has it or none has (a pack holds one structure), else `None`.
pub trait Gather: Sized {
    /// The packed form.
    type Packed<V: Real>;
    /// Packs `items` (one per lane, `items.len() == V::LANES`); `None` if their structure
    /// differs.
    fn gather<V: Real>(items: &[&Self]) -> Option<Self::Packed<V>>;
}

impl Gather for f64 {
    type Packed<V: Real> = V;
    #[inline]
    fn gather<V: Real>(items: &[&Self]) -> Option<V> {
        Some(V::from_lanes(|i| *items[i]))
    }
}

impl<A: Gather, const K: usize> Gather for [A; K] {
    type Packed<V: Real> = [A::Packed<V>; K];
    fn gather<V: Real>(items: &[&Self]) -> Option<Self::Packed<V>> {
        let mut out = Vec::with_capacity(K);
        for k in 0..K {
            let col: Vec<&A> = items.iter().map(|a| &a[k]).collect();
            out.push(A::gather::<V>(&col)?);
        }
        out.try_into().ok()
    }
}

impl<A: Gather> Gather for Option<A> {
    type Packed<V: Real> = Option<A::Packed<V>>;
    fn gather<V: Real>(items: &[&Self]) -> Option<Self::Packed<V>> {
        let some: Vec<&A> = items.iter().filter_map(|o| o.as_ref()).collect();
        if some.is_empty() {
            Some(None)
        } else if some.len() == items.len() {
            A::gather::<V>(&some).map(Some)
        } else {
            None
        }
    }
}

/// Implements [`Gather`] for a struct generic over its number type, field by field (every
/// field itself [`Gather`]).
macro_rules! gather_fields {
    ($ty:ident { $($f:ident),* $(,)? }) => {
        impl $crate::model::num::Gather for $ty<f64> {
            type Packed<V: $crate::model::num::Real> = $ty<V>;
            fn gather<V: $crate::model::num::Real>(items: &[&Self]) -> Option<$ty<V>> {
                Some($ty {
                    $($f: $crate::model::num::Gather::gather::<V>(
                        &items.iter().map(|s| &s.$f).collect::<Vec<_>>(),
                    )?,)*
                })
            }
        }
    };
}

pub(crate) use gather_fields;

/// Lane `i` of an array of lanes.
#[inline(always)]
pub fn lane_of<V: Real, const K: usize>(x: &[V; K], i: usize) -> [f64; K] {
    std::array::from_fn(|k| x[k].lane(i))
}
