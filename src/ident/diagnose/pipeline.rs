//! The diagnosis as a pipeline over a collection: its runs split and their raw noise, a
//! calibration (the parametric fit, then the frozen discrepancy and its nulls), and the
//! discrepancy a calibrated design names. `caudal diagnose` and `caudal gap-bench` run it.

use super::base_free;
use super::force::{self, CalibrationReport, Discrepancy};
use super::gap;
use crate::design::Design;
use crate::ident::fit::{FitError, Problem, equation_error, output_error};
use crate::ident::replay::{Drive, Recording};
use crate::io::run::Run;
use std::path::Path;

/// A diagnosis could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DiagnoseError {
    /// The runs or the parametric fit failed (a bad run, a split, the solver).
    #[error(transparent)]
    Fit(#[from] FitError),
    /// The discrepancy and its nulls could not be fitted.
    #[error("calibration: {0}")]
    Calibration(String),
    /// A diagnosis needs a calibrated design.
    #[error(
        "the design carries no [calibration]: calibrate first (caudal diagnose NOMINAL --out CAL)"
    )]
    NotCalibrated,
    /// The discrepancy file a calibrated design names is unreadable.
    #[error("{0}")]
    Discrepancy(String),
    /// The diagnosis itself refused its runs.
    #[error("{0}")]
    Runs(String),
}

/// How a calibration's parametric fit runs: where its replays run, its output-error
/// iterations, and what drives the replayed fin.
pub struct Fits<'a> {
    /// Where the batches run.
    pub backend: &'a crate::engine::Backend,
    /// Output-error iterations of the parametric fit.
    pub max_iter: usize,
    /// What drives the replayed fin.
    pub drive: Drive,
    /// Whether the calibration fits the design's coefficients before δ (false: δ and the nulls
    /// on the design as given, what `caudal gap-bench --ablate no-parametric-fit` measures).
    pub parametric: bool,
}

/// The runs of a collection split into training and held-out runs as `caudal fit` splits them,
/// with the raw noise of each held-out run's x, y and ψ.
#[allow(
    clippy::type_complexity,
    reason = "the two halves of the split and the noise"
)]
pub fn load_split(
    collection: &Path,
    train: &[String],
    test: &[String],
) -> Result<(Vec<(Recording, Run)>, Vec<(Recording, Run)>, Vec<[f64; 3]>), DiagnoseError> {
    let (tr, ho) = crate::ident::fit::split_collection(collection, train, test, "a diagnosis")?;
    let noise = ho.iter().map(|(rec, run)| raw_noise(rec, run)).collect();
    Ok((tr, ho, noise))
}

fn raw_noise(rec: &Recording, run: &Run) -> [f64; 3] {
    let col = |c: &str| {
        run.kinematics
            .column(c)
            .map(|v| v.to_vec())
            .unwrap_or_default()
    };
    [
        gap::raw_noise(&col("x_m"), rec.period_s),
        gap::raw_noise(&col("y_m"), rec.period_s),
        gap::raw_noise(&col("psi_rad"), rec.period_s),
    ]
}

/// A calibration: the parametric fit of `design` on `fit_runs` (equation error, then output
/// error, as `caudal fit`), then the frozen discrepancy and nulls on `all_runs`, each with its
/// collection in `collection` (all 0 for one). The calibrated design (its `[calibration]`
/// naming `discrepancy.json`), the discrepancy and its report.
pub fn calibration_of(
    design: &Design,
    fit_runs: &[(Recording, Run)],
    all_runs: &[(Recording, Run)],
    collection: &[usize],
    fits: &Fits,
    seed: u64,
    progress: &dyn Fn(&str),
) -> Result<(Design, Discrepancy, CalibrationReport), DiagnoseError> {
    let mut base = design.clone();
    base.calibration = None;
    let free = base_free(&base);
    let recs: Vec<Recording> = fit_runs.iter().map(|(r, _)| r.clone()).collect();
    let mut pb = Problem::new(&base, &free, &recs)?;
    pb.drive = fits.drive;
    progress(&format!(
        "parametric fit of {} ({} coefficients) on {} runs",
        base.name,
        free.len(),
        recs.len()
    ));
    let theta = if fits.parametric {
        let qp = equation_error(&pb)?;
        output_error(
            &pb,
            &qp.theta,
            &vec![true; free.len()],
            fits.max_iter,
            fits.backend,
        )?
        .0
    } else {
        pb.start()
    };
    let mut fitted = pb.design_with(&theta);
    progress(&format!(
        "frozen discrepancy and null distributions on {} runs ({})",
        all_runs.len(),
        super::select::NullFolds::of(collection).words()
    ));
    let floor = reference_values(&base, &free);
    let (delta, report) = force::calibrate(&fitted, &free, &floor, all_runs, collection, seed)
        .map_err(DiagnoseError::Calibration)?;
    fitted.calibration = Some(crate::design::Calibration {
        discrepancy: "discrepancy.json".into(),
    });
    Ok((fitted, delta, report))
}

/// The values of `free` on `design` (the noise floor's reference, [`Discrepancy::floor`]).
pub fn reference_values(design: &Design, free: &[String]) -> Vec<(String, f64)> {
    free.iter()
        .filter_map(|k| {
            let v = crate::design::keys::key(k).ok()?.get(design)?;
            Some((k.clone(), v))
        })
        .collect()
}

/// The discrepancy a calibrated design names.
pub fn discrepancy_of(design: &Design) -> Result<Discrepancy, DiagnoseError> {
    let Some(c) = &design.calibration else {
        return Err(DiagnoseError::NotCalibrated);
    };
    Discrepancy::load(Path::new(&c.discrepancy)).map_err(DiagnoseError::Discrepancy)
}

/// What a diagnosis of one collection is asked: `caudal diagnose`'s arguments.
pub struct DiagnoseRequest<'a> {
    /// The collection (a folder of swimmer-run/1 runs).
    pub collection: &'a Path,
    /// The design: calibrated (its `[calibration]` names a discrepancy) to diagnose, or not, to
    /// calibrate on this collection.
    pub design: &'a Design,
    /// Training runs (names); empty: all but the held-out ones.
    pub train: &'a [String],
    /// Held-out runs (names); empty: the last run.
    pub test: &'a [String],
    /// Calibrate on this collection even when the design carries a calibration.
    pub calibrate: bool,
    /// How a calibration's parametric fit runs (unused when the design is calibrated).
    pub fits: Fits<'a>,
    /// Seed of the bootstrap resamples and nulls.
    pub seed: u64,
    /// The calibrated design's discrepancy, when the caller holds it (a calibration made in
    /// this process); `None` reads the file the design's `[calibration]` names.
    pub discrepancy: Option<&'a Discrepancy>,
}

impl DiagnoseRequest<'_> {
    /// Whether the request calibrates (and so runs the parametric fit on `fits.backend`).
    pub fn calibrates(&self) -> bool {
        calibrates(self.design, self.calibrate)
    }
}

/// Whether a diagnosis from `design` calibrates (`calibrate`, or a design without one).
pub fn calibrates(design: &Design, calibrate: bool) -> bool {
    calibrate || design.calibration.is_none()
}

/// A diagnosis of a collection with what its output directory needs.
pub struct DiagnoseOutcome {
    /// The diagnosis.
    pub diagnosis: force::Diagnosis,
    /// The calibration's report, when this diagnosis calibrated.
    pub calibration: Option<CalibrationReport>,
    /// The discrepancy fitted, when this diagnosis calibrated (`discrepancy.json`).
    pub discrepancy: Option<Discrepancy>,
    /// The design to carry forward (`calibrated.toml`): the calibration when this diagnosis
    /// calibrated, else the calibrated design with the chosen effects fitted; named
    /// `<design>-calibrated`.
    pub calibrated_design: Design,
    /// Whether the diagnosis is of the runs it was calibrated on.
    pub in_sample: bool,
    /// The training runs.
    pub train_runs: Vec<String>,
    /// The held-out runs.
    pub heldout_runs: Vec<String>,
    /// The held-out recordings (for the overlay).
    pub heldout: Vec<Recording>,
    /// Wall time (s).
    pub wall_s: f64,
}

/// The diagnosis `req` asks for; `progress` is told each stage.
pub fn diagnose_collection(
    req: &DiagnoseRequest,
    progress: &dyn Fn(&str),
) -> Result<DiagnoseOutcome, DiagnoseError> {
    let t0 = std::time::Instant::now();
    let (tr, ho, noise) = load_split(req.collection, req.train, req.test)?;
    let calibrating = req.calibrates();
    let (cal, delta, report) = if calibrating {
        let all: Vec<(Recording, Run)> = tr.iter().chain(&ho).cloned().collect();
        let (d, delta, report) = calibration_of(
            req.design,
            &tr,
            &all,
            &vec![0; all.len()],
            &req.fits,
            req.seed,
            progress,
        )?;
        (d, delta, Some(report))
    } else {
        let delta = match req.discrepancy {
            Some(d) if req.design.calibration.is_some() => d.clone(),
            _ => discrepancy_of(req.design)?,
        };
        (req.design.clone(), delta, None)
    };
    progress("force-domain diagnosis");
    let opts = force::Options {
        seed: req.seed,
        ..force::Options::default()
    };
    let mut diagnosis =
        force::diagnose(&cal, &delta, &tr, &ho, &noise, opts).map_err(DiagnoseError::Runs)?;
    if calibrating {
        diagnosis.verdict.words = format!(
            "calibrated on these runs (the diagnosis below is in-sample): {}",
            diagnosis.verdict.words
        );
    }
    let mut calibrated_design = if calibrating {
        cal
    } else {
        diagnosis.calibrated.clone()
    };
    calibrated_design.name = format!(
        "{}-calibrated",
        req.design.name.trim_end_matches("-calibrated")
    );
    let names = |r: &[(Recording, Run)]| r.iter().map(|r| r.0.name.clone()).collect::<Vec<_>>();
    Ok(DiagnoseOutcome {
        train_runs: names(&tr),
        heldout_runs: names(&ho),
        heldout: ho.into_iter().map(|(r, _)| r).collect(),
        diagnosis,
        calibration: report,
        discrepancy: calibrating.then_some(delta),
        calibrated_design,
        in_sample: calibrating,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
