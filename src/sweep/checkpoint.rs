//! A sweep runs in chunks, and each finished chunk is kept on disk, so an interrupted sweep
//! (Ctrl-C, a kill, a node that fails) resumes without recomputing what it finished.
//!
//! The work lives in a hidden sibling of the output directory, `.NAME.sweep-work/`:
//! `rows.csv` (the finished chunks' rows, in the `results.csv` format, appended chunk by chunk)
//! and `checkpoint.json` (which sweep, shard and chunk size it belongs to, and how many chunks
//! are done, written atomically after each chunk's rows). A kill between the two leaves rows of
//! an unfinished chunk in `rows.csv`; resuming drops them. When the results are written the
//! work directory is removed.

use super::{Row, Sweep, SweepError, parse_results, results_csv};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a work directory belongs to; a resume must match it exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// `caudal-sweep-checkpoint/1`.
    pub format: String,
    /// The sweep spec and base design, as TOML.
    pub sweep: String,
    /// The shard `[I, N]`, if any.
    pub shard: Option<[usize; 2]>,
    /// Instances per chunk.
    pub chunk: usize,
    /// Chunks in all.
    pub chunks: usize,
    /// Chunks finished.
    pub done: usize,
    /// Seconds spent simulating the finished chunks.
    pub wall_s: f64,
    /// The backend the chunks ran on (`cpu`, `cpu-f32`, `gpu`, ...): a resume on another
    /// would mix its numbers with theirs.
    #[serde(default)]
    pub backend: String,
}

const FORMAT: &str = "caudal-sweep-checkpoint/1";

/// An open work directory, locked against other processes while it is open.
#[derive(Debug)]
pub struct Work {
    dir: PathBuf,
    lock: Option<crate::io::output::WorkLock>,
    /// Its checkpoint.
    pub checkpoint: Checkpoint,
    /// The rows of the chunks a stopped run finished, as opened (later chunks' rows are the
    /// caller's).
    pub rows: Vec<Row>,
}

/// A failed write of the work directory: the output's error (a full disk, a read-only mount),
/// naming the file.
fn write_err(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| {
        SweepError::Output(crate::io::output::OutputError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The work directory of the output `out`.
pub fn work_dir(out: &Path) -> PathBuf {
    hidden_sibling(out, "sweep-work")
}

/// `.NAME.KIND` beside the output `out` named NAME: where a command keeps the work that lets
/// an interrupted run resume (the sweep's chunks, the optimiser's batches).
pub fn hidden_sibling(out: &Path, kind: &str) -> PathBuf {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let base = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    parent.join(format!(".{base}.{kind}"))
}

fn identity(sweep: &Sweep) -> String {
    format!(
        "{}\n# base design\n{}",
        toml::to_string(&sweep.spec).expect("a spec serialises"),
        sweep.base.to_toml()
    )
}

impl Work {
    /// Opens the work directory for writing `out`: a new one, or with `resume` the one an
    /// interrupted run of the same sweep, shard, chunk size and backend left. It is locked
    /// first: one another running process holds is refused, naming it. One with finished
    /// chunks is refused without `resume` (so it is never thrown away unasked); one with none
    /// (a run stopped before its first chunk) starts afresh, as `resume` without one does.
    pub fn open(
        out: &Path,
        sweep: &Sweep,
        shard: Option<(usize, usize)>,
        chunk: usize,
        chunks: usize,
        backend: &str,
        resume: bool,
    ) -> Result<Self, SweepError> {
        let dir = work_dir(out);
        let cp_path = dir.join("checkpoint.json");
        let want = Checkpoint {
            format: FORMAT.into(),
            sweep: identity(sweep),
            shard: shard.map(|(i, n)| [i, n]),
            chunk,
            chunks,
            done: 0,
            wall_s: 0.0,
            backend: backend.to_string(),
        };
        let lock = crate::io::output::lock_work_dir(&dir)?;
        let finished = std::fs::read_to_string(&cp_path)
            .ok()
            .and_then(|t| serde_json::from_str::<Checkpoint>(&t).ok())
            .is_none_or(|cp| cp.done > 0);
        if cp_path.exists() && finished {
            if !resume {
                return Err(SweepError::Resume(format!(
                    "{} holds the finished chunks of an interrupted run: pass --resume to finish it, or delete that directory to start over",
                    dir.display()
                )));
            }
            let text = std::fs::read_to_string(&cp_path).map_err(io(&cp_path))?;
            let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| {
                SweepError::Resume(format!(
                    "{}: not a sweep checkpoint: {e}",
                    cp_path.display()
                ))
            })?;
            if cp.format != FORMAT
                || cp.sweep != want.sweep
                || cp.shard != want.shard
                || cp.chunk != chunk
                || cp.chunks != chunks
            {
                return Err(SweepError::Resume(format!(
                    "{} belongs to another sweep, shard or chunk size than this one: resume with the same sweep file and options, or delete it to start over",
                    dir.display()
                )));
            }
            if cp.backend != want.backend {
                return Err(SweepError::Resume(format!(
                    "{} holds chunks run on {}, and this run is on {}: their numbers would mix; resume on {} (--backend/--precision), or delete it to start over",
                    dir.display(),
                    if cp.backend.is_empty() { "an unrecorded backend" } else { &cp.backend },
                    want.backend,
                    if cp.backend.is_empty() { "the same" } else { &cp.backend },
                )));
            }
            let rows_path = dir.join("rows.csv");
            let text = std::fs::read_to_string(&rows_path).map_err(io(&rows_path))?;
            // Rows past the checkpoint (a chunk killed, or stopped by a full disk, before its
            // checkpoint, its last line perhaps cut short) are dropped unread.
            let keep = cp.done * chunk;
            let text: String = text.lines().take(1 + keep).flat_map(|l| [l, "\n"]).collect();
            let all = parse_results(sweep, &text, &rows_path)?;
            let keep = keep.min(all.len());
            let rows = all.into_iter().take(keep).collect();
            let w = Self {
                dir,
                lock: Some(lock),
                checkpoint: cp,
                rows,
            };
            w.rewrite_rows(sweep)?;
            return Ok(w);
        }
        // `resume` with nothing to resume starts the run: a requeued cluster task passes
        // --resume on every start, its first included.
        let w = Self {
            dir,
            lock: Some(lock),
            checkpoint: want,
            rows: Vec::new(),
        };
        w.rewrite_rows(sweep)?;
        w.save_checkpoint()?;
        Ok(w)
    }

    /// The work directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `rows.csv` with exactly the rows kept, through a temporary renamed into place.
    fn rewrite_rows(&self, sweep: &Sweep) -> Result<(), SweepError> {
        let p = self.dir.join("rows.csv");
        let tmp = self.dir.join("rows.csv.tmp");
        std::fs::write(&tmp, results_csv(sweep, &self.rows)).map_err(write_err(&tmp))?;
        std::fs::rename(&tmp, &p).map_err(write_err(&p))
    }

    fn save_checkpoint(&self) -> Result<(), SweepError> {
        let p = self.dir.join("checkpoint.json");
        let tmp = self.dir.join("checkpoint.json.tmp");
        let text = serde_json::to_string_pretty(&self.checkpoint).expect("serialises") + "\n";
        std::fs::write(&tmp, text).map_err(write_err(&tmp))?;
        std::fs::rename(&tmp, &p).map_err(write_err(&p))
    }

    /// Records a finished chunk: its rows appended (and flushed to disk) first, then the
    /// checkpoint.
    pub fn finish_chunk(
        &mut self,
        sweep: &Sweep,
        rows: &[Row],
        wall_s: f64,
    ) -> Result<(), SweepError> {
        let p = self.dir.join("rows.csv");
        let csv = results_csv(sweep, rows);
        let body = csv.split_once('\n').map_or("", |(_, b)| b);
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&p)
            .map_err(write_err(&p))?;
        f.write_all(body.as_bytes()).map_err(write_err(&p))?;
        f.sync_all().map_err(write_err(&p))?;
        self.checkpoint.done += 1;
        self.checkpoint.wall_s += wall_s;
        self.save_checkpoint()
    }

    /// Removes the work directory once the results are written.
    pub fn remove(mut self) -> Result<(), SweepError> {
        drop(self.lock.take());
        for name in [
            "rows.csv",
            "checkpoint.json",
            "rows.csv.tmp",
            "checkpoint.json.tmp",
            crate::io::output::LOCK,
        ] {
            let p = self.dir.join(name);
            if p.exists() {
                std::fs::remove_file(&p).map_err(io(&p))?;
            }
        }
        // Only if nothing else was put there.
        std::fs::remove_dir(&self.dir).map_err(io(&self.dir))
    }
}
