//! The calibration of the force-domain diagnosis ([`super::force`]): the frozen discrepancy δ
//! fitted on an effect-free collection, and with it the envelope, the parametric prior and the
//! null distribution of every selection statistic from block cross-validation.

use super::settings::{NULL_QUANTILE, RIDGE_GRID};
use super::groups;
use super::library::{self, ENVELOPE, Kin};
use super::select::{Columns, NullFolds, Prepared, best_shape, penalties};
use super::stats::{self, Gram};
use crate::design::Design;
use crate::ident::replay::Recording;
use crate::ident::weak::{self, SUPPORTS_S};
use crate::io::rng::Rng;
use crate::io::run::Run;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The discrepancy file's format.
pub const FORMAT: &str = "caudal-discrepancy/1";
/// Resamples of each calibration fold for the null.
const NULL_RESAMPLES: usize = 30;

/// One statistic's null distribution.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Null {
    /// Its samples.
    pub samples: Vec<f64>,
    /// The 99th percentile.
    pub p99: f64,
}

impl Null {
    fn of(samples: Vec<f64>) -> Self {
        let p99 = stats::quantile(&samples, NULL_QUANTILE);
        Self { samples, p99 }
    }
}

/// The frozen discrepancy and what the calibration measured with it (`discrepancy.json`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Discrepancy {
    /// [`FORMAT`].
    pub format: String,
    /// The runs it was calibrated on.
    pub calibration_runs: Vec<String>,
    /// The test functions' supports (s).
    pub supports_s: Vec<f64>,
    /// Per force row (X, Y, N): term name and coefficient (the row's unit per the term's).
    pub terms: [Vec<(String, f64)>; 3],
    /// Each row's ridge factor, chosen by block cross-validation error.
    pub ridge: [f64; 3],
    /// The terms' quantities' range on the calibration runs: name, min, max.
    pub envelope: Vec<(String, f64, f64)>,
    /// The calibrated design's free coefficients and their values.
    pub parametric: Vec<(String, f64)>,
    /// The parametric prior: each coefficient's RMS shift between effect-free runs.
    pub prior_std: Vec<f64>,
    /// The residual energy per row (noise floors²) left on effect-free runs: the prior's
    /// weight.
    pub leftover_energy: f64,
    /// How many rows carry one row's evidence: (1 + ρ)/(1 − ρ), ρ the lag-one correlation of
    /// consecutive rows' residuals on the calibration's folds; the prior's weight is the
    /// leftover energy times this.
    pub row_inflation: f64,
    /// Null of the parametric group's statistic.
    pub null_parametric: Null,
    /// Null of the residual energy per row after the parametric group.
    pub null_energy: Null,
    /// Null of each effect group's statistic.
    pub null_groups: BTreeMap<String, Null>,
    /// The noise floor's reference: the starting design's free coefficients (key, value),
    /// which [`weak::floor_design`] sets on the calibrated design, its effects removed, so that
    /// every structure built on this calibration is measured on one floor. Empty in a file
    /// written before it: the floor is then the calibrated design's, effects removed.
    #[serde(default)]
    pub floor: Vec<(String, f64)>,
    /// What the nulls' cross-validation folds held out.
    #[serde(default)]
    pub null_folds: NullFolds,
}

impl Discrepancy {
    /// Reads a discrepancy file; errors name the file.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let d: Self = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a {FORMAT} file: {e}", path.display()))?;
        if d.format != FORMAT {
            return Err(format!(
                "{}: format `{}`, expected `{FORMAT}`",
                path.display(),
                d.format
            ));
        }
        for (c, t) in d.terms.iter().enumerate() {
            let known: Vec<&str> = library::terms(c).iter().map(|t| t.name).collect();
            if let Some((n, _)) = t.iter().find(|(n, _)| !known.contains(&n.as_str())) {
                return Err(format!(
                    "{}: terms[{c}]: unknown term `{n}`; expected some of {}",
                    path.display(),
                    known.join(", ")
                ));
            }
        }
        Ok(d)
    }

    /// δ's rows over prepared runs.
    /// δ's rows over prepared runs. Its terms are evaluated on the recorded quantities held to
    /// the calibration's envelope, so that δ does not extrapolate a polynomial beyond the
    /// states it was fitted on (those windows are counted as outside the envelope).
    pub(super) fn predict(&self, p: &Prepared) -> Vec<f64> {
        let held: Vec<Kin> = p.kin.iter().map(|k| self.held_to_envelope(k)).collect();
        let mut out = vec![0.0; p.layout.rows()];
        for (c, terms) in self.terms.iter().enumerate() {
            for (name, beta) in terms {
                let Some(t) = library::terms(c).iter().find(|t| t.name == name) else {
                    continue;
                };
                let series: Vec<Vec<f64>> = held
                    .iter()
                    .map(|k| (0..k.u.len()).map(|i| (t.f)(k, i)).collect())
                    .collect();
                let f = weak::weak_feature(&series, &p.recs, &p.layout, t.rate);
                for (w, v) in f.iter().enumerate() {
                    out[3 * w + c] += beta * v;
                }
            }
        }
        out
    }

    /// `k` with each quantity clamped to the envelope (unchanged where it has none).
    fn held_to_envelope(&self, k: &Kin) -> Kin {
        let range = |name: &str| {
            self.envelope
                .iter()
                .find(|e| e.0 == name)
                .filter(|e| e.1 <= e.2)
                .map_or((f64::NEG_INFINITY, f64::INFINITY), |e| (e.1, e.2))
        };
        let hold = |v: &[f64], name: &str| -> Vec<f64> {
            let (lo, hi) = range(name);
            v.iter().map(|x| x.clamp(lo, hi)).collect()
        };
        Kin {
            u: hold(&k.u, ENVELOPE[0]),
            v: hold(&k.v, ENVELOPE[1]),
            r: hold(&k.r, ENVELOPE[2]),
            th: hold(&k.th, ENVELOPE[3]),
            h: hold(&k.h, ENVELOPE[4]),
            thd: hold(&k.thd, ENVELOPE[5]),
            hd: hold(&k.hd, ENVELOPE[6]),
        }
    }
}

/// Ridge fit of δ on the rows `use_row`, per force row; the coefficients and the ridge
/// factors: the given ones, or each chosen by block cross-validation error.
pub(super) fn fit_delta(
    p: &Prepared,
    y: &[f64],
    use_row: &[bool],
    ridge: Option<[f64; 3]>,
) -> ([Vec<(String, f64)>; 3], [f64; 3]) {
    let mut terms: [Vec<(String, f64)>; 3] = Default::default();
    let mut chosen = [0.0; 3];
    for c in 0..3 {
        let lib = library::terms(c);
        let rows: Vec<usize> = (0..p.layout.windows.len())
            .filter(|&w| use_row[3 * w + c] && y[3 * w + c].is_finite())
            .collect();
        let z: Vec<f64> = rows
            .iter()
            .map(|&w| y[3 * w + c] / p.sigma[3 * w + c])
            .collect();
        let cols: Vec<Vec<f64>> = (0..lib.len())
            .map(|k| {
                rows.iter()
                    .map(|&w| p.feats[c][k][w] / p.sigma[3 * w + c])
                    .collect()
            })
            .collect();
        let scale: Vec<f64> = cols
            .iter()
            .map(|col| {
                (col.iter().map(|v| v * v).sum::<f64>() / col.len().max(1) as f64)
                    .sqrt()
                    .max(1e-300)
            })
            .collect();
        let cols: Vec<Vec<f64>> = cols
            .iter()
            .zip(&scale)
            .map(|(col, s)| col.iter().map(|v| v / s).collect())
            .collect();
        let solve = |w: &[f64], lam: f64| -> Vec<f64> {
            let g = Gram::new(&z, &cols, w);
            let pen = vec![lam * g.n; lib.len()];
            let inf = vec![f64::INFINITY; lib.len()];
            let ninf = vec![f64::NEG_INFINITY; lib.len()];
            let idx: Vec<usize> = (0..lib.len()).collect();
            g.fit(&idx, &pen, &ninf, &inf).0
        };
        let run_of: Vec<usize> = rows.iter().map(|&w| p.fold(w)).collect();
        let mut runs = run_of.clone();
        runs.sort_unstable();
        runs.dedup();
        let lam = match ridge {
            Some(r) => r[c],
            None if runs.len() >= 2 => {
                // Each fold's held-out error a row; the largest ridge whose mean is within one
                // standard error of the best (the one-standard-error rule), so that δ stays
                // small where the runs do not ask for it.
                let cv = |lam: f64| -> Vec<f64> {
                    runs.iter()
                        .map(|&out| {
                            let w: Vec<f64> = run_of
                                .iter()
                                .map(|&r| if r == out { 0.0 } else { 1.0 })
                                .collect();
                            let b = solve(&w, lam);
                            let held: Vec<f64> = (0..z.len())
                                .filter(|&i| run_of[i] == out)
                                .map(|i| {
                                    let pred: f64 = (0..b.len()).map(|k| b[k] * cols[k][i]).sum();
                                    (z[i] - pred).powi(2)
                                })
                                .collect();
                            held.iter().sum::<f64>() / held.len().max(1) as f64
                        })
                        .collect()
                };
                let scores: Vec<(f64, f64, f64)> = RIDGE_GRID
                    .iter()
                    .map(|&lam| {
                        let e = cv(lam);
                        let n = e.len() as f64;
                        let m = e.iter().sum::<f64>() / n;
                        let sd = (e.iter().map(|v| (v - m).powi(2)).sum::<f64>()
                            / (n - 1.0).max(1.0))
                        .sqrt();
                        (lam, m, sd / n.sqrt())
                    })
                    .collect();
                let best = scores
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .copied()
                    .unwrap_or((1e-2, 0.0, 0.0));
                scores
                    .iter()
                    .filter(|s| s.1 <= best.1 + best.2)
                    .map(|s| s.0)
                    .fold(best.0, f64::max)
            }
            None => 1e-2,
        };
        chosen[c] = lam;
        let b = solve(&vec![1.0; z.len()], lam);
        terms[c] = lib
            .iter()
            .zip(b.iter().zip(&scale))
            .map(|(t, (b, s))| (t.name.to_string(), b / s))
            .collect();
    }
    (terms, chosen)
}

/// What a calibration measured, beside the discrepancy.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationReport {
    /// Rows the calibration used.
    pub rows: usize,
    /// Residual energy per row (noise floors²) before δ and after it, on all calibration runs.
    pub energy_before_after: [f64; 2],
    /// The same on each cross-validation fold with δ fitted on the others (mean over folds).
    pub energy_heldout: [f64; 2],
}

/// Calibrates on effect-free runs: `design` is the parametric fit's, `free` its free
/// coefficients, `floor` the noise floor's reference coefficients (the starting design's), `collection` each run's collection (all 0 for one): with several, each is a
/// cross-validation fold, so the null is measured on runs of another draw than δ's.
pub fn calibrate(
    design: &Design,
    free: &[String],
    floor: &[(String, f64)],
    runs: &[(Recording, Run)],
    collection: &[usize],
    seed: u64,
) -> Result<(Discrepancy, CalibrationReport), String> {
    if runs.is_empty() || collection.len() != runs.len() {
        return Err("a calibration needs runs, each with its collection".into());
    }
    let mut p = Prepared::with_floor(&weak::floor_design(design, floor), runs, seed);
    p.collection = collection.to_vec();
    let y = weak::residual(design, &p.recs, &p.layout);
    let all = vec![true; y.len()];
    let (terms, ridge) = fit_delta(&p, &y, &all, None);
    let mut groups_v = vec![groups::parametric_group(
        design, free, &p.recs, &p.layout, &y,
    )];
    groups_v.extend(groups::effect_groups(
        design,
        &p.recs,
        &p.layout,
        &y,
        p.mean_x(),
    ));
    let cols = Columns::new(groups_v, &p, &y);
    let blocks = p.blocks();
    let energy = |r: &[f64], rows: &[bool]| -> f64 {
        let (mut s, mut n) = (0.0f64, 0.0f64);
        for i in 0..r.len() {
            if rows[i] && cols.ok[i] {
                s += (r[i] / p.sigma[i]).powi(2);
                n += 1.0;
            }
        }
        s / n.max(1.0)
    };
    let mut envelope: Vec<(String, f64, f64)> = ENVELOPE
        .iter()
        .map(|n| (n.to_string(), f64::INFINITY, f64::NEG_INFINITY))
        .collect();
    for k in &p.kin {
        for i in 0..k.u.len() {
            for (e, v) in envelope.iter_mut().zip(k.envelope_at(i)) {
                if v.is_finite() {
                    e.1 = e.1.min(v);
                    e.2 = e.2.max(v);
                }
            }
        }
    }
    let delta_all = Discrepancy {
        format: FORMAT.into(),
        calibration_runs: p.recs.iter().map(|r| r.name.clone()).collect(),
        supports_s: SUPPORTS_S.to_vec(),
        terms: terms.clone(),
        ridge,
        envelope: envelope.clone(),
        parametric: Vec::new(),
        prior_std: Vec::new(),
        leftover_energy: 0.0,
        row_inflation: 1.0,
        null_parametric: Null::of(Vec::new()),
        null_energy: Null::of(Vec::new()),
        null_groups: BTreeMap::new(),
        floor: floor.to_vec(),
        null_folds: p.null_folds(),
    };
    let fitted_rows = delta_all.predict(&p);
    let after: Vec<f64> = y.iter().zip(&fitted_rows).map(|(a, b)| a - b).collect();
    // Cross-validation: each fold (a collection, a run, or blocks of a single run) held out,
    // δ refitted on the others with the same ridge.
    let mut folds: Vec<(Vec<f64>, Vec<bool>)> = Vec::new();
    let mut held_before_after = [0.0, 0.0];
    let n_folds = p.folds();
    for fold in 0..n_folds {
        let held: Vec<bool> = (0..y.len()).map(|i| p.fold(i / 3) == fold).collect();
        let train: Vec<bool> = held.iter().map(|h| !h).collect();
        let (t, _) = fit_delta(&p, &y, &train, Some(ridge));
        let d = Discrepancy {
            terms: t,
            ..delta_all.clone()
        };
        let pred = d.predict(&p);
        let z: Vec<f64> = (0..y.len())
            .map(|i| (y[i] - pred[i]) / p.sigma[i])
            .collect();
        held_before_after[0] += energy(&y, &held) / n_folds as f64;
        let r: Vec<f64> = (0..y.len()).map(|i| y[i] - pred[i]).collect();
        held_before_after[1] += energy(&r, &held) / n_folds as f64;
        folds.push((z, held));
    }
    let mut rng = Rng::new(seed ^ 0x5eed);
    let resamples: Vec<Vec<Vec<f64>>> = folds
        .iter()
        .map(|(_, held)| {
            (0..NULL_RESAMPLES)
                .map(|b| {
                    let w = stats::block_weights(&blocks, &mut rng);
                    (0..held.len())
                        .map(|i| {
                            if !held[i] {
                                0.0
                            } else if b == 0 {
                                1.0
                            } else {
                                w[i]
                            }
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    // Pass 1: the parametric shifts each fold and resample would fit, unpenalised: the prior.
    let k = free.len();
    let none = vec![0.0; cols.cols.len()];
    let mut shifts: Vec<Vec<f64>> = Vec::new();
    let mut leftover = Vec::new();
    // The lag-one correlation of consecutive rows' residuals (same run, support and force
    // row) after the parametric group, over the folds: neighbouring windows overlap and the
    // discrepancy is smooth, so a row carries less than one row's evidence.
    let (mut c01, mut c00) = (0.0, 0.0);
    for ((z, held), ws) in folds.iter().zip(&resamples) {
        for (b, w) in ws.iter().enumerate() {
            let gm = cols.gram(z, w);
            let (beta, ss) = gm.fit(&cols.at[0][0], &none, &cols.lower, &cols.upper);
            if b == 0 {
                let e = |i: usize| -> f64 {
                    z[i] - cols.at[0][0]
                        .iter()
                        .zip(&beta)
                        .map(|(&j, bj)| bj * cols.cols[j][i])
                        .sum::<f64>()
                };
                for win in 0..p.layout.windows.len() - 1 {
                    let (a, nx) = (&p.layout.windows[win], &p.layout.windows[win + 1]);
                    if a.run != nx.run || a.support != nx.support {
                        continue;
                    }
                    for ch in 0..3 {
                        let (i, j) = (3 * win + ch, 3 * (win + 1) + ch);
                        if held[i] && held[j] && cols.ok[i] && cols.ok[j] {
                            let (ei, ej) = (e(i), e(j));
                            c01 += ei * ej;
                            c00 += 0.5 * (ei * ei + ej * ej);
                        }
                    }
                }
            }
            shifts.push(beta);
            leftover.push(ss / gm.n.max(1.0));
        }
    }
    let rho = if c00 > 0.0 {
        (c01 / c00).clamp(0.0, 0.98)
    } else {
        0.0
    };
    let row_inflation = (1.0 + rho) / (1.0 - rho);
    let prior_std: Vec<f64> = (0..k)
        .map(|j| {
            (shifts.iter().map(|b| b[j] * b[j]).sum::<f64>() / shifts.len().max(1) as f64)
                .sqrt()
                .max(0.01)
        })
        .collect();
    let leftover_energy = stats::quantile(&leftover, 0.5);
    // Pass 2: the statistics' null with the prior.
    let pen = penalties(&cols, &prior_std, leftover_energy * row_inflation);
    let mut null_p = Vec::new();
    let mut null_e = Vec::new();
    let mut null_g: Vec<Vec<f64>> = vec![Vec::new(); cols.groups.len()];
    for ((z, _), ws) in folds.iter().zip(&resamples) {
        for w in ws {
            let gm = cols.gram(z, w);
            let base = &cols.at[0][0];
            let (_, ss) = gm.fit(base, &pen, &cols.lower, &cols.upper);
            let n = gm.n.max(1.0);
            null_p.push((gm.zz - ss) / n);
            null_e.push(ss / n);
            for (g, samples) in null_g.iter_mut().enumerate().skip(1) {
                samples.push(best_shape(&gm, &cols, &pen, base, ss, g).1);
            }
        }
    }
    let d = Discrepancy {
        parametric: free
            .iter()
            .map(|n| {
                let v = crate::design::keys::key(n)
                    .ok()
                    .and_then(|k| k.get(design))
                    .unwrap_or(f64::NAN);
                (n.clone(), v)
            })
            .collect(),
        prior_std,
        leftover_energy,
        row_inflation,
        null_parametric: Null::of(null_p),
        null_energy: Null::of(null_e),
        null_groups: cols
            .groups
            .iter()
            .zip(null_g)
            .skip(1)
            .map(|(g, s)| (g.name.clone(), Null::of(s)))
            .collect(),
        ..delta_all
    };
    let report = CalibrationReport {
        rows: cols.ok.iter().filter(|&&o| o).count(),
        energy_before_after: [energy(&y, &all), energy(&after, &all)],
        energy_heldout: held_before_after,
    };
    Ok((d, report))
}
