//! What the output-error estimate is worth: the directions of the coefficients the training
//! runs determine (the SVD of the scaled sensitivity) and the covariance (the Jacobian at the
//! estimate, the residual variance, the residuals' autocorrelation, the weak prior).

use super::{FitError, Jacobian, Problem, jacobian};
use crate::engine::Backend;
use crate::io::nullable;

/// One direction of the scaled sensitivity of the output error at an estimate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Direction {
    /// Its singular value over the largest: how well the data determine it (1 best).
    #[serde(deserialize_with = "nullable::read")]
    pub relative_sensitivity: f64,
    /// Whether the data determine it (relative sensitivity above 1e-2); otherwise the weak
    /// prior holds it near the nominal design.
    pub determined: bool,
    /// The combination, as (coefficient, weight) on the coefficients in their scale units
    /// (unit norm, largest weights first).
    pub combination: Vec<(String, f64)>,
    /// Its value at the estimate (Σ weight·θ/scale).
    pub value: f64,
    /// The same combination in the coefficients' own units, normalised to its leading
    /// coefficient (weight 1) and keeping the weights of at least 0.1: "drag.axial_scale +
    /// 0.80 pectoral_fins.cd0".
    #[serde(deserialize_with = "nullable::read")]
    pub natural: Vec<(String, f64)>,
    /// The natural combination's value at the estimate.
    #[serde(deserialize_with = "nullable::read")]
    pub natural_value: f64,
    /// Its standard deviation from the estimate's covariance (for a direction the data do not
    /// determine, the weak prior's, not a measurement).
    #[serde(deserialize_with = "nullable::read")]
    pub natural_std: f64,
    /// Whether the coefficients of this determined combination are, one by one, not
    /// determined (they also weigh in a direction the data do not determine).
    pub individually_undetermined: bool,
}

impl Direction {
    /// "drag.axial_scale + 0.80 pectoral_fins.cd0 = 1.234 ± 0.012, individually not".
    pub fn statement(&self) -> String {
        let terms: Vec<String> = self
            .natural
            .iter()
            .enumerate()
            .map(|(i, (n, w))| match (i, *w < 0.0) {
                (0, _) => n.clone(),
                (_, true) => format!("- {:.3} {n}", w.abs()),
                (_, false) => format!("+ {:.3} {n}", w),
            })
            .collect();
        format!(
            "{} = {:.4} ± {:.4}{}",
            terms.join(" "),
            self.natural_value,
            self.natural_std,
            if self.individually_undetermined {
                ", individually not"
            } else {
                ""
            }
        )
    }

    /// "0.71 drag.axial_scale + 0.70 pectoral_fins.cd0" (weights of at least 0.1).
    pub fn describe(&self) -> String {
        let terms: Vec<String> = self
            .combination
            .iter()
            .filter(|(_, w)| w.abs() >= 0.1)
            .enumerate()
            .map(|(i, (n, w))| {
                let sign = if *w < 0.0 {
                    "- "
                } else if i > 0 {
                    "+ "
                } else {
                    ""
                };
                format!("{sign}{:.2} {n}", w.abs())
            })
            .collect();
        terms.join(" ")
    }
}

/// The directions the training runs determine at `theta`, and those they do not: the SVD of
/// the output error's Jacobian (forward differences, one batch) with each coefficient in its
/// scale unit, strongest first.
pub fn sensitivity(
    pb: &Problem,
    theta: &[f64],
    backend: &Backend,
) -> Result<Vec<Direction>, FitError> {
    Ok(jacobian(pb, theta, backend)?.map_or_else(Vec::new, |j| {
        directions(pb, theta, &j, &uncertainty_of(pb, theta, Some(&j)))
    }))
}

/// [`sensitivity`] from a Jacobian already at hand and the estimate's [`Uncertainty`] (for the
/// combinations' standard deviations).
pub fn directions(
    pb: &Problem,
    theta: &[f64],
    jac: &Jacobian,
    unc: &Uncertainty,
) -> Vec<Direction> {
    let p = pb.free.len();
    let scale = &jac.scale;
    let js =
        nalgebra::DMatrix::from_fn(jac.matrix.nrows(), p, |i, j| jac.matrix[(i, j)] * scale[j]);
    let svd = js.svd(false, true);
    let vt = svd.v_t.expect("asked for");
    let smax = svd.singular_values.max().max(1e-300);
    let mut out: Vec<Direction> = (0..svd.singular_values.len())
        .map(|k| {
            let rel = svd.singular_values[k] / smax;
            let mut w: Vec<(String, f64)> = (0..p)
                .map(|j| (pb.free[j].name.to_string(), vt[(k, j)]))
                .collect();
            // A sign convention: the largest weight positive.
            let big = w
                .iter()
                .map(|x| x.1)
                .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
            if big < 0.0 {
                for x in &mut w {
                    x.1 = -x.1;
                }
            }
            let value = (0..p).map(|j| w[j].1 * theta[j] / scale[j]).sum::<f64>();
            // In natural units: Σ (w_j/s_j)·θ_j over the weights ≥ 0.1, over the leading one's.
            let mut order: Vec<usize> = (0..p).filter(|&j| w[j].1.abs() >= 0.1).collect();
            order.sort_by(|&a, &b| w[b].1.abs().total_cmp(&w[a].1.abs()));
            let lead = order[0];
            let a: Vec<f64> = (0..p)
                .map(|j| {
                    if order.contains(&j) {
                        (w[j].1 / scale[j]) / (w[lead].1 / scale[lead])
                    } else {
                        0.0
                    }
                })
                .collect();
            let natural_value = (0..p).map(|j| a[j] * theta[j]).sum::<f64>();
            let var: f64 = (0..p)
                .flat_map(|i| (0..p).map(move |j| (i, j)))
                .map(|(i, j)| a[i] * a[j] * unc.correlation[i][j] * unc.std[i] * unc.std[j])
                .sum();
            let natural = order
                .iter()
                .map(|&j| (pb.free[j].name.to_string(), a[j]))
                .collect();
            w.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            Direction {
                relative_sensitivity: rel,
                determined: rel > 1e-2,
                combination: w,
                value,
                natural,
                natural_value,
                natural_std: var.max(0.0).sqrt(),
                individually_undetermined: false,
            }
        })
        .collect();
    out.sort_by(|a, b| b.relative_sensitivity.total_cmp(&a.relative_sensitivity));
    // A determined combination of several coefficients whose members also weigh (≥ 0.3) in an
    // undetermined direction is determined only as a combination.
    let heavy = |d: &Direction| -> Vec<String> {
        d.combination
            .iter()
            .filter(|(_, w)| w.abs() >= 0.3)
            .map(|(n, _)| n.clone())
            .collect()
    };
    let undetermined: Vec<Vec<String>> = out.iter().filter(|d| !d.determined).map(heavy).collect();
    for d in out
        .iter_mut()
        .filter(|d| d.determined && d.natural.len() > 1)
    {
        let members: Vec<String> = d.natural.iter().map(|(n, _)| n.clone()).collect();
        d.individually_undetermined = undetermined
            .iter()
            .any(|u| u.iter().filter(|n| members.contains(n)).count() >= 2);
    }
    out
}

/// The output-error estimate's uncertainty.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Uncertainty {
    /// Standard deviation per coefficient, in the problem's order.
    #[serde(deserialize_with = "nullable::read")]
    pub std: Vec<f64>,
    /// Correlation matrix, in the problem's order.
    #[serde(deserialize_with = "nullable::read")]
    pub correlation: Vec<Vec<f64>>,
    /// The factor (1 + ρ)/(1 − ρ) by which the residuals' lag-1 autocorrelation ρ inflates the
    /// variances (frames at 30 fps are not independent samples).
    #[serde(deserialize_with = "nullable::read")]
    pub autocorrelation_inflation: f64,
    /// The residuals' lag-1 autocorrelation.
    #[serde(deserialize_with = "nullable::read")]
    pub residual_lag1_autocorrelation: f64,
    /// Per coefficient: `lower` or `upper` where the estimate sits on a physical bound.
    pub at_bound: Vec<Option<String>>,
}

/// The covariance of the output-error estimate `theta`: σ²·c·(JᵀJ + λ·S⁻²)⁻¹, with J the
/// residuals' Jacobian at `theta` (forward differences, one batch), σ² the residual variance
/// ‖r‖²/(N − p), c = (1 + ρ)/(1 − ρ) the variance inflation of residuals with lag-1
/// autocorrelation ρ (an AR(1) approximation of the correlation between neighbouring frames),
/// and λ·S⁻² the weak prior of [`output_error`](super::output_error::output_error), which keeps the combinations the data do not
/// determine from an infinite variance (their standard deviations are then the prior's, not a
/// measurement: [`sensitivity`] names them).
pub fn uncertainty(
    pb: &Problem,
    theta: &[f64],
    backend: &Backend,
) -> Result<Uncertainty, FitError> {
    Ok(uncertainty_of(
        pb,
        theta,
        jacobian(pb, theta, backend)?.as_ref(),
    ))
}

/// [`uncertainty`] from a Jacobian already at hand (`None`: the estimate does not replay).
pub fn uncertainty_of(pb: &Problem, theta: &[f64], jac: Option<&Jacobian>) -> Uncertainty {
    let p = pb.free.len();
    let at_bound: Vec<Option<String>> = pb
        .free
        .iter()
        .zip(theta)
        .map(|(c, v)| c.bound_side(*v).map(str::to_string))
        .collect();
    let Some(Jacobian {
        residuals: r,
        matrix: jac,
        scale,
    }) = jac.filter(|j| j.residuals.len() > p)
    else {
        return Uncertainty {
            std: vec![f64::NAN; p],
            correlation: vec![vec![f64::NAN; p]; p],
            autocorrelation_inflation: f64::NAN,
            residual_lag1_autocorrelation: f64::NAN,
            at_bound,
        };
    };
    let n = r.len();
    let rr: f64 = r.iter().map(|x| x * x).sum();
    let rho = (r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / rr.max(1e-300)).clamp(0.0, 0.99);
    let inflation = (1.0 + rho) / (1.0 - rho);
    let sigma2 = rr / (n - p) as f64;
    let smax = nalgebra::DMatrix::from_fn(n, p, |i, j| jac[(i, j)] * scale[j])
        .singular_values()
        .max();
    let lambda = 1e-4 * smax * smax;
    let mut h = jac.transpose() * jac;
    for j in 0..p {
        h[(j, j)] += lambda / (scale[j] * scale[j]);
    }
    let cov = h
        .try_inverse()
        .map(|m| m * (sigma2 * inflation))
        .unwrap_or_else(|| nalgebra::DMatrix::from_element(p, p, f64::NAN));
    let std: Vec<f64> = (0..p).map(|j| cov[(j, j)].max(0.0).sqrt()).collect();
    let correlation = (0..p)
        .map(|i| {
            (0..p)
                .map(|j| cov[(i, j)] / (std[i] * std[j]).max(1e-300))
                .collect()
        })
        .collect();
    Uncertainty {
        std,
        correlation,
        autocorrelation_inflation: inflation,
        residual_lag1_autocorrelation: rho,
        at_bound,
    }
}
