//! The joint selection over every candidate effect at once: a sparse, bounded fit.
//!
//! Each candidate e, refitted on its own, changes the training residual vector by
//! d_e = r_0 − r_e (r_0 the parametric fit's residuals, r_e the candidate's). A combination
//! that takes a fraction s_e of each candidate's departure from "off" predicts the residual
//! r_0 − D·s. The selection is the lasso of that linear model,
//!
//! ```text
//! minimise ‖r_0 − D·s‖² + λ·Σ s_e   subject to  0 ≤ s_e ≤ 1.5
//! ```
//!
//! (s_e ≥ 0, so the L1 norm of the departure from off is the linear term), a Clarabel QP, for a
//! path of λ from λ_max (nothing selected) down by quarter decades. Each distinct support S
//! is then judged on the **held-out** runs: its debiased fractions (the bounded least squares
//! restricted to S, on the training runs) predict the held-out residual, and the information
//! criterion n_eff·ln(SS_∅/SS_S) − k_S·ln(n_eff) (k_S the coefficients S adds, n_eff the
//! held-out residual's effective number of independent samples) picks the support. The
//! support chosen is refitted jointly by the caller.

use crate::ident::fit::{FitError, bounded_qp};
use nalgebra::{DMatrix, DVector};

/// The columns of one candidate: its training and held-out residual changes and its number of
/// coefficients.
pub struct Column {
    /// d_e on the training runs.
    pub train: Vec<f64>,
    /// d_e on the held-out runs.
    pub heldout: Vec<f64>,
    /// Coefficients the candidate adds.
    pub k: usize,
}

/// One point of the λ path.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PathPoint {
    /// The penalty.
    pub lambda: f64,
    /// The fractions s_e (in the candidates' order).
    pub s: Vec<f64>,
    /// The support (candidate indices with s_e > 0.02).
    pub support: Vec<usize>,
    /// Held-out information criterion of the debiased support (0 for the empty one).
    pub criterion: f64,
}

fn lasso(
    d: &DMatrix<f64>,
    r: &DVector<f64>,
    lambda: f64,
    cols: &[usize],
) -> Result<Vec<f64>, FitError> {
    let sub = DMatrix::from_fn(d.nrows(), cols.len(), |i, j| d[(i, cols[j])]);
    let (s, _) = bounded_qp(
        &sub,
        r,
        &vec![lambda; cols.len()],
        &vec![0.0; cols.len()],
        &vec![1.5; cols.len()],
    )?;
    Ok(s)
}

/// Effective number of independent samples of a residual vector with lag-one autocorrelation
/// ρ: n(1 − ρ)/(1 + ρ), at least 2.
pub fn effective_samples(r: &[f64]) -> f64 {
    let n = r.len() as f64;
    let m = r.iter().sum::<f64>() / n;
    let var: f64 = r.iter().map(|v| (v - m).powi(2)).sum();
    let cov: f64 = r.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    let rho = if var > 0.0 {
        (cov / var).clamp(0.0, 0.999)
    } else {
        0.0
    };
    (n * (1.0 - rho) / (1.0 + rho)).max(2.0)
}

/// The information criterion of a held-out sum of squares `ss` against the parametric fit's
/// `ss0`, with `k` added coefficients and `n_eff` effective samples.
pub fn criterion(ss0: f64, ss: f64, k: usize, n_eff: f64) -> f64 {
    if !(ss > 0.0 && ss0 > 0.0) {
        return f64::NEG_INFINITY;
    }
    n_eff * (ss0 / ss).ln() - k as f64 * n_eff.ln()
}

/// The λ path and the chosen support (candidate indices; empty when no support beats the
/// parametric fit on the held-out runs).
pub fn select(
    r0: &[f64],
    r0_heldout: &[f64],
    columns: &[Column],
    n_eff: f64,
) -> Result<(Vec<PathPoint>, Vec<usize>), FitError> {
    let m = columns.len();
    if m == 0 || r0.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let d = DMatrix::from_fn(r0.len(), m, |i, j| columns[j].train[i]);
    let dh = DMatrix::from_fn(r0_heldout.len(), m, |i, j| columns[j].heldout[i]);
    let r = DVector::from_column_slice(r0);
    let rh = DVector::from_column_slice(r0_heldout);
    let ss0 = rh.norm_squared();
    let lambda_max = (2.0 * d.transpose() * &r).amax().max(1e-12);
    let all: Vec<usize> = (0..m).collect();
    let mut path = Vec::new();
    let mut best = (0.0, Vec::new());
    let mut seen: Vec<Vec<usize>> = Vec::new();
    for j in 0..=16 {
        let lambda = lambda_max * 10f64.powf(-j as f64 / 4.0);
        let s = lasso(&d, &r, lambda, &all)?;
        let support: Vec<usize> = (0..m).filter(|&e| s[e] > 0.02).collect();
        let crit = if support.is_empty() {
            0.0
        } else {
            let sd = lasso(&d, &r, 0.0, &support)?;
            let pred = DMatrix::from_fn(dh.nrows(), support.len(), |i, k| dh[(i, support[k])])
                * DVector::from_column_slice(&sd);
            let ss = (&rh - pred).norm_squared();
            let k: usize = support.iter().map(|&e| columns[e].k).sum();
            criterion(ss0, ss, k, n_eff)
        };
        if !support.is_empty() && !seen.contains(&support) && crit > best.0 {
            best = (crit, support.clone());
        }
        if !seen.contains(&support) {
            seen.push(support.clone());
        }
        path.push(PathPoint {
            lambda,
            s,
            support,
            criterion: crit,
        });
    }
    Ok((path, best.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A residual made of two of four candidate directions plus noise: the path picks those
    /// two, and nothing when the residual is noise alone.
    #[test]
    fn the_lasso_path_finds_the_true_support_and_not_noise() {
        let n = 400;
        let mut seed = 7u64;
        let mut noise = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let dirs: Vec<Vec<f64>> = (0..4)
            .map(|e| {
                (0..n)
                    .map(|i| ((i * (e + 1)) as f64 * 0.05).sin())
                    .collect()
            })
            .collect();
        let make = |coef: [f64; 4], noise: &mut dyn FnMut() -> f64| -> Vec<f64> {
            (0..n)
                .map(|i| (0..4).map(|e| coef[e] * dirs[e][i]).sum::<f64>() + 0.05 * noise())
                .collect()
        };
        let cols: Vec<Column> = dirs
            .iter()
            .map(|d| Column {
                train: d.clone(),
                heldout: d.clone(),
                k: 1,
            })
            .collect();
        let r = make([0.8, 0.0, 0.5, 0.0], &mut noise);
        let rh = make([0.8, 0.0, 0.5, 0.0], &mut noise);
        let (_, chosen) = select(&r, &rh, &cols, 100.0).unwrap();
        assert_eq!(chosen, vec![0, 2]);
        let r = make([0.0; 4], &mut noise);
        let rh = make([0.0; 4], &mut noise);
        let (_, chosen) = select(&r, &rh, &cols, 100.0).unwrap();
        assert!(chosen.is_empty(), "noise explained by {chosen:?}");
    }
}
