//! The work directory that lets `caudal optimize --resume` go on after an interruption.
//!
//! Everything is deterministic given the seed, so a resumed run replays the optimiser from the
//! start and takes each batch it finished before from the work directory
//! (`.NAME.optimize-work/batches.jsonl`, one line per batch, appended and flushed as each batch
//! ends) instead of simulating it again; the first batch not there is simulated, and so on.
//! A batch's line records its candidates' variable values, and a resumed batch must match
//! them exactly (else the work belongs to another optimisation and is refused).

use super::OptimizeError;
use crate::sweep::Row;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The batches run so far and those cached by an interrupted run.
pub struct Work {
    dir: PathBuf,
    lock: Option<crate::io::output::WorkLock>,
    cached: Vec<(Vec<Vec<f64>>, Vec<Row>)>,
    next: usize,
    /// Batches taken from the cache.
    pub resumed: usize,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OptimizeError + '_ {
    move |source| OptimizeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A failed write of the work directory: the output's error (exit 5), naming the file.
fn written(path: &Path) -> impl FnOnce(std::io::Error) -> OptimizeError + '_ {
    move |source| {
        OptimizeError::Output(crate::io::output::OutputError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// The work directory of the output `out`.
pub fn work_dir(out: &Path) -> PathBuf {
    crate::sweep::checkpoint::hidden_sibling(out, "optimize-work")
}

fn row_json(r: &Row) -> serde_json::Value {
    serde_json::json!({"values": r.values, "steady": r.steady, "failure": r.failure})
}

fn row_from(point: Vec<f64>, v: &serde_json::Value) -> Option<Row> {
    let vals = v["values"].as_array()?;
    let mut values = [None; crate::sweep::METRIC_COLUMNS.len()];
    if vals.len() != values.len() {
        return None;
    }
    for (slot, x) in values.iter_mut().zip(vals) {
        *slot = x.as_f64();
    }
    Some(Row {
        index: 0,
        point,
        values,
        steady: v["steady"].as_bool()?,
        failure: v["failure"].as_str().map(str::to_string),
    })
}

impl Work {
    /// Opens the work directory: new, or with `resume` the one an interrupted run of the same
    /// optimisation left (refused without `resume`, so it is never thrown away unasked);
    /// `resume` without one starts afresh.
    pub fn open(out: &Path, identity: &str, resume: bool) -> Result<Self, OptimizeError> {
        let dir = work_dir(out);
        let id_path = dir.join("identity.toml");
        let b_path = dir.join("batches.jsonl");
        // Locked first: one another running process holds is refused, naming it; one with no
        // finished batch (stopped before its first) starts afresh.
        let lock = crate::io::output::lock_work_dir(&dir)
            .map_err(|e| OptimizeError::Sweep(crate::sweep::SweepError::Output(e)))?;
        let finished = std::fs::metadata(&b_path).is_ok_and(|m| m.len() > 0);
        if id_path.exists() && finished {
            if !resume {
                return Err(OptimizeError::Resume(format!(
                    "{} holds the batches of an interrupted run: pass --resume to finish it, or delete that directory to start over",
                    dir.display()
                )));
            }
            let id = std::fs::read_to_string(&id_path).map_err(io(&id_path))?;
            if id != identity {
                return Err(OptimizeError::Resume(format!(
                    "{} belongs to another optimisation (file or designs changed): resume with the same file, or delete it to start over",
                    dir.display()
                )));
            }
            let text = std::fs::read_to_string(&b_path).map_err(io(&b_path))?;
            let mut cached = Vec::new();
            // A line cut short by a kill fails to parse: it and anything after are dropped.
            for line in text.lines() {
                let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
                    break;
                };
                let points: Option<Vec<Vec<f64>>> = v["points"].as_array().map(|a| {
                    a.iter()
                        .map(|p| {
                            p.as_array()
                                .map(|q| q.iter().filter_map(|x| x.as_f64()).collect())
                                .unwrap_or_default()
                        })
                        .collect()
                });
                let Some(points) = points else { break };
                let rows: Option<Vec<Row>> = v["rows"].as_array().and_then(|a| {
                    a.iter()
                        .enumerate()
                        .map(|(i, r)| row_from(points.get(i).cloned().unwrap_or_default(), r))
                        .collect()
                });
                let Some(rows) = rows else { break };
                cached.push((points, rows));
            }
            // Keep exactly the lines read, so appends follow whole lines.
            let mut keep = String::new();
            for (p, r) in &cached {
                keep += &serde_json::json!({"points": p, "rows": r.iter().map(row_json).collect::<Vec<_>>()}).to_string();
                keep.push('\n');
            }
            let tmp = dir.join("batches.jsonl.tmp");
            std::fs::write(&tmp, keep).map_err(written(&tmp))?;
            std::fs::rename(&tmp, &b_path).map_err(written(&b_path))?;
            return Ok(Self {
                dir,
                lock: Some(lock),
                cached,
                next: 0,
                resumed: 0,
            });
        }
        // `resume` with nothing to resume starts the run: a requeued cluster task passes
        // --resume on every start, its first included.
        std::fs::write(&id_path, identity).map_err(written(&id_path))?;
        std::fs::write(&b_path, "").map_err(written(&b_path))?;
        Ok(Self {
            dir,
            lock: Some(lock),
            cached: Vec::new(),
            next: 0,
            resumed: 0,
        })
    }

    /// Removes the work directory once the results are written.
    pub fn remove(mut self) -> Result<(), OptimizeError> {
        drop(self.lock.take());
        for name in [
            "identity.toml",
            "batches.jsonl",
            "batches.jsonl.tmp",
            crate::io::output::LOCK,
        ] {
            let p = self.dir.join(name);
            if p.exists() {
                std::fs::remove_file(&p).map_err(io(&p))?;
            }
        }
        std::fs::remove_dir(&self.dir).map_err(io(&self.dir))
    }

    /// The rows of one batch: from the cache when an interrupted run finished it, else run
    /// and recorded.
    pub(super) fn batch(
        &mut self,
        points: Vec<Vec<f64>>,
        run: impl FnOnce() -> Result<Vec<Row>, OptimizeError>,
    ) -> Result<Vec<Row>, OptimizeError> {
        let k = self.next;
        self.next += 1;
        if let Some((p, rows)) = self.cached.get(k) {
            if *p != points {
                return Err(OptimizeError::Resume(format!(
                    "{}: batch {k} was run with other candidates than this run asks for: the work belongs to another optimisation; delete it to start over",
                    self.dir.display()
                )));
            }
            self.resumed += 1;
            return Ok(rows.clone());
        }
        let rows = run()?;
        let path = self.dir.join("batches.jsonl");
        let line = serde_json::json!({"points": points, "rows": rows.iter().map(row_json).collect::<Vec<_>>()}).to_string() + "\n";
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(written(&path))?;
        f.write_all(line.as_bytes()).map_err(written(&path))?;
        f.sync_all().map_err(written(&path))?;
        Ok(rows)
    }
}
