//! `caudal._caudal`: the compiled half of the `caudal` Python package, a thin layer over the
//! Rust library (no physics here). Designs, runs and batches cross as Python objects and numpy
//! arrays; structured reports (a fit, a diagnosis, an inspection) cross as the JSON the
//! command line writes, which `caudal/__init__.py` turns into Python objects. Long work
//! (batches, fits, diagnoses) runs with the interpreter detached, so other Python threads go
//! on; a progress callback is called back attached, at most ten times a second.

pub(crate) use caudal::design::Design;
pub(crate) use caudal::engine::simulate::SimRequest;
pub(crate) use caudal::engine::{Backend, BackendChoice, BatchConfig};
pub(crate) use caudal::ident::diagnose::force::Discrepancy;
pub(crate) use caudal::io::run::{Kinematics, Run, RunMeta};
pub(crate) use caudal::model::swimmer::Mode;
pub(crate) use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
pub(crate) use pyo3::create_exception;
pub(crate) use pyo3::exceptions::{PyException, PyFileNotFoundError, PyKeyError, PyValueError};
pub(crate) use pyo3::prelude::*;
pub(crate) use pyo3::types::{PyDict, PyList};
pub(crate) use std::path::{Path, PathBuf};
pub(crate) use std::sync::{Arc, Mutex};

mod batches;
mod design;
mod ident;
mod run;

use batches::{batch, metric_columns, sweep};
use design::{PyDesign, keys};
use ident::{PyDiagnosed, diagnose, fit};
use run::{PyRun, read_run, simulate};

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
pub(crate) fn message(e: &dyn std::error::Error) -> String {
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

/// A library error as Python's: `FileNotFoundError` where a file or folder it needed is
/// missing (an I/O error of that kind among its causes), else [`CaudalError`].
pub(crate) fn caudal_err(e: impl std::error::Error + 'static) -> PyErr {
    let mut cause: Option<&dyn std::error::Error> = Some(&e);
    while let Some(c) = cause {
        if let Some(caudal::FitError::UnknownCoefficient { .. }) = c.downcast_ref() {
            return PyKeyError::new_err(c.to_string());
        }
        if c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::NotFound)
        {
            return PyFileNotFoundError::new_err(message(&e));
        }
        cause = c.source();
    }
    CaudalError::new_err(message(&e))
}

/// The fin drive named `name` (`fin`, `tail-plate`, `commands`).
pub(crate) fn drive_of(name: &str) -> PyResult<caudal::ident::replay::Drive> {
    name.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "drive = {name:?}: expected one of \"fin\", \"tail-plate\", \"commands\""
        ))
    })
}

pub(crate) fn key_err(e: caudal::design::keys::KeyError) -> PyErr {
    PyKeyError::new_err(e.to_string())
}

/// A JSON text as Python objects (`json.loads`).
pub(crate) fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

pub(crate) fn backend_of(
    name: &str,
    precision: &str,
    design: &Design,
) -> PyResult<(Backend, String)> {
    let choice: BackendChoice = name.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "backend = {name:?}: expected one of {}",
            BackendChoice::ALL
                .map(|b| format!("{:?}", b.name()))
                .join(", ")
        ))
    })?;
    let precision: caudal::engine::simd::Precision = precision.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "precision = {precision:?}: expected \"f64\" or \"f32\""
        ))
    })?;
    let (b, line) =
        Backend::select_for(choice, &design.swimmer().transmission).map_err(caudal_err)?;
    b.at_precision(precision, line)
        .map_err(|e| PyValueError::new_err(e.to_string().replace("--precision", "precision")))
}

/// A progress callback called from the batch's worker threads: attached to the interpreter,
/// at most ten times a second and at the end; the first exception it raises is kept.
pub(crate) struct Progress {
    callback: Option<Py<PyAny>>,
    last: Mutex<(std::time::Instant, Option<PyErr>)>,
}

impl Progress {
    pub(crate) fn new(callback: Option<Py<PyAny>>) -> Self {
        let long_ago = std::time::Instant::now() - std::time::Duration::from_secs(1);
        Progress {
            callback,
            last: Mutex::new((long_ago, None)),
        }
    }

    pub(crate) fn tell(&self, done: usize, total: usize) {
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

    /// Whether the callback has raised.
    pub(crate) fn failed(&self) -> bool {
        self.last
            .lock()
            .expect("the progress lock is never poisoned")
            .1
            .is_some()
    }

    pub(crate) fn finish(self) -> PyResult<()> {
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
