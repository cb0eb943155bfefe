//! Design sweeps: a base design, axes over any numeric design key (caudal fin aspect ratio
//! and leading-edge sweep required), every combination simulated as one batch, and results a
//! person can read at a glance (`results.csv`, `summary.json`, heatmaps).
//!
//! The sweep file (TOML):
//!
//! ```toml
//! format = "caudal-sweep/1"
//! name = "ar-sweep"
//! design = "mcmastercarp.toml"  # relative to this file; "builtin:mcmastercarp" for the built-in
//! mode = "planar"               # or "6dof"
//! duration_s = 30.0
//! dt_s = 0.002
//! hold = "span"                 # what the caudal fin keeps while its aspect ratio varies: span or area
//!
//! [[axis]]
//! key = "caudal_fin.aspect_ratio"
//! from = 2.0
//! to = 10.0
//! steps = 9                     # or: values = [...]
//! ```
//!
//! Instances are numbered in row-major order of the axes (the last axis fastest); a shard
//! `I/N` takes the instances whose number is I modulo N, so shards merge back into exactly the
//! unsharded results.

use crate::engine::{Backend, BatchConfig, Job, Outcome};
use crate::io::output::write_dir_atomically;
use crate::design::Design;
use crate::model::swimmer::Mode;
use crate::report::plot;
use crate::engine::simulate::{Summary, rest_state, summary_of};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The default sweep, built into the binary.
pub const DEFAULT_SWEEP_TOML: &str = include_str!("../../designs/sweep-ar-sweep.toml");

/// What went wrong with a sweep.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The sweep file is malformed.
    #[error("{path}: {message}")]
    Spec {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A design problem (the base design, or one instance's).
    #[error("{0}")]
    Design(String),
    /// Shards that do not fit together.
    #[error("merge: {0}")]
    Merge(String),
    /// Writing results.
    #[error("{0}")]
    Write(String),
}

/// One axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted design key, e.g. `caudal_fin.aspect_ratio` or `tail.freq_hz`.
    pub key: String,
    /// Explicit values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// First value of an even grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// Last value of an even grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// Number of values of an even grid (≥ 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
}

/// A sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// `"caudal-sweep/1"`.
    pub format: String,
    /// Name; results go to `results/<name>/` by default.
    pub name: String,
    /// Base design path (relative to the sweep file) or `builtin:mcmastercarp`.
    pub design: String,
    /// `planar` or `6dof`.
    pub mode: String,
    /// Simulated time per instance (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// `span` or `area`: what the caudal fin keeps while its aspect ratio varies.
    pub hold: String,
    /// The axes.
    pub axis: Vec<AxisSpec>,
}

/// The required axes.
pub const AR_KEY: &str = "caudal_fin.aspect_ratio";
/// The required axes.
pub const SWEEP_KEY: &str = "caudal_fin.sweep_le_deg";

/// A sweep ready to run: the base design and every axis' values.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The spec as read.
    pub spec: SweepSpec,
    /// The base design (with the hold applied).
    pub base: Design,
    /// Axis keys and values.
    pub axes: Vec<(String, Vec<f64>)>,
    /// Degrees of freedom.
    pub mode: Mode,
}

fn spec_err(path: &Path, message: String) -> SweepError {
    SweepError::Spec {
        path: path.to_path_buf(),
        message,
    }
}

fn get_mut<'a>(v: &'a mut toml::Value, key: &str) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for part in key.split('.') {
        cur = cur.as_table_mut()?.get_mut(part)?;
    }
    Some(cur)
}

impl Sweep {
    /// Reads a sweep file; `None` reads the built-in default.
    pub fn load(path: Option<&Path>) -> Result<Self, SweepError> {
        match path {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|source| SweepError::Io {
                    path: p.to_path_buf(),
                    source,
                })?;
                Self::parse(&text, p)
            }
            None => Self::parse(
                DEFAULT_SWEEP_TOML,
                Path::new("<embedded designs/sweep-ar-sweep.toml>"),
            ),
        }
    }

    /// Parses sweep text; `origin` names it in errors and anchors relative design paths.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, SweepError> {
        let spec: SweepSpec = toml::from_str(text)
            .map_err(|e| spec_err(origin, e.to_string().trim_end().to_string()))?;
        if spec.format != "caudal-sweep/1" {
            return Err(spec_err(
                origin,
                format!(
                    "key `format` = \"{}\": expected \"caudal-sweep/1\"",
                    spec.format
                ),
            ));
        }
        let mode = match spec.mode.as_str() {
            "planar" => Mode::Planar,
            "6dof" => Mode::SixDof,
            m => {
                return Err(spec_err(
                    origin,
                    format!("key `mode` = \"{m}\": expected \"planar\" or \"6dof\""),
                ));
            }
        };
        if !(spec.duration_s.is_finite() && spec.duration_s > 0.0 && spec.duration_s <= 1e4) {
            return Err(spec_err(
                origin,
                format!(
                    "key `duration_s` = {}: expected a number in (0, 10000]",
                    spec.duration_s
                ),
            ));
        }
        if !(spec.dt_s.is_finite() && spec.dt_s >= 1e-5 && spec.dt_s <= 0.05) {
            return Err(spec_err(
                origin,
                format!(
                    "key `dt_s` = {}: expected a number in [1e-5, 0.05]",
                    spec.dt_s
                ),
            ));
        }
        let base = if let Some(name) = spec.design.strip_prefix("builtin:") {
            if name != "mcmastercarp" {
                return Err(spec_err(
                    origin,
                    format!(
                        "key `design` = \"{}\": the only built-in design is builtin:mcmastercarp",
                        spec.design
                    ),
                ));
            }
            Design::mcmastercarp()
        } else {
            let p = origin.parent().unwrap_or(Path::new(".")).join(&spec.design);
            crate::design::load(&p).map_err(|e| SweepError::Design(e.to_string()))?
        };
        Self::assemble(spec, base, mode, origin)
    }

    /// The sweep from its spec and resolved base design (before the hold is applied).
    pub fn assemble(
        spec: SweepSpec,
        mut base: Design,
        mode: Mode,
        origin: &Path,
    ) -> Result<Self, SweepError> {
        match spec.hold.as_str() {
            "span" => {
                let p = base.caudal_planform();
                base.caudal_fin.fin.span_m = Some(p.span_m);
                base.caudal_fin.fin.area_m2 = None;
            }
            "area" => {
                let p = base.caudal_planform();
                base.caudal_fin.fin.area_m2 = Some(p.area_m2);
                base.caudal_fin.fin.span_m = None;
            }
            h => {
                return Err(spec_err(
                    origin,
                    format!("key `hold` = \"{h}\": expected \"span\" or \"area\""),
                ));
            }
        }
        let base_value = toml::Value::try_from(&base).expect("a design serialises");
        let mut axes = Vec::new();
        for (i, a) in spec.axis.iter().enumerate() {
            let key = format!("axis[{i}]");
            let values = match (&a.values, a.from, a.to, a.steps) {
                (Some(v), None, None, None) if !v.is_empty() => v.clone(),
                (None, Some(f), Some(t), Some(n)) if n >= 1 => {
                    if n == 1 {
                        vec![f]
                    } else {
                        (0..n)
                            .map(|k| f + (t - f) * k as f64 / (n - 1) as f64)
                            .collect()
                    }
                }
                _ => {
                    return Err(spec_err(
                        origin,
                        format!(
                            "{key} (`{}`): give either `values` (non-empty) or `from`, `to` and `steps` (≥ 1)",
                            a.key
                        ),
                    ));
                }
            };
            if values.iter().any(|v| !v.is_finite()) {
                return Err(spec_err(
                    origin,
                    format!("{key} (`{}`): values must be finite numbers", a.key),
                ));
            }
            let mut probe = base_value.clone();
            match get_mut(&mut probe, &a.key) {
                Some(toml::Value::Float(_)) | Some(toml::Value::Integer(_)) => {}
                _ => {
                    return Err(spec_err(
                        origin,
                        format!("{key}: `{}` is not a numeric key of the base design", a.key),
                    ));
                }
            }
            if axes.iter().any(|(k, _): &(String, Vec<f64>)| *k == a.key) {
                return Err(spec_err(
                    origin,
                    format!("{key}: `{}` is swept twice", a.key),
                ));
            }
            axes.push((a.key.clone(), values));
        }
        for req in [AR_KEY, SWEEP_KEY] {
            if !axes.iter().any(|(k, _)| k == req) {
                return Err(spec_err(
                    origin,
                    format!("the sweep needs an axis with key = \"{req}\""),
                ));
            }
        }
        let sweep = Self {
            spec,
            base,
            axes,
            mode,
        };
        // Every instance must be a valid design: say which one is not, before anything runs.
        for i in 0..sweep.len() {
            sweep.design_of(i)?;
        }
        Ok(sweep)
    }

    /// Number of instances.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|(_, v)| v.len()).product()
    }

    /// No instances.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Axis values of instance `i` (row-major, last axis fastest).
    pub fn point(&self, mut i: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.axes.len()];
        for (k, (_, vals)) in self.axes.iter().enumerate().rev() {
            out[k] = vals[i % vals.len()];
            i /= vals.len();
        }
        out
    }

    /// The validated design of instance `i`.
    pub fn design_of(&self, i: usize) -> Result<Design, SweepError> {
        let point = self.point(i);
        let mut v = toml::Value::try_from(&self.base).expect("a design serialises");
        for ((key, _), x) in self.axes.iter().zip(&point) {
            let slot = get_mut(&mut v, key).expect("checked at parse");
            *slot = match slot {
                toml::Value::Integer(_) if x.fract() == 0.0 => toml::Value::Integer(*x as i64),
                _ => toml::Value::Float(*x),
            };
        }
        let label = || {
            self.axes
                .iter()
                .zip(&point)
                .map(|((k, _), x)| format!("{k} = {x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let text = toml::to_string(&v).expect("serialises");
        Design::parse(&text, Path::new(&format!("instance {i} ({})", label())))
            .map_err(|e| SweepError::Design(e.to_string()))
    }

    /// The instance numbers of shard `index` of `count`.
    pub fn shard(&self, index: usize, count: usize) -> Vec<usize> {
        (0..self.len()).filter(|i| i % count == index).collect()
    }
}

/// The metric columns of `results.csv`, in order (then `steady` and `diverged`).
pub const METRIC_COLUMNS: [&str; 10] = [
    "steady_surge_speed_m_s",
    "steady_surge_speed_bl_s",
    "strouhal_thesis",
    "strouhal_conventional",
    "reynolds_length",
    "propulsive_efficiency",
    "cost_of_transport_j_kg_m",
    "turning_radius_m",
    "mean_yaw_rate_rad_s",
    "time_to_90pct_s",
];

/// Column numbers into [`Row::values`].
pub mod col {
    /// Steady surge speed (m/s).
    pub const SPEED: usize = 0;
    /// Propulsive efficiency.
    pub const EFFICIENCY: usize = 5;
    /// Cost of transport.
    pub const COT: usize = 6;
    /// Turning radius.
    pub const RADIUS: usize = 7;
    /// Rise time.
    pub const T90: usize = 9;
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Instance number.
    pub index: usize,
    /// Axis values.
    pub point: Vec<f64>,
    /// The metrics of [`METRIC_COLUMNS`]; `None` where undefined (no bias, diverged).
    pub values: [Option<f64>; 10],
    /// Whether the speed had settled.
    pub steady: bool,
    /// Why it diverged, if it did.
    pub failure: Option<String>,
}

impl Row {
    fn new(index: usize, point: Vec<f64>, s: &Summary) -> Self {
        let f = |x: f64| x.is_finite().then_some(x);
        Self {
            index,
            point,
            values: [
                f(s.steady_surge_speed_m_s),
                f(s.steady_surge_speed_bl_s),
                f(s.strouhal_thesis),
                f(s.strouhal_conventional),
                f(s.reynolds_length),
                f(s.propulsive_efficiency),
                f(s.cost_of_transport_j_kg_m),
                s.turning_radius_m,
                f(s.mean_yaw_rate_rad_s),
                s.time_to_90pct_s,
            ],
            steady: s.steady,
            failure: s.failure.as_ref().map(|f| f.replace(',', ";")),
        }
    }
}

/// Runs the instances `which` of the sweep on the CPU; `progress` gets the count finished.
pub fn run_cpu(
    sweep: &Sweep,
    which: &[usize],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Row>, SweepError> {
    run(sweep, which, &Backend::Cpu, &|done, _| progress(done))
}

/// Runs the instances `which` of the sweep on `backend`; `progress(done, total)`.
pub fn run(
    sweep: &Sweep,
    which: &[usize],
    backend: &Backend,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>, SweepError> {
    let designs: Vec<Design> = which
        .iter()
        .map(|&i| sweep.design_of(i))
        .collect::<Result<_, _>>()?;
    let jobs: Vec<Job> = designs
        .iter()
        .map(|d| Job::new(d.swimmer(), d.default_inputs(), rest_state()))
        .collect();
    let cfg = BatchConfig {
        mode: sweep.mode,
        dt_s: sweep.spec.dt_s,
        duration_s: sweep.spec.duration_s,
    };
    let outcomes: Vec<Outcome> = backend
        .run(&jobs, &cfg, progress)
        .map_err(|e| SweepError::Write(e.to_string()))?;
    Ok(which
        .iter()
        .zip(jobs.iter().zip(&outcomes))
        .map(|(&i, (j, o))| {
            let s = summary_of(
                &sweep.base.name,
                &j.swimmer,
                &j.inputs,
                sweep.mode,
                &o.acc,
                &o.windows,
                cfg.dt_s,
            );
            Row::new(i, sweep.point(i), &s)
        })
        .collect())
}

fn fmt(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{v}"))
}

/// `results.csv`: a row per instance, every axis value and metric.
pub fn results_csv(sweep: &Sweep, rows: &[Row]) -> String {
    let mut out = String::from("index");
    for (k, _) in &sweep.axes {
        out.push(',');
        out.push_str(k);
    }
    for m in METRIC_COLUMNS {
        out.push(',');
        out.push_str(m);
    }
    out.push_str(",steady,diverged\n");
    for r in rows {
        out.push_str(&r.index.to_string());
        for x in &r.point {
            out.push(',');
            out.push_str(&format!("{x}"));
        }
        for v in r.values {
            out.push(',');
            out.push_str(&fmt(v));
        }
        out.push_str(if r.steady { ",true," } else { ",false," });
        out.push_str(r.failure.as_deref().unwrap_or(""));
        out.push('\n');
    }
    out
}

/// Reads the rows of a `results.csv` written by [`results_csv`] for `sweep`.
pub fn parse_results(sweep: &Sweep, text: &str, path: &Path) -> Result<Vec<Row>, SweepError> {
    let n_axes = sweep.axes.len();
    let want = 1 + n_axes + METRIC_COLUMNS.len() + 2;
    let bad =
        |line: usize, what: String| SweepError::Merge(format!("{}:{line}: {what}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| bad(1, "empty file".into()))?;
    if header != results_csv(sweep, &[]).trim_end() {
        return Err(bad(
            1,
            "the header does not match this sweep's axes and metrics".into(),
        ));
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let lineno = n + 2;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != want {
            return Err(bad(
                lineno,
                format!("expected {want} fields, found {}", f.len()),
            ));
        }
        let num = |s: &str| -> Result<Option<f64>, SweepError> {
            if s.is_empty() {
                Ok(None)
            } else {
                s.parse::<f64>()
                    .map(Some)
                    .map_err(|_| bad(lineno, format!("`{s}` is not a number")))
            }
        };
        let index = f[0]
            .parse::<usize>()
            .map_err(|_| bad(lineno, format!("`{}` is not an instance index", f[0])))?;
        let mut point = Vec::with_capacity(n_axes);
        for s in &f[1..1 + n_axes] {
            point.push(num(s)?.ok_or_else(|| bad(lineno, "an axis value is empty".into()))?);
        }
        let mut values = [None; 10];
        for (k, s) in f[1 + n_axes..1 + n_axes + 10].iter().enumerate() {
            values[k] = num(s)?;
        }
        let steady = match f[want - 2] {
            "true" => true,
            "false" => false,
            s => {
                return Err(bad(
                    lineno,
                    format!("steady = `{s}`, expected true or false"),
                ));
            }
        };
        let failure = (!f[want - 1].is_empty()).then(|| f[want - 1].to_string());
        rows.push(Row {
            index,
            point,
            values,
            steady,
            failure,
        });
    }
    Ok(rows)
}

/// Best instance per metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Best {
    /// Instance number.
    pub index: usize,
    /// Its axis values by key.
    pub point: BTreeMap<String, f64>,
    /// The metric's value.
    pub value: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Sweep name.
    pub name: String,
    /// Base design name.
    pub design: String,
    /// Mode.
    pub mode: String,
    /// Instances in the sweep.
    pub instances: usize,
    /// Instances that diverged.
    pub diverged: usize,
    /// Steps per instance.
    pub steps_per_instance: u64,
    /// Axes and values.
    pub axes: BTreeMap<String, Vec<f64>>,
    /// Best instance per metric (fastest, most efficient, cheapest transport, tightest turn).
    pub best: BTreeMap<String, Best>,
    /// `cpu` or `gpu` (for merged shards, the first shard's).
    pub backend: String,
    /// The GPU adapter, when one was used.
    pub adapter: Option<String>,
    /// Wall time of the simulation (s).
    pub wall_s: f64,
    /// Instance-steps per second.
    pub instance_steps_per_s: f64,
}

fn best_by(sweep: &Sweep, rows: &[Row], column: usize, maximise: bool) -> Option<Best> {
    rows.iter()
        .filter(|r| r.failure.is_none())
        .filter_map(|r| r.values[column].map(|v| (r, v)))
        .filter(|(_, v)| column != col::COT || *v > 0.0)
        .reduce(|a, b| {
            if (b.1 > a.1) == maximise && b.1 != a.1 {
                b
            } else {
                a
            }
        })
        .map(|(r, v)| Best {
            index: r.index,
            point: sweep
                .axes
                .iter()
                .map(|(k, _)| k.clone())
                .zip(r.point.iter().copied())
                .collect(),
            value: v,
        })
}

/// Builds `summary.json` for the rows, run on `backend` (with `adapter`).
pub fn summary(
    sweep: &Sweep,
    rows: &[Row],
    wall_s: f64,
    backend: &str,
    adapter: Option<String>,
) -> SweepSummary {
    let steps = BatchConfig {
        mode: sweep.mode,
        dt_s: sweep.spec.dt_s,
        duration_s: sweep.spec.duration_s,
    }
    .steps();
    let mut best = BTreeMap::new();
    let mut put = |k: &str, b: Option<Best>| {
        if let Some(b) = b {
            best.insert(k.to_string(), b);
        }
    };
    put(
        "steady_surge_speed_m_s",
        best_by(sweep, rows, col::SPEED, true),
    );
    put(
        "propulsive_efficiency",
        best_by(sweep, rows, col::EFFICIENCY, true),
    );
    put(
        "cost_of_transport_j_kg_m",
        best_by(sweep, rows, col::COT, false),
    );
    put("turning_radius_m", best_by(sweep, rows, col::RADIUS, false));
    put("time_to_90pct_s", best_by(sweep, rows, col::T90, false));
    SweepSummary {
        name: sweep.spec.name.clone(),
        design: sweep.base.name.clone(),
        mode: sweep.spec.mode.clone(),
        instances: rows.len(),
        diverged: rows.iter().filter(|r| r.failure.is_some()).count(),
        steps_per_instance: steps,
        axes: sweep.axes.iter().cloned().collect(),
        best,
        backend: backend.into(),
        adapter,
        wall_s,
        instance_steps_per_s: rows.len() as f64 * steps as f64 / wall_s.max(1e-12),
    }
}

/// `shard.json`: enough to check and merge shards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// This shard's number (0-based).
    pub index: usize,
    /// Number of shards.
    pub count: usize,
    /// Instances in the whole sweep.
    pub instances: usize,
    /// The sweep spec.
    pub spec: SweepSpec,
    /// The base design as TOML (after the hold).
    pub base_design_toml: String,
    /// This shard's wall time (s).
    pub wall_s: f64,
    /// The backend it ran on.
    pub backend: String,
    /// The GPU adapter, if any.
    pub adapter: Option<String>,
}

/// Heatmaps of speed and efficiency over aspect ratio × sweep, other axes at the best
/// instance's values (named in the title).
fn heatmaps(sweep: &Sweep, rows: &[Row]) -> Result<Vec<(String, Vec<u8>)>, SweepError> {
    let ar = sweep
        .axes
        .iter()
        .position(|(k, _)| k == AR_KEY)
        .expect("required axis");
    let sw = sweep
        .axes
        .iter()
        .position(|(k, _)| k == SWEEP_KEY)
        .expect("required axis");
    let mut out = Vec::new();
    for (file, column, label, maximise) in [
        (
            "heatmap_speed.png",
            col::SPEED,
            "steady surge speed [m/s]",
            true,
        ),
        (
            "heatmap_efficiency.png",
            col::EFFICIENCY,
            "propulsive efficiency",
            true,
        ),
    ] {
        let best = best_by(sweep, rows, column, maximise);
        let anchor: Vec<f64> = best
            .as_ref()
            .map_or_else(|| sweep.point(0), |b| sweep.point(b.index));
        let others: Vec<String> = sweep
            .axes
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != ar && *k != sw)
            .map(|(k, (name, _))| format!("{name} = {}", anchor[k]))
            .collect();
        let xs = &sweep.axes[ar].1;
        let ys = &sweep.axes[sw].1;
        let mut grid = vec![None; xs.len() * ys.len()];
        for r in rows {
            let same = (0..sweep.axes.len()).all(|k| k == ar || k == sw || r.point[k] == anchor[k]);
            if !same || r.failure.is_some() {
                continue;
            }
            let ix = xs.iter().position(|x| *x == r.point[ar]);
            let iy = ys.iter().position(|y| *y == r.point[sw]);
            if let (Some(ix), Some(iy)) = (ix, iy) {
                grid[ix * ys.len() + iy] = r.values[column];
            }
        }
        let title = format!(
            "{}: {label}, {} ({}){}",
            sweep.spec.name,
            sweep.base.name,
            sweep.spec.mode,
            if others.is_empty() {
                String::new()
            } else {
                format!(", at the best's {}", others.join(", "))
            }
        );
        let best_cell = best.map(|b| {
            let p = sweep.point(b.index);
            (
                xs.iter().position(|x| *x == p[ar]).unwrap_or(0),
                ys.iter().position(|y| *y == p[sw]).unwrap_or(0),
            )
        });
        let png = plot::heatmap_png(
            &title,
            "caudal fin aspect ratio",
            xs,
            "leading-edge sweep [deg]",
            ys,
            &grid,
            label,
            best_cell,
        )
        .map_err(|e| SweepError::Write(e.to_string()))?;
        out.push((file.to_string(), png));
    }
    Ok(out)
}

/// Writes a sweep's (or a shard's) results into `dir` atomically: `results.csv`,
/// `summary.json`, and for a whole sweep the heatmaps, for a shard `shard.json`.
#[allow(clippy::too_many_arguments)]
pub fn write_results(
    dir: &Path,
    sweep: &Sweep,
    rows: &[Row],
    wall_s: f64,
    backend: &str,
    adapter: Option<String>,
    shard: Option<(usize, usize)>,
) -> Result<SweepSummary, SweepError> {
    write_results_with_runs(dir, sweep, rows, wall_s, backend, adapter, shard, &[])
}

/// The trajectories of chosen instances, as swimmer-run/1 runs under `runs/instance-N/`,
/// simulated with the f64 CPU reference (the batch itself keeps only summaries).
pub fn trajectory_files(
    sweep: &Sweep,
    which: &[usize],
) -> Result<Vec<(String, Vec<u8>)>, SweepError> {
    let mut out = Vec::new();
    for &i in which {
        if i >= sweep.len() {
            return Err(SweepError::Design(format!(
                "--trajectories {i}: the sweep has instances 0..{}",
                sweep.len()
            )));
        }
        let d = sweep.design_of(i)?;
        let sw = d.swimmer();
        let cfg = crate::engine::simulate::SimConfig {
            duration_s: sweep.spec.duration_s,
            dt_s: sweep.spec.dt_s,
            frame_rate_hz: 30.0,
            mode: sweep.mode,
            inputs: d.default_inputs(),
            initial: rest_state(),
        };
        let tr = crate::engine::simulate::simulate(&sw, &cfg);
        let name = format!("instance-{i}");
        let run = crate::engine::record::to_run(&d, &sw, &cfg, &tr, &name);
        let title = format!("{} instance {i}", sweep.spec.name);
        let png =
            plot::trajectory_png(&tr, &title).map_err(|e| SweepError::Write(e.to_string()))?;
        out.push((
            format!("runs/{name}/run.toml"),
            run.meta.to_toml().into_bytes(),
        ));
        out.push((
            format!("runs/{name}/kinematics.csv"),
            run.kinematics.to_csv().into_bytes(),
        ));
        out.push((format!("runs/{name}/trajectory.png"), png));
    }
    Ok(out)
}

/// As [`write_results`], with extra files (such as [`trajectory_files`]) in the same atomic
/// write.
#[allow(clippy::too_many_arguments)]
pub fn write_results_with_runs(
    dir: &Path,
    sweep: &Sweep,
    rows: &[Row],
    wall_s: f64,
    backend: &str,
    adapter: Option<String>,
    shard: Option<(usize, usize)>,
    extra: &[(String, Vec<u8>)],
) -> Result<SweepSummary, SweepError> {
    let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
    for (name, bytes) in extra {
        files.insert(name.as_str(), bytes.clone());
    }
    files.insert("results.csv", results_csv(sweep, rows).into_bytes());
    let sum = summary(sweep, rows, wall_s, backend, adapter.clone());
    files.insert(
        "summary.json",
        (serde_json::to_string_pretty(&sum).expect("serialises") + "\n").into_bytes(),
    );
    let maps;
    match shard {
        Some((index, count)) => {
            let info = ShardInfo {
                index,
                count,
                instances: sweep.len(),
                spec: sweep.spec.clone(),
                base_design_toml: sweep.base.to_toml(),
                wall_s,
                backend: backend.to_string(),
                adapter,
            };
            files.insert(
                "shard.json",
                (serde_json::to_string_pretty(&info).expect("serialises") + "\n").into_bytes(),
            );
        }
        None => {
            maps = heatmaps(sweep, rows)?;
            for (name, png) in &maps {
                files.insert(name.as_str(), png.clone());
            }
        }
    }
    write_dir_atomically(dir, &files).map_err(|e| SweepError::Write(e.to_string()))?;
    Ok(sum)
}

/// Joins shard directories into what one unsharded run writes; returns the sweep and rows.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepSummary, SweepError> {
    let mut infos = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p).map_err(|source| SweepError::Io {
            path: p.clone(),
            source,
        })?;
        let info: ShardInfo = serde_json::from_str(&text)
            .map_err(|e| SweepError::Merge(format!("{}: {e}", p.display())))?;
        infos.push((d.clone(), info));
    }
    let Some((_, first)) = infos.first() else {
        return Err(SweepError::Merge("no shard directories given".into()));
    };
    for (d, i) in &infos {
        if i.spec != first.spec
            || i.base_design_toml != first.base_design_toml
            || i.count != first.count
            || i.instances != first.instances
        {
            return Err(SweepError::Merge(format!(
                "{} belongs to another sweep than {}",
                d.display(),
                infos[0].0.display()
            )));
        }
    }
    let mut seen: Vec<usize> = infos.iter().map(|(_, i)| i.index).collect();
    seen.sort_unstable();
    let want: Vec<usize> = (0..first.count).collect();
    if seen != want {
        return Err(SweepError::Merge(format!(
            "expected shards 0..{} once each, found {seen:?}",
            first.count
        )));
    }
    let base = Design::parse(&first.base_design_toml, Path::new("shard.json base design"))
        .map_err(|e| SweepError::Design(e.to_string()))?;
    let mode = if first.spec.mode == "6dof" {
        Mode::SixDof
    } else {
        Mode::Planar
    };
    let sweep = Sweep::assemble(first.spec.clone(), base, mode, Path::new("shard.json"))?;
    let mut rows = Vec::new();
    for (d, i) in &infos {
        let p = d.join("results.csv");
        let text = std::fs::read_to_string(&p).map_err(|source| SweepError::Io {
            path: p.clone(),
            source,
        })?;
        let part = parse_results(&sweep, &text, &p)?;
        let expected = sweep.shard(i.index, i.count);
        if part.iter().map(|r| r.index).collect::<Vec<_>>() != expected {
            return Err(SweepError::Merge(format!(
                "{}: rows do not match shard {}/{}",
                p.display(),
                i.index,
                i.count
            )));
        }
        rows.extend(part);
    }
    rows.sort_by_key(|r| r.index);
    let wall: f64 = infos.iter().map(|(_, i)| i.wall_s).sum();
    write_results(
        out,
        &sweep,
        &rows,
        wall,
        &first.backend,
        first.adapter.clone(),
        None,
    )
}
