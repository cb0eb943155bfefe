//! The gap-bench run end to end: nominal collections drawn from the tank and calibrated on,
//! cases of every kind drawn and diagnosed blind from that calibration (training on runs 1-4,
//! holding out 5-6), and their outcomes scored ([`super::gap_bench`] draws and scores;
//! `report::gap_bench` writes what a person reads; `caudal gap-bench` parses and prints).

use super::gap_bench::{self as gb, CameraScale, Label, Outcome, Scores};
use crate::design::Design;
use crate::engine::Backend;
use crate::ident::diagnose::calibration::{CalibrationReport, Discrepancy};
use crate::ident::diagnose::force::{self, Diagnosis, Options};
use crate::ident::diagnose::pipeline::{DiagnoseError, Fits, calibration_of, load_split};
use crate::ident::replay::{Drive, Recording};
use crate::io::rng::Rng;
use crate::io::run::Run;
use crate::truth::{Case, GenerateError};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Nominal collections the bench calibrates on by default: each a fold of the calibration's
/// null, so the null spans other pilots' and draws' effect-free runs, not only resamples of
/// one.
pub const NOMINAL_DRAWS: usize = 8;

/// A part of the diagnosis the bench can remove, to measure what it is worth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ablation {
    /// δ refitted on each case's training runs.
    RefitDelta,
    /// No δ.
    NoDelta,
    /// One forward selection instead of stability selection.
    NoStability,
    /// The calibration keeps the design's coefficients (δ and the nulls as usual).
    NoParametricFit,
}

impl std::str::FromStr for Ablation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "refit-delta" => Ok(Self::RefitDelta),
            "no-delta" => Ok(Self::NoDelta),
            "no-stability" => Ok(Self::NoStability),
            "no-parametric-fit" => Ok(Self::NoParametricFit),
            other => Err(format!(
                "{other}: expected one of refit-delta, no-delta, no-stability, no-parametric-fit"
            )),
        }
    }
}

impl Ablation {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::RefitDelta => "refit-delta",
            Self::NoDelta => "no-delta",
            Self::NoStability => "no-stability",
            Self::NoParametricFit => "no-parametric-fit",
        }
    }
}

/// How to run the bench.
pub struct Settings<'a> {
    /// Cases to draw and diagnose.
    pub cases: usize,
    /// Seed of the cases' effects, magnitudes, pilots and noise.
    pub seed: u64,
    /// Nominal collections to calibrate on (2 to 32).
    pub nominal_draws: usize,
    /// The part removed, if any.
    pub ablate: Option<Ablation>,
    /// The parametric fit's backend.
    pub backend: &'a Backend,
    /// The parametric fit's iterations.
    pub max_iter: usize,
    /// What drives the replayed fin.
    pub drive: Drive,
    /// Keep each case's diagnosis (with its held-out recordings) in [`CaseResult::kept`].
    pub keep_diagnoses: bool,
    /// Keep each case's run files in [`CaseResult::kept`].
    pub keep_cases: bool,
}

/// What went wrong running the bench.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// Bad settings.
    #[error("gap-bench: {0}")]
    Settings(String),
    /// The scratch directory or a case's files.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The tank could not record a case (other than a swimmer leaving it, which is drawn
    /// again).
    #[error(transparent)]
    Generate(#[from] GenerateError),
    /// A run could not be read back.
    #[error(transparent)]
    Run(#[from] crate::io::run::RunError),
    /// Calibrating or loading a case.
    #[error(transparent)]
    Diagnose(#[from] DiagnoseError),
    /// A case's diagnosis.
    #[error("case {case}: {message}")]
    Case {
        /// The case (1-based).
        case: usize,
        /// What failed.
        message: String,
    },
    /// No draw of a case kept the swimmer in the tank.
    #[error("gap-bench: no draw of the case kept the swimmer in the tank (the last: {0})")]
    LeftTheTank(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One case's outcome.
pub struct CaseResult {
    /// Its kind (`none`, `one`, `two`, `parameters`, `outside`).
    pub kind: &'static str,
    /// What was withheld, in words.
    pub withheld: String,
    /// The effects the tank had on.
    pub labels: Vec<Label>,
    /// The effect's path difference over the position noise.
    pub signal_over_noise: f64,
    /// Its scoring.
    pub outcome: Outcome,
    /// Its diagnosis.
    pub diagnosis: Diagnosis,
    /// Seconds the diagnosis took.
    pub diagnosis_s: f64,
    /// The pilot's reaction time (s) and irregularity.
    pub pilot: (f64, f64),
    /// What the settings asked to keep.
    pub kept: Option<Kept>,
}

/// A case's files and diagnosis inputs, kept to be looked at or diagnosed again by hand.
pub struct Kept {
    /// Its run files (relative path, bytes), with `keep_cases`.
    pub files: Vec<(String, Vec<u8>)>,
    /// Its held-out recordings, for the diagnosis' report.
    pub heldout: Vec<Recording>,
    /// The training and held-out run names.
    pub names: (Vec<String>, Vec<String>),
}

/// The bench's results.
pub struct Bench {
    /// The calibrated design every case was diagnosed from.
    pub calibrated: Design,
    /// Its discrepancy.
    pub delta: Discrepancy,
    /// The calibration's report.
    pub calibration: CalibrationReport,
    /// Every case, in order.
    pub cases: Vec<CaseResult>,
    /// The scores.
    pub scores: Scores,
    /// Seconds in all.
    pub wall_s: f64,
    /// Whether the calibration is to be kept beside the cases (`keep_cases`).
    pub keep_calibration: bool,
}

/// A scratch directory the bench made, removed with everything in it when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn write_case(case: &Case, dir: &Path, fault: Option<CameraScale>) -> Result<(), BenchError> {
    for (name, bytes) in crate::truth::generate(case, case.seed)? {
        let p = dir.join(&name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        std::fs::write(&p, bytes).map_err(io(&p))?;
    }
    if let Some(f) = fault {
        for run in crate::io::run::collection(dir)? {
            let mut r = Run::load(&run)?;
            gb::scale_lengths(&mut r.kinematics, f.0);
            let p = run.join("kinematics.csv");
            std::fs::write(&p, r.kinematics.to_csv()).map_err(io(&p))?;
        }
    }
    Ok(())
}

/// A six-run case of `effects` recorded into `dir`; a case whose swimmer would leave the tank
/// is drawn again (new pilot and starts).
fn draw(
    design: &Design,
    rng: &mut Rng,
    effects: &crate::truth::loads::TankEffects,
    fault: Option<CameraScale>,
    dir: &Path,
) -> Result<Case, BenchError> {
    let mut last = String::new();
    for _ in 0..12 {
        let c = gb::six_run_case(design, effects.clone(), rng);
        match write_case(&c, dir, fault) {
            Ok(()) => return Ok(c),
            Err(BenchError::Generate(e @ GenerateError::Run(_))) => {
                last = e.to_string();
                if dir.exists() {
                    std::fs::remove_dir_all(dir).map_err(io(dir))?;
                }
            }
            Err(e) => return Err(e),
        }
    }
    Err(BenchError::LeftTheTank(last))
}

/// Runs the bench; `log` gets a line as each stage and case finishes.
pub fn run(s: &Settings, log: &dyn Fn(&str)) -> Result<Bench, BenchError> {
    if !(2..=32).contains(&s.nominal_draws) {
        return Err(BenchError::Settings(format!(
            "--nominal-draws {}: expected 2 to 32",
            s.nominal_draws
        )));
    }
    let opts = Options {
        refit_delta: s.ablate == Some(Ablation::RefitDelta),
        no_delta: s.ablate == Some(Ablation::NoDelta),
        no_stability: s.ablate == Some(Ablation::NoStability),
        ..Options::default()
    };
    let design = Design::mcmastercarp();
    let t0 = Instant::now();
    let scratch = std::env::temp_dir().join(format!("caudal-gap-bench-{}", std::process::id()));
    if scratch.exists() {
        return Err(BenchError::Settings(format!(
            "{} exists: another gap-bench of this process id is running, or left it",
            scratch.display()
        )));
    }
    std::fs::create_dir_all(&scratch).map_err(io(&scratch))?;
    let scratch = Scratch(scratch);
    let mut rng = Rng::new(s.seed);
    let fits = Fits {
        backend: s.backend,
        max_iter: s.max_iter,
        drive: s.drive,
        parametric: s.ablate != Some(Ablation::NoParametricFit),
    };
    let mut nominal: Vec<(Recording, Run)> = Vec::new();
    let mut collection = Vec::new();
    for k in 0..s.nominal_draws {
        let dir = scratch.0.join(format!("nominal-{}", k + 1));
        draw(&design, &mut rng, &Default::default(), None, &dir)?;
        let (mut a, b, _) = load_split(&dir, &[], &[])?;
        a.extend(b);
        for (r, _) in a.iter_mut() {
            r.name = format!("nominal-{}/{}", k + 1, r.name);
        }
        collection.extend(std::iter::repeat_n(k, a.len()));
        nominal.extend(a);
    }
    log(&format!(
        "[{:6.1} s] calibrating on {} nominal collections ({} runs)",
        t0.elapsed().as_secs_f64(),
        s.nominal_draws,
        nominal.len()
    ));
    let (calibrated, delta, calibration) = calibration_of(
        &design,
        &nominal,
        &nominal,
        &collection,
        &fits,
        s.seed,
        &|_| {},
    )?;
    let train: Vec<String> = (1..=4).map(|i| format!("run-{i:02}")).collect();
    let test: Vec<String> = (5..=6).map(|i| format!("run-{i:02}")).collect();
    let mut cases = Vec::new();
    for i in 0..s.cases {
        let kind = gb::PATTERN[i % gb::PATTERN.len()];
        let (labels, effects, fault, withheld) = gb::draw_kind(kind, &mut rng);
        let dir = scratch.0.join(format!("case-{:03}", i + 1));
        let case = draw(&design, &mut rng, &effects, fault, &dir)?;
        let snr = gb::signal_over_noise(&case);
        let td = Instant::now();
        let (tr, ho, noise) = load_split(&dir, &train, &test)?;
        let d = force::diagnose(&calibrated, &delta, &tr, &ho, &noise, opts).map_err(|m| {
            BenchError::Case {
                case: i + 1,
                message: m,
            }
        })?;
        let diagnosis_s = td.elapsed().as_secs_f64();
        let outcome = Outcome {
            kind: kind.into(),
            truth: labels.iter().map(|l| l.name.to_string()).collect(),
            verdict: d.verdict.kind.into(),
            predicted: d.verdict.effects.clone(),
        };
        log(&format!(
            "[{:6.1} s] case {}/{} ({kind}: {withheld}; signal {snr:.0}x noise): verdict {} {:?}{}",
            t0.elapsed().as_secs_f64(),
            i + 1,
            s.cases,
            d.verdict.kind,
            d.verdict.effects,
            if gb::exact(&outcome) { "" } else { "  MISSED" }
        ));
        let kept = if s.keep_cases || s.keep_diagnoses {
            let mut files = Vec::new();
            if s.keep_cases {
                for rel in crate::io::output::files_under(&dir).map_err(|e| BenchError::Io {
                    path: dir.clone(),
                    source: std::io::Error::other(e.to_string()),
                })? {
                    let p = dir.join(&rel);
                    files.push((rel, std::fs::read(&p).map_err(io(&p))?));
                }
            }
            let names =
                |r: &[(Recording, Run)]| r.iter().map(|r| r.0.name.clone()).collect::<Vec<_>>();
            Some(Kept {
                files,
                heldout: ho.iter().map(|(r, _)| r.clone()).collect(),
                names: (names(&tr), names(&ho)),
            })
        } else {
            None
        };
        cases.push(CaseResult {
            kind,
            withheld,
            labels,
            signal_over_noise: snr,
            outcome,
            diagnosis: d,
            diagnosis_s,
            pilot: (case.pilot.reaction_s, case.pilot.irregularity),
            kept,
        });
    }
    let outcomes: Vec<Outcome> = cases.iter().map(|c| c.outcome.clone()).collect();
    Ok(Bench {
        calibrated,
        delta,
        calibration,
        cases,
        scores: gb::score(&outcomes),
        wall_s: t0.elapsed().as_secs_f64(),
        keep_calibration: s.keep_cases,
    })
}

impl Bench {
    /// The share of cases whose verdict and effect set were exactly right.
    pub fn accuracy(&self) -> f64 {
        self.scores.exact as f64 / self.scores.cases.max(1) as f64
    }
}
