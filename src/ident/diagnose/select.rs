//! The selection's machinery: runs prepared for the weak form (layout, noise floors, library
//! terms), every candidate column flattened against the noise-scaled residual, the
//! parametric prior as a penalty, grouped forward selection, and the isolability table.

use super::settings::{BLOCK_S, FOLD_BLOCK_S, FOLDS, MAX_GROUPS, MIN_SHARE};
use super::groups::Group;
use super::library::{self, Kin};
use super::stats::Gram;
use crate::design::Design;
use crate::ident::replay::Recording;
use crate::ident::weak::{self, Layout};
use crate::io::run::Run;

/// Runs laid out for the weak form, with their noise floors and library terms.
pub struct Prepared {
    /// The recordings.
    pub recs: Vec<Recording>,
    /// The windows.
    pub layout: Layout,
    /// Each row's noise floor.
    pub sigma: Vec<f64>,
    /// Library terms in the weak form: `feats[c][term][window]`.
    pub feats: [Vec<Vec<f64>>; 3],
    /// Each recording's collection (0 for all when there is one).
    pub collection: Vec<usize>,
    /// The library's quantities per recording.
    pub(super) kin: Vec<Kin>,
}

impl Prepared {
    /// Lays out `runs`, propagates their noise (seeded) and evaluates the library, the noise
    /// floor on `design`'s reference ([`weak::floor_design`] at its own coefficients).
    pub fn new(design: &Design, runs: &[(Recording, Run)], seed: u64) -> Self {
        Self::with_floor(&weak::floor_design(design, &[]), runs, seed)
    }

    /// As [`new`](Self::new), the noise floor evaluated on `floor` (a reference design that
    /// stays the same for every structure compared on these runs).
    pub fn with_floor(floor: &Design, runs: &[(Recording, Run)], seed: u64) -> Self {
        let recs: Vec<Recording> = runs.iter().map(|(r, _)| r.clone()).collect();
        let layout = Layout::new(&recs);
        let sigma = weak::noise_floor(floor, runs, &layout, seed);
        let kin: Vec<Kin> = recs.iter().map(Kin::of).collect();
        let feats = std::array::from_fn(|c| {
            library::terms(c)
                .iter()
                .map(|t| {
                    let series: Vec<Vec<f64>> = kin
                        .iter()
                        .map(|k| (0..k.u.len()).map(|i| (t.f)(k, i)).collect())
                        .collect();
                    weak::weak_feature(&series, &recs, &layout, t.rate)
                })
                .collect()
        });
        Self {
            collection: vec![0; recs.len()],
            recs,
            layout,
            sigma,
            feats,
            kin,
        }
    }

    pub(super) fn rows_of_runs(&self, runs: &[usize]) -> Vec<bool> {
        (0..self.layout.rows())
            .map(|i| runs.contains(&self.layout.windows[i / 3].run))
            .collect()
    }

    /// Each row's moving-block label.
    pub(super) fn blocks(&self) -> Vec<usize> {
        (0..self.layout.rows())
            .map(|i| {
                let w = &self.layout.windows[i / 3];
                w.run * 100_000 + (w.centre_s / BLOCK_S) as usize
            })
            .collect()
    }

    /// Each window's cross-validation fold, so that what a fold leaves is what a run the
    /// calibration never saw leaves ([`NullFolds`]): its run's collection where the runs come
    /// from more than one (each collection's pilot and draws unseen by the others), else its
    /// run where there are several (a run and its manoeuvre unseen), else contiguous blocks of
    /// [`FOLD_BLOCK_S`] of the one run dealt to [`FOLDS`] folds in turn.
    pub(super) fn fold(&self, w: usize) -> usize {
        let win = &self.layout.windows[w];
        match self.null_folds() {
            NullFolds::Collections => self.collection[win.run],
            NullFolds::Runs => win.run,
            NullFolds::Blocks => (win.centre_s / FOLD_BLOCK_S) as usize % FOLDS,
        }
    }

    /// What the cross-validation folds hold out.
    pub(super) fn null_folds(&self) -> NullFolds {
        NullFolds::of(&self.collection)
    }

    /// The number of cross-validation folds.
    pub(super) fn folds(&self) -> usize {
        match self.null_folds() {
            NullFolds::Collections => self.collection.iter().copied().max().unwrap_or(0) + 1,
            NullFolds::Runs => self.recs.len(),
            NullFolds::Blocks => FOLDS,
        }
    }

    pub(super) fn mean_x(&self) -> f64 {
        let xs: Vec<f64> = self
            .recs
            .iter()
            .flat_map(|r| r.pose[0].iter().copied())
            .collect();
        xs.iter().sum::<f64>() / xs.len().max(1) as f64
    }
}

/// What the calibration's cross-validation folds hold out, and so what its nulls measure
/// (`discrepancy.json`'s `null_folds`: `collections`, `runs` or `blocks`; a file written
/// before it reads as blocks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NullFolds {
    /// Each collection (draw) in turn: the draw-to-draw error of a new campaign's runs.
    Collections,
    /// Each run in turn: a run of the programme the calibration did not see.
    Runs,
    /// Time blocks of a single run: the same run's error, which understates a new run's.
    #[default]
    Blocks,
}

impl NullFolds {
    /// The folds of runs from collections `collection` (each run's index): the collections
    /// where there are several, else the runs where there are several, else blocks.
    pub fn of(collection: &[usize]) -> Self {
        if collection.iter().any(|&c| c > 0) {
            Self::Collections
        } else if collection.len() > 1 {
            Self::Runs
        } else {
            Self::Blocks
        }
    }

    /// What a fold holds out, for a person.
    pub fn words(self) -> &'static str {
        match self {
            Self::Collections => "each collection left out in turn",
            Self::Runs => "each run left out in turn",
            Self::Blocks => "4 s blocks of the one run left out in turn",
        }
    }

}

/// Every group's columns, flattened: the noise-scaled target and columns over all rows, and
/// where each group's shapes sit.
pub(super) struct Columns {
    pub(super) groups: Vec<Group>,
    /// `at[g][s]`: the column indices of group g's shape s.
    pub(super) at: Vec<Vec<Vec<usize>>>,
    pub(super) cols: Vec<Vec<f64>>,
    pub(super) lower: Vec<f64>,
    pub(super) upper: Vec<f64>,
    /// Rows where every column and the target are finite.
    pub(super) ok: Vec<bool>,
}

impl Columns {
    pub(super) fn new(groups: Vec<Group>, p: &Prepared, target: &[f64]) -> Self {
        let mut at = Vec::new();
        let (mut cols, mut lower, mut upper) = (Vec::new(), Vec::new(), Vec::new());
        for g in &groups {
            let mut shapes = Vec::new();
            for s in &g.shapes {
                let mut idx = Vec::new();
                for (j, c) in s.cols.iter().enumerate() {
                    idx.push(cols.len());
                    cols.push(
                        c.iter()
                            .zip(&p.sigma)
                            .map(|(v, s)| v / s)
                            .collect::<Vec<f64>>(),
                    );
                    lower.push(g.lower[j]);
                    upper.push(g.upper[j]);
                }
                shapes.push(idx);
            }
            at.push(shapes);
        }
        let ok = (0..target.len())
            .map(|i| {
                target[i].is_finite() && p.sigma[i] > 0.0 && cols.iter().all(|c| c[i].is_finite())
            })
            .collect();
        Self {
            groups,
            at,
            cols,
            lower,
            upper,
            ok,
        }
    }

    pub(super) fn gram(&self, z: &[f64], w: &[f64]) -> Gram {
        let w: Vec<f64> = w
            .iter()
            .zip(&self.ok)
            .map(|(w, ok)| if *ok { *w } else { 0.0 })
            .collect();
        let z: Vec<f64> = z
            .iter()
            .map(|v| if v.is_finite() { *v } else { 0.0 })
            .collect();
        let cols: Vec<Vec<f64>> = self
            .cols
            .iter()
            .map(|c| {
                c.iter()
                    .map(|v| if v.is_finite() { *v } else { 0.0 })
                    .collect()
            })
            .collect();
        Gram::new(&z, &cols, &w)
    }
}

/// The penalty vector: the parametric group's prior (index 0's columns), none elsewhere.
pub(super) fn penalties(c: &Columns, prior_std: &[f64], weight: f64) -> Vec<f64> {
    let mut pen = vec![0.0; c.cols.len()];
    for (j, &i) in c.at[0][0].iter().enumerate() {
        let s = prior_std.get(j).copied().unwrap_or(1.0).max(1e-6);
        pen[i] = weight / (s * s);
    }
    pen
}

/// A step of forward selection: the best shape of each remaining group and its statistic.
pub(super) fn best_shape(
    gm: &Gram,
    c: &Columns,
    pen: &[f64],
    base: &[usize],
    ss_base: f64,
    g: usize,
) -> (usize, f64) {
    let mut best = (0, f64::NEG_INFINITY);
    for (s, idx) in c.at[g].iter().enumerate() {
        let mut all = base.to_vec();
        all.extend(idx);
        let (_, ss) = gm.fit(&all, pen, &c.lower, &c.upper);
        let stat = (ss_base - ss) / gm.n.max(1.0);
        if stat > best.1 {
            best = (s, stat);
        }
    }
    best
}

/// Grouped forward selection with the parametric group always in; a step is taken while the
/// best group's statistic beats its threshold (the best by statistic over threshold): its
/// null's 99th percentile, and [`MIN_SHARE`] of the residual energy left at that step.
pub(super) fn forward(
    gm: &Gram,
    c: &Columns,
    pen: &[f64],
    thresholds: &[f64],
) -> Vec<(usize, usize, f64)> {
    let mut base = c.at[0][0].clone();
    let (_, mut ss) = gm.fit(&base, pen, &c.lower, &c.upper);
    let mut chosen: Vec<(usize, usize, f64)> = Vec::new();
    while chosen.len() < MAX_GROUPS {
        let mut best: Option<(usize, usize, f64, f64)> = None;
        for (g, &threshold) in thresholds.iter().enumerate().skip(1) {
            if chosen.iter().any(|x| x.0 == g) || !threshold.is_finite() {
                continue;
            }
            let (s, stat) = best_shape(gm, c, pen, &base, ss, g);
            let t = threshold.max(MIN_SHARE * ss / gm.n.max(1.0));
            let ratio = stat / t.max(1e-12);
            if best.is_none_or(|b| ratio > b.3) {
                best = Some((g, s, stat, ratio));
            }
        }
        match best {
            Some((g, s, stat, ratio)) if ratio > 1.0 => {
                base.extend(&c.at[g][s]);
                ss -= stat * gm.n.max(1.0);
                chosen.push((g, s, stat));
            }
            _ => break,
        }
    }
    chosen
}

/// The cosine of the smallest principal angle between every pair of `groups`' column spaces
/// (each at its best shape `first[g].0`), the parametric group projected out, under the Gram
/// matrix's inner product.
pub(super) fn isolability(
    gm: &Gram,
    c: &Columns,
    groups: &[usize],
    first: &[(usize, f64)],
) -> Vec<Vec<f64>> {
    use nalgebra::DMatrix;
    let base = &c.at[0][0];
    let sub =
        |a: &[usize], b: &[usize]| DMatrix::from_fn(a.len(), b.len(), |i, j| gm.g[(a[i], b[j])]);
    let gpp = sub(base, base);
    let gpp_inv = (gpp.clone()
        + DMatrix::identity(base.len(), base.len()) * 1e-12 * gpp.trace().max(1e-300))
    .try_inverse()
    .unwrap_or_else(|| DMatrix::zeros(base.len(), base.len()));
    // The projected Gram of columns a and b: G_ab − G_aP G_PP⁻¹ G_Pb.
    let proj = |a: &[usize], b: &[usize]| sub(a, b) - sub(a, base) * &gpp_inv * sub(base, b);
    let whiten = |a: &[usize]| -> Option<DMatrix<f64>> {
        let g = proj(a, a);
        let e = g.symmetric_eigen();
        let max = e.eigenvalues.iter().copied().fold(0.0, f64::max);
        if max <= 0.0 {
            return None;
        }
        // G^(−½), dropping directions below 1e-9 of the largest.
        let mut d = DMatrix::zeros(a.len(), a.len());
        for i in 0..a.len() {
            let l = e.eigenvalues[i];
            if l > 1e-9 * max {
                d[(i, i)] = 1.0 / l.sqrt();
            }
        }
        Some(&e.eigenvectors * d * e.eigenvectors.transpose())
    };
    let idx = |g: usize| c.at[g][first[g].0].clone();
    let wh: Vec<Option<DMatrix<f64>>> = groups.iter().map(|&g| whiten(&idx(g))).collect();
    let n = groups.len();
    let mut out = vec![vec![0.0; n]; n];
    for a in 0..n {
        for b in 0..n {
            out[a][b] = match (&wh[a], &wh[b]) {
                (Some(wa), Some(wb)) if a != b => {
                    let m = wa * proj(&idx(groups[a]), &idx(groups[b])) * wb;
                    m.singular_values()
                        .iter()
                        .copied()
                        .fold(0.0, f64::max)
                        .min(1.0)
                }
                (Some(_), Some(_)) => 1.0,
                _ => f64::NAN,
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::NullFolds;

    #[test]
    fn the_null_leaves_out_collections_then_runs_then_blocks() {
        assert_eq!(NullFolds::of(&[0, 0, 1, 1, 2]), NullFolds::Collections);
        assert_eq!(NullFolds::of(&[0, 0, 0]), NullFolds::Runs);
        assert_eq!(NullFolds::of(&[0]), NullFolds::Blocks);
        // As discrepancy.json spells them; a file without the key reads as blocks.
        let names = [NullFolds::Collections, NullFolds::Runs, NullFolds::Blocks]
            .map(|f| serde_json::to_string(&f).unwrap());
        assert_eq!(names, ["\"collections\"", "\"runs\"", "\"blocks\""]);
        assert_eq!(NullFolds::default(), NullFolds::Blocks);
    }
}
