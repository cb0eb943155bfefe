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
    let qp = equation_error(&pb)?;
    let (theta, _, _) = output_error(
        &pb,
        &qp.theta,
        &vec![true; free.len()],
        fits.max_iter,
        fits.backend,
    )?;
    let mut fitted = pb.design_with(&theta);
    progress(&format!(
        "frozen discrepancy and null distributions on {} runs",
        all_runs.len()
    ));
    let (delta, report) = force::calibrate(&fitted, &free, all_runs, collection, seed)
        .map_err(DiagnoseError::Calibration)?;
    fitted.calibration = Some(crate::design::Calibration {
        discrepancy: "discrepancy.json".into(),
    });
    Ok((fitted, delta, report))
}

/// The discrepancy a calibrated design names.
pub fn discrepancy_of(design: &Design) -> Result<Discrepancy, DiagnoseError> {
    let Some(c) = &design.calibration else {
        return Err(DiagnoseError::NotCalibrated);
    };
    Discrepancy::load(Path::new(&c.discrepancy)).map_err(DiagnoseError::Discrepancy)
}
