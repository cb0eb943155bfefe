//! Profile-likelihood intervals: for a coefficient the data determine poorly, the linearised
//! interval θ ± 1.96σ can be far off (the output error is not quadratic that far out, and a
//! bound may cut it). The profile fixes the coefficient at trial values, refits all the others
//! at each, and reads the interval off where the cost has risen by what a 95 % χ²(1) allows:
//!
//! ```text
//! D(v) = (S(v) − S(θ̂)) / (σ²·c) ≤ 3.84,   σ² = S(θ̂)/(N − p),   c = (1 + ρ)/(1 − ρ)
//! ```
//!
//! with S the output-error cost (a sum of squared residuals), N the residuals, and c the
//! autocorrelation inflation of [`super::Uncertainty`] (Venzon & Moolgavkar 1988; Bates & Watts
//! 1988, *Nonlinear Regression Analysis*, §6.1; Raue et al. 2009, Bioinformatics 25(15), for
//! profiles in dynamic-model identification). Every trial value of every profiled coefficient
//! is one start of one Levenberg-Marquardt run, so all the refits ride in the same batches.

use super::output_error::levenberg_marquardt;
use super::{FitError, Jacobian, Problem, Uncertainty};
use crate::engine::Backend;
use crate::io::nullable;
use serde::Serialize;

/// χ²(1) at 95 %.
pub const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// The profile of one coefficient.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Profile {
    /// The coefficient's design key.
    pub coefficient: String,
    /// Its estimate.
    #[serde(deserialize_with = "nullable::read")]
    pub estimate: f64,
    /// The linearised 95 % interval, θ̂ ± 1.96σ.
    #[serde(deserialize_with = "nullable::read")]
    pub linearised: [f64; 2],
    /// The profile's 95 % interval; a side is `None` where the deviance stays under 3.84 as far
    /// as the profile went (see `beyond`).
    pub interval: [Option<f64>; 2],
    /// Per side: `bound` where the interval runs into the physical bound, `open` where it runs
    /// past the last trial value (the interval is at least that wide), `null` otherwise.
    pub beyond: [Option<String>; 2],
    /// The trial values and their deviances D, in increasing order of value.
    #[serde(deserialize_with = "nullable::read")]
    pub points: Vec<[f64; 2]>,
}

impl Profile {
    /// "[1.21, 1.68] (linearised [1.25, 1.61])", with "≤" or "≥" for open sides.
    pub fn describe(&self) -> String {
        let side = |i: usize| -> String {
            match (self.interval[i], self.beyond[i].as_deref()) {
                (Some(v), Some("bound")) => format!("{v:.4} (its bound)"),
                (Some(v), _) => format!("{v:.4}"),
                (None, _) => {
                    let last = if i == 0 {
                        self.points.first()
                    } else {
                        self.points.last()
                    };
                    let v = last.map_or(f64::NAN, |p| p[0]);
                    format!("{}{v:.4}", if i == 0 { "< " } else { "> " })
                }
            }
        };
        format!(
            "[{}, {}] (linearised [{:.4}, {:.4}])",
            side(0),
            side(1),
            self.linearised[0],
            self.linearised[1]
        )
    }
}

/// The indices of the `count` least certain coefficients: largest standard deviation relative
/// to the coefficient's scale (a tenth of its physical range), those at a bound included.
pub fn least_certain(pb: &Problem, unc: &Uncertainty, count: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..pb.free.len())
        .filter(|&j| unc.std[j].is_finite())
        .collect();
    let rel = |j: usize| unc.std[j] / (0.1 * (pb.free[j].upper - pb.free[j].lower)).max(1e-12);
    order.sort_by(|&a, &b| rel(b).total_cmp(&rel(a)));
    order.truncate(count);
    order
}

/// Profiles of coefficients `which` at the estimate `theta` (with its Jacobian and
/// uncertainty): trial values at 1.96σ and 3.92σ either side (clamped to the bounds), the
/// others refitted from their conditional means by at most `max_iter` Levenberg-Marquardt
/// iterations, all in the same batches.
pub fn profiles(
    pb: &Problem,
    theta: &[f64],
    jac: &Jacobian,
    unc: &Uncertainty,
    which: &[usize],
    max_iter: usize,
    backend: &Backend,
) -> Result<Vec<Profile>, FitError> {
    let p = pb.free.len();
    let n = jac.residuals.len();
    if n <= p {
        return Ok(Vec::new());
    }
    let s_min: f64 = jac.residuals.iter().map(|r| r * r).sum();
    let sigma2c = s_min / (n - p) as f64 * unc.autocorrelation_inflation;
    // (coefficient, value, side: −1 or +1, reached its bound)
    let mut trials: Vec<(usize, f64, i32, bool)> = Vec::new();
    let mut starts = Vec::new();
    for &j in which {
        let c = pb.free[j];
        for side in [-1i32, 1] {
            let mut last = f64::NAN;
            for t in [1.0, 2.0] {
                let raw = theta[j] + f64::from(side) * t * 1.96 * unc.std[j];
                let v = raw.clamp(c.lower, c.upper);
                if v == last || v == theta[j] {
                    break;
                }
                last = v;
                let mut start = theta.to_vec();
                for k in (0..p).filter(|&k| k != j) {
                    let slope = unc.correlation[k][j] * unc.std[k] / unc.std[j].max(1e-300);
                    start[k] = (theta[k] + slope * (v - theta[j]))
                        .clamp(pb.free[k].lower, pb.free[k].upper);
                }
                start[j] = v;
                let mask: Vec<bool> = (0..p).map(|k| k != j).collect();
                starts.push((start, mask));
                trials.push((j, v, side, v != raw));
            }
        }
    }
    let (ends, _) = levenberg_marquardt(pb, starts, max_iter, backend)?;
    let mut out = Vec::new();
    for &j in which {
        let half = 1.96 * unc.std[j];
        let mut points = vec![[theta[j], 0.0]];
        let mut interval = [None, None];
        let mut beyond = [None, None];
        let c = pb.free[j];
        let tol = 1e-9 * (c.upper - c.lower);
        for (si, side) in [(0usize, -1i32), (1, 1)] {
            let bound = if side < 0 { c.lower } else { c.upper };
            if (theta[j] - bound).abs() <= tol {
                interval[si] = Some(bound);
                beyond[si] = Some("bound".to_string());
                continue;
            }
            // This side's trial points, nearest first, from the estimate.
            let mut prev = (theta[j], 0.0);
            for ((_, v, _, clamped), e) in trials
                .iter()
                .zip(&ends)
                .filter(|(t, _)| t.0 == j && t.2 == side)
            {
                let d = ((e.cost - s_min) / sigma2c).max(0.0);
                points.push([*v, d]);
                if interval[si].is_none() && d >= CHI2_1_95 {
                    let f = (CHI2_1_95 - prev.1) / (d - prev.1).max(1e-300);
                    interval[si] = Some(prev.0 + f * (v - prev.0));
                } else if interval[si].is_none() && *clamped {
                    interval[si] = Some(*v);
                    beyond[si] = Some("bound".to_string());
                }
                prev = (*v, d);
            }
            if interval[si].is_none() {
                beyond[si] = Some("open".to_string());
            }
        }
        points.sort_by(|a, b| a[0].total_cmp(&b[0]));
        out.push(Profile {
            coefficient: pb.free[j].name.to_string(),
            estimate: theta[j],
            linearised: [theta[j] - half, theta[j] + half],
            interval,
            beyond,
            points,
        });
    }
    Ok(out)
}
