//! Cubic splines with natural or clamped (given slope) ends: the body-segment fits of thesis
//! section 5.2.3 and the filling of dropped frames (section 5.1).

/// An end condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// Zero second derivative.
    Natural,
    /// A given first derivative dy/dx.
    Slope(f64),
}

/// A cubic spline through knots with strictly monotonic x.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl Spline {
    /// Fits the spline; `None` with fewer than 2 knots or x not strictly monotonic. The end
    /// conditions refer to the first and last knots as given.
    pub fn new(x: &[f64], y: &[f64], first: End, last: End) -> Option<Self> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return None;
        }
        let increasing = x[1] > x[0];
        let (mut x, mut y, mut first, mut last) = (x.to_vec(), y.to_vec(), first, last);
        if !increasing {
            x.reverse();
            y.reverse();
            std::mem::swap(&mut first, &mut last);
        }
        if x.windows(2).any(|w| w[1] <= w[0]) {
            return None;
        }
        // Tridiagonal system for the second derivatives m (Thomas algorithm).
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let (mut a, mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        match first {
            End::Natural => b[0] = 1.0,
            End::Slope(s) => {
                b[0] = 2.0 * h[0];
                c[0] = h[0];
                d[0] = 6.0 * ((y[1] - y[0]) / h[0] - s);
            }
        }
        for i in 1..n - 1 {
            a[i] = h[i - 1];
            b[i] = 2.0 * (h[i - 1] + h[i]);
            c[i] = h[i];
            d[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
        }
        match last {
            End::Natural => b[n - 1] = 1.0,
            End::Slope(s) => {
                a[n - 1] = h[n - 2];
                b[n - 1] = 2.0 * h[n - 2];
                d[n - 1] = 6.0 * (s - (y[n - 1] - y[n - 2]) / h[n - 2]);
            }
        }
        for i in 1..n {
            let w = a[i] / b[i - 1];
            b[i] -= w * c[i - 1];
            d[i] -= w * d[i - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = d[n - 1] / b[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (d[i] - c[i] * m[i + 1]) / b[i];
        }
        Some(Self { x, y, m })
    }

    fn segment(&self, t: f64) -> usize {
        self.x
            .partition_point(|&v| v <= t)
            .clamp(1, self.x.len() - 1)
            - 1
    }

    /// Value at `t` (the end cubics extend beyond the knots).
    pub fn value(&self, t: f64) -> f64 {
        let i = self.segment(t);
        let h = self.x[i + 1] - self.x[i];
        let (a, b) = ((self.x[i + 1] - t) / h, (t - self.x[i]) / h);
        a * self.y[i]
            + b * self.y[i + 1]
            + ((a * a * a - a) * self.m[i] + (b * b * b - b) * self.m[i + 1]) * h * h / 6.0
    }

    /// First derivative at `t`.
    pub fn slope(&self, t: f64) -> f64 {
        let i = self.segment(t);
        let h = self.x[i + 1] - self.x[i];
        let (a, b) = ((self.x[i + 1] - t) / h, (t - self.x[i]) / h);
        (self.y[i + 1] - self.y[i]) / h
            + ((1.0 - 3.0 * a * a) * self.m[i] + (3.0 * b * b - 1.0) * self.m[i + 1]) * h / 6.0
    }
}

/// Fills NaN samples of `y` (at times `t`) by a natural cubic spline through the rest;
/// samples before the first or after the last valid one take the nearest valid value.
/// Returns the filled series and which samples were filled. All NaN stays all NaN.
pub fn fill_gaps(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<bool>) {
    let (kt, ky): (Vec<f64>, Vec<f64>) = t
        .iter()
        .zip(y)
        .filter(|(_, v)| v.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    let filled: Vec<bool> = y.iter().map(|v| !v.is_finite()).collect();
    if kt.is_empty() {
        return (y.to_vec(), filled);
    }
    let sp = Spline::new(&kt, &ky, End::Natural, End::Natural);
    let out = t
        .iter()
        .zip(y)
        .map(|(&ti, &v)| {
            if v.is_finite() {
                v
            } else if ti <= kt[0] {
                ky[0]
            } else if ti >= kt[kt.len() - 1] {
                ky[ky.len() - 1]
            } else {
                sp.as_ref().map_or(ky[0], |s| s.value(ti))
            }
        })
        .collect();
    (out, filled)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clamped spline reproduces a cubic exactly when the end slopes are the cubic's.
    #[test]
    fn clamped_reproduces_cubics() {
        let f = |x: f64| 0.2 - x + 3.0 * x * x - 2.0 * x * x * x;
        let fd = |x: f64| -1.0 + 6.0 * x - 6.0 * x * x;
        let xs = [0.0, 0.15, 0.4, 0.7, 1.0];
        let ys: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        let s = Spline::new(&xs, &ys, End::Slope(fd(0.0)), End::Slope(fd(1.0))).unwrap();
        for k in 0..=50 {
            let x = k as f64 / 50.0;
            assert!((s.value(x) - f(x)).abs() < 1e-12);
            assert!((s.slope(x) - fd(x)).abs() < 1e-11);
        }
        // Decreasing knots (body x from marker 3 aft) give the same curve.
        let (rx, ry): (Vec<f64>, Vec<f64>) = xs.iter().rev().map(|&x| (x, f(x))).unzip();
        let r = Spline::new(&rx, &ry, End::Slope(fd(1.0)), End::Slope(fd(0.0))).unwrap();
        assert!((r.value(0.33) - f(0.33)).abs() < 1e-12);
    }

    /// A natural spline through a straight line is that line.
    #[test]
    fn natural_and_gaps() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let mut y: Vec<f64> = t.iter().map(|x| 2.0 * x + 1.0).collect();
        y[0] = f64::NAN;
        y[4] = f64::NAN;
        y[5] = f64::NAN;
        let (f, flag) = fill_gaps(&t, &y);
        assert!((f[4] - 9.0).abs() < 1e-12 && (f[5] - 11.0).abs() < 1e-12);
        assert_eq!(f[0], 3.0);
        assert_eq!(flag.iter().filter(|x| **x).count(), 3);
        assert!(Spline::new(&[0.0, 0.0], &[1.0, 2.0], End::Natural, End::Natural).is_none());
    }
}
