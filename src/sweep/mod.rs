//! Design sweeps: a base design, axes over any numeric design key (the caudal fin's aspect
//! ratio and leading-edge sweep in the built-in one), every combination simulated in batches,
//! and results a person can read at a glance (`results.csv`, `summary.json`, heatmaps over two
//! axes or line plots over one).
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
//! hold = "span"                 # with an aspect-ratio axis: what the fin keeps, span or area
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

pub mod checkpoint;
pub mod execute;
mod results;
mod run;

pub use results::{
    Best, Merged, ShardInfo, SweepSummary, best_by, merge_shards, parse_results, results_csv,
    summary,
};
pub use execute::{Event, Finished, Settings, execute};
pub use run::{
    Column, InstanceTrajectory, METRIC_COLUMNS, Plan, Row, available_memory, bytes_per_instance, plan,
    run, run_cpu, run_designs, trajectories,
};

use crate::design::Design;
use crate::design::keys::{self, Key};
use crate::model::swimmer::Mode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default sweep, built into the binary.
pub const DEFAULT_SWEEP_TOML: &str = include_str!("../../designs/sweep/ar-sweep.toml");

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
    /// An interrupted sweep cannot be resumed, or must be.
    #[error("{0}")]
    Resume(String),
    /// The sweep cannot fit this machine.
    #[error("{0}")]
    TooLarge(String),
    /// The backend failed while running the batch.
    #[error(transparent)]
    Backend(#[from] crate::engine::BackendError),
    /// The output directory cannot be written.
    #[error(transparent)]
    Output(#[from] crate::io::output::OutputError),
    /// The caller cancelled the run between chunks.
    #[error("cancelled after {done} of {chunks} chunk(s){}", kept.as_ref().map(|k| format!("; the finished chunks are kept in {}: run the same sweep again with resume (--resume) to finish it", k.display())).unwrap_or_default())]
    Cancelled {
        /// Chunks finished.
        done: usize,
        /// Chunks in all.
        chunks: usize,
        /// Where the finished chunks are kept, if anywhere.
        kept: Option<PathBuf>,
    },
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
    pub mode: Mode,
    /// Simulated time per instance (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// `span` or `area`: what the caudal fin keeps while its aspect ratio varies (required
    /// with a `caudal_fin.aspect_ratio` axis, and only there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<Hold>,
    /// The axes.
    #[serde(default)]
    pub axis: Vec<AxisSpec>,
}

/// What the caudal fin keeps while its aspect ratio varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Hold {
    /// The span (a higher aspect ratio is a smaller fin).
    Span,
    /// The area (a higher aspect ratio is a longer, narrower fin).
    Area,
}

/// Values one axis may have.
pub const MAX_AXIS_VALUES: usize = 10_000_000;
/// Instances one sweep may have (their results are kept until written: about 200 bytes each).
pub const MAX_INSTANCES: usize = 1_000_000_000;

/// The caudal fin's aspect ratio, the axis a `hold` goes with.
pub const AR_KEY: &str = "caudal_fin.aspect_ratio";
/// The caudal fin's leading-edge sweep, the heatmaps' second axis when it is swept with the
/// aspect ratio.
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
    /// The registry entry of each axis.
    pub keys: Vec<&'static Key>,
    /// Degrees of freedom.
    pub mode: Mode,
}

/// Gives the design's caudal fin by its span or by its area (whichever `hold` keeps fixed
/// while its aspect ratio varies), at its present planform.
pub fn apply_hold(d: &mut Design, hold: Hold) {
    let p = d.caudal_planform();
    match hold {
        Hold::Span => {
            d.caudal_fin.fin.span_m = Some(p.span_m);
            d.caudal_fin.fin.area_m2 = None;
        }
        Hold::Area => {
            d.caudal_fin.fin.area_m2 = Some(p.area_m2);
            d.caudal_fin.fin.span_m = None;
        }
    }
}

fn spec_err(path: &Path, message: String) -> SweepError {
    SweepError::Spec {
        path: path.to_path_buf(),
        message,
    }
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
                Path::new("<embedded designs/sweep/ar-sweep.toml>"),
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
        let mode = spec.mode;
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
            crate::design::load(&p)
                .map_err(|e| spec_err(origin, format!("key `design` = \"{}\": {e}", spec.design)))?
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
        if spec.axis.is_empty() {
            return Err(spec_err(
                origin,
                "no [[axis]]: a sweep needs at least one axis (key = a numeric design key, see `caudal keys`)".into(),
            ));
        }
        let sweeps_ar = spec.axis.iter().any(|a| a.key == AR_KEY);
        match (spec.hold, sweeps_ar) {
            (Some(h), true) => apply_hold(&mut base, h),
            (None, false) => {}
            (None, true) => {
                return Err(spec_err(
                    origin,
                    format!(
                        "key `hold`: an axis on `{AR_KEY}` needs hold = \"span\" or \"area\", what the fin keeps while its aspect ratio varies"
                    ),
                ));
            }
            (Some(_), false) => {
                return Err(spec_err(
                    origin,
                    format!(
                        "key `hold`: it says what the fin keeps while its aspect ratio varies, and no axis is on `{AR_KEY}`: remove it"
                    ),
                ));
            }
        }
        let mut axes = Vec::new();
        let mut axis_keys = Vec::new();
        for (i, a) in spec.axis.iter().enumerate() {
            let key = format!("axis[{i}]");
            let values = match (&a.values, a.from, a.to, a.steps) {
                (Some(v), None, None, None) if !v.is_empty() => v.clone(),
                (None, Some(_), Some(_), Some(n)) if n > MAX_AXIS_VALUES => {
                    return Err(spec_err(
                        origin,
                        format!(
                            "{key} (`{}`): steps = {n}: at most {MAX_AXIS_VALUES} values an axis",
                            a.key
                        ),
                    ));
                }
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
            let entry = keys::key(&a.key).map_err(|e| spec_err(origin, format!("{key}: {e}")))?;
            if entry.get(&base).is_none() {
                return Err(spec_err(
                    origin,
                    format!(
                        "{key}: `{}` has no value in the base design{}",
                        a.key,
                        match spec.hold {
                            Some(Hold::Span) => " (after hold = \"span\")",
                            Some(Hold::Area) => " (after hold = \"area\")",
                            None => "",
                        }
                    ),
                ));
            }
            if axes.iter().any(|(k, _): &(String, Vec<f64>)| *k == a.key) {
                return Err(spec_err(
                    origin,
                    format!("{key}: `{}` is swept twice", a.key),
                ));
            }
            axes.push((a.key.clone(), values));
            axis_keys.push(entry);
        }
        let total = axes
            .iter()
            .try_fold(1usize, |acc: usize, (_, v): &(String, Vec<f64>)| {
                acc.checked_mul(v.len())
            });
        match total {
            Some(n) if n <= MAX_INSTANCES => {}
            _ => {
                return Err(spec_err(
                    origin,
                    format!(
                        "the axes make {} instances: at most {MAX_INSTANCES} in one sweep file (split it into several, or shard a smaller grid)",
                        total.map_or("more than 2^64".to_string(), |n| n.to_string())
                    ),
                ));
            }
        }
        let sweep = Self {
            spec,
            base,
            axes,
            keys: axis_keys,
            mode,
        };
        // The grid's corners (every axis at its extremes) must be valid designs: say which one
        // is not before anything runs. Every other instance is validated as its chunk is built
        // (a sweep of millions of instances would otherwise spend minutes here first).
        for i in sweep.corners() {
            sweep.design_of(i).map_err(|e| {
                spec_err(
                    origin,
                    format!("the axes' extremes make an invalid design: {e}"),
                )
            })?;
        }
        Ok(sweep)
    }

    /// The instances at the grid's corners: each axis at its smallest or largest value (at most
    /// 2^axes of them).
    pub fn corners(&self) -> Vec<usize> {
        let mut out = vec![0usize];
        let mut stride = 1;
        for (_, vals) in self.axes.iter().rev() {
            let (lo, hi) = vals.iter().enumerate().fold((0, 0), |(lo, hi), (k, v)| {
                (
                    if *v < vals[lo] { k } else { lo },
                    if *v > vals[hi] { k } else { hi },
                )
            });
            out = out
                .iter()
                .flat_map(|&base| [base + lo * stride, base + hi * stride])
                .collect();
            out.sort_unstable();
            out.dedup();
            stride *= vals.len();
        }
        out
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

    /// The validated design of instance `i`: the base design with the axis keys set through
    /// the registry.
    pub fn design_of(&self, i: usize) -> Result<Design, SweepError> {
        let point = self.point(i);
        let mut d = self.base.clone();
        for (k, x) in self.keys.iter().zip(&point) {
            k.set(&mut d, *x)
                .map_err(|e| SweepError::Design(format!("instance {i}: {e}")))?;
        }
        let label = || {
            self.axes
                .iter()
                .zip(&point)
                .map(|((k, _), x)| format!("{k} = {x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        d.validate(Path::new(&format!("instance {i} ({})", label())))
            .map_err(|e| SweepError::Design(e.to_string()))?;
        Ok(d)
    }

    /// The instance numbers of shard `index` of `count`.
    pub fn shard(&self, index: usize, count: usize) -> Vec<usize> {
        (0..self.len()).filter(|i| i % count == index).collect()
    }
}
