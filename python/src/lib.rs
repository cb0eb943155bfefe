//! `caudal._caudal`: the compiled half of the `caudal` Python package, a thin layer over the
//! Rust library (no physics here). Designs, runs and batches cross as Python objects and numpy
//! arrays; structured reports (a fit, a diagnosis, an inspection) cross as the JSON the
//! command line writes, which `caudal/__init__.py` turns into Python objects. Long work
//! (batches, fits, diagnoses) runs with the interpreter detached, so other Python threads go
//! on; a progress callback is called back attached, at most ten times a second.

use caudal::design::Design;
use caudal::engine::simulate::SimRequest;
use caudal::engine::{Backend, BackendChoice, BatchConfig};
use caudal::ident::diagnose::force::Discrepancy;
use caudal::io::run::{Kinematics, Run, RunMeta};
use caudal::model::swimmer::Mode;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

create_exception!(
    caudal,
    CaudalError,
    PyException,
    "An error caudal reports: a bad file (named, with its line or key), a bad argument, a failed solve."
);
create_exception!(
    caudal,
    DivergedError,
    CaudalError,
    "A simulation left the model's domain (its state diverged); the message says where and why."
);

/// An error's message with its causes, as the command line prints it.
fn message(e: &dyn std::error::Error) -> String {
    let mut m = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let t = s.to_string();
        if !m.contains(&t) {
            m = format!("{m}: {t}");
        }
        source = s.source();
    }
    m
}

fn caudal_err(e: impl std::error::Error) -> PyErr {
    CaudalError::new_err(message(&e))
}

fn design_err(e: caudal::DesignError) -> PyErr {
    match &e {
        caudal::DesignError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message(&e))
        }
        _ => caudal_err(e),
    }
}

fn key_err(e: caudal::design::keys::KeyError) -> PyErr {
    PyKeyError::new_err(e.to_string())
}

/// A JSON text as Python objects (`json.loads`).
fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

fn backend_of(name: &str, design: &Design) -> PyResult<(Backend, String)> {
    let choice: BackendChoice = name.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "backend = {name:?}: expected one of {}",
            BackendChoice::ALL
                .map(|b| format!("{:?}", b.name()))
                .join(", ")
        ))
    })?;
    Backend::select_for(choice, &design.swimmer().transmission).map_err(caudal_err)
}

/// A progress callback called from the batch's worker threads: attached to the interpreter,
/// at most ten times a second and at the end; the first exception it raises is kept.
struct Progress {
    callback: Option<Py<PyAny>>,
    last: Mutex<(std::time::Instant, Option<PyErr>)>,
}

impl Progress {
    fn new(callback: Option<Py<PyAny>>) -> Self {
        let long_ago = std::time::Instant::now() - std::time::Duration::from_secs(1);
        Progress {
            callback,
            last: Mutex::new((long_ago, None)),
        }
    }

    fn tell(&self, done: usize, total: usize) {
        let Some(cb) = &self.callback else {
            return;
        };
        let mut last = self
            .last
            .lock()
            .expect("the progress lock is never poisoned");
        if last.1.is_some() || (done < total && last.0.elapsed().as_secs_f64() < 0.1) {
            return;
        }
        last.0 = std::time::Instant::now();
        if let Err(e) = Python::attach(|py| cb.call1(py, (done, total)).map(drop)) {
            last.1 = Some(e);
        }
    }

    fn finish(self) -> PyResult<()> {
        match self
            .last
            .into_inner()
            .expect("the progress lock is never poisoned")
            .1
        {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// A swimmer design (caudal-design/1): the built-in prototype, a design file, or either with
/// keys replaced. Immutable: `replace` returns a new design.
#[pyclass(name = "Design", module = "caudal", frozen)]
#[derive(Clone)]
struct PyDesign {
    inner: Design,
    /// A calibration's discrepancy, held with the calibrated design it was made for (its
    /// `[calibration]` names the file `write` puts beside it).
    discrepancy: Option<Arc<Discrepancy>>,
}

impl PyDesign {
    fn of(inner: Design) -> Self {
        PyDesign {
            inner,
            discrepancy: None,
        }
    }
}

#[pymethods]
impl PyDesign {
    /// A built-in design by name (`mcmastercarp`, the thesis' prototype).
    #[staticmethod]
    #[pyo3(signature = (name = "mcmastercarp"))]
    fn builtin(name: &str) -> PyResult<Self> {
        match name {
            "mcmastercarp" => Ok(PyDesign::of(Design::mcmastercarp())),
            _ => Err(PyKeyError::new_err(format!(
                "no built-in design {name:?}: the built-in design is \"mcmastercarp\""
            ))),
        }
    }

    /// A design file (TOML), its `base` resolved, validated.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(PyDesign::of(
            caudal::load_design(&path).map_err(design_err)?,
        ))
    }

    /// A design from TOML text (a `base` path is taken from the working directory).
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Self> {
        let origin = Path::new(origin);
        let d = Design::parse(text, origin).map_err(design_err)?;
        d.validate(origin).map_err(design_err)?;
        Ok(PyDesign::of(d))
    }

    /// A copy with design keys set (`replace(**{"caudal_fin.aspect_ratio": 9.0})`), validated.
    #[pyo3(signature = (**values))]
    fn replace(&self, values: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut d = self.inner.clone();
        let mut given = Vec::new();
        if let Some(values) = values {
            for (k, v) in values.iter() {
                let name: String = k.extract()?;
                let v: f64 = v.extract().map_err(|_| {
                    PyValueError::new_err(format!("{name}: expected a number, got {v}"))
                })?;
                caudal::key(&name)
                    .map_err(key_err)?
                    .set(&mut d, v)
                    .map_err(key_err)?;
                given.push(name);
            }
        }
        d.validate(Path::new(&format!(
            "<Design.replace({})>",
            given.join(", ")
        )))
        .map_err(|e| PyValueError::new_err(message(&e)))?;
        Ok(PyDesign {
            inner: d,
            discrepancy: self.discrepancy.clone(),
        })
    }

    /// The value of a design key.
    fn __getitem__(&self, key: &str) -> PyResult<f64> {
        let k = caudal::key(key).map_err(key_err)?;
        k.get(&self.inner)
            .ok_or_else(|| key_err(caudal::design::keys::KeyError::Absent(key.to_string())))
    }

    /// The design's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The derived quantities `caudal inspect --json` prints (masses, added masses, fin
    /// planforms, stability margins), as a dict.
    fn inspect<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.inspect()).map_err(caudal_err)?;
        from_json(py, &text)
    }

    /// The design as a complete caudal-design/1 file.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    fn __repr__(&self) -> String {
        format!("caudal.Design({:?})", self.inner.name)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner.to_toml() == other.inner.to_toml()
    }
}

/// Every numeric design key, as `caudal keys --json` lists them: a list of dicts with `key`,
/// `unit`, `lower`, `upper`, `lower_open`, `narrowed_by_other_keys`, `default`,
/// `default_source` and `meaning`.
#[pyfunction]
fn keys(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    from_json(py, &caudal::design::keys::registry_json().to_string())
}

/// A swimmer-run/1 run: its metadata (`run.toml`) and kinematics (`kinematics.csv`).
#[pyclass(name = "Run", module = "caudal", frozen)]
struct PyRun {
    inner: Run,
    /// A simulated run's `summary.json` (steady speed, Strouhal number, efficiency, ...).
    summary: Option<String>,
}

#[pymethods]
impl PyRun {
    /// A run from its metadata (the keys of `run.toml`: `name` and `frame_rate_hz` at
    /// least; `format` is swimmer-run/1) and kinematics (a column name to equal-length 1-D float arrays, `t_s` first),
    /// checked as a run read from disk is.
    #[new]
    fn new(meta: &Bound<'_, PyDict>, kinematics: &Bound<'_, PyDict>) -> PyResult<Self> {
        let json = meta
            .py()
            .import("json")?
            .call_method1("dumps", (meta,))?
            .extract::<String>()?;
        let mut table: toml::Table = serde_json::from_str(&json)
            .map_err(|e| PyValueError::new_err(format!("Run meta: {e}")))?;
        table
            .entry("format")
            .or_insert_with(|| toml::Value::String(caudal::io::run::FORMAT.into()));
        let text =
            toml::to_string(&table).map_err(|e| PyValueError::new_err(format!("Run meta: {e}")))?;
        let meta = RunMeta::parse(&text, Path::new("<Run meta>")).map_err(caudal_err)?;
        let mut columns = Vec::new();
        for (k, v) in kinematics.iter() {
            let name: String = k.extract()?;
            let values: PyReadonlyArray1<f64> = v.extract().map_err(|_| {
                PyValueError::new_err(format!(
                    "Run kinematics {name:?}: expected a 1-D float array"
                ))
            })?;
            columns.push((name, values.as_array().to_vec()));
        }
        // The columns are checked by writing and reading them as kinematics.csv.
        let csv = Kinematics { columns }.to_csv();
        let kinematics =
            Kinematics::parse(&csv, Path::new("<Run kinematics>")).map_err(caudal_err)?;
        Ok(PyRun {
            inner: Run { meta, kinematics },
            summary: None,
        })
    }

    /// The run's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.meta.name.clone()
    }

    /// The metadata (`run.toml`'s keys) as a dict.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let table: toml::Table = toml::from_str(&self.inner.meta.to_toml())
            .map_err(|e| CaudalError::new_err(e.to_string()))?;
        from_json(py, &serde_json::to_string(&table).map_err(caudal_err)?)
    }

    /// A simulated run's summary (what `caudal simulate` writes as summary.json) as a dict;
    /// None for a run read from disk or built from arrays.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.summary
            .as_deref()
            .map(|s| from_json(py, s))
            .transpose()
    }

    /// The kinematics: column name to a float64 array, in the file's order.
    #[getter]
    fn kinematics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in &self.inner.kinematics.columns {
            d.set_item(name, v.clone().into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The kinematics as a pandas DataFrame (pandas must be installed).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas")?;
        pandas.call_method1("DataFrame", (self.kinematics(py)?,))
    }

    /// Writes the run to the directory `path` (new, empty, or a run caudal wrote), atomically.
    fn write(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path, &[]).map_err(caudal_err)
    }

    fn __len__(&self) -> usize {
        self.inner.kinematics.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "caudal.Run({:?}, {} frames at {} Hz)",
            self.inner.meta.name,
            self.inner.kinematics.len(),
            self.inner.meta.frame_rate_hz
        )
    }
}

/// Reads a swimmer-run/1 run directory.
#[pyfunction]
fn read_run(path: PathBuf) -> PyResult<PyRun> {
    Ok(PyRun {
        inner: Run::load(&path).map_err(caudal_err)?,
        summary: None,
    })
}

/// One design swum from rest, as `caudal simulate` swims it, with its summary.
#[pyfunction]
#[pyo3(signature = (design, freq_hz, amp_deg, bias_deg, duration_s, dt_s, frame_rate_hz, planar, heading_deg, name))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal simulate's arguments, one each"
)]
fn simulate(
    py: Python<'_>,
    design: &PyDesign,
    freq_hz: Option<f64>,
    amp_deg: Option<f64>,
    bias_deg: Option<f64>,
    duration_s: f64,
    dt_s: f64,
    frame_rate_hz: f64,
    planar: bool,
    heading_deg: f64,
    name: &str,
) -> PyResult<PyRun> {
    let d = &design.inner;
    let cfg = SimRequest {
        freq_hz,
        amp_deg,
        bias_deg,
        duration_s,
        dt_s,
        frame_rate_hz,
        mode: if planar { Mode::Planar } else { Mode::SixDof },
        heading_deg,
    }
    .config(d)
    .map_err(PyValueError::new_err)?;
    let (run, summary) = py.detach(|| {
        let sw = d.swimmer();
        let tr = caudal::simulate(&sw, &cfg);
        let summary = caudal::summarize(d, &sw, &cfg, &tr);
        let run = caudal::engine::record::to_run(d, &sw, &cfg, &tr, name);
        (run, summary)
    });
    if let Some(f) = &summary.failure {
        return Err(DivergedError::new_err(format!(
            "the simulation of {} stopped: {f}",
            summary.design
        )));
    }
    Ok(PyRun {
        inner: run,
        summary: Some(serde_json::to_string(&summary).map_err(caudal_err)?),
    })
}

/// Metric columns of a batch, in `results.csv`'s order.
#[pyfunction]
fn metric_columns() -> Vec<&'static str> {
    caudal::sweep::METRIC_COLUMNS.to_vec()
}

/// The results rows as columns: index, each axis, each metric (NaN where undefined), steady,
/// diverged (the reason, empty where it did not).
fn columns<'py>(
    py: Python<'py>,
    rows: &[caudal::sweep::Row],
    axes: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let index: Vec<i64> = rows.iter().map(|r| r.index as i64).collect();
    d.set_item("index", index.into_pyarray(py))?;
    for (a, name) in axes.iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| r.point[a]).collect();
        d.set_item(name, v.into_pyarray(py))?;
    }
    for (m, name) in caudal::sweep::METRIC_COLUMNS.iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r.values[m].unwrap_or(f64::NAN))
            .collect();
        d.set_item(*name, v.into_pyarray(py))?;
    }
    let steady: Vec<bool> = rows.iter().map(|r| r.steady).collect();
    d.set_item("steady", PyArray1::from_vec(py, steady))?;
    let diverged: Vec<String> = rows
        .iter()
        .map(|r| r.failure.clone().unwrap_or_default())
        .collect();
    d.set_item("diverged", PyList::new(py, diverged)?)?;
    Ok(d)
}

/// Designs swum from rest with their own commands as one batch, as a sweep's instances are:
/// the results columns and the backend's line.
#[pyfunction]
#[pyo3(signature = (designs, duration_s, dt_s, planar, backend, progress))]
fn batch<'py>(
    py: Python<'py>,
    designs: Vec<PyRef<'py, PyDesign>>,
    duration_s: f64,
    dt_s: f64,
    planar: bool,
    backend: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, String)> {
    let designs: Vec<Design> = designs.iter().map(|d| d.inner.clone()).collect();
    let Some(first) = designs.first() else {
        return Err(PyValueError::new_err("batch: no designs"));
    };
    for (name, v, lo, hi) in [
        ("duration_s", duration_s, 1e-3, 1e5),
        ("dt_s", dt_s, 1e-6, 0.1),
    ] {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            return Err(PyValueError::new_err(format!(
                "{name} = {v}: expected {lo} to {hi} s"
            )));
        }
    }
    let (backend, line) = backend_of(backend, first)?;
    let cfg = BatchConfig {
        mode: if planar { Mode::Planar } else { Mode::SixDof },
        dt_s,
        duration_s,
    };
    let points = (0..designs.len()).map(|i| (i, Vec::new())).collect();
    let progress = Progress::new(progress);
    let rows = py.detach(|| {
        caudal::sweep::run_designs("batch", &designs, points, &cfg, &backend, &|done, total| {
            progress.tell(done, total)
        })
    });
    progress.finish()?;
    let rows = rows.map_err(caudal_err)?;
    Ok((columns(py, &rows, &[])?, line))
}

/// A sweep file (or the built-in sweep when `path` is None) run as one batch: its axes, the
/// results columns, and the backend's line.
#[pyfunction]
#[pyo3(signature = (path, text, backend, progress))]
fn sweep<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<&str>,
    backend: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Vec<String>, Bound<'py, PyDict>, String)> {
    let sw = match text {
        Some(t) => caudal::sweep::Sweep::parse(t, Path::new("<sweep text>")),
        None => caudal::sweep::Sweep::load(path.as_deref()),
    }
    .map_err(|e| match &e {
        caudal::sweep::SweepError::Io { source, .. }
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(message(&e))
        }
        _ => caudal_err(e),
    })?;
    let (backend, line) = backend_of(backend, &sw.base)?;
    let which: Vec<usize> = (0..sw.len()).collect();
    let progress = Progress::new(progress);
    let rows = py.detach(|| {
        caudal::sweep::run(&sw, &which, &backend, &|done, total| {
            progress.tell(done, total)
        })
    });
    progress.finish()?;
    let rows = rows.map_err(caudal_err)?;
    let axes: Vec<String> = sw.axes.iter().map(|(k, _)| k.clone()).collect();
    let cols = columns(py, &rows, &axes)?;
    Ok((axes, cols, line))
}

/// `caudal fit` on a collection: the caudal-fit/1 report (JSON) and the fitted design.
#[pyfunction]
#[pyo3(signature = (collection, design, train, test, free, max_iter, backend, window_s, shooting, drive))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal fit's arguments, one each"
)]
fn fit(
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
    let drive: caudal::ident::replay::Drive = drive.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "drive = {drive:?}: expected one of \"fin\", \"tail-plate\", \"commands\""
        ))
    })?;
    if !(window_s.is_finite() && window_s >= 0.1) {
        return Err(PyValueError::new_err(format!(
            "window_s = {window_s}: expected at least 0.1 s"
        )));
    }
    caudal::io::run::collection(&collection).map_err(|e| match &e {
        caudal::io::run::RunError::Io { source, .. }
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            PyFileNotFoundError::new_err(message(&e))
        }
        _ => caudal_err(e),
    })?;
    let d = &design.inner;
    let (backend, _) = backend_of(backend, d)?;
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
struct PyDiagnosed {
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
fn diagnose(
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
    let drive: caudal::ident::replay::Drive = drive.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "drive = {drive:?}: expected one of \"fin\", \"tail-plate\", \"commands\""
        ))
    })?;
    caudal::io::run::collection(&collection).map_err(caudal_err)?;
    let d = &design.inner;
    let backend = if calibrates(d, calibrate) {
        backend_of(backend, d)?.0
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

/// The compiled module.
#[pymodule]
fn _caudal(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CaudalError", py.get_type::<CaudalError>())?;
    m.add("DivergedError", py.get_type::<DivergedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyDesign>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyDiagnosed>()?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add_function(wrap_pyfunction!(read_run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(metric_columns, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose, m)?)?;
    Ok(())
}
