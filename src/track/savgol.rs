//! Savitzky-Golay smoothing and differentiation filters (thesis sections 5.1 and 5.2.2):
//! each output is the value (or derivative) at a sample of the least-squares polynomial of
//! degree `order` fitted over a window of `window` samples around it. Near the ends the
//! polynomial fitted to the first (last) window is evaluated at the end samples (SciPy's
//! `mode="interp"`, against which this is checked).
//!
//! ## Reference
//!
//! Savitzky, A. and Golay, M. J. E. (1964), Anal. Chem. 36(8), 1627-1639.

use nalgebra::DMatrix;

/// Filter settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SavGol {
    /// Window length (odd, > order).
    pub window: usize,
    /// Polynomial degree.
    pub order: usize,
}

/// The smoothing filter of tracked coordinates (7 frames, cubic: thesis section 5.2 smooths
/// over about a quarter of a tail beat at 30 fps). Tracking, replay and fit share it.
pub const SMOOTH: SavGol = SavGol {
    window: 7,
    order: 3,
};

/// The differentiating filter for velocities and accelerations (11 frames, cubic): wider, since
/// differentiation amplifies the noise. Tracking, replay and fit share it.
pub const DIFFERENTIATE: SavGol = SavGol {
    window: 11,
    order: 3,
};

impl SavGol {
    /// The weights giving the `deriv`-th derivative at window position `pos` (0-based) for a
    /// sample spacing `delta`.
    pub fn weights(&self, deriv: usize, pos: usize, delta: f64) -> Vec<f64> {
        let (w, p) = (self.window, self.order);
        let a = DMatrix::from_fn(w, p + 1, |j, k| (j as f64 - pos as f64).powi(k as i32));
        // Least squares: coefficients = (AᵀA)⁻¹Aᵀ y; the deriv-th derivative at z = 0 is
        // deriv!·coefficient[deriv].
        let ata = a.transpose() * &a;
        let inv = ata
            .try_inverse()
            .expect("Vandermonde normal matrix of distinct points");
        let pinv = inv * a.transpose();
        let fact: f64 = (1..=deriv).map(|k| k as f64).product();
        let scale = fact / delta.powi(deriv as i32);
        (0..w).map(|j| pinv[(deriv, j)] * scale).collect()
    }

    /// Filters `y` (no missing values) for derivative `deriv` at spacing `delta`. Shorter
    /// series than the window come back as NaN.
    pub fn apply(&self, y: &[f64], deriv: usize, delta: f64) -> Vec<f64> {
        let (n, w) = (y.len(), self.window);
        if n < w {
            return vec![f64::NAN; n];
        }
        let half = w / 2;
        let centre = self.weights(deriv, half, delta);
        let mut out = vec![0.0; n];
        for (i, o) in out.iter_mut().enumerate().take(n - half).skip(half) {
            *o = centre
                .iter()
                .zip(&y[i - half..i + half + 1])
                .map(|(c, v)| c * v)
                .sum();
        }
        for i in 0..half {
            let c = self.weights(deriv, i, delta);
            out[i] = c.iter().zip(&y[..w]).map(|(c, v)| c * v).sum();
            let j = n - half + i;
            let c = self.weights(deriv, w - half + i, delta);
            out[j] = c.iter().zip(&y[n - w..]).map(|(c, v)| c * v).sum();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cubic is reproduced, with its derivatives, by a cubic filter, ends included.
    #[test]
    fn polynomials_pass_unchanged() {
        let sg = SavGol {
            window: 7,
            order: 3,
        };
        let d = 0.1;
        let f = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t + 0.3 * t * t * t;
        let fd = |t: f64| -2.0 + t + 0.9 * t * t;
        let fdd = |t: f64| 1.0 + 1.8 * t;
        let y: Vec<f64> = (0..30).map(|i| f(i as f64 * d)).collect();
        let (v, v1, v2) = (sg.apply(&y, 0, d), sg.apply(&y, 1, d), sg.apply(&y, 2, d));
        for i in 0..30 {
            let t = i as f64 * d;
            assert!((v[i] - f(t)).abs() < 1e-10);
            assert!((v1[i] - fd(t)).abs() < 1e-8, "{i}: {} vs {}", v1[i], fd(t));
            assert!((v2[i] - fdd(t)).abs() < 1e-6);
        }
    }

    /// The classical 5-point quadratic smoothing weights (−3, 12, 17, 12, −3)/35.
    #[test]
    fn classical_weights() {
        let w = SavGol {
            window: 5,
            order: 2,
        }
        .weights(0, 2, 1.0);
        for (a, b) in w.iter().zip([-3.0, 12.0, 17.0, 12.0, -3.0]) {
            assert!((a - b / 35.0).abs() < 1e-12);
        }
    }
}
