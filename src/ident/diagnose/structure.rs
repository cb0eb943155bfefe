//! Which base-model options the effect-free runs need beyond the thesis model, decided by
//! prediction on runs each fit did not see.
//!
//! A structure is the design with a set of base options on ([`OPTIONS`]: the tail's recoil
//! and the peduncle's cross-flow drag, the fin's centre on its arc or on the recorded tail's
//! chain, the fin's large-angle force law). For each fold (by default the collection's two halves: the two draws of a
//! campaign recorded in order) the structure's coefficients are fitted on the other runs (the
//! parametric fit of `caudal fit`: equation error, then output error) and its weak-form force
//! residual is scored on the fold's runs, in noise floors² a row on one fixed floor (the
//! starting design's, [`weak::floor_design`]), so that structures compare on one yardstick.
//!
//! Selection is forward and greedy: from the design as given, each remaining option is tried,
//! and the best is kept only if it lowers the held-out energy by more than one standard error
//! of that energy over the held-out runs (the one-standard-error rule: the simpler structure
//! stands unless the richer one is better by more than its own score's uncertainty). On runs a
//! structure made itself, no option it lacks earns its place: the known-answer test.
//!
//! ## References
//!
//! Hastie, Tibshirani and Friedman, *The Elements of Statistical Learning* (2009), section
//! 7.10 (cross-validation and the one-standard-error rule).

use super::base_free;
use super::pipeline::{DiagnoseError, Fits, reference_values};
use super::select::Prepared;
use crate::design::catalog::CATALOG;
use crate::design::{Design, LargeAngleSpec};
use crate::ident::fit::{Problem, equation_error, output_error};
use crate::ident::replay::Recording;
use crate::ident::weak;
use crate::io::run::Run;
use serde::Serialize;

/// The base options a selection may add: two catalog terms the tail's own loads need, and two
/// forms of the fin's kinematics and force law.
pub const OPTIONS: [&str; 5] = [
    "tail_inertia",
    "peduncle_drag",
    "caudal_fin.arc",
    "caudal_fin.chain",
    "caudal_fin.large_angle",
];

/// The large-angle law's broadside normal-force coefficient when a selection adds it: a flat
/// plate of aspect ratio near 2 normal to the flow (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3,
/// fig. 22: C_N 1.1-1.2 for AR 1-5).
pub const LARGE_ANGLE_K_V: f64 = 1.2;

/// Whether `option` is on in `d`.
pub fn is_on(d: &Design, option: &str) -> bool {
    match option {
        "caudal_fin.arc" => d.caudal_fin.arc,
        "caudal_fin.chain" => d.caudal_fin.chain,
        "caudal_fin.large_angle" => d.caudal_fin.large_angle.is_some(),
        name => CATALOG
            .iter()
            .find(|e| e.name == name)
            .is_some_and(|e| e.is_on(&d.effects)),
    }
}

/// `d` with `option` on (a catalog term at its fit's starting values).
pub fn with_option(d: &Design, option: &str) -> Result<Design, String> {
    let mut d = d.clone();
    match option {
        "caudal_fin.arc" => d.caudal_fin.arc = true,
        "caudal_fin.chain" => d.caudal_fin.chain = true,
        "caudal_fin.large_angle" => {
            d.caudal_fin.large_angle = Some(LargeAngleSpec {
                k_v: LARGE_ANGLE_K_V,
            })
        }
        name => {
            let e = CATALOG
                .iter()
                .find(|e| e.name == name)
                .ok_or_else(|| format!("`{name}` is not a base option (expected one of {})", OPTIONS.join(", ")))?;
            (e.start)(&mut d, 0.0);
        }
    }
    Ok(d)
}

/// One structure's held-out score.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The options on beyond the starting design.
    pub options: Vec<String>,
    /// Row-weighted mean over every fold's held-out rows (noise floors² a row).
    pub held_out: f64,
    /// Each run's mean (noise floors² a row), in the collection's order.
    pub per_run: Vec<f64>,
    /// Each fold's fitted coefficients.
    pub coefficients: Vec<Vec<(String, f64)>>,
    /// Coefficients a fold left at a bound (name and side).
    pub at_bound: Vec<(String, &'static str)>,
}

/// One step of the forward selection.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    /// Each option tried on top of the structure so far.
    pub tried: Vec<Candidate>,
    /// The best of them.
    pub best: String,
    /// Its gain over the structure so far (held-out noise floors² a row).
    pub gain: f64,
    /// The standard error of its held-out energy (over the held-out runs).
    pub gain_se: f64,
    /// Whether it was kept (gain > its standard error).
    pub kept: bool,
}

/// A structure selection.
#[derive(Debug, Clone, Serialize)]
pub struct Selection {
    /// The runs of each fold (held out in turn).
    pub folds: Vec<Vec<String>>,
    /// The starting structure's score.
    pub start: Candidate,
    /// Each step.
    pub steps: Vec<Step>,
    /// The options selected, in the order they were kept.
    pub selected: Vec<String>,
    /// The selected structure's score.
    pub selected_score: Candidate,
}

/// The default folds of `n` runs: the two halves in order (a two-draw campaign's draws) from
/// four runs, each run alone below.
pub fn default_folds(n: usize) -> Vec<Vec<usize>> {
    if n >= 4 {
        vec![(0..n / 2).collect(), (n / 2..n).collect()]
    } else {
        (0..n).map(|i| vec![i]).collect()
    }
}

/// The held-out rows of each fold prepared on the fixed floor.
struct FoldData {
    test: Vec<usize>,
    prep: Prepared,
}

fn score(
    d: &Design,
    options: &[String],
    runs: &[(Recording, Run)],
    folds: &[FoldData],
    fits: &Fits,
) -> Result<Candidate, DiagnoseError> {
    let free = base_free(d);
    let mut sums = vec![[0.0f64; 2]; runs.len()];
    let mut coefficients = Vec::new();
    let mut at_bound = Vec::new();
    for f in folds {
        let train: Vec<Recording> = (0..runs.len())
            .filter(|r| !f.test.contains(r))
            .map(|r| runs[r].0.clone())
            .collect();
        let mut pb = Problem::new(d, &free, &train)?;
        pb.drive = fits.drive;
        let theta = if fits.parametric {
            let qp = equation_error(&pb)?;
            output_error(&pb, &qp.theta, &vec![true; free.len()], fits.max_iter, fits.backend)?.0
        } else {
            pb.start()
        };
        for (c, v) in pb.free.iter().zip(&theta) {
            if let Some(side) = c.bound_side(*v)
                && !at_bound.iter().any(|(n, s)| n == c.name && *s == side)
            {
                at_bound.push((c.name.to_string(), side));
            }
        }
        coefficients.push(
            pb.free
                .iter()
                .zip(&theta)
                .map(|(c, v)| (c.name.to_string(), *v))
                .collect(),
        );
        let fitted = pb.design_with(&theta);
        let (y, _) = weak::residual_and_load(&fitted, &f.prep.recs, &f.prep.layout);
        for (i, yi) in y.iter().enumerate() {
            let s = f.prep.sigma[i];
            if !(yi.is_finite() && s.is_finite() && s > 0.0) {
                continue;
            }
            let run = f.test[f.prep.layout.windows[i / 3].run];
            sums[run][0] += (yi / s).powi(2);
            sums[run][1] += 1.0;
        }
    }
    let (e, n) = sums.iter().fold((0.0, 0.0), |a, s| (a.0 + s[0], a.1 + s[1]));
    Ok(Candidate {
        options: options.to_vec(),
        held_out: e / n.max(1.0),
        per_run: sums.iter().map(|s| s[0] / s[1].max(1.0)).collect(),
        coefficients,
        at_bound,
    })
}

/// The standard error of the mean of `v` (runs no fold scored left out).
fn standard_error(v: &[f64]) -> f64 {
    let d: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = d.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let m = d.iter().sum::<f64>() / n;
    (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
}

/// Forward selection of `options` on `runs`, each fold of `folds` (indices) held out in turn,
/// from `start`. `progress` is told each structure as it is fitted.
pub fn select(
    start: &Design,
    runs: &[(Recording, Run)],
    folds: &[Vec<usize>],
    options: &[&str],
    fits: &Fits,
    seed: u64,
    progress: &dyn Fn(&str),
) -> Result<Selection, DiagnoseError> {
    if folds.len() < 2 || folds.iter().any(|f| f.is_empty() || f.len() >= runs.len()) {
        return Err(DiagnoseError::Runs(
            "a structure selection needs at least two folds, each with held-out runs and runs to fit on".into(),
        ));
    }
    for o in options {
        if !OPTIONS.contains(o) {
            return Err(DiagnoseError::Runs(format!(
                "`{o}` is not a base option (expected one of {})",
                OPTIONS.join(", ")
            )));
        }
    }
    let mut base = start.clone();
    base.calibration = None;
    let floor = weak::floor_design(&base, &reference_values(&base, &base_free(&base)));
    let data: Vec<FoldData> = folds
        .iter()
        .enumerate()
        .map(|(k, test)| {
            let held: Vec<(Recording, Run)> = test.iter().map(|&r| runs[r].clone()).collect();
            FoldData {
                test: test.clone(),
                prep: Prepared::with_floor(&floor, &held, seed + k as u64),
            }
        })
        .collect();
    progress("structure: the design as given");
    let first = score(&base, &[], runs, &data, fits)?;
    let mut current = (base.clone(), first.clone());
    let mut selected: Vec<String> = Vec::new();
    let mut steps = Vec::new();
    let mut left: Vec<&str> = options.iter().copied().filter(|o| !is_on(&base, o)).collect();
    while !left.is_empty() {
        let mut tried = Vec::new();
        for o in &left {
            let mut names = selected.clone();
            names.push(o.to_string());
            progress(&format!("structure: + {}", names.join(" + ")));
            let d = with_option(&current.0, o).map_err(DiagnoseError::Runs)?;
            tried.push((o.to_string(), d.clone(), score(&d, &names, runs, &data, fits)?));
        }
        let (bi, _) = tried
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.2.held_out.total_cmp(&b.1.2.held_out))
            .expect("options left");
        let gain = current.1.held_out - tried[bi].2.held_out;
        let se = standard_error(&tried[bi].2.per_run);
        let kept = gain.is_finite() && gain > se;
        let best = tried[bi].0.clone();
        steps.push(Step {
            tried: tried.iter().map(|t| t.2.clone()).collect(),
            best: best.clone(),
            gain,
            gain_se: se,
            kept,
        });
        if !kept {
            break;
        }
        let (_, d, c) = tried.swap_remove(bi);
        current = (d, c);
        left.retain(|o| *o != best);
        selected.push(best);
    }
    let names = |ix: &[usize]| ix.iter().map(|&i| runs[i].0.name.clone()).collect::<Vec<_>>();
    Ok(Selection {
        folds: folds.iter().map(|f| names(f)).collect(),
        start: first,
        steps,
        selected,
        selected_score: current.1,
    })
}

/// `d` with every option of `selection` on.
pub fn apply(d: &Design, selection: &Selection) -> Result<Design, String> {
    selection
        .selected
        .iter()
        .try_fold(d.clone(), |d, o| with_option(&d, o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standard_error_is_the_sample_sd_over_root_n() {
        // 1, 2, 3: sample sd 1, SE 1/√3; a NaN (a run no fold scored) is left out.
        let se = standard_error(&[1.0, 2.0, f64::NAN, 3.0]);
        assert!((se - 1.0 / 3f64.sqrt()).abs() < 1e-12, "{se}");
        assert!(standard_error(&[1.0]).is_nan());
    }

    #[test]
    fn default_folds_are_the_two_draws_or_each_run() {
        assert_eq!(default_folds(12), vec![(0..6).collect::<Vec<_>>(), (6..12).collect()]);
        assert_eq!(default_folds(3), vec![vec![0], vec![1], vec![2]]);
    }

    #[test]
    fn every_option_turns_on_and_is_seen_on() {
        let d = Design::mcmastercarp();
        for o in OPTIONS {
            assert!(!is_on(&d, o), "{o} is on in the built-in design");
            assert!(is_on(&with_option(&d, o).unwrap(), o), "{o}");
        }
        assert!(with_option(&d, "no_such_option").is_err());
    }
}
