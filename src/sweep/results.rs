//! `results.csv`, `summary.json` and `shard.json`: written, read back, and shards joined.

use super::run::{Column, METRIC_COLUMNS, Row};
use super::{Sweep, SweepError, SweepSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
        let mut values = [None; METRIC_COLUMNS.len()];
        for (k, s) in f[1 + n_axes..1 + n_axes + METRIC_COLUMNS.len()]
            .iter()
            .enumerate()
        {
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

/// The row of `rows` with the largest (`maximise`) or smallest value in metric `column`, among
/// those that did not diverge and have one (a cost of transport only where positive), with its
/// point on `sweep`'s axes; the first such row on a tie.
pub fn best_by(sweep: &Sweep, rows: &[Row], column: Column, maximise: bool) -> Option<Best> {
    rows.iter()
        .filter(|r| r.failure.is_none())
        .filter_map(|r| r.get(column).map(|v| (r, v)))
        .filter(|(_, v)| column != Column::CostOfTransport || *v > 0.0)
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
    let steps = sweep.batch_config().steps();
    let mut best = BTreeMap::new();
    let mut put = |k: &str, b: Option<Best>| {
        if let Some(b) = b {
            best.insert(k.to_string(), b);
        }
    };
    put(
        "steady_surge_speed_m_s",
        best_by(sweep, rows, Column::SteadySurgeSpeed, true),
    );
    put(
        "propulsive_efficiency",
        best_by(sweep, rows, Column::PropulsiveEfficiency, true),
    );
    put(
        "cost_of_transport_j_kg_m",
        best_by(sweep, rows, Column::CostOfTransport, false),
    );
    put("turning_radius_m", best_by(sweep, rows, Column::TurningRadius, false));
    put("time_to_90pct_s", best_by(sweep, rows, Column::TimeTo90pct, false));
    SweepSummary {
        name: sweep.spec.name.clone(),
        design: sweep.base.name.clone(),
        mode: sweep.mode.name().into(),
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

/// Shards joined: the sweep, every row in order, the summed wall time, and the first shard's
/// backend and adapter.
pub struct Merged {
    /// The sweep the shards belong to.
    pub sweep: Sweep,
    /// Every instance's row, by instance number.
    pub rows: Vec<Row>,
    /// The shards' wall times added up (s).
    pub wall_s: f64,
    /// The first shard's backend.
    pub backend: String,
    /// Its adapter.
    pub adapter: Option<String>,
}

/// Reads shard directories and joins them into the rows one unsharded run computes.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<Merged, SweepError> {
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
    let base =
        crate::design::load_text(&first.base_design_toml, Path::new("shard.json base design"))
            .map_err(|e| SweepError::Design(e.to_string()))?;
    let sweep = Sweep::assemble(
        first.spec.clone(),
        base,
        first.spec.mode,
        Path::new("shard.json"),
    )?;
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
    Ok(Merged {
        sweep,
        rows,
        wall_s: wall,
        backend: first.backend.clone(),
        adapter: first.adapter.clone(),
    })
}
