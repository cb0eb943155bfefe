//! Finite Volterra series from a tail plate variable to a caudal fin variable (thesis section
//! 5.3), fitted by ridge-regularised least squares.
//!
//! With input u sampled at period T and memory L (lags 0..L−1), the degree-D series is
//!
//! ```text
//! ŷ(k) = h0 + Σ_i h1(i)·u(k−i) + Σ_{i≤j} h2(i,j)·u(k−i)·u(k−j) + … (up to degree D)
//! ```
//!
//! linear in the kernels, so they are the least-squares solution over the training samples
//! (every sample whose lags and output are measured). The regularisation λ·‖h‖² (the constant
//! h0 unpenalised, columns scaled to unit RMS first) is chosen by generalised cross-validation,
//! GCV(λ) = n·RSS(λ)/(n − df(λ))² over a logarithmic grid, computed from one SVD (Golub, Heath
//! & Wahba 1979). NRMSE is the RMS error over the measured output's standard deviation (1 is no
//! better than its mean).

use crate::io::volterra::row;
pub use crate::io::volterra::{Symmetry, Volterra, terms, terms_with};
use nalgebra::{DMatrix, DVector};

/// What went wrong fitting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VolterraError {
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// Too little data.
    #[error("{0}")]
    Data(String),
}

/// How a series is fitted beyond its memory and degree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FitOptions {
    /// Every term, or odd-degree terms only (an antisymmetric series).
    pub symmetry: Symmetry,
    /// Complete the training data with their mirror images (−u, −y): the swimmer is mirror
    /// symmetric, so a run turning one way is also a record of the mirrored run turning the
    /// other way.
    pub mirror: bool,
}

impl Volterra {
    /// Fits a full series on (input, output) sample pairs of one or more runs sampled at
    /// `sample_period_s`; NaN samples (missing, or flagged by the caller) are left out.
    pub fn fit(
        input: &str,
        output: &str,
        runs: &[(Vec<f64>, Vec<f64>)],
        lags: usize,
        degree: usize,
        sample_period_s: f64,
    ) -> Result<Self, VolterraError> {
        Self::fit_with(
            input,
            output,
            runs,
            lags,
            degree,
            sample_period_s,
            FitOptions::default(),
        )
    }

    /// As [`Volterra::fit`], with the symmetry and mirrored data of `options`.
    pub fn fit_with(
        input: &str,
        output: &str,
        runs: &[(Vec<f64>, Vec<f64>)],
        lags: usize,
        degree: usize,
        sample_period_s: f64,
        options: FitOptions,
    ) -> Result<Self, VolterraError> {
        if lags == 0 || lags > 64 {
            return Err(VolterraError::Settings(format!(
                "--lags {lags}: expected 1 to 64"
            )));
        }
        if !(1..=3).contains(&degree) {
            return Err(VolterraError::Settings(format!(
                "--degree {degree}: expected 1, 2 or 3"
            )));
        }
        let terms = terms_with(lags, degree, options.symmetry);
        let has_const = terms.first().is_some_and(|t| t.is_empty());
        let p = terms.len();
        let mut rows = Vec::new();
        let mut ys = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mirrored: Vec<(Vec<f64>, Vec<f64>)> = if options.mirror {
            runs.iter()
                .map(|(u, y)| {
                    (
                        u.iter().map(|v| -v).collect(),
                        y.iter().map(|v| -v).collect(),
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        for (u, y) in runs.iter().chain(&mirrored) {
            for k in 0..u.len().min(y.len()) {
                if !y[k].is_finite() {
                    continue;
                }
                if let Some(r) = row(u, k, &terms) {
                    lo = lo.min(u[k]);
                    hi = hi.max(u[k]);
                    rows.push(r);
                    ys.push(y[k]);
                }
            }
        }
        let n = rows.len();
        if n < 3 * p {
            return Err(VolterraError::Data(format!(
                "{n} usable training samples for {p} kernel values: need at least {}",
                3 * p
            )));
        }
        let phi = DMatrix::from_fn(n, p, |i, j| rows[i][j]);
        let yv = DVector::from_vec(ys);
        // Scale columns to unit RMS; the constant column is left unpenalised by centring. An odd
        // series has no constant, and is fitted through the origin.
        let scale: Vec<f64> = (0..p)
            .map(|j| (phi.column(j).norm_squared() / n as f64).sqrt().max(1e-300))
            .collect();
        let ymean = if has_const { yv.mean() } else { 0.0 };
        let cols: Vec<usize> = (usize::from(has_const)..p).collect();
        let means: Vec<f64> = cols
            .iter()
            .map(|&j| if has_const { phi.column(j).mean() } else { 0.0 })
            .collect();
        let x = DMatrix::from_fn(n, cols.len(), |i, c| {
            (phi[(i, cols[c])] - means[c]) / scale[cols[c]]
        });
        let yc = yv.add_scalar(-ymean);
        let svd = x.clone().svd(true, true);
        let (uu, s, vt) = (svd.u.unwrap(), svd.singular_values, svd.v_t.unwrap());
        let uty = uu.transpose() * &yc;
        let ynorm2 = yc.norm_squared();
        let mut best = (f64::INFINITY, 0.0);
        for e in -12..=4 {
            for m in [1.0, 3.0] {
                let lam = m * 10f64.powi(e) * n as f64;
                let mut df = 0.0;
                let mut fit2 = 0.0;
                for k in 0..s.len() {
                    let f = s[k] * s[k] / (s[k] * s[k] + lam);
                    df += f;
                    fit2 += (f * uty[k]) * (f * uty[k]) - 2.0 * f * uty[k] * uty[k];
                }
                let rss = (ynorm2 + fit2).max(0.0);
                let gcv = n as f64 * rss / (n as f64 - df).powi(2);
                if gcv < best.0 {
                    best = (gcv, lam);
                }
            }
        }
        let lam = best.1;
        let z = DVector::from_fn(s.len(), |k, _| s[k] / (s[k] * s[k] + lam) * uty[k]);
        let beta = vt.transpose() * z;
        let mut coefficients = vec![0.0; p];
        let mut c0 = ymean;
        for (c, &j) in cols.iter().enumerate() {
            coefficients[j] = beta[c] / scale[j];
            c0 -= coefficients[j] * means[c];
        }
        if has_const {
            coefficients[0] = c0;
        }
        Ok(Self {
            input: input.to_string(),
            output: output.to_string(),
            lags,
            degree,
            sample_period_s,
            terms,
            coefficients,
            lambda: lam / n as f64,
            samples: n,
            input_range: [lo, hi],
            symmetry: options.symmetry,
            mirrored: options.mirror,
        })
    }
}

/// RMS error over the measured output's standard deviation, over samples where both are
/// finite.
pub fn nrmse(measured: &[f64], estimated: &[f64]) -> f64 {
    let pairs: Vec<(f64, f64)> = measured
        .iter()
        .zip(estimated)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    if pairs.len() < 2 {
        return f64::NAN;
    }
    let n = pairs.len() as f64;
    let mean = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let var = pairs.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / n;
    let mse = pairs.iter().map(|p| (p.0 - p.1).powi(2)).sum::<f64>() / n;
    (mse / var).sqrt()
}

/// What `caudal identify volterra` produces.
pub struct Identified {
    /// The fitted series.
    pub model: Volterra,
    /// NRMSE per training run.
    pub nrmse_train: std::collections::BTreeMap<String, f64>,
    /// NRMSE per test run.
    pub nrmse_test: std::collections::BTreeMap<String, f64>,
    /// `volterra.json`.
    pub json: serde_json::Value,
    /// The run shown in the figure (the first test run, else the first training run): its
    /// name, input, measured output and the series' estimate.
    pub shown: (String, Vec<f64>, Vec<f64>, Vec<f64>),
    /// The frame rate (Hz).
    pub rate_hz: f64,
    /// Test runs that leave the training runs' envelope (amplitude, bias, frequency of the
    /// input), in words: their NRMSE is an extrapolation.
    pub warnings: Vec<String>,
}

/// The series to fit: memory, degree and options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeriesSpec {
    /// Memory in samples.
    pub lags: usize,
    /// Polynomial degree.
    pub degree: usize,
    /// Symmetry and mirrored data.
    pub options: FitOptions,
}

/// An input record's amplitude (half its 2-98 % range), bias (mean) and frequency (upward
/// crossings of the mean per second).
fn envelope_of(u: &[f64], rate_hz: f64) -> Option<[f64; 3]> {
    let mut v: Vec<f64> = u.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 10 {
        return None;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let crossings = v.windows(2).filter(|w| w[0] < mean && w[1] >= mean).count();
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    Some([
        0.5 * (q(0.98) - q(0.02)),
        mean,
        crossings as f64 * rate_hz / u.len() as f64,
    ])
}

/// Fits a series from column `input` to column `output` of a collection's runs: trained on
/// `train` (default: all but the test runs), tested on `test` (default: the last run, or with a
/// single run its last 30 %).
pub fn identify_collection(
    collection: &std::path::Path,
    input: &str,
    output: &str,
    spec: SeriesSpec,
    train: &[String],
    test: &[String],
) -> Result<Identified, VolterraError> {
    let SeriesSpec {
        lags,
        degree,
        options,
    } = spec;
    let data = |m: String| VolterraError::Data(m);
    let mut runs = Vec::new();
    for dir in crate::io::run::collection(collection).map_err(|e| data(e.to_string()))? {
        let run = crate::io::run::Run::load(&dir).map_err(|e| data(e.to_string()))?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or(run.meta.name.clone());
        runs.push((name, run));
    }
    let rate = runs[0].1.meta.frame_rate_hz;
    if let Some((n, _)) = runs.iter().find(|(_, r)| r.meta.frame_rate_hz != rate) {
        return Err(data(format!(
            "run {n}: frame rate differs from {rate} Hz; a Volterra series has one sample period"
        )));
    }
    for n in train.iter().chain(test) {
        if !runs.iter().any(|(m, _)| m == n) {
            let names: Vec<&str> = runs.iter().map(|r| r.0.as_str()).collect();
            return Err(data(format!(
                "run `{n}` is not in {} (runs: {})",
                collection.display(),
                names.join(", ")
            )));
        }
    }
    let col = |r: &crate::io::run::Run, c: &str| {
        r.kinematics
            .column(c)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| data(format!("run {}: no column {c}", r.meta.name)))
    };
    let mut fit_set = Vec::new();
    let mut test_set = Vec::new();
    let test_names: Vec<String> = if test.is_empty() && train.is_empty() && runs.len() > 1 {
        vec![runs[runs.len() - 1].0.clone()]
    } else {
        test.to_vec()
    };
    for (name, run) in &runs {
        let (u, y) = (col(run, input)?, col(run, output)?);
        if runs.len() == 1 && train.is_empty() && test.is_empty() {
            let cut = u.len() * 7 / 10;
            fit_set.push((name.clone(), u[..cut].to_vec(), y[..cut].to_vec()));
            test_set.push((
                format!("{name} (last 30 %)"),
                u[cut..].to_vec(),
                y[cut..].to_vec(),
            ));
        } else if test_names.contains(name) {
            test_set.push((name.clone(), u, y));
        } else if train.is_empty() || train.contains(name) {
            fit_set.push((name.clone(), u, y));
        }
    }
    if fit_set.is_empty() {
        return Err(data(
            "no training runs left (give --train, or fewer --test runs)".into(),
        ));
    }
    let pairs: Vec<(Vec<f64>, Vec<f64>)> = fit_set
        .iter()
        .map(|(_, u, y)| (u.clone(), y.clone()))
        .collect();
    let model = Volterra::fit_with(input, output, &pairs, lags, degree, 1.0 / rate, options)?;
    // The training envelope (with mirrored data, the mirror images' too) and the test runs
    // that leave it.
    let train_env: Vec<[f64; 3]> = fit_set
        .iter()
        .filter_map(|(_, u, _)| envelope_of(u, rate))
        .flat_map(|e| {
            let m = [e[0], -e[1], e[2]];
            if options.mirror { vec![e, m] } else { vec![e] }
        })
        .collect();
    let mut warnings = Vec::new();
    if !train_env.is_empty() {
        let lo = |k: usize| train_env.iter().map(|e| e[k]).fold(f64::INFINITY, f64::min);
        let hi = |k: usize| {
            train_env
                .iter()
                .map(|e| e[k])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let amp_max = hi(0);
        for (name, u, _) in &test_set {
            let Some(e) = envelope_of(u, rate) else {
                continue;
            };
            let mut out = Vec::new();
            for (k, what, tol) in [
                (0, "amplitude", 0.1 * amp_max),
                (1, "bias", 0.1 * amp_max),
                (2, "frequency", 0.1 * hi(2)),
            ] {
                if e[k] < lo(k) - tol || e[k] > hi(k) + tol {
                    out.push(format!(
                        "{what} {:.4} (training {:.4} to {:.4})",
                        e[k],
                        lo(k),
                        hi(k)
                    ));
                }
            }
            if !out.is_empty() {
                warnings.push(format!(
                    "test run {name} leaves the training envelope of {input}: {}; its NRMSE is an extrapolation{}",
                    out.join(", "),
                    if options.mirror || options.symmetry == Symmetry::Odd {
                        ""
                    } else {
                        " (a turn the other way than the training runs' is predicted by the mirror symmetry: --odd or --mirror)"
                    }
                ));
            }
        }
    }
    let score = |set: &[(String, Vec<f64>, Vec<f64>)]| -> std::collections::BTreeMap<String, f64> {
        set.iter()
            .map(|(n, u, y)| (n.clone(), nrmse(y, &model.predict(u))))
            .collect()
    };
    let (nrmse_train, nrmse_test) = (score(&fit_set), score(&test_set));
    let shown = test_set
        .first()
        .or(fit_set.first())
        .expect("a training run");
    let estimate = model.predict(&shown.1);
    let json = serde_json::json!({ "model": model, "nrmse_train": nrmse_train, "nrmse_test": nrmse_test, "warnings": warnings,
        "train": fit_set.iter().map(|s| s.0.clone()).collect::<Vec<_>>(), "test": test_set.iter().map(|s| s.0.clone()).collect::<Vec<_>>() });
    Ok(Identified {
        model,
        nrmse_train,
        nrmse_test,
        json,
        shown: (shown.0.clone(), shown.1.clone(), shown.2.clone(), estimate),
        rate_hz: rate,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system(u: &[f64]) -> Vec<f64> {
        (0..u.len())
            .map(|k| {
                if k < 2 {
                    return f64::NAN;
                }
                0.1 + 1.5 * u[k] - 0.7 * u[k - 1] + 0.2 * u[k - 2] + 0.8 * u[k] * u[k - 1]
                    - 0.3 * u[k - 2] * u[k - 2]
            })
            .collect()
    }

    fn input(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|k| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                0.3 * (0.21 * k as f64).sin() + 0.1 * ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            })
            .collect()
    }

    /// A degree-2, 3-lag system is recovered exactly without noise.
    #[test]
    fn recovers_a_volterra_system_exactly() {
        let u = input(600, 3);
        let y = system(&u);
        let m = Volterra::fit("u", "y", &[(u.clone(), y.clone())], 3, 2, 1.0 / 30.0).unwrap();
        assert_eq!(m.terms.len(), 10);
        let want = [
            (vec![], 0.1),
            (vec![0], 1.5),
            (vec![1], -0.7),
            (vec![2], 0.2),
            (vec![0, 1], 0.8),
            (vec![2, 2], -0.3),
        ];
        for (t, c) in m.terms.iter().zip(&m.coefficients) {
            let w = want.iter().find(|(wt, _)| wt == t).map_or(0.0, |w| w.1);
            assert!((c - w).abs() < 1e-6, "term {t:?}: {c} vs {w}");
        }
        let u2 = input(300, 11);
        assert!(nrmse(&system(&u2), &m.predict(&u2)) < 1e-6);
    }

    /// With output noise of 2 % of the output's spread, the kernels are within a few per cent
    /// and the held-out NRMSE is near the noise floor.
    #[test]
    fn recovers_with_noise_within_tolerance() {
        let u = input(3000, 5);
        let clean = system(&u);
        let sd = {
            let v: Vec<f64> = clean.iter().copied().filter(|x| x.is_finite()).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        // Uniform noise of RMS 2 % of the output's standard deviation.
        let mut s = 99u64;
        let y: Vec<f64> = clean
            .iter()
            .map(|c| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let r = (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                c + 0.02 * sd * 3f64.sqrt() * r
            })
            .collect();
        let m = Volterra::fit("u", "y", &[(u, y)], 3, 2, 1.0).unwrap();
        let lin = m.terms.iter().position(|t| t == &vec![0]).unwrap();
        assert!(
            (m.coefficients[lin] - 1.5).abs() < 0.05,
            "{}",
            m.coefficients[lin]
        );
        let u2 = input(500, 17);
        assert!(nrmse(&system(&u2), &m.predict(&u2)) < 0.05);
    }

    #[test]
    fn rate_is_the_derivative() {
        let m = Volterra {
            input: "u".into(),
            output: "y".into(),
            lags: 2,
            degree: 2,
            sample_period_s: 0.1,
            terms: terms(2, 2),
            coefficients: vec![0.1, 1.0, -0.5, 0.3, 0.2, -0.4],
            lambda: 0.0,
            samples: 0,
            input_range: [0.0, 0.0],
            symmetry: Symmetry::Full,
            mirrored: false,
        };
        let f = |t: f64| [t.sin(), (t - 0.1).sin()];
        let fd = |t: f64| [t.cos(), (t - 0.1).cos()];
        let (t, h) = (0.7, 1e-6);
        let k = m.kernel();
        let (_, rate) = k.eval_with_rate(&f(t), &fd(t));
        let num = (k.eval_with_rate(&f(t + h), &fd(t)).0 - k.eval_with_rate(&f(t - h), &fd(t)).0)
            / (2.0 * h);
        assert!((rate - num).abs() < 1e-8);
    }

    #[test]
    fn settings_and_data_errors() {
        assert!(Volterra::fit("u", "y", &[(vec![0.0; 10], vec![0.0; 10])], 0, 2, 1.0).is_err());
        assert!(Volterra::fit("u", "y", &[(vec![0.0; 10], vec![0.0; 10])], 3, 5, 1.0).is_err());
        let e = Volterra::fit("u", "y", &[(vec![0.1; 10], vec![0.0; 10])], 3, 2, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("usable training samples"), "{e}");
    }
}
