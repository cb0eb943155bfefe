//! `caudal optimize`: design optimisation on the batch runner.
//!
//! An optimisation file (`caudal-optimize/1`, TOML) names a base design, the variables (any
//! key of the design-key registry, with bounds and an optional grid step), one or more
//! objectives, the constraints, and optionally a robust mode and a second design to compare
//! with. One objective (or several combined by weights) is minimised by CMA-ES
//! ([`cmaes`]) with IPOP restarts; two or more are traded off by NSGA-II ([`nsga2`]), giving
//! the Pareto front. Each generation, with every coefficient sample of the robust mode, is
//! **one batch** on the batch runner ([`crate::sweep::run_designs`]), on the CPU or the GPU.
//!
//! Constraints are never a silent penalty: a candidate's violation of each (relative to its
//! limit) is recorded in `results.csv`, and candidates are ranked feasibility first (Deb 2000
//! for CMA-ES, the constrained domination of NSGA-II), so an infeasible candidate never passes
//! for a good one and the best design reported is always feasible (or the report says none
//! was found).

pub mod cmaes;
pub mod nsga2;
pub use crate::io::rng;
pub mod run;
pub mod work;

use crate::design::{Design, keys};
use crate::ident::fit::FitReport;
use crate::model::swimmer::Mode;
use crate::sweep::{Column, Hold, apply_hold};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// The optimisation file is wrong.
    #[error("{path}: {message}")]
    Spec {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The batch failed.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// `--resume` cannot go on.
    #[error("{0}")]
    Resume(String),
    /// Writing the optimisation's work directory failed (a full or read-only disk).
    #[error(transparent)]
    Output(#[from] crate::io::output::OutputError),
}

/// A variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// Design key (`caudal_fin.aspect_ratio`, `tail.freq_hz`, ...).
    pub key: String,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Grid step from `lower`, for a variable that only takes grid values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
}

/// What an objective measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Steady surge speed (maximised).
    Speed,
    /// Propulsive efficiency (maximised).
    Efficiency,
    /// Mechanical cost of transport (minimised).
    CostOfTransport,
    /// Turning radius at the design's tail bias (minimised).
    TurningRadius,
    /// Time to 90 % of the steady speed (minimised).
    TimeTo90pct,
    /// Peak servo torque (minimised).
    ServoTorque,
}

impl Metric {
    /// Its column of the results rows and whether it is maximised.
    pub fn column(self) -> (Column, bool) {
        match self {
            Self::Speed => (Column::SteadySurgeSpeed, true),
            Self::Efficiency => (Column::PropulsiveEfficiency, true),
            Self::CostOfTransport => (Column::CostOfTransport, false),
            Self::TurningRadius => (Column::TurningRadius, false),
            Self::TimeTo90pct => (Column::TimeTo90pct, false),
            Self::ServoTorque => (Column::ServoTorque, false),
        }
    }

    /// Its name in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Speed => "speed",
            Self::Efficiency => "efficiency",
            Self::CostOfTransport => "cost_of_transport",
            Self::TurningRadius => "turning_radius",
            Self::TimeTo90pct => "time_to_90pct",
            Self::ServoTorque => "servo_torque",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Speed => "m/s",
            Self::Efficiency => "1",
            Self::CostOfTransport => "J/(kg·m)",
            Self::TurningRadius => "m",
            Self::TimeTo90pct => "s",
            Self::ServoTorque => "N·m",
        }
    }
}

/// An objective.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// What it measures.
    pub metric: Metric,
    /// Its weight when objectives are combined (`combine = "weighted"`), on the metric
    /// divided by its value for the base design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
}

/// How several objectives are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// A Pareto front (NSGA-II).
    Pareto,
    /// One weighted sum of the objectives, each relative to the base design's value (CMA-ES).
    Weighted,
}

/// The constraints.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// Band of the conventional Strouhal number 2fH/ū.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strouhal: Option<[f64; 2]>,
    /// Band of the caudal fin's area (m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fin_area_m2: Option<[f64; 2]>,
    /// Hold the tail's peak torque and rate within the design's `[servo]` limits (default: on
    /// when the design has them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<bool>,
}

/// The statistic a robust optimisation minimises over the coefficient samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// The mean.
    Mean,
    /// The worst sample.
    Worst,
    /// The `quantile` on the bad side (0.1: nine samples in ten do better).
    Quantile,
}

/// The robust mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// A `caudal fit` report (`*.fit.json`): its estimate and covariance.
    pub fit: String,
    /// Coefficient sets drawn per candidate.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// What is minimised over them.
    #[serde(default = "default_statistic")]
    pub statistic: Statistic,
    /// For `quantile`: the fraction on the bad side, in (0, 0.5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantile: Option<f64>,
}

fn default_samples() -> usize {
    8
}
fn default_statistic() -> Statistic {
    Statistic::Mean
}
fn default_mode() -> Mode {
    Mode::Planar
}
fn default_generations() -> usize {
    40
}
fn default_evaluations() -> usize {
    2000
}
fn default_restarts() -> usize {
    2
}
fn default_seed() -> u64 {
    1
}

/// An optimisation file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptSpec {
    /// `"caudal-optimize/1"`.
    pub format: String,
    /// Name; results go to `results/<name>/` by default.
    pub name: String,
    /// Base design path (relative to this file) or `builtin:mcmastercarp`.
    pub design: String,
    /// `planar` (default) or `6dof`.
    #[serde(default = "default_mode")]
    pub mode: Mode,
    /// Simulated time per evaluation (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// What the caudal fin keeps while its aspect ratio varies (default `span`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<Hold>,
    /// Seed of every random draw.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Candidates per generation (default: CMA-ES's 4 + ⌊3 ln n⌋, NSGA-II's 40).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// Generations at most (over all restarts).
    #[serde(default = "default_generations")]
    pub max_generations: usize,
    /// Candidate evaluations at most (a robust candidate counts once).
    #[serde(default = "default_evaluations")]
    pub max_evaluations: usize,
    /// CMA-ES restarts with a doubled population after a stop on tolerance (IPOP).
    #[serde(default = "default_restarts")]
    pub restarts: usize,
    /// The variables.
    pub variable: Vec<VariableSpec>,
    /// The objectives.
    pub objective: Vec<ObjectiveSpec>,
    /// With several objectives: `pareto` (default) or `weighted`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub combine: Option<Combine>,
    /// The constraints.
    #[serde(default)]
    pub constraints: ConstraintSpec,
    /// The robust mode, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSpec>,
    /// A second design (for instance one calibrated on recordings) optimised the same way, to
    /// show how the recommendation moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compare_design: Option<String>,
}

/// A variable ready to use.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The spec.
    pub spec: VariableSpec,
    /// Its registry entry.
    pub key: &'static keys::Key,
}

impl Variable {
    /// The value at normalised coordinate `u` ∈ [0, 1] (on the grid, if it has one).
    pub fn value(&self, u: f64) -> f64 {
        let (lo, hi) = (self.spec.lower, self.spec.upper);
        let v = lo + u.clamp(0.0, 1.0) * (hi - lo);
        match self.spec.step {
            Some(s) => {
                let k = ((v - lo) / s).round();
                (lo + k * s).min(lo + ((hi - lo) / s + 1e-9).floor() * s)
            }
            None => v,
        }
    }

    /// The normalised coordinate of `v`.
    pub fn normalised(&self, v: f64) -> f64 {
        ((v - self.spec.lower) / (self.spec.upper - self.spec.lower)).clamp(0.0, 1.0)
    }
}

/// The coefficient samples of the robust mode: the fit's free keys, its estimate and draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// The fit report.
    pub fit: PathBuf,
    /// Its free keys.
    pub keys: Vec<&'static keys::Key>,
    /// The estimate.
    pub estimate: Vec<f64>,
    /// The draws (each within the keys' fitted bounds).
    pub draws: Vec<Vec<f64>>,
    /// The statistic.
    pub statistic: Statistic,
    /// Its quantile.
    pub quantile: f64,
}

/// An optimisation ready to run.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The spec as read.
    pub spec: OptSpec,
    /// The file it came from.
    pub origin: PathBuf,
    /// The base design (hold applied).
    pub base: Design,
    /// The comparison design (hold applied), if any.
    pub compare: Option<Design>,
    /// The variables.
    pub variables: Vec<Variable>,
    /// Pareto (several objectives, not weighted) or not.
    pub pareto: bool,
    /// Whether the servo constraint applies.
    pub servo: bool,
    /// The robust samples, if any.
    pub robust: Option<Samples>,
}

fn spec_err(path: &Path, message: String) -> OptimizeError {
    OptimizeError::Spec {
        path: path.to_path_buf(),
        message,
    }
}

fn load_design(name: &str, origin: &Path, key: &str) -> Result<Design, OptimizeError> {
    if name == "builtin:mcmastercarp" {
        return Ok(Design::mcmastercarp());
    }
    let p = origin.parent().unwrap_or(Path::new(".")).join(name);
    crate::design::load(&p).map_err(|e| spec_err(origin, format!("{key} = \"{name}\": {e}")))
}

impl Problem {
    /// Reads and checks an optimisation file.
    pub fn load(path: &Path) -> Result<Self, OptimizeError> {
        let text = std::fs::read_to_string(path).map_err(|source| OptimizeError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks optimisation text; `origin` names it in errors and anchors relative
    /// paths.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, OptimizeError> {
        let spec: OptSpec = toml::from_str(text).map_err(|e| spec_err(origin, e.to_string()))?;
        let bad = |m: String| spec_err(origin, m);
        if spec.format != "caudal-optimize/1" {
            return Err(bad(format!(
                "format = \"{}\": expected \"caudal-optimize/1\"",
                spec.format
            )));
        }
        if !(spec.dt_s > 0.0 && spec.dt_s <= 0.05) {
            return Err(bad(format!("dt_s = {}: expected (0, 0.05] s", spec.dt_s)));
        }
        if !(spec.duration_s >= 20.0 * spec.dt_s && spec.duration_s <= 3600.0) {
            return Err(bad(format!(
                "duration_s = {}: expected at least 20 steps and at most 3600 s",
                spec.duration_s
            )));
        }
        if spec.max_generations == 0 || spec.max_evaluations == 0 {
            return Err(bad(
                "max_generations and max_evaluations must be at least 1".into(),
            ));
        }
        if spec.population.is_some_and(|p| !(4..=100_000).contains(&p)) {
            return Err(bad("population: expected 4 to 100000".into()));
        }
        let mut base = load_design(&spec.design, origin, "design")?;
        let hold = spec.hold.unwrap_or(Hold::Span);
        apply_hold(&mut base, hold);
        let compare = match &spec.compare_design {
            Some(n) => {
                let mut d = load_design(n, origin, "compare_design")?;
                apply_hold(&mut d, hold);
                Some(d)
            }
            None => None,
        };
        if spec.variable.is_empty() {
            return Err(bad("no [[variable]]: give at least one".into()));
        }
        let mut variables = Vec::new();
        for (i, v) in spec.variable.iter().enumerate() {
            let at = format!("variable[{i}] (`{}`)", v.key);
            let key = keys::key(&v.key).map_err(|e| bad(format!("variable[{i}]: {e}")))?;
            if key.get(&base).is_none() {
                return Err(bad(format!("{at}: the design has no such part")));
            }
            if !(v.lower.is_finite() && v.upper.is_finite() && v.lower < v.upper) {
                return Err(bad(format!(
                    "{at}: lower = {}, upper = {}: expected finite numbers with lower < upper",
                    v.lower, v.upper
                )));
            }
            if !(key.admits(v.lower) && key.admits(v.upper)) {
                return Err(bad(format!(
                    "{at}: [{}, {}] leaves the key's physical range [{}, {}] {}",
                    v.lower, v.upper, key.bounds[0], key.bounds[1], key.unit
                )));
            }
            if let Some(s) = v.step
                && !(s > 0.0 && s <= v.upper - v.lower)
            {
                return Err(bad(format!(
                    "{at}: step = {s}: expected (0, upper − lower]"
                )));
            }
            if variables.iter().any(|w: &Variable| w.spec.key == v.key) {
                return Err(bad(format!("{at}: given twice")));
            }
            variables.push(Variable {
                spec: v.clone(),
                key,
            });
        }
        if spec.objective.is_empty() {
            return Err(bad("no [[objective]]: give at least one".into()));
        }
        let weighted = spec.combine == Some(Combine::Weighted);
        for (i, o) in spec.objective.iter().enumerate() {
            if weighted && !o.weight.is_some_and(|w| w.is_finite() && w > 0.0) {
                return Err(bad(format!(
                    "objective[{i}] (`{}`): combine = \"weighted\" needs a positive weight",
                    o.metric.name()
                )));
            }
            if o.metric == Metric::TurningRadius
                && base.tail.bias_deg == 0.0
                && !variables.iter().any(|v| v.spec.key == "tail.bias_deg")
            {
                return Err(bad(format!(
                    "objective[{i}] (`turning_radius`): the design's tail.bias_deg is 0 (a straight run has no turning radius): set a bias or make tail.bias_deg a variable"
                )));
            }
        }
        let pareto = spec.objective.len() > 1 && !weighted;
        if spec.objective.len() == 1 && spec.combine == Some(Combine::Pareto) {
            return Err(bad(
                "combine = \"pareto\" needs at least two objectives".into()
            ));
        }
        for (name, band) in [
            ("constraints.strouhal", spec.constraints.strouhal),
            ("constraints.fin_area_m2", spec.constraints.fin_area_m2),
        ] {
            if let Some([lo, hi]) = band
                && !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi)
            {
                return Err(bad(format!(
                    "{name} = [{lo}, {hi}]: expected 0 < low < high"
                )));
            }
        }
        let servo = match spec.constraints.servo {
            Some(true) if base.servo.is_none() => {
                return Err(bad(
                    "constraints.servo = true: the design has no [servo] section with its limits"
                        .into(),
                ));
            }
            Some(s) => s,
            None => base.servo.is_some(),
        };
        let robust = match &spec.robust {
            Some(r) => Some(samples(r, origin, spec.seed)?),
            None => None,
        };
        Ok(Self {
            spec,
            origin: origin.to_path_buf(),
            base,
            compare,
            variables,
            pareto,
            servo,
            robust,
        })
    }

    /// The design at normalised point `u` from `base`.
    pub fn design_at(&self, base: &Design, u: &[f64]) -> Result<Design, String> {
        let mut d = base.clone();
        for (v, x) in self.variables.iter().zip(u) {
            v.key.set(&mut d, v.value(*x)).map_err(|e| e.to_string())?;
        }
        d.validate(Path::new("candidate"))
            .map_err(|e| e.to_string())?;
        Ok(d)
    }

    /// The variable values at normalised point `u`.
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.variables
            .iter()
            .zip(u)
            .map(|(v, x)| v.value(*x))
            .collect()
    }
}

/// Draws the robust mode's coefficient sets from a fit report: θ̂ + L·z with LLᵀ the fit's
/// covariance (its standard deviations and correlations), each draw clamped to the fit's
/// bounds.
fn samples(r: &RobustSpec, origin: &Path, seed: u64) -> Result<Samples, OptimizeError> {
    let bad = |m: String| spec_err(origin, m);
    if !(1..=256).contains(&r.samples) {
        return Err(bad(format!(
            "robust.samples = {}: expected 1 to 256",
            r.samples
        )));
    }
    let quantile = r.quantile.unwrap_or(0.1);
    if !(quantile > 0.0 && quantile <= 0.5) {
        return Err(bad(format!(
            "robust.quantile = {quantile}: expected (0, 0.5]"
        )));
    }
    let path = origin.parent().unwrap_or(Path::new(".")).join(&r.fit);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| bad(format!("robust.fit = \"{}\": {e}", r.fit)))?;
    let fit_err = |what: &str| bad(format!("robust.fit: {}: {what}", path.display()));
    let report = FitReport::parse(&text).map_err(|e| fit_err(&e))?;
    let p = report.free_order.len();
    let mut ks = Vec::new();
    let mut est = Vec::new();
    let mut bounds = Vec::new();
    for n in &report.free_order {
        ks.push(keys::key(n).map_err(|e| fit_err(&e.to_string()))?);
        let f = &report.free[n];
        est.push(f.value);
        bounds.push([f.lower, f.upper]);
    }
    if let Some(n) = report
        .free_order
        .iter()
        .zip(&est)
        .find_map(|(n, v)| (!v.is_finite()).then_some(n))
    {
        return Err(fit_err(&format!("free.{n}.value is not a number")));
    }
    let std = &report.uncertainty.std;
    let corr = &report.uncertainty.correlation;
    if std.iter().any(|s| !s.is_finite()) {
        return Err(fit_err(
            "no finite uncertainty.std for its free coefficients (the fit's Jacobian failed)",
        ));
    }
    let cov = nalgebra::DMatrix::from_fn(p, p, |a, b| corr[a][b] * std[a] * std[b]);
    // A small ridge keeps a near-singular covariance factorisable.
    let ridge = 1e-12 * (0..p).map(|i| cov[(i, i)]).fold(0.0, f64::max).max(1e-300);
    let l = (cov + nalgebra::DMatrix::identity(p, p) * ridge)
        .cholesky()
        .ok_or_else(|| fit_err("its covariance is not positive definite"))?
        .l();
    let mut rng = rng::Rng::new(seed ^ 0x0005_EED0_FF17);
    let draws = (0..r.samples)
        .map(|_| {
            let z: Vec<f64> = (0..p).map(|_| rng.normal()).collect();
            (0..p)
                .map(|a| {
                    let d: f64 = (0..=a).map(|b| l[(a, b)] * z[b]).sum();
                    (est[a] + d).clamp(bounds[a][0], bounds[a][1])
                })
                .collect()
        })
        .collect();
    Ok(Samples {
        fit: path,
        keys: ks,
        estimate: est,
        draws,
        statistic: r.statistic,
        quantile,
    })
}
