//! The least squares under the selection: a weighted Gram matrix of every candidate column
//! against the noise-scaled residual, bounded fits of column subsets on it (Clarabel, through
//! [`crate::ident::fit::bounded_qp`], where the unconstrained solution leaves the bounds),
//! moving-block bootstrap weights, and percentiles.

use nalgebra::{DMatrix, DVector};

/// Weighted normal equations of every column at once.
pub struct Gram {
    /// AᵀWA.
    pub g: DMatrix<f64>,
    /// AᵀWz.
    pub b: DVector<f64>,
    /// zᵀWz.
    pub zz: f64,
    /// Σ w (rows counted).
    pub n: f64,
}

impl Gram {
    /// Over rows with weights `w` (0 leaves a row out); `cols[j][i]` is column j at row i.
    pub fn new(z: &[f64], cols: &[Vec<f64>], w: &[f64]) -> Self {
        let p = cols.len();
        let mut g = DMatrix::zeros(p, p);
        let mut b = DVector::zeros(p);
        let (mut zz, mut n) = (0.0, 0.0);
        for (i, (&zi, &wi)) in z.iter().zip(w).enumerate() {
            if wi == 0.0 {
                continue;
            }
            zz += wi * zi * zi;
            n += wi;
            for j in 0..p {
                let a = cols[j][i] * wi;
                if a == 0.0 {
                    continue;
                }
                b[j] += a * zi;
                for k in j..p {
                    g[(j, k)] += a * cols[k][i];
                }
            }
        }
        for j in 0..p {
            for k in 0..j {
                g[(j, k)] = g[(k, j)];
            }
        }
        Self { g, b, zz, n }
    }

    /// The fit of columns `idx` (penalties `pen` on the diagonal, bounds `lo`, `hi`, all
    /// indexed like the columns): the coefficients and the residual sum of squares (without
    /// the penalty).
    pub fn fit(&self, idx: &[usize], pen: &[f64], lo: &[f64], hi: &[f64]) -> (Vec<f64>, f64) {
        let p = idx.len();
        if p == 0 {
            return (Vec::new(), self.zz);
        }
        let trace: f64 = idx.iter().map(|&j| self.g[(j, j)]).sum::<f64>() / p as f64;
        let h = DMatrix::from_fn(p, p, |a, b| {
            self.g[(idx[a], idx[b])]
                + if a == b {
                    pen[idx[a]] + 1e-10 * trace.max(1e-300)
                } else {
                    0.0
                }
        });
        let rhs = DVector::from_fn(p, |a, _| self.b[idx[a]]);
        let Some(ch) = h.clone().cholesky() else {
            return (vec![0.0; p], self.zz);
        };
        let mut beta = ch.solve(&rhs);
        let inside = |x: &DVector<f64>| {
            (0..p).all(|a| x[a] >= lo[idx[a]] - 1e-12 && x[a] <= hi[idx[a]] + 1e-12)
        };
        if !inside(&beta) {
            // ‖Lᵀβ − L⁻¹b‖² = βᵀHβ − 2βᵀb + const.
            let l = ch.l();
            let jw = l.transpose();
            let bw = l
                .solve_lower_triangular(&rhs)
                .unwrap_or_else(|| rhs.clone());
            let lower: Vec<f64> = idx.iter().map(|&j| lo[j]).collect();
            let upper: Vec<f64> = idx.iter().map(|&j| hi[j]).collect();
            if let Ok((x, _)) =
                crate::ident::fit::bounded_qp(&jw, &bw, &vec![0.0; p], &lower, &upper)
            {
                beta = DVector::from_fn(p, |a, _| x[a].clamp(lower[a], upper[a]));
            } else {
                beta = DVector::from_fn(p, |a, _| beta[a].clamp(lower[a], upper[a]));
            }
        }
        let gs = DMatrix::from_fn(p, p, |a, b| self.g[(idx[a], idx[b])]);
        let ss = self.zz - 2.0 * beta.dot(&rhs) + (beta.transpose() * &gs * &beta)[(0, 0)];
        (beta.iter().copied().collect(), ss.max(0.0))
    }
}

/// Moving-block bootstrap weights: the rows' blocks (`block[i]`, any labels) drawn with
/// replacement as many times as there are blocks; a row's weight is how often its block was
/// drawn.
pub fn block_weights(block: &[usize], rng: &mut crate::io::rng::Rng) -> Vec<f64> {
    let mut labels: Vec<usize> = block.to_vec();
    labels.sort_unstable();
    labels.dedup();
    let mut count = std::collections::HashMap::new();
    for _ in 0..labels.len() {
        *count.entry(labels[rng.below(labels.len())]).or_insert(0.0) += 1.0;
    }
    block
        .iter()
        .map(|b| *count.get(b).unwrap_or(&0.0))
        .collect()
}

/// The `q`-quantile (0..1) of `v` (linear between order statistics); NaN if empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    let x = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (a, b) = (x.floor() as usize, x.ceil() as usize);
    s[a] + (x - a as f64) * (s[b] - s[a])
}

/// The fraction of `v` at or below `x`.
pub fn rank(v: &[f64], x: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().filter(|&&a| a <= x).count() as f64 / v.len() as f64
}

/// χ²'s 99th percentile for `k` degrees of freedom (k ≤ 10 tabulated, Wilson-Hilferty above).
pub fn chi2_99(k: usize) -> f64 {
    const T: [f64; 10] = [
        6.635, 9.210, 11.345, 13.277, 15.086, 16.812, 18.475, 20.090, 21.666, 23.209,
    ];
    match k {
        0 => 0.0,
        1..=10 => T[k - 1],
        _ => {
            let k = k as f64;
            let z = 2.326;
            k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bounded_fit_matches_the_closed_form_and_holds_its_bound() {
        // z = 2·a + noise-free; a second column orthogonal.
        let a: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).sin()).collect();
        let c: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).cos()).collect();
        let z: Vec<f64> = a.iter().zip(&c).map(|(x, y)| 2.0 * x - 0.5 * y).collect();
        let g = Gram::new(&z, &[a.clone(), c.clone()], &vec![1.0; 50]);
        let (b, ss) = g.fit(&[0, 1], &[0.0; 2], &[-9.0; 2], &[9.0; 2]);
        assert!(
            (b[0] - 2.0).abs() < 1e-8 && (b[1] + 0.5).abs() < 1e-8,
            "{b:?}"
        );
        assert!(ss < 1e-12);
        // The second held at ≥ 0: it sits at 0, the first as before (nearly orthogonal).
        let (b, ss) = g.fit(&[0, 1], &[0.0; 2], &[-9.0, 0.0], &[9.0; 2]);
        assert!(b[1].abs() < 1e-6, "{b:?}");
        let cc: f64 = c.iter().map(|x| x * x).sum();
        assert!((ss - 0.25 * cc).abs() / (0.25 * cc) < 0.05, "{ss}");
    }

    #[test]
    fn quantiles_and_chi2() {
        let v: Vec<f64> = (0..101).map(|i| i as f64).collect();
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(rank(&v, 49.5), 50.0 / 101.0);
        assert!((chi2_99(12) - 26.217).abs() < 0.1);
    }
}
