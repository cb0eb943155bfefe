//! The swimmer's body in its undeformed ("stretched-straight") state as a stack of elliptic
//! sections along b x (thesis section 3.3, figure 3-4, and section 3.5.1): the geometry that the
//! lumped masses (eq. 3.24), the strip-theory added mass (eq. 3.36-3.37), the section drag
//! (eq. 3.40) and the hydrostatics (eq. 3.29) are integrated over.
//!
//! Each section is an ellipse with half-width `ry` (along b y) and half-height `rz` (along
//! b z); both follow one normalised profile `f(ξ)` along the body, ξ = 0 at the nose and 1 at the
//! tail, so `ry = f·W/2` and `rz = f·H/2`. Integrals use the midpoint rule over equal slices.
//!
//! ## Reference
//!
//! Wahab (2008), section 3.3 (eq. 3.22-3.25) and 3.5.1.

use std::f64::consts::PI;

/// The shape of the normalised profile f(ξ) along the body.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// f = sqrt(1 − (2ξ − 1)²): with equal width and height, a prolate spheroid.
    Ellipsoid,
    /// Piecewise-linear through the points `(ξ_k, f_k)`, ξ strictly increasing from 0 to 1,
    /// f in [0, 1] with maximum 1.
    Stations {
        /// Stations ξ along the body from the nose.
        x_frac: Vec<f64>,
        /// Profile value f at each station.
        radius_frac: Vec<f64>,
    },
}

impl Profile {
    /// f(ξ) for ξ in [0, 1].
    pub fn eval(&self, xi: f64) -> f64 {
        match self {
            Profile::Ellipsoid => {
                let s = 2.0 * xi - 1.0;
                (1.0 - s * s).max(0.0).sqrt()
            }
            Profile::Stations {
                x_frac,
                radius_frac,
            } => {
                let k = x_frac
                    .partition_point(|&x| x <= xi)
                    .clamp(1, x_frac.len() - 1);
                let (x0, x1) = (x_frac[k - 1], x_frac[k]);
                let (f0, f1) = (radius_frac[k - 1], radius_frac[k]);
                f0 + (f1 - f0) * ((xi - x0) / (x1 - x0)).clamp(0.0, 1.0)
            }
        }
    }
}

/// One slice of the body: centre station `x` (body frame, m), thickness `dx` (m), and the
/// section half-extents `ry`, `rz` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Body-frame x of the slice centre (m).
    pub x: f64,
    /// Slice thickness (m).
    pub dx: f64,
    /// Half-width along b y (m).
    pub ry: f64,
    /// Half-height along b z (m).
    pub rz: f64,
}

impl Section {
    /// Section area π·ry·rz (m²).
    pub fn area_m2(&self) -> f64 {
        PI * self.ry * self.rz
    }
}

/// The body as slices from nose to tail.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Overall length l (m).
    pub length_m: f64,
    /// Body-frame x of the nose (m); the tail end is at `nose_x_m − length_m`.
    pub nose_x_m: f64,
    /// Maximum half-width (m).
    pub max_ry_m: f64,
    /// Maximum half-height (m).
    pub max_rz_m: f64,
    /// The slices, nose first.
    pub sections: Vec<Section>,
    /// Wetted surface area (m²): frustums between the slice boundaries, Ramanujan's ellipse
    /// perimeter, and the flat tail-end cap if the profile does not close.
    pub wetted_area_m2: f64,
}

/// Ramanujan's second approximation to the perimeter of an ellipse (relative error < 1e-9
/// for the fineness of fish sections).
fn ellipse_perimeter(a: f64, b: f64) -> f64 {
    if a + b <= 0.0 {
        return 0.0;
    }
    let h = ((a - b) / (a + b)).powi(2);
    PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
}

impl Hull {
    /// Slices a body of length `length_m` whose nose is at `nose_x_m`, with maximum width and
    /// height `max_width_m`, `max_height_m` and profile `profile`, into `slices` equal slices.
    pub fn new(
        length_m: f64,
        nose_x_m: f64,
        max_width_m: f64,
        max_height_m: f64,
        profile: &Profile,
        slices: usize,
    ) -> Self {
        let dx = length_m / slices as f64;
        let sections = (0..slices)
            .map(|k| {
                let xi = (k as f64 + 0.5) / slices as f64;
                let f = profile.eval(xi);
                Section {
                    x: nose_x_m - xi * length_m,
                    dx,
                    ry: 0.5 * max_width_m * f,
                    rz: 0.5 * max_height_m * f,
                }
            })
            .collect();
        let (wy, wz) = (0.5 * max_width_m, 0.5 * max_height_m);
        let mut wetted = 0.0;
        let mut f0 = profile.eval(0.0);
        for k in 0..slices {
            let f1 = profile.eval((k + 1) as f64 / slices as f64);
            let p =
                0.5 * (ellipse_perimeter(wy * f0, wz * f0) + ellipse_perimeter(wy * f1, wz * f1));
            let dr = 0.5 * (wy + wz) * (f1 - f0);
            wetted += p * (dx * dx + dr * dr).sqrt();
            f0 = f1;
        }
        wetted += PI * wy * wz * f0 * f0;
        Self {
            wetted_area_m2: wetted,
            length_m,
            nose_x_m,
            max_ry_m: 0.5 * max_width_m,
            max_rz_m: 0.5 * max_height_m,
            sections,
        }
    }

    /// Displaced volume ∫ π·ry·rz dx (m³).
    pub fn volume_m3(&self) -> f64 {
        self.sections.iter().map(|s| s.area_m2() * s.dx).sum()
    }

    /// Centre of buoyancy (the volume centroid) in the body frame (m); on the b x axis.
    pub fn centre_of_buoyancy_m(&self) -> [f64; 3] {
        let v = self.volume_m3();
        let mx: f64 = self.sections.iter().map(|s| s.area_m2() * s.dx * s.x).sum();
        [mx / v, 0.0, 0.0]
    }

    /// Maximum frontal (cross-section) area π·ry_max·rz_max (m²).
    pub fn frontal_area_m2(&self) -> f64 {
        PI * self.max_ry_m * self.max_rz_m
    }

    /// Lateral projected area of the elliptic-planform hull (π/4)·l·h, h = 2·rz_max (m²): the
    /// reference area of `body_sideslip_lift`.
    pub fn lateral_area_m2(&self) -> f64 {
        PI / 4.0 * self.length_m * 2.0 * self.max_rz_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn spheroid_volume_and_centroid() {
        let h = Hull::new(0.4, 0.25, 0.1, 0.1, &Profile::Ellipsoid, 2000);
        let v = 4.0 / 3.0 * PI * 0.2 * 0.05 * 0.05;
        assert_relative_eq!(h.volume_m3(), v, max_relative = 1e-6);
        assert_relative_eq!(h.centre_of_buoyancy_m()[0], 0.05, epsilon = 1e-9);
        // Surface of a prolate spheroid: 2πb²(1 + a/(b e) asin e).
        let (a, b) = (0.2_f64, 0.05_f64);
        let e = (1.0 - b * b / (a * a)).sqrt();
        let s = 2.0 * PI * b * b * (1.0 + a / (b * e) * e.asin());
        assert_relative_eq!(h.wetted_area_m2, s, max_relative = 1e-4);
    }

    #[test]
    fn station_profile_interpolates() {
        let p = Profile::Stations {
            x_frac: vec![0.0, 0.5, 1.0],
            radius_frac: vec![0.0, 1.0, 0.2],
        };
        assert_relative_eq!(p.eval(0.25), 0.5);
        assert_relative_eq!(p.eval(0.75), 0.6);
        assert_relative_eq!(p.eval(1.0), 0.2);
        assert_relative_eq!(p.eval(0.0), 0.0);
    }
}
