//! The transfer check: how a calibration carries over to effect-free runs it was never fitted
//! on, cell by cell of the force gap map, against what a perfect model would leave there.
//!
//! - **Measured**: the calibrated design on a held-out collection, split into training and
//!   test runs; the parametric shift (under the calibration's prior) fitted on the training
//!   runs, as a diagnosis fits it; every test row's residual energy per force row × support ×
//!   phase, in noise floors² a row, in the row's units (N, N m, RMS) and as a share of the
//!   row's RMS inertial load (−∫φ̇·M·ν): what the physics carries over. Beside it the same less
//!   the frozen δ (δ's terms are functions of the recorded, noisy states, so on any run it
//!   also cancels part of the residual's noise: that column is not judged against the band).
//! - **Fixed floor**: every row's floor is evaluated on the calibration's reference design
//!   ([`crate::ident::weak::floor_design`]), not on the design checked, so that structures
//!   compare on one yardstick.
//! - **Reference** (what a perfect model would reach): the calibrated design's own runs of the
//!   same programme, driven by each check run's tracked fin from its recorded start, written
//!   as a camera would (pose and fin with white noise at each recorded column's own measured
//!   level, the run's dropped frames dropped) and analysed exactly as the check runs are (same
//!   filters, same split, same parametric fit, no δ). Over
//!   [`REPLICATES`] noise draws each cell's energy is matched to a scaled χ² (its mean and
//!   variance), and the band is that distribution's Bonferroni interval over the split's cells:
//!   a simultaneous 95 % band.

use super::attribution::{self, Attribution, Follow, WindowResidual};
use super::calibration::Discrepancy;
use super::groups;
use super::select::{Columns, Prepared, penalties};
use crate::design::Design;
use crate::ident::replay::{self, Drive, Recording};
use crate::ident::run_phases::{PHASES, raw_noise};
use crate::ident::weak::{self, FORCE_CHANNELS, SUPPORTS_S};
use crate::io::rng::Rng;
use crate::io::run::Run;
use crate::model::swimmer::Mode;
use serde::Serialize;

/// Noise draws of the model-made reference.
pub const REPLICATES: usize = 24;
/// The band's simultaneous coverage.
pub const COVERAGE: f64 = 0.95;
/// Cells of at least this many rows enter the absolute summary (worst, mean).
pub const MIN_ROWS: usize = 20;

/// One cell of a split's transfer table.
#[derive(Debug, Clone, Serialize)]
pub struct TransferCell {
    /// X, Y or N.
    pub channel: &'static str,
    /// Support (s).
    pub support_s: f64,
    /// The run's phase.
    pub phase: &'static str,
    /// Test rows in the cell.
    pub rows: usize,
    /// Residual energy a row (noise floors²) of the calibrated design's physics (no δ).
    pub measured: f64,
    /// The same less the frozen δ.
    pub with_delta: f64,
    /// RMS residual a row in the row's units (N or N m), no δ.
    pub rms: f64,
    /// That RMS as a share of the row's RMS inertial load.
    pub share_of_load: f64,
    /// The model-made reference: median, and the simultaneous band's lower and upper ends.
    pub reference: [f64; 3],
    /// Whether `measured` lies inside the band.
    pub inside: bool,
}

/// One split of the check collection.
#[derive(Debug, Clone, Serialize)]
pub struct TransferSplit {
    /// Runs the parametric shift was fitted on.
    pub train: Vec<String>,
    /// Runs scored.
    pub test: Vec<String>,
    /// Every cell with test rows.
    pub cells: Vec<TransferCell>,
    /// Row-weighted mean energy a row, measured (the base physics, no δ).
    pub mean: f64,
    /// The same with δ.
    pub mean_with_delta: f64,
    /// The reference's row-weighted mean (its replicates' median of it).
    pub reference_mean: f64,
    /// `mean / reference_mean`.
    pub mean_ratio: f64,
    /// Cells outside the band, of all.
    pub outside: [usize; 2],
    /// Over cells of at least [`MIN_ROWS`] rows: the worst and the row-weighted mean (NaN, null
    /// in JSON, where no cell has that many).
    pub absolute: [f64; 2],
}

/// A transfer check.
#[derive(Debug, Clone, Serialize)]
pub struct Transfer {
    /// Each split.
    pub splits: Vec<TransferSplit>,
    /// Noise draws of the reference.
    pub replicates: usize,
    /// Model-made runs that diverged (left out of their replicate), of all made.
    pub diverged: [usize; 2],
    /// The design checked.
    pub design: String,
    /// Where the test rows' residual lies in the swimmer's state ([`attribution`]).
    pub attribution: Vec<Attribution>,
    /// The test rows' signed residual against each row's rigid-body terms
    /// ([`attribution::follow`]).
    pub follows: Vec<Follow>,
    /// Every test row's residual and its window's state (`windows.csv`, not in the JSON).
    #[serde(skip)]
    pub windows: Vec<WindowResidual>,
}

/// Per cell, over the test rows: Σz², rows, Σ residual², Σ load².
type Sums = Vec<[f64; 4]>;

/// A test row's residual: split, window, force row, z, the row's noise floor.
type RowResidual = (usize, usize, usize, f64, f64);

fn cell_index(c: usize, s: usize, ph: usize) -> usize {
    (c * SUPPORTS_S.len() + s) * PHASES.len() + ph
}

const CELLS: usize = 3 * SUPPORTS_S.len() * PHASES.len();

/// The cell sums of every split on one collection: `design`'s residual (less δ when given)
/// with the parametric shift fitted on each split's training runs; with `rows`, each test
/// row's residual of the pass without δ, and the prepared collection.
fn split_sums(
    design: &Design,
    delta: &Discrepancy,
    use_delta: &[bool],
    runs: &[(Recording, Run)],
    tests: &[Vec<usize>],
    seed: u64,
    mut rows: Option<&mut (Vec<RowResidual>, Option<Prepared>)>,
) -> Vec<Vec<Sums>> {
    let floor = weak::floor_design(design, &delta.floor);
    let p = Prepared::with_floor(&floor, runs, seed);
    let free: Vec<String> = delta.parametric.iter().map(|(n, _)| n.clone()).collect();
    let (y, load) = weak::residual_and_load(design, &p.recs, &p.layout);
    let d_rows = delta.predict(&p);
    let g = groups::parametric_group(design, &free, &p.recs, &p.layout, &y);
    let out = use_delta
        .iter()
        .map(|&with| {
            let target: Vec<f64> = (0..y.len())
                .map(|i| if with { y[i] - d_rows[i] } else { y[i] })
                .collect();
            let z: Vec<f64> = (0..y.len()).map(|i| target[i] / p.sigma[i]).collect();
            let cols = Columns::new(vec![g.clone()], &p, &target);
            let pen = penalties(
                &cols,
                &delta.prior_std,
                delta.leftover_energy * delta.row_inflation,
            );
            let base = cols.at[0][0].clone();
            tests
                .iter()
                .enumerate()
                .map(|(s, test)| {
                    let train: Vec<usize> = (0..runs.len()).filter(|r| !test.contains(r)).collect();
                    let tr = p.rows_of_runs(&train);
                    let ho = p.rows_of_runs(test);
                    let w: Vec<f64> = tr.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
                    let gm = cols.gram(&z, &w);
                    let (beta, _) = gm.fit(&base, &pen, &cols.lower, &cols.upper);
                    let mut sums = vec![[0.0; 4]; CELLS];
                    for (wi, win) in p.layout.windows.iter().enumerate() {
                        for c in 0..3 {
                            let i = 3 * wi + c;
                            if !(ho[i] && cols.ok[i] && load[i].is_finite()) {
                                continue;
                            }
                            let r = z[i]
                                - base
                                    .iter()
                                    .zip(&beta)
                                    .map(|(&j, b)| b * cols.cols[j][i])
                                    .sum::<f64>();
                            if !with && let Some((r_out, _)) = rows.as_deref_mut() {
                                r_out.push((s, wi, c, r, p.sigma[i]));
                            }
                            let e = &mut sums[cell_index(c, win.support, win.phase)];
                            e[0] += r * r;
                            e[1] += 1.0;
                            e[2] += (r * p.sigma[i]).powi(2);
                            e[3] += load[i] * load[i];
                        }
                    }
                    sums
                })
                .collect()
        })
        .collect();
    if let Some((_, prep)) = rows {
        *prep = Some(p);
    }
    out
}

/// The calibrated design's own run of `rec`'s programme (`run` its file): from the recorded
/// start, driven by the recorded (smoothed) fin, its pose and that fin written as a camera
/// would, with white noise at the recorded columns' own levels and the recording's dropped
/// frames dropped: the analysis then meets the fin's tracking error as it does on the recorded
/// run. `None` if the replay diverged.
pub fn model_made(design: &Design, rec: &Recording, run: &Run, rng: &mut Rng) -> Option<Run> {
    let sw0 = design.swimmer();
    let (sw, inputs) =
        replay::prepare(&sw0, rec, Drive::Fin, replay::FinStations::of(design)).ok()?;
    let spf = replay::steps_per_frame(rec);
    let rep = replay::replay(&sw, &inputs, rec, Mode::Planar, spf);
    if rep.failure.is_some() {
        return None;
    }
    // Frames before the replay's start hold its first state.
    let k0 = rec.start.min(rec.len().saturating_sub(1));
    let states: Vec<_> = (0..rec.len()).map(|k| rep.states[k.max(k0)]).collect();
    use crate::model::swimmer::idx;
    let pose = |i: usize| states.iter().map(|s| s[i]).collect::<Vec<f64>>();
    let clean: [(&str, Vec<f64>); 7] = [
        ("x_m", pose(idx::X)),
        ("y_m", pose(idx::Y)),
        ("psi_rad", pose(idx::PSI)),
        ("theta_tp_rad", rec.tail[0].clone()),
        ("h_tp_m", rec.tail[1].clone()),
        ("theta_cf_rad", rec.tail[2].clone()),
        ("h_cf_m", rec.tail[3].clone()),
    ];
    let mut out = run.clone();
    for (name, value) in clean {
        let Some((_, col)) = out.kinematics.columns.iter_mut().find(|(n, _)| n == name) else {
            continue;
        };
        let s = raw_noise(col, rec.period_s);
        for (k, v) in col.iter_mut().enumerate() {
            if v.is_finite() {
                *v = value[k] + s * rng.normal();
            }
        }
    }
    Some(out)
}

/// The `(1 − a)` quantile of the standard normal (Acklam's rational approximation, relative
/// error below 1.2e-9).
fn normal_upper(a: f64) -> f64 {
    let p = 1.0 - a;
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        let q = (-2.0 * q.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The band of a cell of `rows` rows from its replicates' energies: a scaled χ² of their mean
/// and variance, its degrees of freedom at most the rows (overlapping windows carry less than
/// a row each, never more), its two-sided interval at `a` (Wilson-Hilferty).
fn band(v: &[f64], rows: usize, a: f64) -> [f64; 3] {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return [f64::NAN; 3];
    }
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let med = super::stats::quantile(&v, 0.5);
    if var <= 0.0 || m <= 0.0 {
        return [med, m, m];
    }
    let k = (2.0 * m * m / var).min(rows.max(1) as f64);
    let z = normal_upper(a / 2.0);
    let wh = |z: f64| m * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).max(0.0).powi(3);
    [med, wh(-z), wh(z)]
}

/// The transfer of `design` (calibrated, with its discrepancy `delta`) to `runs`, each split
/// of `tests` (indices of the test runs) scored as the module says.
pub fn transfer(
    design: &Design,
    delta: &Discrepancy,
    runs: &[(Recording, Run)],
    tests: &[Vec<usize>],
    seed: u64,
) -> Result<Transfer, String> {
    if tests.is_empty() || tests.iter().any(|t| t.is_empty() || t.len() >= runs.len()) {
        return Err("a transfer check needs splits, each with test runs and training runs".into());
    }
    let mut rows = (Vec::new(), None);
    let measured = split_sums(design, delta, &[true, false], runs, tests, seed, Some(&mut rows));
    let windows = window_residuals(design, &rows.0, rows.1.as_ref());
    let mut rng = Rng::new(seed ^ 0x7a5f);
    let mut diverged = [0usize, 0];
    let made: Vec<Vec<Option<(Recording, Run)>>> = (0..REPLICATES)
        .map(|_| {
            runs.iter()
                .map(|(rec, run)| {
                    diverged[1] += 1;
                    let out = model_made(design, rec, run, &mut rng)
                        .and_then(|r| Recording::standard(&r).ok().map(|rec| (rec, r)));
                    if out.is_none() {
                        diverged[0] += 1;
                    }
                    out
                })
                .collect()
        })
        .collect();
    let reference: Vec<Vec<Sums>> = made
        .iter()
        .enumerate()
        .filter_map(|(k, reps)| {
            // A replicate with a diverged run is left out whole: its splits would differ.
            let runs: Vec<(Recording, Run)> = reps.iter().cloned().collect::<Option<_>>()?;
            Some(split_sums(design, delta, &[false], &runs, tests, seed + 1 + k as u64, None).remove(0))
        })
        .collect();
    let names = |ix: &[usize]| ix.iter().map(|&i| runs[i].0.name.clone()).collect::<Vec<_>>();
    let splits = tests
        .iter()
        .enumerate()
        .map(|(s, test)| {
            // The base physics (no δ) is what the band judges; δ's column beside it.
            let m = &measured[1][s];
            let md = &measured[0][s];
            let used: Vec<usize> = (0..CELLS).filter(|&i| m[i][1] > 0.0).collect();
            let a = (1.0 - COVERAGE) / used.len().max(1) as f64;
            let mut cells = Vec::new();
            let (mut sum, mut sum0, mut n) = (0.0, 0.0, 0.0);
            let (mut abs_worst, mut abs_sum, mut abs_n) = (0.0f64, 0.0, 0.0);
            let mut ref_means = vec![0.0; reference.len()];
            for &i in &used {
                let (c, rest) = (i / (SUPPORTS_S.len() * PHASES.len()), i % (SUPPORTS_S.len() * PHASES.len()));
                let (sup, ph) = (rest / PHASES.len(), rest % PHASES.len());
                let e = m[i][0] / m[i][1];
                let reps: Vec<f64> = reference
                    .iter()
                    .map(|r| r[s][i][0] / r[s][i][1].max(1.0))
                    .collect();
                for (rm, r) in ref_means.iter_mut().zip(&reference) {
                    *rm += r[s][i][0];
                }
                let rows = m[i][1] as usize;
                let b = band(&reps, rows, a);
                cells.push(TransferCell {
                    channel: FORCE_CHANNELS[c],
                    support_s: SUPPORTS_S[sup],
                    phase: PHASES[ph],
                    rows,
                    measured: e,
                    with_delta: md[i][0] / md[i][1],
                    rms: (m[i][2] / m[i][1]).sqrt(),
                    share_of_load: (m[i][2] / m[i][3].max(1e-300)).sqrt(),
                    reference: b,
                    inside: e >= b[1] && e <= b[2],
                });
                sum += m[i][0];
                sum0 += md[i][0];
                n += m[i][1];
                if rows >= MIN_ROWS {
                    abs_worst = abs_worst.max(e);
                    abs_sum += m[i][0];
                    abs_n += m[i][1];
                }
            }
            let reference_mean = super::stats::quantile(
                &ref_means.iter().map(|v| v / n.max(1.0)).collect::<Vec<_>>(),
                0.5,
            );
            let mean = sum / n.max(1.0);
            let outside = cells.iter().filter(|c| !c.inside).count();
            TransferSplit {
                train: names(&(0..runs.len()).filter(|r| !test.contains(r)).collect::<Vec<_>>()),
                test: names(test),
                mean,
                mean_with_delta: sum0 / n.max(1.0),
                reference_mean,
                mean_ratio: mean / reference_mean,
                outside: [outside, cells.len()],
                absolute: if abs_n > 0.0 {
                    [abs_worst, abs_sum / abs_n]
                } else {
                    [f64::NAN; 2]
                },
                cells,
            }
        })
        .collect();
    Ok(Transfer {
        splits,
        replicates: reference.len(),
        diverged,
        design: design.name.clone(),
        attribution: attribution::attribute(&windows),
        follows: attribution::follow(&windows),
        windows,
    })
}

/// The test rows' residuals with their windows' features.
fn window_residuals(
    design: &Design,
    rows: &[RowResidual],
    p: Option<&Prepared>,
) -> Vec<WindowResidual> {
    let Some(p) = p else { return Vec::new() };
    rows.iter()
        .map(|&(s, wi, c, z, sigma)| {
            let w = &p.layout.windows[wi];
            let rec = &p.recs[w.run];
            WindowResidual {
                split: s,
                run: rec.name.clone(),
                centre_s: w.centre_s,
                support_s: SUPPORTS_S[w.support],
                phase: PHASES[w.phase],
                channel: FORCE_CHANNELS[c],
                z,
                features: attribution::features(rec, w, design.caudal_fin.hc_x_m),
                residual: z * sigma,
                terms: attribution::terms(rec, w, c),
            }
        })
        .collect()
}

/// The default splits of `n` runs: every third run held out in turn (runs 1, 4, ...; 2, 5,
/// ...; 3, 6, ...), so that each run is scored once and each split trains on two thirds; two
/// runs: each held out in turn.
pub fn default_splits(n: usize) -> Vec<Vec<usize>> {
    let k = n.clamp(2, 3);
    (0..k)
        .map(|s| (0..n).filter(|i| i % k == s).collect::<Vec<_>>())
        .filter(|t| !t.is_empty() && t.len() < n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_quantile_matches_its_table() {
        // Published values of the standard normal's upper quantiles.
        for (a, z) in [(0.025, 1.959964), (0.005, 2.575829), (0.05, 1.644854), (1e-4, 3.719016)] {
            assert!((normal_upper(a) - z).abs() < 1e-5, "{a}: {}", normal_upper(a));
        }
        assert!((normal_upper(0.5)).abs() < 1e-9);
    }

    #[test]
    fn the_band_of_chi2_draws_covers_them_at_its_level() {
        // Draws of χ²(k)/k (mean 1, variance 2/k): the band from 40 of them covers 95 % of
        // fresh draws at a = 0.05 (within the estimate's scatter).
        let mut rng = Rng::new(3);
        let k = 30;
        let draw = |rng: &mut Rng| (0..k).map(|_| rng.normal().powi(2)).sum::<f64>() / k as f64;
        let reps: Vec<f64> = (0..40).map(|_| draw(&mut rng)).collect();
        let b = band(&reps, 1000, 0.05);
        let inside = (0..2000)
            .filter(|_| {
                let x = draw(&mut rng);
                x >= b[1] && x <= b[2]
            })
            .count();
        assert!((1800..=1990).contains(&inside), "{inside} of 2000 in {b:?}");
        assert!((b[0] - 1.0).abs() < 0.15, "{b:?}");
    }

    #[test]
    fn default_splits_score_each_run_once() {
        assert_eq!(default_splits(6), vec![vec![0, 3], vec![1, 4], vec![2, 5]]);
        assert_eq!(default_splits(2), vec![vec![0], vec![1]]);
        let s = default_splits(12);
        let mut all: Vec<usize> = s.concat();
        all.sort();
        assert_eq!(all, (0..12).collect::<Vec<_>>());
    }
}
