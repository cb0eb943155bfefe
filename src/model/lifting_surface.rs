//! Lifting surfaces: straight-tapered planforms (thesis eq. 3.41-3.43), the NACA 4-digit
//! symmetric section (eq. 3.49), Kuchemann's lift-curve slope for swept wings (eq. 3.51), the
//! quasi-steady lift (eq. 3.52) and induced drag with an Oswald factor (eq. 3.53).
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.6.1 and 3.6.3. Kuchemann's form of Helmbold's equation, with Λ the
//! half-chord sweep and a0 the section slope:
//!
//! ```text
//! a = a0·cosΛ / ( sqrt(1 + (a0·cosΛ/(π·AR))²) + a0·cosΛ/(π·AR) )
//! ```
//!
//! The half-chord sweep of a straight-tapered wing follows from the leading-edge sweep:
//! `tan Λ_n = tan Λ_LE − 4n(1−λ)/(AR(1+λ))` at chord fraction n (n = ½ here).

use std::f64::consts::PI;

/// A straight-tapered, swept planform of the full span (both halves; for a caudal fin the
/// two lobes, for the pectoral fins the left and right fins together).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planform {
    /// Full span b (m), tip to tip.
    pub span_m: f64,
    /// Planform area S of the full span (m², eq. 3.41).
    pub area_m2: f64,
    /// Aspect ratio b²/S (eq. 3.42).
    pub aspect_ratio: f64,
    /// Taper ratio λ = c_t/c_r in [0, 1] (eq. 3.43).
    pub taper: f64,
    /// Leading-edge sweep Λ_LE (rad).
    pub sweep_le_rad: f64,
}

impl Planform {
    /// A planform from its span and aspect ratio.
    pub fn from_span(span_m: f64, aspect_ratio: f64, taper: f64, sweep_le_rad: f64) -> Self {
        Self {
            span_m,
            area_m2: span_m * span_m / aspect_ratio,
            aspect_ratio,
            taper,
            sweep_le_rad,
        }
    }

    /// A planform from its area and aspect ratio.
    pub fn from_area(area_m2: f64, aspect_ratio: f64, taper: f64, sweep_le_rad: f64) -> Self {
        Self {
            span_m: (area_m2 * aspect_ratio).sqrt(),
            area_m2,
            aspect_ratio,
            taper,
            sweep_le_rad,
        }
    }

    /// Root chord c_r = 2S / (b(1+λ)) (m).
    pub fn root_chord_m(&self) -> f64 {
        2.0 * self.area_m2 / (self.span_m * (1.0 + self.taper))
    }

    /// Tip chord c_t = λ·c_r (m).
    pub fn tip_chord_m(&self) -> f64 {
        self.taper * self.root_chord_m()
    }

    /// Mean hydrodynamic (aerodynamic) chord (2/3)·c_r·(1+λ+λ²)/(1+λ) (m).
    pub fn mac_m(&self) -> f64 {
        let l = self.taper;
        2.0 / 3.0 * self.root_chord_m() * (1.0 + l + l * l) / (1.0 + l)
    }

    /// Spanwise station of the mean hydrodynamic chord from the root, (b/6)(1+2λ)/(1+λ) (m).
    pub fn mac_span_station_m(&self) -> f64 {
        self.span_m / 6.0 * (1.0 + 2.0 * self.taper) / (1.0 + self.taper)
    }

    /// Sweep at chord fraction `n` (0 leading edge, 1 trailing edge) (rad).
    pub fn sweep_at_rad(&self, n: f64) -> f64 {
        let t = self.sweep_le_rad.tan()
            - 4.0 * n * (1.0 - self.taper) / (self.aspect_ratio * (1.0 + self.taper));
        t.atan()
    }

    /// Half-chord sweep Λ_c/2 (rad).
    pub fn sweep_half_chord_rad(&self) -> f64 {
        self.sweep_at_rad(0.5)
    }

    /// Lift-curve slope of this planform (per rad) for a section slope `a0` (eq. 3.51).
    pub fn lift_slope_per_rad(&self, a0_per_rad: f64) -> f64 {
        kuchemann_lift_slope(a0_per_rad, self.aspect_ratio, self.sweep_half_chord_rad())
    }
}

/// Kuchemann's lift-curve slope (thesis eq. 3.51), per radian.
///
/// `a0_per_rad`: section slope (2π for a thin section); `aspect_ratio` > 0; `sweep_half_rad`:
/// half-chord sweep.
pub fn kuchemann_lift_slope(a0_per_rad: f64, aspect_ratio: f64, sweep_half_rad: f64) -> f64 {
    let k = a0_per_rad * sweep_half_rad.cos();
    let x = k / (PI * aspect_ratio);
    k / ((1.0 + x * x).sqrt() + x)
}

/// Induced drag coefficient C_Di = C_L² / (π·AR·e) (thesis eq. 3.53), `oswald` e in (0, 1].
#[inline(always)]
pub fn induced_drag_coefficient<T: super::num::Real>(cl: T, aspect_ratio: T, oswald: T) -> T {
    cl * cl / (T::c(PI) * aspect_ratio * oswald)
}

/// A symmetric NACA 4-digit section ("00tt").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Naca4 {
    /// Maximum thickness as a fraction of the chord (the last two digits / 100).
    pub thickness: f64,
}

impl Naca4 {
    /// Parses a designation such as `"0030"`. Only symmetric sections (leading `00`) are
    /// modelled, as in the thesis.
    pub fn parse(designation: &str) -> Option<Self> {
        let d = designation.trim();
        if d.len() != 4 || !d.bytes().all(|b| b.is_ascii_digit()) || !d.starts_with("00") {
            return None;
        }
        let tt: u32 = d[2..].parse().ok()?;
        if tt == 0 {
            return None;
        }
        Some(Self {
            thickness: f64::from(tt) / 100.0,
        })
    }

    /// Half-thickness y/c at chord fraction `xn` in [0, 1] (thesis eq. 3.49).
    ///
    /// The extracted text of 3.49 is garbled in its prefactor; the standard form
    /// `y = 5t(0.2969√x − 0.1260x − 0.3516x² + 0.2843x³ − 0.1015x⁴)` is used, which gives the
    /// maximum half-thickness t/2 near 30 % chord.
    pub fn half_thickness(&self, xn: f64) -> f64 {
        let x = xn.clamp(0.0, 1.0);
        5.0 * self.thickness
            * (0.2969 * x.sqrt() - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x
                - 0.1015 * x * x * x * x)
    }

    /// Section area as a fraction of chord² (∫ 2y dx over the chord), by quadrature of 3.49.
    pub fn area_per_chord_sq(&self) -> f64 {
        // Substitute x = s² to remove the √x end singularity: ∫₀¹ 2y(s²)·2s ds.
        let n = 400;
        let h = 1.0 / n as f64;
        (0..n)
            .map(|i| {
                let s = (i as f64 + 0.5) * h;
                2.0 * self.half_thickness(s * s) * 2.0 * s * h
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The published table of REFERENCES.md (a0 = 2π, Λ at half chord), to its 3 decimals.
    #[test]
    #[allow(clippy::approx_constant, reason = "3.142 is a table entry, not π")]
    fn lift_slope_table() {
        let sweeps: [f64; 4] = [0.0, 30.0, 45.0, 60.0];
        let table = [
            (1.0, [1.483, 1.458, 1.412, 1.301]),
            (2.0, [2.603, 2.486, 2.300, 1.942]),
            (4.0, [3.883, 3.573, 3.142, 2.453]),
            (6.0, [4.529, 4.093, 3.517, 2.661]),
        ];
        for (ar, row) in table {
            for (s, expected) in sweeps.iter().zip(row) {
                let a = kuchemann_lift_slope(2.0 * PI, ar, s.to_radians());
                assert!(
                    (a - expected).abs() < 6e-4,
                    "AR {ar} Λ {s}: {a} vs {expected}"
                );
            }
        }
    }

    /// At zero Mach the DATCOM form is the same function (REFERENCES.md).
    #[test]
    fn lift_slope_equals_datcom() {
        for ar in [0.5, 1.0, 3.0, 7.2, 12.0] {
            for s in [0.0_f64, 20.0, 40.0, 55.0] {
                let t = s.to_radians().tan();
                let datcom = 2.0 * PI * ar / (2.0 + (ar * ar * (1.0 + t * t) + 4.0).sqrt());
                let a = kuchemann_lift_slope(2.0 * PI, ar, s.to_radians());
                assert_relative_eq!(a, datcom, max_relative = 1e-12);
            }
        }
    }

    /// The prototype's fins (Table 4.1 and REFERENCES.md): half-chord sweeps 27.9° and 33.2°,
    /// lift slopes 4.354 and 3.956 per rad at the table's aspect ratios.
    #[test]
    fn prototype_fins() {
        let caudal = Planform::from_span(0.353, 7.2, 0.24, 35f64.to_radians());
        assert!((caudal.sweep_half_chord_rad().to_degrees() - 27.9).abs() < 0.05);
        assert!((caudal.lift_slope_per_rad(2.0 * PI) - 4.354).abs() < 1e-3);
        let pectoral = Planform::from_span(0.54, 5.8, 0.3, 40f64.to_radians());
        assert!((pectoral.sweep_half_chord_rad().to_degrees() - 33.2).abs() < 0.05);
        assert!((pectoral.lift_slope_per_rad(2.0 * PI) - 3.956).abs() < 1e-3);
    }

    /// Trapezoid identities: S = b·c_r(1+λ)/2, and MAC from the chord-squared integral.
    #[test]
    fn planform_geometry() {
        let p = Planform::from_span(0.353, 7.2, 0.24, 0.6);
        let cr = p.root_chord_m();
        assert_relative_eq!(
            p.span_m * cr * (1.0 + p.taper) / 2.0,
            p.area_m2,
            max_relative = 1e-14
        );
        // MAC = (2/S)∫₀^{b/2} c(y)² dy, by quadrature.
        let n = 20000;
        let h = p.span_m / 2.0 / n as f64;
        let mut i2 = 0.0;
        let mut iy = 0.0;
        for k in 0..n {
            let y = (k as f64 + 0.5) * h;
            let c = cr * (1.0 - (1.0 - p.taper) * y / (p.span_m / 2.0));
            i2 += c * c * h;
            iy += c * y * h;
        }
        assert_relative_eq!(p.mac_m(), 2.0 * i2 / p.area_m2, max_relative = 1e-7);
        // The MAC station is the area centroid of the half span.
        assert_relative_eq!(
            p.mac_span_station_m(),
            iy / (p.area_m2 / 2.0),
            max_relative = 1e-7
        );
        // Table 4.1 prototype: MAC 0.0552 BL from c_r 0.08 BL (REFERENCES.md computes 0.0558).
        let q = Planform::from_span(
            0.353,
            0.353 * 0.353 / (0.353 * 0.08 * 1.24 / 2.0),
            0.24,
            0.0,
        );
        assert_relative_eq!(q.root_chord_m(), 0.08, max_relative = 1e-12);
        assert!((q.mac_m() - 0.0558).abs() < 1e-4);
    }

    #[test]
    fn naca_section() {
        let s = Naca4::parse("0030").unwrap();
        assert_relative_eq!(s.thickness, 0.30);
        // Maximum thickness t at about 30 % chord.
        let ymax = (0..=1000)
            .map(|i| s.half_thickness(i as f64 / 1000.0))
            .fold(0.0, f64::max);
        assert!((2.0 * ymax - 0.30).abs() < 2e-3, "{ymax}");
        // Closed form of ∫ 2y dx: 10t(0.2969·2/3 − 0.126/2 − 0.3516/3 + 0.2843/4 − 0.1015/5).
        let closed = 10.0 * 0.30 * (0.2969 * 2.0 / 3.0 - 0.063 - 0.1172 + 0.071075 - 0.0203);
        assert_relative_eq!(s.area_per_chord_sq(), closed, max_relative = 1e-5);
        assert!(Naca4::parse("2412").is_none());
        assert!(Naca4::parse("00x1").is_none());
        assert!(Naca4::parse("0000").is_none());
        assert!(Naca4::parse("030").is_none());
    }

    #[test]
    fn induced_drag() {
        assert_relative_eq!(induced_drag_coefficient(0.5, 6.0, 0.8), 0.25 / (PI * 4.8));
    }
}
