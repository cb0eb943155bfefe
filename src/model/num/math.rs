//! Branch-free sin/cos, atan2, exp and ln in plain f64 arithmetic and bit operations, so that a
//! loop of them over lanes vectorises (std's libm calls do not). Each is a range reduction and
//! a truncated Taylor series whose first omitted term is below 1e-17 of the result on the
//! reduced range, so they agree with libm to a few ulp (tested against it below).
//!
//! - sin/cos: x = q·π/2 + r, |r| ≤ π/4, with π/2 in three 33-bit pieces (Cody & Waite 1980,
//!   as in fdlibm's `__ieee754_rem_pio2`); q·π/2 is exact for |q| < 2²⁰ (|x| < 1.6e6 rad).
//!   Series to r¹⁷ and r¹⁸ (the omitted terms (π/4)¹⁹/19! ≈ 8e-20, (π/4)²⁰/20! ≈ 3e-21).
//! - atan2: the ratio a = min/max of |y|, |x| in [0, 1], moved by atan a = atan c +
//!   atan((a − c)/(1 + a·c)) with c = 0, tan(π/8) or 1 to |b| ≤ tan(π/16) ≈ 0.199 (one
//!   division), then the series to b²⁵ (omitted b²⁷/27 < 1e-20); the octant by selects.
//! - exp: x = n·ln 2 + r, |r| ≤ ln 2 / 2, series to r¹⁴ (omitted 0.347¹⁵/15! ≈ 1e-19), 2ⁿ by the
//!   exponent bits; x clamped to [−708, 708].
//! - ln: x = 2ᵉ·m, m in [√½, √2), ln m = 2·atanh s with s = (m − 1)/(m + 1), |s| ≤ 0.172,
//!   series to s²¹ (omitted s²³/23 < 1e-19). For x > 0 and finite (the physics takes it of a
//!   Reynolds number); elsewhere the value is meaningless and the caller selects it away.
//!
//! Rounding to an integer is the "magic number" add of 1.5·2⁵² (round to nearest, even), which
//! also leaves the integer in the low bits of the sum.

use super::Real;

const MAGIC: f64 = 6755399441055744.0; // 1.5·2⁵²

/// Nearest integer to `x` (|x| < 2⁵¹) as an f64, and its low bits.
#[inline(always)]
fn round_magic(x: f64) -> (f64, u64) {
    let t = x + MAGIC;
    (t - MAGIC, t.to_bits().wrapping_sub(MAGIC.to_bits()))
}

const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const SIGN: u64 = 0x8000_0000_0000_0000;

/// (sin x, cos x).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (q, qi) = round_magic(x * std::f64::consts::FRAC_2_PI);
    let r = ((x - q * PIO2_1) - q * PIO2_2) - q * PIO2_3;
    let z = r * r;
    // sin r = r·(1 − z/3! + z²/5! − ...), cos r = 1 − z/2! + z²/4! − ..., by Estrin's scheme
    // (pairs, then powers z², z⁴, z⁸: a third of Horner's dependency chain).
    let (z2, z4) = (z * z, z * z * (z * z));
    let z8 = z4 * z4;
    let s = r
        * ((1.0 - z * (1.0 / 6.0) + z2 * (1.0 / 120.0 - z * (1.0 / 5040.0)))
            + z4 * ((1.0 / 362880.0 - z * (1.0 / 39916800.0))
                + z2 * (1.0 / 6227020800.0 - z * (1.0 / 1307674368000.0)))
            + z8 * (1.0 / 355687428096000.0));
    let c = (1.0 - z * 0.5 + z2 * (1.0 / 24.0 - z * (1.0 / 720.0)))
        + z4 * ((1.0 / 40320.0 - z * (1.0 / 3628800.0))
            + z2 * (1.0 / 479001600.0 - z * (1.0 / 87178291200.0)))
        + z8 * (1.0 / 20922789888000.0 - z * (1.0 / 6402373705728000.0));
    // Quadrant q mod 4: sin x = (s, c, −s, −c), cos x = (c, −s, −c, s).
    let swap = qi & 1 == 1;
    let (sx, cx) = if swap { (c, s) } else { (s, c) };
    let sin_neg = (qi & 2) << 62;
    let cos_neg = (qi.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(sx.to_bits() ^ sin_neg),
        f64::from_bits(cx.to_bits() ^ cos_neg),
    )
}

/// atan2(y, x), as libm's on finite arguments (0 for (0, 0); the sign of a zero y kept).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI};
    // tan(π/16), tan(3π/16), tan(π/8).
    const T1: f64 = 0.198_912_367_379_658;
    const T3: f64 = 0.668_178_637_919_298_9;
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay > ax;
    let (num, den) = if steep { (ax, ay) } else { (ay, ax) };
    // a = num/den in [0, 1], reduced to |b| ≤ tan(π/16) by atan a = atan c + atan((a − c)/(1 + a·c))
    // with c = 0, tan(π/8) or 1: the numerator and denominator are chosen before the one
    // division.
    let hi = num > T3 * den;
    let mid = num > T1 * den;
    let c = if hi {
        1.0
    } else if mid {
        TAN_PI_8
    } else {
        0.0
    };
    let offset = if hi {
        FRAC_PI_4
    } else if mid {
        FRAC_PI_8
    } else {
        0.0
    };
    let (n, d) = (num - c * den, den + c * num);
    let b = if d > 0.0 { n / d } else { 0.0 };
    let z = b * b;
    // The series 1 − z/3 + z²/5 − ... to z¹², by Estrin's scheme.
    let (z2, z4) = (z * z, z * z * (z * z));
    let z8 = z4 * z4;
    let p = ((1.0 - z * (1.0 / 3.0)) + z2 * (1.0 / 5.0 - z * (1.0 / 7.0)))
        + z4 * ((1.0 / 9.0 - z * (1.0 / 11.0)) + z2 * (1.0 / 13.0 - z * (1.0 / 15.0)))
        + z8 * ((1.0 / 17.0 - z * (1.0 / 19.0))
            + z2 * (1.0 / 21.0 - z * (1.0 / 23.0))
            + z4 * (1.0 / 25.0));
    let t = offset + b * p;
    let t = if steep { FRAC_PI_2 - t } else { t };
    let t = if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
        PI - t
    } else {
        t
    };
    f64::from_bits(t.to_bits() | (y.to_bits() & SIGN))
}

/// [`sin_cos`] in a lane type's own arithmetic, compares and selects (no integer operations,
/// which instruction sets without 64-bit integer lanes, AVX2's, leave to scalar code): the
/// same reduction and series, the quadrant q mod 4 as m = q − 4·round(q/4) in {−2, ..., 2}, so
/// that every lane gets [`sin_cos`]'s result bit for bit.
#[inline(always)]
pub fn sin_cos_lanes<T: Real>(x: T) -> (T, T) {
    let t = x * std::f64::consts::FRAC_2_PI + MAGIC;
    let q = t - MAGIC;
    let r = ((x - q * PIO2_1) - q * PIO2_2) - q * PIO2_3;
    let z = r * r;
    let (z2, z4) = (z * z, z * z * (z * z));
    let z8 = z4 * z4;
    let one = T::c(1.0);
    let s = r
        * ((one - z * (1.0 / 6.0) + z2 * (T::c(1.0 / 120.0) - z * (1.0 / 5040.0)))
            + z4 * ((T::c(1.0 / 362880.0) - z * (1.0 / 39916800.0))
                + z2 * (T::c(1.0 / 6227020800.0) - z * (1.0 / 1307674368000.0)))
            + z8 * (1.0 / 355687428096000.0));
    let c = (one - z * 0.5 + z2 * (T::c(1.0 / 24.0) - z * (1.0 / 720.0)))
        + z4 * ((T::c(1.0 / 40320.0) - z * (1.0 / 3628800.0))
            + z2 * (T::c(1.0 / 479001600.0) - z * (1.0 / 87178291200.0)))
        + z8 * (T::c(1.0 / 20922789888000.0) - z * (1.0 / 6402373705728000.0));
    // q/4 is exact, its rounding by the magic number too.
    let m = q - ((q * 0.25 + MAGIC) - MAGIC) * 4.0;
    let am = m.abs();
    let swap = am.gt(T::c(0.5)) & am.lt(T::c(1.5));
    let (sx, cx) = (T::select(swap, c, s), T::select(swap, s, c));
    // sin < 0 in quadrants 2 and 3 (m = ±2, −1), cos < 0 in 1 and 2 (m = 1, ±2).
    let sin_neg = m.gt(T::c(1.5)) | m.lt(T::c(-0.5));
    let cos_neg = m.gt(T::c(0.5)) | m.lt(T::c(-1.5));
    (
        T::select(sin_neg, -sx, sx),
        T::select(cos_neg, -cx, cx),
    )
}

/// [`atan2`] in a lane type's own arithmetic, compares and selects, as [`sin_cos_lanes`] is
/// [`sin_cos`]'s: every lane gets [`atan2`]'s result bit for bit.
#[inline(always)]
pub fn atan2_lanes<T: Real>(y: T, x: T) -> T {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI};
    const T1: f64 = 0.198_912_367_379_658;
    const T3: f64 = 0.668_178_637_919_298_9;
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay.gt(ax);
    let (num, den) = (T::select(steep, ax, ay), T::select(steep, ay, ax));
    let hi = num.gt(den * T3);
    let mid = num.gt(den * T1);
    let zero = T::zero();
    let c = T::select(hi, T::c(1.0), T::select(mid, T::c(TAN_PI_8), zero));
    let offset = T::select(hi, T::c(FRAC_PI_4), T::select(mid, T::c(FRAC_PI_8), zero));
    let (n, d) = (num - c * den, den + c * num);
    let b = T::select(d.gt(zero), n / d, zero);
    let z = b * b;
    let (z2, z4) = (z * z, z * z * (z * z));
    let z8 = z4 * z4;
    let p = ((T::c(1.0) - z * (1.0 / 3.0)) + z2 * (T::c(1.0 / 5.0) - z * (1.0 / 7.0)))
        + z4 * ((T::c(1.0 / 9.0) - z * (1.0 / 11.0)) + z2 * (T::c(1.0 / 13.0) - z * (1.0 / 15.0)))
        + z8 * ((T::c(1.0 / 17.0) - z * (1.0 / 19.0))
            + z2 * (T::c(1.0 / 21.0) - z * (1.0 / 23.0))
            + z4 * (1.0 / 25.0));
    let t = offset + b * p;
    let t = T::select(steep, T::c(FRAC_PI_2) - t, t);
    // x < 0, or a zero x with its sign bit set (the smallest subnormal is above every zero).
    let x_zero = ax.lt(T::c(f64::from_bits(1)));
    let x_neg = x.lt(zero) | (x_zero & T::c(1.0).copysign(x).lt(zero));
    // t is never negative: y's sign bit onto it is a copysign.
    T::select(x_neg, T::c(PI) - t, t).copysign(y)
}

const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);

/// eˣ (x clamped to [−708, 708], where 2ⁿ stays a normal number).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 708.0);
    let (n, ni) = round_magic(x * std::f64::consts::LOG2_E);
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 87178291200.0; // 1/14!
    p = p * r + 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let scale = f64::from_bits(ni.wrapping_add(1023) << 52);
    p * scale
}

/// ln x for finite x > 0 (normal numbers).
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & 0x000F_FFFF_FFFF_FFFF) | 0x3FF0_0000_0000_0000);
    let big = m > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let e = if big { e + 1 } else { e };
    // e as f64 through the magic number (|e| < 2¹¹).
    let ef = f64::from_bits(MAGIC.to_bits().wrapping_add(e as u64)) - MAGIC;
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let mut p = 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z + 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z + 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z + 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z + 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    p = p * z + 1.0;
    ef * LN2_HI + (2.0 * s * p + ef * LN2_LO)
}

/// The f32 lanes' sin/cos: the same reduction with π/2 in three f32 pieces (Cephes' split,
/// 8, 13 and 24 bits: q·π/2 exact for |q| < 2¹⁵, |x| < 5e4 rad), the series to r⁹ and r¹⁰
/// (omitted terms below 3e-9 of the result, a twentieth of f32's ε).
#[inline(always)]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    const MAGIC32: f32 = 12582912.0; // 1.5·2²³
    const P1: f32 = 1.5703125;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    let t = x * std::f32::consts::FRAC_2_PI + MAGIC32;
    let (q, qi) = (t - MAGIC32, t.to_bits().wrapping_sub(MAGIC32.to_bits()));
    let r = ((x - q * P1) - q * P2) - q * P3;
    let z = r * r;
    let s = r
        * (1.0 + z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z * (1.0 / 362880.0)))));
    let c = 1.0
        + z * (-0.5
            + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0 + z * (-1.0 / 3628800.0)))));
    let swap = qi & 1 == 1;
    let (sx, cx) = if swap { (c, s) } else { (s, c) };
    let sin_neg = (qi & 2) << 30;
    let cos_neg = (qi.wrapping_add(1) & 2) << 30;
    (
        f32::from_bits(sx.to_bits() ^ sin_neg),
        f32::from_bits(cx.to_bits() ^ cos_neg),
    )
}

/// The f32 lanes' atan2: [`atan2`]'s reduction to |b| ≤ tan(π/16), the series to b¹¹ (the
/// omitted b¹³/13 is below 3e-10 of b).
#[inline(always)]
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI};
    const T1: f32 = 0.198_912_37;
    const T3: f32 = 0.668_178_6;
    const TAN_PI_8: f32 = 0.414_213_57;
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay > ax;
    let (num, den) = if steep { (ax, ay) } else { (ay, ax) };
    let hi = num > T3 * den;
    let mid = num > T1 * den;
    let c = if hi {
        1.0
    } else if mid {
        TAN_PI_8
    } else {
        0.0
    };
    let offset = if hi {
        FRAC_PI_4
    } else if mid {
        FRAC_PI_8
    } else {
        0.0
    };
    let (n, d) = (num - c * den, den + c * num);
    let b = if d > 0.0 { n / d } else { 0.0 };
    let z = b * b;
    let p = 1.0
        + z * (-1.0 / 3.0
            + z * (1.0 / 5.0 + z * (-1.0 / 7.0 + z * (1.0 / 9.0 + z * (-1.0 / 11.0)))));
    let t = offset + b * p;
    let t = if steep { FRAC_PI_2 - t } else { t };
    let t = if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
        PI - t
    } else {
        t
    };
    f32::from_bits(t.to_bits() | (y.to_bits() & 0x8000_0000))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn sin_cos_agree_with_libm() {
        let mut worst: f64 = 0.0;
        for k in 0..200_001 {
            let x = -5000.0 + k as f64 * 0.05 + 1e-3 * (k as f64).sin();
            let (s, c) = sin_cos(x);
            // Absolute against |x|·ε: near a zero of sin the relative error of any
            // reduction grows.
            let tol = 4.0 * f64::EPSILON * x.abs().max(1.0);
            assert!((s - x.sin()).abs() <= tol, "sin {x}: {s} vs {}", x.sin());
            assert!((c - x.cos()).abs() <= tol, "cos {x}: {c} vs {}", x.cos());
            if x.abs() < 10.0 {
                worst = worst.max((s - x.sin()).abs() / f64::EPSILON);
            }
        }
        assert!(worst < 2.0, "{worst} ε");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    /// The lane forms give the scalar functions' results bit for bit, lane by lane, over
    /// every quadrant and octant, at the reduction's boundaries, and for signed zeros.
    #[test]
    fn the_lane_forms_are_the_scalar_functions_bit_for_bit() {
        use crate::model::num::Lanes;
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let mut xs: Vec<f64> = (0..40_001)
            .map(|k| -2000.0 + k as f64 * 0.1 + 1e-3 * (k as f64).sin())
            .collect();
        // Multiples of π/4 (the quadrants' and the q/4 rounding's ties) and their neighbours.
        for k in -64..=64 {
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([x, x.next_up(), x.next_down()]);
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 1e6, -1e6]);
        for x in xs.chunks_exact(4) {
            let (s, c) = sin_cos_lanes(Lanes::<4>(x.try_into().unwrap()));
            for (i, &xi) in x.iter().enumerate() {
                let (s1, c1) = sin_cos(xi);
                assert!(same(s.0[i], s1) && same(c.0[i], c1), "sin_cos {xi}");
            }
        }
        let mut pairs = Vec::new();
        for i in 0..4000 {
            let a = i as f64 * (std::f64::consts::TAU / 4000.0) - std::f64::consts::PI;
            for r in [1e-9, 0.3, 1.0, 1e4] {
                pairs.push((r * a.sin(), r * a.cos()));
            }
        }
        for y in [0.0, -0.0, 1.0, -1.0] {
            for x in [0.0, -0.0, 1.0, -1.0] {
                pairs.push((y, x));
            }
        }
        // tan(π/16), tan(3π/16): the reduction's thresholds.
        for t in [0.198_912_367_379_658, 0.668_178_637_919_298_9] {
            pairs.extend([(t, 1.0), (1.0, t), (-t, -1.0)]);
        }
        while pairs.len() % 4 != 0 {
            pairs.push((0.5, 0.5));
        }
        for p in pairs.chunks_exact(4) {
            let y = Lanes::<4>(std::array::from_fn(|i| p[i].0));
            let x = Lanes::<4>(std::array::from_fn(|i| p[i].1));
            let t = atan2_lanes(y, x);
            for (i, &(yi, xi)) in p.iter().enumerate() {
                let want = atan2(yi, xi);
                assert!(same(t.0[i], want), "atan2({yi}, {xi}): {} vs {want}", t.0[i]);
            }
        }
    }

    #[test]
    fn atan2_agrees_with_libm_in_every_octant() {
        for i in 0..2000 {
            for r in [1e-9, 0.01, 0.3, 1.0, 7.0, 1e4] {
                let t = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 2000.0 + 1e-4;
                let (y, x) = (r * t.sin(), r * t.cos());
                let (a, b) = (atan2(y, x), y.atan2(x));
                assert!(ulps(a, b) < 4.0, "atan2({y}, {x}) = {a} vs {b}");
            }
        }
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan2(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2(-0.0, -1.0), -std::f64::consts::PI);
    }

    #[test]
    fn exp_and_ln_agree_with_libm() {
        for k in 0..100_000 {
            let x = -700.0 + k as f64 * 0.014 + 1e-5;
            assert!(
                ulps(exp(x), x.exp()) < 4.0,
                "exp {x}: {} vs {}",
                exp(x),
                x.exp()
            );
        }
        assert_eq!(exp(0.0), 1.0);
        for k in 0..100_000 {
            let x = 1.07_f64.powf(k as f64 * 0.01 - 500.0);
            let tol = 4.0 * f64::EPSILON * x.ln().abs().max(1.0);
            assert!(
                (ln(x) - x.ln()).abs() <= tol,
                "ln {x}: {} vs {}",
                ln(x),
                x.ln()
            );
        }
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn the_f32_functions_agree_with_libm_to_a_few_f32_ulps() {
        let eps = f32::EPSILON as f64;
        for k in 0..200_001 {
            let x = -500.0 + k as f64 * 0.005 + 1e-4 * (k as f64).sin();
            let xf = x as f32;
            let (s, c) = sin_cos_f32(xf);
            let xr = xf as f64;
            let tol = 3.0 * eps * xr.abs().max(1.0);
            assert!(
                (s as f64 - xr.sin()).abs() <= tol,
                "sin {xf}: {s} vs {}",
                xr.sin()
            );
            assert!(
                (c as f64 - xr.cos()).abs() <= tol,
                "cos {xf}: {c} vs {}",
                xr.cos()
            );
        }
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        for i in 0..2000 {
            for r in [1e-6f64, 0.01, 0.3, 1.0, 7.0, 1e4] {
                let t = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 2000.0 + 1e-4;
                let (y, x) = ((r * t.sin()) as f32, (r * t.cos()) as f32);
                let want = (y as f64).atan2(x as f64);
                let got = atan2_f32(y, x) as f64;
                assert!(
                    (got - want).abs() <= 3.0 * eps * want.abs().max(1e-30) + 1e-7 * eps,
                    "atan2({y}, {x}) = {got} vs {want}"
                );
            }
        }
        assert_eq!(atan2_f32(0.0, 0.0), 0.0);
        assert_eq!(atan2_f32(1.0, 0.0), std::f32::consts::FRAC_PI_2);
    }
}
