//! The force-domain diagnosis: the weak-form residual ([`crate::ident::weak`]) of a calibrated
//! design along recorded runs, less a frozen discrepancy δ fitted on an effect-free
//! collection, tested against each catalog effect's columns ([`super::groups`]) by grouped
//! forward selection, each step stopped by the null distribution the calibration measured on
//! effect-free runs it did not fit, and wrapped in stability selection over moving-block
//! bootstrap resamples.
//!
//! - **Calibration** ([`calibrate`]): on a nominal collection, δ is a ridge regression of the
//!   calibrated design's residual on [`super::library`], mirror-symmetric; with it are kept its
//!   terms' envelope on the calibration runs, the parametric prior (how far the calibrated
//!   coefficients appear to move between effect-free runs) and the null distribution of every
//!   selection statistic, from block cross-validation (δ refitted without a fold of 4 s
//!   blocks of every run, the statistics computed on the fold) and moving-block resamples of
//!   each fold.
//! - **Diagnosis** ([`diagnose`]): the statistic of a group is the residual energy it removes
//!   per row (in noise floors²) with the parametric group always in the model, under its
//!   prior. Verdicts: `effects`; `parametric_only` (no effect, the parametric group moves
//!   beyond its prior and above its null); `unexplained` (structure above the null's energy
//!   that no catalog group removes); `none`.

use super::calibration::fit_delta;
pub use super::calibration::{CalibrationReport, Discrepancy, FORMAT, Null, calibrate};
use super::groups;
pub use super::select::Prepared;
use super::select::{Columns, best_shape, forward, isolability, penalties};

use super::stats;
use crate::design::Design;
use crate::ident::diagnose::gap;
use crate::ident::replay::Recording;
use crate::ident::weak::{self, SUPPORTS_S};
use crate::io::rng::Rng;
use crate::io::run::Run;
use serde::Serialize;
use std::collections::BTreeMap;

pub use super::settings::{
    BLOCK_S, EQUIVALENT_COS, FOLD_BLOCK_S, FOLDS, MIN_FREQUENCY, MIN_SHARE, NULL_QUANTILE,
    RESAMPLES,
};

/// How a diagnosis runs (the switches remove one part each, to measure what it is worth).
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Seed of the noise propagation and the resamples.
    pub seed: u64,
    /// Refit δ on the case's own training runs instead of using the frozen one.
    pub refit_delta: bool,
    /// Use no δ at all.
    pub no_delta: bool,
    /// Choose by one forward selection on all training rows instead of stability selection.
    pub no_stability: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            seed: 1,
            refit_delta: false,
            no_delta: false,
            no_stability: false,
        }
    }
}

/// A group's line in the diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct GroupResult {
    /// The group.
    pub name: String,
    /// Its statistic on the training rows (residual energy removed per row, noise floors²,
    /// the parametric group in).
    pub statistic: f64,
    /// The null's 99th percentile it is judged against.
    pub null_p99: f64,
    /// Where the statistic falls in the null (fraction of null samples at or below it).
    pub null_percentile: f64,
    /// Fraction of bootstrap resamples whose forward selection chose it.
    pub inclusion_frequency: f64,
    /// Its statistic's bootstrap mean over standard deviation.
    pub bootstrap_z: f64,
    /// Its best shape on the training rows.
    pub shape: String,
    /// Whether it was chosen.
    pub chosen: bool,
}

/// A fitted coefficient.
#[derive(Debug, Clone, Serialize)]
pub struct Coefficient {
    /// Its group.
    pub group: String,
    /// What it is.
    pub name: String,
    /// Its value (a shift for the parametric group).
    pub value: f64,
    /// The bootstrap 5-95 % interval.
    pub interval: [f64; 2],
}

/// The force-domain gap map: per force row × support × phase, the held-out residual energy
/// per row (noise floors²) before and after the chosen effects, and the rows counted.
#[derive(Debug, Clone, Serialize)]
pub struct ForceCell {
    /// X, Y or N.
    pub channel: &'static str,
    /// Support (s).
    pub support_s: f64,
    /// The run's phase.
    pub phase: &'static str,
    /// Rows.
    pub rows: usize,
    /// Energy per row before (after δ and the parametric shift).
    pub before: f64,
    /// After the chosen effects.
    pub after: f64,
}

/// Per channel before and after.
#[derive(Debug, Clone, Serialize)]
pub struct Shrinkage {
    /// Held-out force residual energy per row, X, Y, N: before, after.
    pub force: [[f64; 2]; 3],
    /// Held-out free-run NRMSE of u, v, r, ψ, x, y: before, after.
    pub free_run: [[f64; 2]; 6],
    /// Held-out windowed (multiple-shooting, 2 s) NRMSE: before, after.
    pub windowed: [[f64; 2]; 6],
}

/// The verdict.
#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    /// `effects`, `parametric_only`, `none` or `unexplained`.
    pub kind: &'static str,
    /// The chosen effects.
    pub effects: Vec<String>,
    /// Equivalence classes the chosen effects belong to (more than one member: not told apart
    /// on these runs).
    pub classes: Vec<Vec<String>>,
    /// The verdict in words.
    pub words: String,
    /// What makes the verdict less certain than its frequencies say: many windows outside the
    /// calibration's envelope, or a residual the chosen effects leave above the null.
    pub cautions: Vec<String>,
}

/// A force-domain diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// The verdict.
    pub verdict: Verdict,
    /// Each effect group.
    pub groups: Vec<GroupResult>,
    /// The parametric group's statistic, its null's 99th percentile, and its shift's squared
    /// Mahalanobis distance under the prior with χ²'s 99th percentile.
    pub parametric: [f64; 4],
    /// The training residual energy per row after the parametric group, and its null's 99th
    /// percentile.
    pub energy: [f64; 2],
    /// Isolability: the cosine of the smallest angle between every pair of groups' column
    /// spaces, the parametric group projected out (names in `groups`' order).
    pub isolability: Vec<Vec<f64>>,
    /// The groups' names in the isolability table's order.
    pub isolability_names: Vec<String>,
    /// The fitted coefficients (parametric shifts and the chosen effects').
    pub coefficients: Vec<Coefficient>,
    /// The held-out force gap map.
    pub gap_map: Vec<ForceCell>,
    /// Shrinkage on the held-out runs.
    pub shrinkage: Shrinkage,
    /// Training and held-out windows outside the calibration's envelope, of all.
    pub outside_envelope: [usize; 2],
    /// The rows used (training, held-out).
    pub rows: [usize; 2],
    /// The calibrated design with the parametric shift and the chosen effects.
    #[serde(skip)]
    pub calibrated: Design,
    /// The same without the effects (the "before" of the shrinkage).
    #[serde(skip)]
    pub before: Design,
    /// The motion-domain gap map of the "before" model's free runs on the held-out runs, with
    /// its noise floor.
    #[serde(skip)]
    pub motion: (gap::Energies, gap::Energies),
    /// The first held-out run's free replays before and after.
    #[serde(skip)]
    pub overlay: Vec<crate::ident::replay::Replayed>,
}

/// Diagnoses `train` and `heldout` runs from the calibrated `design` and its discrepancy.
pub fn diagnose(
    design: &Design,
    delta: &Discrepancy,
    train: &[(Recording, Run)],
    heldout: &[(Recording, Run)],
    noise: &[[f64; 3]],
    opts: Options,
) -> Result<Diagnosis, String> {
    if train.is_empty() || heldout.is_empty() {
        return Err("a diagnosis needs training and held-out runs".into());
    }
    let free: Vec<String> = delta.parametric.iter().map(|(n, _)| n.clone()).collect();
    let all: Vec<(Recording, Run)> = train.iter().chain(heldout).cloned().collect();
    let p = Prepared::with_floor(&weak::floor_design(design, &delta.floor), &all, opts.seed);
    let tr_runs: Vec<usize> = (0..train.len()).collect();
    let ho_runs: Vec<usize> = (train.len()..all.len()).collect();
    let tr = p.rows_of_runs(&tr_runs);
    let ho = p.rows_of_runs(&ho_runs);
    let y = weak::residual(design, &p.recs, &p.layout);
    let d_rows = if opts.no_delta {
        vec![0.0; y.len()]
    } else if opts.refit_delta {
        let (t, _) = fit_delta(&p, &y, &tr, Some(delta.ridge));
        Discrepancy {
            terms: t,
            ..delta.clone()
        }
        .predict(&p)
    } else {
        delta.predict(&p)
    };
    let target: Vec<f64> = (0..y.len()).map(|i| y[i] - d_rows[i]).collect();
    let z: Vec<f64> = (0..y.len()).map(|i| target[i] / p.sigma[i]).collect();
    let mut gs = vec![groups::parametric_group(
        design, &free, &p.recs, &p.layout, &y,
    )];
    let mean_x = {
        let xs: Vec<f64> = p.recs[..train.len()]
            .iter()
            .flat_map(|r| r.pose[0].iter().copied())
            .collect();
        xs.iter().sum::<f64>() / xs.len().max(1) as f64
    };
    gs.extend(groups::effect_groups(
        design, &p.recs, &p.layout, &y, mean_x,
    ));
    let cols = Columns::new(gs, &p, &target);
    let pen = penalties(
        &cols,
        &delta.prior_std,
        delta.leftover_energy * delta.row_inflation,
    );
    // A group's threshold is its null's 99th percentile, and never below a thousandth of the
    // effect-free runs' leftover energy; a group whose columns leave no trace on the rows
    // (wave drag at this Froude number) is not observable here and has none.
    let floor = 1e-3 * delta.leftover_energy;
    let seen_rows: Vec<bool> = tr.iter().zip(&cols.ok).map(|(a, b)| *a && *b).collect();
    let thresholds: Vec<f64> = cols
        .groups
        .iter()
        .enumerate()
        .map(|(g, grp)| {
            let seen = cols.at[g].iter().flatten().any(|&j| {
                cols.cols[j]
                    .iter()
                    .zip(&seen_rows)
                    .any(|(v, ok)| *ok && v.abs() > 1e-6)
            });
            match delta.null_groups.get(&grp.name) {
                Some(n) if seen => n.p99.max(floor),
                _ => f64::NAN,
            }
        })
        .collect();
    let w_tr: Vec<f64> = tr.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let w_ho: Vec<f64> = ho.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let gm = cols.gram(&z, &w_tr);
    let base = cols.at[0][0].clone();
    let (beta_p, ss_p) = gm.fit(&base, &pen, &cols.lower, &cols.upper);
    let n_tr = gm.n.max(1.0);
    // Each group's first-step statistic and shape on all training rows.
    let first: Vec<(usize, f64)> = (0..cols.groups.len())
        .map(|g| {
            if g == 0 {
                (0, f64::NAN)
            } else {
                best_shape(&gm, &cols, &pen, &base, ss_p, g)
            }
        })
        .collect();
    let full = forward(&gm, &cols, &pen, &thresholds);
    // Stability selection.
    let blocks = p.blocks();
    let mut rng = Rng::new(opts.seed ^ 0xb007);
    let mut freq = vec![0.0; cols.groups.len()];
    let mut boot_stat: Vec<Vec<f64>> = vec![Vec::new(); cols.groups.len()];
    let mut shape_votes: Vec<BTreeMap<usize, usize>> = vec![BTreeMap::new(); cols.groups.len()];
    let weights: Vec<Vec<f64>> = (0..RESAMPLES)
        .map(|_| {
            let w = stats::block_weights(&blocks, &mut rng);
            w.iter()
                .zip(&tr)
                .map(|(w, t)| if *t { *w } else { 0.0 })
                .collect()
        })
        .collect();
    type Selected = Vec<(usize, usize, f64)>;
    let boots: Vec<(Selected, Vec<f64>)> = {
        use rayon::prelude::*;
        weights
            .par_iter()
            .map(|w| {
                let gb = cols.gram(&z, w);
                let (_, ssb) = gb.fit(&base, &pen, &cols.lower, &cols.upper);
                let st: Vec<f64> = (0..cols.groups.len())
                    .map(|g| {
                        if g == 0 {
                            f64::NAN
                        } else {
                            best_shape(&gb, &cols, &pen, &base, ssb, g).1
                        }
                    })
                    .collect();
                (forward(&gb, &cols, &pen, &thresholds), st)
            })
            .collect()
    };
    for (sel, st) in &boots {
        for &(g, s, _) in sel {
            freq[g] += 1.0 / RESAMPLES as f64;
            *shape_votes[g].entry(s).or_default() += 1;
        }
        for (g, v) in st.iter().enumerate() {
            boot_stat[g].push(*v);
        }
    }
    let chosen: Vec<(usize, usize)> = if opts.no_stability {
        full.iter().map(|&(g, s, _)| (g, s)).collect()
    } else {
        (1..cols.groups.len())
            .filter(|&g| freq[g] >= MIN_FREQUENCY)
            .map(|g| {
                let s = shape_votes[g]
                    .iter()
                    .max_by_key(|(_, n)| **n)
                    .map_or(first[g].0, |(s, _)| *s);
                (g, s)
            })
            .collect()
    };
    // Isolability on the training rows, the parametric group projected out.
    let iso_groups: Vec<usize> = (1..cols.groups.len()).collect();
    let isolability = isolability(&gm, &cols, &iso_groups, &first);
    let names: Vec<String> = iso_groups
        .iter()
        .map(|&g| cols.groups[g].name.clone())
        .collect();
    let classes: Vec<Vec<String>> = chosen
        .iter()
        .map(|&(g, _)| {
            let a = iso_groups.iter().position(|&x| x == g).unwrap_or(0);
            names
                .iter()
                .enumerate()
                .filter(|&(b, _)| b == a || isolability[a][b] >= EQUIVALENT_COS)
                .map(|(_, n)| n.clone())
                .collect()
        })
        .collect();
    // The final fit: the parametric group and the chosen shapes, on the training rows.
    let mut idx = base.clone();
    for &(g, s) in &chosen {
        idx.extend(&cols.at[g][s]);
    }
    let (beta, ss_all) = gm.fit(&idx, &pen, &cols.lower, &cols.upper);
    let boot_beta: Vec<Vec<f64>> = weights
        .iter()
        .map(|w| cols.gram(&z, w).fit(&idx, &pen, &cols.lower, &cols.upper).0)
        .collect();
    let interval = |j: usize| {
        let v: Vec<f64> = boot_beta.iter().map(|b| b[j]).collect();
        [stats::quantile(&v, 0.05), stats::quantile(&v, 0.95)]
    };
    let mut coefficients = Vec::new();
    let mut j = 0;
    for (k, name) in free.iter().enumerate() {
        coefficients.push(Coefficient {
            group: "parametric".into(),
            name: name.clone(),
            value: beta[k],
            interval: interval(k),
        });
        j += 1;
    }
    for &(g, _) in &chosen {
        for name in &cols.groups[g].coefficients {
            coefficients.push(Coefficient {
                group: cols.groups[g].name.clone(),
                name: name.clone(),
                value: beta[j],
                interval: interval(j),
            });
            j += 1;
        }
    }
    // The verdict.
    let m2: f64 = beta_p
        .iter()
        .zip(&delta.prior_std)
        .map(|(b, s)| (b / s).powi(2))
        .sum();
    let s_p = (gm.zz - ss_p) / n_tr;
    let e_p = ss_p / n_tr;
    let chi = stats::chi2_99(free.len());
    let effect_names: Vec<String> = chosen
        .iter()
        .map(|&(g, _)| cols.groups[g].name.clone())
        .collect();
    let mut verdict = if !chosen.is_empty() {
        let shared: Vec<&Vec<String>> = classes.iter().filter(|c| c.len() > 1).collect();
        Verdict {
            kind: "effects",
            effects: effect_names.clone(),
            classes: classes.clone(),
            cautions: Vec::new(),
            words: format!(
                "{} explain{} the force residual (selected in {} of the resamples){}",
                effect_names.join(" and "),
                if effect_names.len() == 1 { "s" } else { "" },
                chosen
                    .iter()
                    .map(|&(g, _)| format!("{:.0} %", 100.0 * freq[g]))
                    .collect::<Vec<_>>()
                    .join(", "),
                if shared.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; not told apart on these runs from: {}",
                        shared
                            .iter()
                            .map(|c| c.join(" ~ "))
                            .collect::<Vec<_>>()
                            .join("; ")
                    )
                }
            ),
        }
    } else if e_p > delta.null_energy.p99 {
        Verdict {
            kind: "unexplained",
            effects: Vec::new(),
            classes: Vec::new(),
            cautions: Vec::new(),
            words: format!(
                "structure above the null that no catalog group removes: {e_p:.2} noise floors² a row after the parametric group, against the effect-free runs' 99th percentile {:.2}",
                delta.null_energy.p99
            ),
        }
    } else if s_p > delta.null_parametric.p99 && m2 > chi {
        Verdict {
            kind: "parametric_only",
            effects: Vec::new(),
            classes: Vec::new(),
            cautions: Vec::new(),
            words: format!(
                "only the calibrated coefficients move: their shift is {:.1} prior standard deviations² (χ² 99 %: {chi:.1}) and removes {s_p:.2} a row (null 99 %: {:.2}); no effect beyond its null",
                m2, delta.null_parametric.p99
            ),
        }
    } else {
        Verdict {
            kind: "none",
            effects: Vec::new(),
            classes: Vec::new(),
            cautions: Vec::new(),
            words: "nothing beyond what effect-free runs show: no group above its null, the parametric shift within its prior".into(),
        }
    };
    let groups_out: Vec<GroupResult> = (1..cols.groups.len())
        .map(|g| {
            let st = first[g].1;
            let bs = &boot_stat[g];
            let m = bs.iter().sum::<f64>() / bs.len().max(1) as f64;
            let sd =
                (bs.iter().map(|v| (v - m).powi(2)).sum::<f64>() / bs.len().max(1) as f64).sqrt();
            let null = delta.null_groups.get(&cols.groups[g].name);
            GroupResult {
                name: cols.groups[g].name.clone(),
                statistic: st,
                null_p99: thresholds[g],
                null_percentile: null.map_or(f64::NAN, |n| stats::rank(&n.samples, st)),
                inclusion_frequency: freq[g],
                bootstrap_z: if sd > 0.0 { m / sd } else { 0.0 },
                shape: cols.groups[g].shapes[first[g].0].label.clone(),
                chosen: chosen.iter().any(|x| x.0 == g),
            }
        })
        .collect();
    // Held-out force residuals before and after.
    let (b_only, _) = gm.fit(&base, &pen, &cols.lower, &cols.upper);
    let resid = |idx: &[usize], b: &[f64], i: usize| -> f64 {
        z[i] - idx
            .iter()
            .zip(b)
            .map(|(&j, b)| b * cols.cols[j][i])
            .sum::<f64>()
    };
    let mut gap_map = Vec::new();
    let mut force = [[0.0; 2]; 3];
    let mut force_n = [0.0; 3];
    for c in 0..3 {
        for (s, &sup) in SUPPORTS_S.iter().enumerate() {
            for (ph, &phase) in gap::PHASES.iter().enumerate() {
                let (mut eb, mut ea, mut n) = (0.0, 0.0, 0usize);
                for (w, win) in p.layout.windows.iter().enumerate() {
                    let i = 3 * w + c;
                    if !(w_ho[i] > 0.0 && cols.ok[i] && win.support == s && win.phase == ph) {
                        continue;
                    }
                    eb += resid(&base, &b_only, i).powi(2);
                    ea += resid(&idx, &beta, i).powi(2);
                    n += 1;
                }
                force[c][0] += eb;
                force[c][1] += ea;
                force_n[c] += n as f64;
                if n > 0 {
                    gap_map.push(ForceCell {
                        channel: weak::FORCE_CHANNELS[c],
                        support_s: sup,
                        phase,
                        rows: n,
                        before: eb / n as f64,
                        after: ea / n as f64,
                    });
                }
            }
        }
    }
    for c in 0..3 {
        force[c][0] /= force_n[c].max(1.0);
        force[c][1] /= force_n[c].max(1.0);
    }
    // The designs and their replays on the held-out runs.
    let before = groups::shifted(design, &free, &b_only);
    let mut after = groups::shifted(design, &free, &beta[..free.len()]);
    let mut j = free.len();
    for &(g, s) in &chosen {
        let k = cols.groups[g].coefficients.len();
        after = cols.groups[g].applied(s, &beta[j..j + k], &after, mean_x);
        j += k;
    }
    let (free_b, win_b, motion, rep_b) = replays(&before, heldout, noise);
    let (free_a, win_a, _, rep_a) = replays(&after, heldout, noise);
    let pair =
        |a: [f64; 6], b: [f64; 6]| -> [[f64; 2]; 6] { std::array::from_fn(|i| [a[i], b[i]]) };
    let outside = |rows: &[bool]| -> usize {
        p.layout
            .windows
            .iter()
            .enumerate()
            .filter(|(w, _)| rows[3 * w])
            .filter(|(_, win)| {
                let k = &p.kin[win.run];
                (win.first..win.first + win.phi.len()).any(|i| {
                    k.envelope_at(i)
                        .iter()
                        .zip(&delta.envelope)
                        .any(|(v, (_, lo, hi))| {
                            let m = 0.1 * (hi - lo);
                            *v < lo - m || *v > hi + m
                        })
                })
            })
            .count()
    };
    let outside_envelope = [outside(&tr), outside(&ho)];
    let tr_windows = (0..p.layout.windows.len()).filter(|w| tr[3 * w]).count();
    if 5 * outside_envelope[0] > tr_windows {
        verdict.cautions.push(format!(
            "{} of {tr_windows} training windows ({:.0} %) lie outside the calibration's envelope: there δ is held at the states it was fitted on, so the residual is partly the calibration's own error",
            outside_envelope[0],
            100.0 * outside_envelope[0] as f64 / tr_windows.max(1) as f64
        ));
    }
    if delta.null_folds == super::select::NullFolds::Blocks {
        verdict.cautions.push(
            "the null comes from time blocks of the calibration's one run: it understates what a new run leaves, so a verdict other than `none` may be the base model's transfer error (calibrate on several runs, best two draws or more of the programme)"
                .into(),
        );
    }
    let e_after = ss_all / n_tr;
    if !chosen.is_empty() && e_after > delta.null_energy.p99 {
        verdict.cautions.push(format!(
            "after the chosen effects the training residual is still {e_after:.2} noise floors² a row, against the effect-free runs' 99th percentile {:.2}: they explain part of the gap, not all of it",
            delta.null_energy.p99
        ));
    }
    let n_rows = |w: &[f64]| {
        w.iter()
            .zip(&cols.ok)
            .filter(|(w, o)| **w > 0.0 && **o)
            .count()
    };
    Ok(Diagnosis {
        verdict,
        groups: groups_out,
        parametric: [s_p, delta.null_parametric.p99, m2, chi],
        energy: [e_p, delta.null_energy.p99],
        isolability,
        isolability_names: names,
        coefficients,
        gap_map,
        shrinkage: Shrinkage {
            force,
            free_run: pair(free_b, free_a),
            windowed: pair(win_b, win_a),
        },
        outside_envelope,
        rows: [n_rows(&w_tr), n_rows(&w_ho)],
        calibrated: after,
        before,
        motion,
        overlay: rep_b.into_iter().chain(rep_a).collect(),
    })
}

/// Free-run and windowed NRMSE (means over the runs) of `design` on `runs`, driven by the
/// recorded fin, and the free runs' motion-domain gap map with its noise floor.
fn replays(
    design: &Design,
    runs: &[(Recording, Run)],
    noise: &[[f64; 3]],
) -> (
    [f64; 6],
    [f64; 6],
    (gap::Energies, gap::Energies),
    Option<crate::ident::replay::Replayed>,
) {
    use crate::ident::replay::{self, Drive};
    use crate::model::swimmer::Mode;
    let sw = design.swimmer();
    let mut free = [0.0; 6];
    let mut win = [0.0; 6];
    let mut parts = Vec::new();
    let mut floors = Vec::new();
    let mut first = None;
    let n = runs.len() as f64;
    for (i, (rec, _)) in runs.iter().enumerate() {
        let Ok((s, inputs)) =
            replay::prepare(&sw, rec, Drive::Fin, replay::FinStations::of(design))
        else {
            continue;
        };
        let spf = replay::steps_per_frame(rec);
        let rep = replay::replay(&s, &inputs, rec, Mode::Planar, spf);
        let wrep = replay::replay_windowed(
            &s,
            &inputs,
            rec,
            Mode::Planar,
            spf,
            (2.0 / rec.period_s) as usize,
        );
        for (a, b) in free.iter_mut().zip(rep.nrmse(rec)) {
            *a += b / n;
        }
        for (a, b) in win.iter_mut().zip(wrep.nrmse(rec)) {
            *a += b / n;
        }
        parts.push(gap::energies(rec, &rep));
        floors.push(gap::noise_floor(
            rec,
            noise.get(i).copied().unwrap_or([0.0; 3]),
        ));
        if i == 0 {
            first = Some(rep);
        }
    }
    (free, win, (gap::total(&parts), gap::total(&floors)), first)
}
