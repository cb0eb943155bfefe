//! `caudal.batch` and `caudal.sweep`: designs as one batch, results as numpy columns.

use crate::*;

/// Metric columns of a batch, in `results.csv`'s order.
#[pyfunction]
pub(crate) fn metric_columns() -> Vec<&'static str> {
    caudal::sweep::METRIC_COLUMNS.to_vec()
}

/// The results rows as columns: index, each axis, each metric (NaN where undefined), steady,
/// diverged (the reason, empty where it did not).
pub(crate) fn columns<'py>(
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
    for (c, name) in caudal::sweep::Column::ALL
        .iter()
        .zip(caudal::sweep::METRIC_COLUMNS)
    {
        let v: Vec<f64> = rows.iter().map(|r| r.get(*c).unwrap_or(f64::NAN)).collect();
        d.set_item(name, v.into_pyarray(py))?;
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
#[pyo3(signature = (designs, duration_s, dt_s, planar, backend, precision, progress))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal.batch's arguments, one each"
)]
pub(crate) fn batch<'py>(
    py: Python<'py>,
    designs: Vec<PyRef<'py, PyDesign>>,
    duration_s: f64,
    dt_s: f64,
    planar: bool,
    backend: &str,
    precision: &str,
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
    let (backend, line) = backend_of(backend, precision, first)?;
    let cfg = BatchConfig {
        mode: if planar { Mode::Planar } else { Mode::SixDof },
        dt_s,
        duration_s,
    };
    let n = designs.len();
    let progress = Progress::new(progress);
    // In slices of about a fifth of a second each (the first of 64 designs, then sized from
    // the last one's time), with the interpreter's signals checked between them, so that
    // Ctrl-C stops the batch within about that, before any array is built; the rows are those
    // of one whole batch (each instance is its own lane).
    let rows = py.detach(|| -> PyResult<Vec<caudal::sweep::Row>> {
        let mut rows = Vec::with_capacity(n);
        let mut size = 64usize;
        while rows.len() < n {
            Python::attach(|py| py.check_signals())?;
            if progress.failed() {
                break;
            }
            let start = rows.len();
            let end = (start + size).min(n);
            let points = (start..end).map(|i| (i, Vec::new())).collect();
            let t0 = std::time::Instant::now();
            let part = caudal::sweep::run_designs(
                "batch",
                &designs[start..end],
                points,
                &cfg,
                &backend,
                &|done, _| progress.tell(start + done, n),
            )
            .map_err(caudal_err)?;
            rows.extend(part);
            let took = t0.elapsed().as_secs_f64().max(1e-4);
            // A multiple of 64 designs, so the SIMD packs are those of one whole batch.
            size = ((size as f64 * 0.2 / took) as usize).clamp(64, 1 << 16) / 64 * 64;
        }
        Python::attach(|py| py.check_signals())?;
        Ok(rows)
    });
    progress.finish()?;
    let rows = rows?;
    Ok((columns(py, &rows, &[])?, line))
}

/// A sweep file (or the built-in sweep when `path` is None) run through the library's sweep
/// orchestration (`caudal::sweep::execute`), as `caudal sweep` runs it: its axes, the results
/// columns, and the backend's line. With `out` the command's files are written there and each
/// finished chunk is kept beside it until they are, so that a run stopped between chunks (an
/// exception in `progress`, Ctrl-C) resumes with `resume`.
#[pyfunction]
#[pyo3(signature = (path, text, backend, precision, progress, out=None, resume=false, chunk=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "caudal.sweep's arguments, one each"
)]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<&str>,
    backend: &str,
    precision: &str,
    progress: Option<Py<PyAny>>,
    out: Option<PathBuf>,
    resume: bool,
    chunk: Option<usize>,
) -> PyResult<(Vec<String>, Bound<'py, PyDict>, String)> {
    let sw = match text {
        Some(t) => caudal::sweep::Sweep::parse(t, Path::new("<sweep text>")),
        None => caudal::sweep::Sweep::load(path.as_deref()),
    }
    .map_err(caudal_err)?;
    if chunk == Some(0) {
        return Err(PyValueError::new_err(
            "chunk = 0: expected at least 1 instance a chunk",
        ));
    }
    let (backend, line) = backend_of(backend, precision, &sw.base)?;
    let progress = Progress::new(progress);
    // Progress over the whole sweep on the CPU (instances), within a chunk on the GPU (steps).
    let chunk_size = std::sync::atomic::AtomicUsize::new(0);
    let instances = std::sync::atomic::AtomicUsize::new(0);
    let signal: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let on_gpu = backend.name() == "gpu";
    let rows = py.detach(|| {
        let on_event = |e: caudal::sweep::Event| match e {
            caudal::sweep::Event::Planned {
                plan, instances: n, ..
            } => {
                chunk_size.store(plan.chunk, std::sync::atomic::Ordering::Relaxed);
                instances.store(n, std::sync::atomic::Ordering::Relaxed);
            }
            caudal::sweep::Event::Progress { chunk, done, total } if !on_gpu => {
                let c = chunk_size.load(std::sync::atomic::Ordering::Relaxed);
                let n = instances.load(std::sync::atomic::Ordering::Relaxed);
                progress.tell(chunk * c + done, n.max(total));
            }
            caudal::sweep::Event::Progress { done, total, .. } => progress.tell(done, total),
            caudal::sweep::Event::ChunkDone { .. } => {}
        };
        // Between chunks: stop when the callback has raised or the interpreter has a signal
        // (Ctrl-C) pending; its exception is raised once the finished chunks are kept.
        let cancelled = || {
            if progress.failed() {
                return true;
            }
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    *signal.lock().expect("never poisoned") = Some(e);
                    true
                }
            }
        };
        let finished = caudal::sweep::execute(
            &sw,
            &caudal::sweep::Settings {
                backend: &backend,
                shard: None,
                chunk,
                out: out.as_deref(),
                resume,
                // Slices on the CPU, so that Ctrl-C stops within about half a second; the
                // GPU's chunks stay whole dispatches.
                slice_s: (!on_gpu).then_some(0.2),
            },
            &on_event,
            &cancelled,
        )
        .map_err(SweepFailure::Sweep)?;
        if let Some(dir) = &out {
            caudal::report::sweep::write_results_with_runs(
                dir,
                &sw,
                &finished.rows,
                finished.wall_s,
                backend.name(),
                backend.adapter(),
                None,
                &[],
            )
            .map_err(SweepFailure::Report)?;
        }
        let rows = finished.rows.clone();
        finished.close().map_err(SweepFailure::Sweep)?;
        Ok(rows)
    });
    progress.finish()?;
    if let Some(e) = signal.into_inner().expect("never poisoned") {
        return Err(e);
    }
    let rows = rows.map_err(|e| match e {
        SweepFailure::Sweep(e) => caudal_err(e),
        SweepFailure::Report(e) => caudal_err(e),
    })?;
    let axes: Vec<String> = sw.axes.iter().map(|(k, _)| k.clone()).collect();
    let cols = columns(py, &rows, &axes)?;
    Ok((axes, cols, line))
}

/// What stopped a sweep: the run, or writing its results.
enum SweepFailure {
    Sweep(caudal::sweep::SweepError),
    Report(caudal::report::ReportError),
}
