//! `caudal.fit` and `caudal.diagnose`: a collection's fit and its diagnosis.

use crate::*;

/// `caudal fit` on a collection: the caudal-fit/1 report (JSON) and the fitted design.
#[pyfunction]
#[pyo3(signature = (collection, design, train, test, free, max_iter, backend, window_s, shooting, drive))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal fit's arguments, one each"
)]
pub(crate) fn fit(
    py: Python<'_>,
    collection: PathBuf,
    design: &PyDesign,
    train: Vec<String>,
    test: Vec<String>,
    free: Vec<String>,
    max_iter: usize,
    backend: &str,
    window_s: f64,
    shooting: bool,
    drive: &str,
) -> PyResult<(String, PyDesign)> {
    let drive = drive_of(drive)?;
    if !(window_s.is_finite() && window_s >= 0.1) {
        return Err(PyValueError::new_err(format!(
            "window_s = {window_s}: expected at least 0.1 s"
        )));
    }
    caudal::io::run::collection(&collection).map_err(caudal_err)?;
    let d = &design.inner;
    let (backend, _) = backend_of(backend, "f64", d)?;
    let o = py
        .detach(|| {
            caudal::fit_collection(&caudal::FitRequest {
                collection: &collection,
                design: d,
                train: &train,
                test: &test,
                free: &free,
                max_iter,
                backend: &backend,
                window_s,
                shooting,
                reference: None,
                reference_design: None,
                from_s: None,
                channels: [true; 3],
                drive,
            })
        })
        .map_err(caudal_err)?;
    Ok((o.report.to_json(), PyDesign::of(o.fitted)))
}

/// A diagnosis, as `caudal diagnose` makes it; `write` writes its output directory.
#[pyclass(name = "_Diagnosed", module = "caudal", frozen)]
pub(crate) struct PyDiagnosed {
    outcome: caudal::ident::diagnose::pipeline::DiagnoseOutcome,
    what: String,
    given: Option<Arc<Discrepancy>>,
}

#[pymethods]
impl PyDiagnosed {
    /// diagnosis.json's content.
    fn json(&self) -> PyResult<String> {
        let o = &self.outcome;
        let v = caudal::report::diagnosis_report::json(
            &o.diagnosis,
            o.calibration.as_ref(),
            (&o.train_runs, &o.heldout_runs),
            o.wall_s,
        );
        Ok(v.to_string())
    }

    /// The design to carry forward (calibrated.toml's).
    fn calibrated_design(&self) -> PyDesign {
        let o = &self.outcome;
        PyDesign {
            inner: o.calibrated_design.clone(),
            // The calibration's own discrepancy, or (diagnosing) the one it was given.
            discrepancy: o
                .discrepancy
                .clone()
                .map(Arc::new)
                .or_else(|| self.given.clone()),
        }
    }

    /// Whether the diagnosis is of the runs it was calibrated on.
    #[getter]
    fn in_sample(&self) -> bool {
        self.outcome.in_sample
    }

    /// Writes caudal diagnose's output directory (new, empty, or one caudal wrote), atomically.
    fn write(&self, path: PathBuf) -> PyResult<()> {
        let files = caudal::report::diagnosis_report::directory(&self.outcome, &self.what)
            .map_err(caudal_err)?;
        let refs = files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        caudal::io::output::write_dir_atomically(&path, &refs).map_err(caudal_err)
    }
}

/// `caudal diagnose` on a collection.
#[pyfunction]
#[pyo3(signature = (collection, design, train, test, calibrate, seed, backend, max_iter, drive, progress))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal diagnose's arguments, one each"
)]
pub(crate) fn diagnose(
    py: Python<'_>,
    collection: PathBuf,
    design: &PyDesign,
    train: Vec<String>,
    test: Vec<String>,
    calibrate: bool,
    seed: u64,
    backend: &str,
    max_iter: usize,
    drive: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyDiagnosed> {
    use caudal::ident::diagnose::pipeline::{
        DiagnoseRequest, Fits, calibrates, diagnose_collection,
    };
    let drive = drive_of(drive)?;
    caudal::io::run::collection(&collection).map_err(caudal_err)?;
    let d = &design.inner;
    let backend = if calibrates(d, calibrate) {
        backend_of(backend, "f64", d)?.0
    } else {
        Backend::Cpu
    };
    let tell = |s: &str| {
        if let Some(cb) = &progress {
            // A stage's name; an exception from the callback is reported, not raised mid-way.
            Python::attach(|py| {
                if let Err(e) = cb.call1(py, (s,)) {
                    e.write_unraisable(py, None);
                }
            });
        }
    };
    let outcome = py
        .detach(|| {
            diagnose_collection(
                &DiagnoseRequest {
                    collection: &collection,
                    design: d,
                    train: &train,
                    test: &test,
                    calibrate,
                    fits: Fits {
                        backend: &backend,
                        max_iter,
                        drive,
                        parametric: true,
                    },
                    seed,
                    discrepancy: design.discrepancy.as_deref(),
                },
                &tell,
            )
        })
        .map_err(caudal_err)?;
    Ok(PyDiagnosed {
        outcome,
        what: collection.display().to_string(),
        given: design.discrepancy.clone(),
    })
}
