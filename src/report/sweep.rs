//! A sweep's output directory: `results.csv`, `summary.json`, plots of speed and efficiency
//! (heatmaps over two axes, lines over one), `shard.json` for a shard, and chosen trajectories.

use crate::io::output::write_dir_atomically;
use crate::report::{ReportError, plot};
use crate::sweep::{AR_KEY, Row, SWEEP_KEY, ShardInfo, Sweep, SweepError, SweepSummary, Column};
use crate::sweep::{best_by, results_csv, summary, trajectories};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An axis' label on a plot: its meaning where it is the fin's planform, else its key and unit.
fn axis_label(sweep: &Sweep, k: usize) -> String {
    let (key, _) = &sweep.axes[k];
    match key.as_str() {
        AR_KEY => "caudal fin aspect ratio".into(),
        SWEEP_KEY => "leading-edge sweep [deg]".into(),
        _ => format!("{key} [{}]", sweep.keys[k].unit),
    }
}

/// The plots of speed and efficiency: over one axis a line (`line_speed.png`,
/// `line_efficiency.png`); over two or more, heatmaps (`heatmap_*.png`) over aspect ratio ×
/// sweep where both are swept, else the first two axes, other axes at the best instance's
/// values (named in the title).
fn heatmaps(sweep: &Sweep, rows: &[Row]) -> Result<Vec<(String, Vec<u8>)>, ReportError> {
    let metrics = [
        (
            "speed",
            Column::SteadySurgeSpeed,
            "steady surge speed [m/s]",
            true,
        ),
        (
            "efficiency",
            Column::PropulsiveEfficiency,
            "propulsive efficiency",
            true,
        ),
    ];
    if sweep.axes.len() == 1 {
        let mut out = Vec::new();
        for (name, column, label, _) in metrics {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.failure.is_none())
                .filter_map(|r| r.get(column).map(|v| (r.point[0], v)))
                .collect();
            let title = format!(
                "{}: {label}, {} ({})",
                sweep.spec.name, sweep.base.name, sweep.spec.mode
            );
            let png = plot::scatter_png(
                &title,
                &axis_label(sweep, 0),
                label,
                &[(label.to_string(), Some(0), 4, pts)],
                true,
            )?;
            out.push((format!("line_{name}.png"), png));
        }
        return Ok(out);
    }
    let pos = |key: &str| sweep.axes.iter().position(|(k, _)| k == key);
    let (ar, sw) = match (pos(AR_KEY), pos(SWEEP_KEY)) {
        (Some(a), Some(s)) => (a, s),
        _ => (0, 1),
    };
    let mut out = Vec::new();
    for (name, column, label, maximise) in metrics {
        let file = format!("heatmap_{name}.png");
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
                grid[ix * ys.len() + iy] = r.get(column);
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
            &axis_label(sweep, ar),
            xs,
            &axis_label(sweep, sw),
            ys,
            &grid,
            label,
            best_cell,
        )?;
        out.push((file, png));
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
) -> Result<SweepSummary, ReportError> {
    write_results_with_runs(dir, sweep, rows, wall_s, backend, adapter, shard, &[])
}

/// The trajectories of chosen instances ([`trajectories`]) as swimmer-run/1 runs under
/// `runs/instance-N/`, each with its trajectory plot.
pub fn trajectory_files(
    sweep: &Sweep,
    which: &[usize],
) -> Result<Vec<(String, Vec<u8>)>, ReportError> {
    let mut out = Vec::new();
    for t in trajectories(sweep, which)? {
        let title = format!("{} instance {}", sweep.spec.name, t.instance);
        let png = plot::trajectory_png(&t.trajectory, &title)?;
        let name = format!("instance-{}", t.instance);
        for (file, bytes) in t.run.files() {
            out.push((format!("runs/{name}/{file}"), bytes));
        }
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
) -> Result<SweepSummary, ReportError> {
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
    write_dir_atomically(dir, &files)?;
    Ok(sum)
}

/// Joins shard directories (`caudal merge`) and writes exactly what one unsharded run writes,
/// the trajectories each shard wrote under `runs/` included.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepSummary, ReportError> {
    let m = crate::sweep::merge_shards(dirs)?;
    // The trajectories each shard wrote (listed in its manifest) go into the merged runs/.
    let mut runs = Vec::new();
    for d in dirs {
        let listed = crate::io::output::manifest(d).unwrap_or_default();
        for name in listed.iter().filter(|n| n.starts_with("runs/")) {
            let p = d.join(name);
            let bytes = std::fs::read(&p).map_err(|source| SweepError::Io {
                path: p.clone(),
                source,
            })?;
            runs.push((name.clone(), bytes));
        }
    }
    write_results_with_runs(
        out, &m.sweep, &m.rows, m.wall_s, &m.backend, m.adapter, None, &runs,
    )
}
