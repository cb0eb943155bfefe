//! `caudal.Design` and `caudal.keys()`: designs through the key registry.

use crate::*;

/// A swimmer design (caudal-design/1): the built-in prototype, a design file, or either with
/// keys replaced. Immutable: `replace` returns a new design.
#[pyclass(name = "Design", module = "caudal", frozen)]
#[derive(Clone)]
pub(crate) struct PyDesign {
    pub(crate) inner: Design,
    /// A calibration's discrepancy, held with the calibrated design it was made for (its
    /// `[calibration]` names the file `write` puts beside it).
    pub(crate) discrepancy: Option<Arc<Discrepancy>>,
}

impl PyDesign {
    pub(crate) fn of(inner: Design) -> Self {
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
            caudal::load_design(&path).map_err(caudal_err)?,
        ))
    }

    /// A design from TOML text (a `base` path is taken from the working directory).
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Self> {
        let origin = Path::new(origin);
        let d = Design::parse(text, origin).map_err(caudal_err)?;
        d.validate(origin).map_err(caudal_err)?;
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
pub(crate) fn keys(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    from_json(py, &caudal::design::registry_json().to_string())
}
