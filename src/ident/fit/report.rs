//! The fit report, `caudal-fit/1` (`<stem>.fit.json`): written by `caudal fit`, read by the
//! optimiser's robust mode (its estimate, bounds and covariance) and by anyone's scripts.
//! Keys are written in sorted order; a NaN (a standard deviation the data do not give, a
//! replay that diverged) is written as `null` and read back as NaN.

use super::{Direction, FitError, Profile, Uncertainty};
use crate::io::nullable;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The report's format tag.
pub const FIT_SCHEMA: &str = "caudal-fit/1";

/// NRMSE per channel (u, v, r), averaged over runs, per stage (`nominal`, `qp`,
/// `output_error`).
pub type StageNrmse = BTreeMap<String, BTreeMap<String, f64>>;

/// A `caudal-fit/1` report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Always [`FIT_SCHEMA`].
    pub schema: String,
    /// The channels the output error compared (`u`, `v`, `r`).
    pub channels: Vec<String>,
    /// The starting design's name.
    pub design: String,
    /// The directions of the coefficients the training runs determine, strongest first.
    pub directions: Vec<Direction>,
    /// What drove the replayed fin (`recorded`, `command`, ...).
    pub drive: String,
    /// RMS weighted equation residual before and after the equation-error stage.
    pub equation_residual_rms: EquationResidual,
    /// Equations the equation-error stage used.
    pub equations: usize,
    /// Per free coefficient: both stages' values, its bounds and flags.
    pub free: BTreeMap<String, FreeCoefficient>,
    /// The free coefficients in the order of the uncertainty's vectors.
    pub free_order: Vec<String>,
    /// The runs were cut from this time on (s from their first frame).
    pub from_s: Option<f64>,
    /// Held-out NRMSE of free runs, per stage.
    #[serde(deserialize_with = "nullable::read")]
    pub heldout: StageNrmse,
    /// The held-out runs.
    pub heldout_runs: Vec<String>,
    /// Held-out NRMSE in windows of `window_s` re-initialised from the recording, per stage.
    #[serde(deserialize_with = "nullable::read")]
    pub heldout_windowed: StageNrmse,
    /// The output-error stage.
    pub output_error: OutputErrorStage,
    /// Each run's NRMSE, per stage.
    pub per_run: PerRun,
    /// Profile-likelihood intervals of the least certain coefficients.
    pub profiles: Vec<Profile>,
    /// The paired runs' reference collection, if the fit subtracted one.
    pub reference: Option<String>,
    /// The design whose residual on the reference runs was subtracted.
    pub reference_design: Option<String>,
    /// Whether the output error was fitted on windows (multiple shooting).
    pub shooting: bool,
    /// Clarabel's status of the equation-error stage's last solve.
    pub solver_status: String,
    /// Training NRMSE of free runs, per stage.
    #[serde(deserialize_with = "nullable::read")]
    pub train: StageNrmse,
    /// The training runs.
    pub train_runs: Vec<String>,
    /// The output-error estimate's standard deviations, correlations and active bounds, in
    /// `free_order`.
    pub uncertainty: Uncertainty,
    /// Wall time of the fit (s).
    #[serde(deserialize_with = "nullable::read")]
    pub wall_s: f64,
    /// The windows of `heldout_windowed` (s).
    #[serde(deserialize_with = "nullable::read")]
    pub window_s: f64,
}

impl Default for FitReport {
    fn default() -> Self {
        FitReport {
            schema: FIT_SCHEMA.into(),
            channels: Vec::new(),
            design: String::new(),
            directions: Vec::new(),
            drive: String::new(),
            equation_residual_rms: EquationResidual::default(),
            equations: 0,
            free: BTreeMap::new(),
            free_order: Vec::new(),
            from_s: None,
            heldout: BTreeMap::new(),
            heldout_runs: Vec::new(),
            heldout_windowed: BTreeMap::new(),
            output_error: OutputErrorStage::default(),
            per_run: PerRun::default(),
            profiles: Vec::new(),
            reference: None,
            reference_design: None,
            shooting: false,
            solver_status: String::new(),
            train: BTreeMap::new(),
            train_runs: Vec::new(),
            uncertainty: Uncertainty::default(),
            wall_s: f64::NAN,
            window_s: f64::NAN,
        }
    }
}

/// One free coefficient in the report.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FreeCoefficient {
    /// Whether the estimate sits on a bound in the equation-error stage.
    pub at_bound: bool,
    /// Whether the equation-error stage's data pin it down.
    pub identifiable: bool,
    /// Its physical lower bound.
    #[serde(deserialize_with = "nullable::read")]
    pub lower: f64,
    /// Why the equation-error stage flags it, if it does.
    pub note: Option<String>,
    /// The equation-error estimate.
    #[serde(deserialize_with = "nullable::read")]
    pub qp_value: f64,
    /// The equation-error standard deviation.
    #[serde(deserialize_with = "nullable::read")]
    pub std: f64,
    /// Its physical upper bound.
    #[serde(deserialize_with = "nullable::read")]
    pub upper: f64,
    /// The output-error estimate (the fitted design's value).
    #[serde(deserialize_with = "nullable::read")]
    pub value: f64,
    /// The variance inflation factor of its equation-error regressor.
    #[serde(deserialize_with = "nullable::read")]
    pub vif: f64,
}

/// The equation-error stage's RMS weighted residual at the nominal design and at its estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EquationResidual {
    /// At the starting design.
    #[serde(deserialize_with = "nullable::read")]
    pub nominal: f64,
    /// At the equation-error estimate.
    #[serde(deserialize_with = "nullable::read")]
    pub qp: f64,
}

/// The output-error stage: its cost, iterations and where its batches ran.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OutputErrorStage {
    /// The GPU adapter, when the batches ran on one.
    pub adapter: Option<String>,
    /// `cpu`, `cpu-scalar` or `gpu`.
    pub backend: String,
    /// The final cost (NaN when the stage was skipped).
    #[serde(deserialize_with = "nullable::read")]
    pub cost: f64,
    /// Levenberg-Marquardt iterations taken.
    pub iterations: usize,
}

/// Each run's NRMSE per channel, per stage: run -> channel -> NRMSE under each stage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PerRun {
    /// The held-out runs, free-running.
    #[serde(deserialize_with = "nullable::read")]
    pub heldout: BTreeMap<String, StageNrmse>,
    /// The held-out runs in windows.
    #[serde(deserialize_with = "nullable::read")]
    pub heldout_windowed: BTreeMap<String, StageNrmse>,
    /// The training runs, free-running.
    #[serde(deserialize_with = "nullable::read")]
    pub train: BTreeMap<String, StageNrmse>,
}

impl FitReport {
    /// The report as written: pretty JSON, keys sorted, a final newline.
    pub fn to_json(&self) -> String {
        // Through a `Value`, whose maps are sorted, so that every level lists its keys in
        // order whatever the structs' field order.
        let v = serde_json::to_value(self).expect("a fit report serialises");
        serde_json::to_string_pretty(&v).expect("a JSON value prints") + "\n"
    }

    /// Parses a report; the error names what is wrong (not JSON, another format, a missing
    /// or mistyped key).
    pub fn parse(text: &str) -> Result<FitReport, String> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        match v.get("schema").and_then(|s| s.as_str()) {
            Some(FIT_SCHEMA) => {}
            Some(other) => {
                return Err(format!(
                    "schema = \"{other}\": expected \"{FIT_SCHEMA}\" (a report of `caudal fit`)"
                ));
            }
            None => {
                return Err(format!(
                    "no `schema` key: expected a \"{FIT_SCHEMA}\" report of `caudal fit`"
                ));
            }
        }
        let r: FitReport = serde_json::from_value(v).map_err(|e| e.to_string())?;
        let p = r.free_order.len();
        if let Some(n) = r.free_order.iter().find(|n| !r.free.contains_key(*n)) {
            return Err(format!("free_order names `{n}`, which `free` lacks"));
        }
        let u = &r.uncertainty;
        if u.std.len() != p
            || u.correlation.len() != p
            || u.correlation.iter().any(|c| c.len() != p)
        {
            return Err(format!(
                "uncertainty: expected a std of {p} and a {p}x{p} correlation, one per free coefficient"
            ));
        }
        Ok(r)
    }

    /// Reads a report from a file; the error names the file.
    pub fn read(path: &Path) -> Result<FitReport, FitError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FitError::Settings(format!("{}: {e}", path.display())))?;
        FitReport::parse(&text).map_err(|e| FitError::Settings(format!("{}: {e}", path.display())))
    }
}
