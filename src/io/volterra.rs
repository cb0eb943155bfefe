//! The Volterra series file (`volterra.json`, written by `caudal identify volterra`): a finite
//! series from a tail plate variable to a caudal fin variable (thesis section 5.3) and its
//! evaluation. The fit is in `ident::volterra`.

use serde::{Deserialize, Serialize};

/// A fitted series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Volterra {
    /// Input column (e.g. `theta_tp_rad`).
    pub input: String,
    /// Output column (e.g. `theta_cf_rad`).
    pub output: String,
    /// Memory: lags 0..lags−1.
    pub lags: usize,
    /// Polynomial degree (1-3).
    pub degree: usize,
    /// Sample period T (s).
    pub sample_period_s: f64,
    /// Each term's lag indices (empty: the constant), in the order of `coefficients`.
    pub terms: Vec<Vec<usize>>,
    /// The kernel values per term (output units per input unit to the term's degree).
    pub coefficients: Vec<f64>,
    /// The regularisation chosen by GCV (on unit-RMS columns).
    pub lambda: f64,
    /// Training samples used.
    pub samples: usize,
    /// Input range seen in training [min, max].
    pub input_range: [f64; 2],
    /// `full` (every term up to the degree) or `odd` (odd-degree terms only, no constant: the
    /// series is then antisymmetric, ŷ(−u) = −ŷ(u), as the mirror-symmetric swimmer is).
    #[serde(default)]
    pub symmetry: Symmetry,
    /// Whether the training data were completed with their mirror images (−u, −y).
    #[serde(default)]
    pub mirrored: bool,
}

/// Which terms a series has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Symmetry {
    /// Every monomial up to the degree, the constant included.
    #[default]
    Full,
    /// Odd-degree monomials only: ŷ(−u) = −ŷ(u) exactly.
    Odd,
}

/// The terms of a series with `symmetry`.
pub fn terms_with(lags: usize, degree: usize, symmetry: Symmetry) -> Vec<Vec<usize>> {
    let all = terms(lags, degree);
    match symmetry {
        Symmetry::Full => all,
        Symmetry::Odd => all.into_iter().filter(|t| t.len() % 2 == 1).collect(),
    }
}

/// The monomials of lagged inputs up to `degree`: multisets of lag indices.
pub fn terms(lags: usize, degree: usize) -> Vec<Vec<usize>> {
    let mut out = vec![vec![]];
    let mut layer: Vec<Vec<usize>> = vec![vec![]];
    for _ in 0..degree {
        let mut next = Vec::new();
        for t in &layer {
            let start = t.last().copied().unwrap_or(0);
            for i in start..lags {
                let mut n = t.clone();
                n.push(i);
                next.push(n);
            }
        }
        out.extend(next.iter().cloned());
        layer = next;
    }
    out
}

pub(crate) fn row(u: &[f64], k: usize, terms: &[Vec<usize>]) -> Option<Vec<f64>> {
    let mut r = Vec::with_capacity(terms.len());
    for t in terms {
        let mut v = 1.0;
        for &i in t {
            let x = *u.get(k.checked_sub(i)?)?;
            if !x.is_finite() {
                return None;
            }
            v *= x;
        }
        r.push(v);
    }
    Some(r)
}

impl Volterra {
    /// The series' output for an input record (NaN where a lag is missing).
    pub fn predict(&self, u: &[f64]) -> Vec<f64> {
        (0..u.len())
            .map(|k| {
                row(u, k, &self.terms).map_or(f64::NAN, |r| {
                    r.iter().zip(&self.coefficients).map(|(a, b)| a * b).sum()
                })
            })
            .collect()
    }

    /// The kernel for the simulator's identified transmission.
    pub fn kernel(&self) -> crate::model::caudal_fin::VolterraKernel {
        crate::model::caudal_fin::VolterraKernel {
            lags: self.lags,
            sample_period_s: self.sample_period_s,
            terms: self.terms.clone(),
            coefficients: self.coefficients.clone(),
        }
    }
}
