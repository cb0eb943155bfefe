//! `caudal.Run`, `caudal.read_run` and `caudal.simulate`: swimmer-run/1 runs.

use crate::*;

/// A swimmer-run/1 run: its metadata (`run.toml`) and kinematics (`kinematics.csv`).
#[pyclass(name = "Run", module = "caudal", frozen)]
pub(crate) struct PyRun {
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
pub(crate) fn read_run(path: PathBuf) -> PyResult<PyRun> {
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
pub(crate) fn simulate(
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
