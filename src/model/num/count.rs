//! An f64 that counts its operations: run the generic step once with it and the counts are
//! that step's floating-point work, from the code itself rather than by hand (the roofline of
//! `caudal bench --roofline`). Its math is std's, so its results are the scalar reference's.

use super::Real;
use std::cell::Cell;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// An f64 whose every operation is counted on this thread.
#[derive(Clone, Copy, PartialEq, Default, Debug)]
pub struct Counted(pub f64);

/// How many of each operation ran.
#[derive(Clone, Copy, PartialEq, Eq, Default, Debug, serde::Serialize)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub add: u64,
    /// Multiplications.
    pub mul: u64,
    /// Divisions.
    pub div: u64,
    /// Square roots.
    pub sqrt: u64,
    /// sin/cos pairs (a lone sin or cos counts as one).
    pub sin_cos: u64,
    /// atan2 calls.
    pub atan2: u64,
    /// exp calls.
    pub exp: u64,
    /// ln calls (a powf counts one ln and one exp).
    pub ln: u64,
    /// Comparisons, selects, abs, min, max, negations.
    pub other: u64,
}

impl OpCounts {
    /// Additions, multiplications and divisions: the arithmetic FLOPs, each counted once
    /// (an FMA the compiler forms is two).
    pub fn arithmetic(&self) -> u64 {
        self.add + self.mul + self.div
    }

    /// The counts of `f`, run on this thread.
    pub fn of<R>(f: impl FnOnce() -> R) -> (Self, R) {
        COUNTS.with(|c| c.set(OpCounts::default()));
        let r = f();
        (COUNTS.with(|c| c.get()), r)
    }
}

thread_local! {
    static COUNTS: Cell<OpCounts> = const { Cell::new(OpCounts {
        add: 0, mul: 0, div: 0, sqrt: 0, sin_cos: 0, atan2: 0, exp: 0, ln: 0, other: 0,
    }) };
}

#[inline]
fn tick(f: impl FnOnce(&mut OpCounts)) {
    COUNTS.with(|c| {
        let mut v = c.get();
        f(&mut v);
        c.set(v);
    });
}

macro_rules! counted_op {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt, $field:ident) => {
        #[allow(clippy::suspicious_arithmetic_impl, reason = "the impl counts the operation")]
        impl $tr for Counted {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self {
                tick(|c| c.$field += 1);
                Counted(self.0 $op o.0)
            }
        }
        #[allow(clippy::suspicious_arithmetic_impl, reason = "the impl counts the operation")]
        impl $tr<f64> for Counted {
            type Output = Self;
            #[inline]
            fn $f(self, o: f64) -> Self {
                tick(|c| c.$field += 1);
                Counted(self.0 $op o)
            }
        }
        impl $tra for Counted {
            #[inline]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

counted_op!(Add, add, AddAssign, add_assign, +, add);
counted_op!(Sub, sub, SubAssign, sub_assign, -, add);
counted_op!(Mul, mul, MulAssign, mul_assign, *, mul);
counted_op!(Div, div, DivAssign, div_assign, /, div);

impl Neg for Counted {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        tick(|c| c.other += 1);
        Counted(-self.0)
    }
}

impl Real for Counted {
    type Mask = bool;
    const LANES: usize = 1;

    fn c(x: f64) -> Self {
        Counted(x)
    }
    fn lane(self, _: usize) -> f64 {
        self.0
    }
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        Counted(f(0))
    }
    fn abs(self) -> Self {
        tick(|c| c.other += 1);
        Counted(self.0.abs())
    }
    fn sqrt(self) -> Self {
        tick(|c| c.sqrt += 1);
        Counted(self.0.sqrt())
    }
    fn sin_cos(self) -> (Self, Self) {
        tick(|c| c.sin_cos += 1);
        let (s, c) = self.0.sin_cos();
        (Counted(s), Counted(c))
    }
    fn atan2(self, x: Self) -> Self {
        tick(|c| c.atan2 += 1);
        Counted(self.0.atan2(x.0))
    }
    fn exp(self) -> Self {
        tick(|c| c.exp += 1);
        Counted(self.0.exp())
    }
    fn ln(self) -> Self {
        tick(|c| c.ln += 1);
        Counted(self.0.ln())
    }
    fn powf(self, p: f64) -> Self {
        tick(|c| {
            c.ln += 1;
            c.exp += 1;
            c.mul += 1;
        });
        Counted(self.0.powf(p))
    }
    fn min(self, o: Self) -> Self {
        tick(|c| c.other += 1);
        Counted(self.0.min(o.0))
    }
    fn max(self, o: Self) -> Self {
        tick(|c| c.other += 1);
        Counted(self.0.max(o.0))
    }
    fn lt(self, o: Self) -> bool {
        tick(|c| c.other += 1);
        self.0 < o.0
    }
    fn gt(self, o: Self) -> bool {
        tick(|c| c.other += 1);
        self.0 > o.0
    }
    fn select(m: bool, a: Self, b: Self) -> Self {
        tick(|c| c.other += 1);
        if m { a } else { b }
    }
    fn is_finite(self) -> bool {
        tick(|c| c.other += 1);
        self.0.is_finite()
    }
}
