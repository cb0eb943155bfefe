//! Output directories and files, written so that nothing is lost and nothing is half-written.
//!
//! - **caudal never removes or replaces what it did not write.** Every directory caudal writes
//!   carries a manifest, [`MANIFEST`], listing the files it wrote there. An output directory may
//!   be replaced as a whole only when it is absent, empty, or holds exactly the files its
//!   manifest lists; an output file only when it is absent or listed in its directory's
//!   manifest. Anything else (an existing file where a directory goes, a directory without a
//!   manifest, a file someone added) is refused, naming what is in the way, before any work
//!   starts ([`check_dir`], [`check_file`]) and again at the write.
//! - **Atomic**: a directory is written into a temporary sibling `.NAME.tmp-PID` (its manifest
//!   first), then renamed into place; a file is written to `.NAME.tmp-PID` and renamed. A write
//!   that fails removes its temporary; one killed half way leaves it, and the next write beside
//!   it removes such leftovers of processes no longer running (only if they carry a manifest, so
//!   only caudal's own).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The manifest file caudal writes into every output directory.
pub const MANIFEST: &str = ".caudal-manifest";

const MANIFEST_HEADER: &str = "# caudal output manifest v1: the files caudal wrote here";

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Something caudal did not write is in the way.
    #[error(
        "refusing to write {path}: {why}; choose another output path (caudal never removes or replaces files it did not write)"
    )]
    Refused {
        /// The output path.
        path: PathBuf,
        /// What is in the way.
        why: String,
    },
    /// Writing failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The path being written.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Another running process holds the work directory.
    #[error(
        "{path} is in use by a running caudal ({holder}): wait for it to finish, or give another --out"
    )]
    Busy {
        /// The work directory.
        path: PathBuf,
        /// Who holds it: its pid, host and start time, as it wrote them.
        holder: String,
    },
}

/// The lock file in a work directory.
pub const LOCK: &str = "lock";

/// An exclusive advisory lock on a work directory (its file [`LOCK`]), held until dropped.
/// The operating system releases it when the process ends, however it ends, so a killed run
/// never leaves a stale lock; its file says who holds it.
#[derive(Debug)]
pub struct WorkLock {
    _file: std::fs::File,
}

/// Takes the lock of the work directory `dir` (made if absent), or says who holds it.
pub fn lock_work_dir(dir: &Path) -> Result<WorkLock, OutputError> {
    use std::io::{Read, Seek, Write};
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(LOCK);
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io_err(&path))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            return Err(OutputError::Busy {
                path: dir.to_path_buf(),
                holder: match holder.trim() {
                    "" => "holder unknown".into(),
                    h => h.to_string(),
                },
            });
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
    }
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let text = format!(
        "pid {} on {} since {}",
        std::process::id(),
        host_name(),
        utc(since)
    );
    file.set_len(0).map_err(io_err(&path))?;
    file.rewind().map_err(io_err(&path))?;
    file.write_all(text.as_bytes()).map_err(io_err(&path))?;
    file.sync_all().map_err(io_err(&path))?;
    Ok(WorkLock { _file: file })
}

/// This machine's name, as the kernel gives it (else the environment's).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())
        .unwrap_or_else(|| "this host".into())
}

/// A Unix time (s) as `YYYY-MM-DD HH:MM:SS UTC` (the proleptic Gregorian calendar, by Howard
/// Hinnant's civil-from-days algorithm).
pub fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn io_err(p: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: p.to_path_buf(),
        source,
    }
}

fn parent_of(p: &Path) -> &Path {
    p.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// The files a directory's manifest lists (empty when there is no manifest).
pub fn manifest(dir: &Path) -> Option<BTreeSet<String>> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).ok()?;
    let mut lines = text.lines();
    if lines.next() != Some(MANIFEST_HEADER) {
        return None;
    }
    Some(
        lines
            .filter(|l| !l.is_empty())
            .map(str::to_string)
            .collect(),
    )
}

fn manifest_text(names: &BTreeSet<String>) -> String {
    let mut out = String::from(MANIFEST_HEADER);
    out.push('\n');
    for n in names {
        out.push_str(n);
        out.push('\n');
    }
    out
}

/// Every file under `dir`, as `/`-separated paths relative to it, sorted.
pub fn files_under(dir: &Path) -> Result<Vec<String>, OutputError> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let here = dir.join(&rel);
        for e in std::fs::read_dir(&here).map_err(io_err(&here))? {
            let e = e.map_err(io_err(&here))?;
            let r = rel.join(e.file_name());
            let ft = e.file_type().map_err(io_err(&here))?;
            if ft.is_dir() {
                stack.push(r);
            } else {
                out.push(r.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Checks that `dir` may receive a whole output directory: absent, empty, or a directory caudal
/// wrote holding only the files its manifest lists.
pub fn check_dir(dir: &Path) -> Result<(), OutputError> {
    let refuse = |why: String| OutputError::Refused {
        path: dir.to_path_buf(),
        why,
    };
    let Ok(meta) = std::fs::symlink_metadata(dir) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(refuse("it exists and is not a directory".into()));
    }
    let files = files_under(dir)?;
    if files.is_empty() {
        return Ok(());
    }
    let Some(listed) = manifest(dir) else {
        return Err(refuse(format!(
            "it is a directory caudal did not write (no {MANIFEST}), holding {}",
            preview(&files)
        )));
    };
    let foreign: Vec<String> = files
        .into_iter()
        .filter(|f| f != MANIFEST && !listed.contains(f))
        .collect();
    if !foreign.is_empty() {
        return Err(refuse(format!(
            "it holds files caudal did not write: {}",
            preview(&foreign)
        )));
    }
    Ok(())
}

/// Checks that `path` may receive an output file: absent, or listed in its directory's
/// manifest.
pub fn check_file(path: &Path) -> Result<(), OutputError> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    let refuse = |why: &str| OutputError::Refused {
        path: path.to_path_buf(),
        why: why.to_string(),
    };
    if meta.is_dir() {
        return Err(refuse("it is a directory"));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match manifest(parent_of(path)) {
        Some(m) if m.contains(&name) => Ok(()),
        _ => Err(refuse("it exists and caudal did not write it")),
    }
}

fn preview(files: &[String]) -> String {
    let shown: Vec<&str> = files.iter().take(5).map(String::as_str).collect();
    if files.len() > 5 {
        format!("{} and {} more", shown.join(", "), files.len() - 5)
    } else {
        shown.join(", ")
    }
}

/// Removes leftovers `.BASE.tmp-PID` and `.BASE.old-PID` of caudal processes no longer
/// running (a write that was killed), beside `target`. Only entries that carry a manifest
/// (directories) or whose name has that exact form (files) are touched.
fn clean_leftovers(target: &Path) {
    let parent = parent_of(target);
    let Some(base) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(&format!(".{base}.")) else {
            continue;
        };
        let Some(pid) = rest
            .strip_prefix("tmp-")
            .or_else(|| rest.strip_prefix("old-"))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid == std::process::id() || process_alive(pid) {
            continue;
        }
        let p = e.path();
        if p.is_dir() {
            if p.join(MANIFEST).is_file() {
                let _ = std::fs::remove_dir_all(&p);
            }
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
}

fn process_alive(pid: u32) -> bool {
    // Where /proc is not available, assume it is running (and leave its files alone).
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// Writes `files` (names may contain `/` for sub-directories) as the directory `dir`, through
/// a temporary sibling renamed into place, with a manifest; refused (see [`check_dir`]) if
/// something caudal did not write is in the way.
pub fn write_dir_atomically(
    dir: &Path,
    files: &BTreeMap<&str, Vec<u8>>,
) -> Result<(), OutputError> {
    check_dir(dir)?;
    let parent = parent_of(dir);
    std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    clean_leftovers(dir);
    let base = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = parent.join(format!(".{base}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
    let result = (|| {
        let names: BTreeSet<String> = files.keys().map(|n| n.to_string()).collect();
        std::fs::write(tmp.join(MANIFEST), manifest_text(&names))
            .map_err(io_err(&tmp.join(MANIFEST)))?;
        for (name, bytes) in files {
            let p = tmp.join(name);
            if let Some(sub) = p.parent() {
                std::fs::create_dir_all(sub).map_err(io_err(sub))?;
            }
            std::fs::write(&p, bytes).map_err(io_err(&p))?;
        }
        if std::fs::symlink_metadata(dir).is_ok() {
            // Checked above: absent, empty, or only caudal's files.
            let old = parent.join(format!(".{base}.old-{}", std::process::id()));
            std::fs::rename(dir, &old).map_err(io_err(dir))?;
            std::fs::rename(&tmp, dir).map_err(io_err(dir))?;
            std::fs::remove_dir_all(&old).map_err(io_err(&old))?;
        } else {
            std::fs::rename(&tmp, dir).map_err(io_err(dir))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// Writes files beside each other in `dir` (which may hold other things), each through a
/// temporary name renamed into place, and adds them to `dir`'s manifest; refused (see
/// [`check_file`]) if any would replace a file caudal did not write.
pub fn write_files_atomically(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), OutputError> {
    for (name, _) in files {
        check_file(&dir.join(name))?;
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut listed = manifest(dir).unwrap_or_default();
    for (name, _) in files {
        listed.insert(name.clone());
    }
    // The manifest first: a file it lists that is not there yet is harmless.
    let m = dir.join(MANIFEST);
    let mtmp = dir.join(format!(".{MANIFEST}.tmp-{}", std::process::id()));
    std::fs::write(&mtmp, manifest_text(&listed)).map_err(io_err(&mtmp))?;
    std::fs::rename(&mtmp, &m).map_err(io_err(&m))?;
    for (name, bytes) in files {
        let p = dir.join(name);
        clean_leftovers(&p);
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
        if let Err(e) = std::fs::rename(&tmp, &p) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io_err(&p)(e));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(names: &[&'static str]) -> BTreeMap<&'static str, Vec<u8>> {
        names.iter().map(|n| (*n, n.as_bytes().to_vec())).collect()
    }

    #[test]
    fn a_directory_caudal_wrote_is_replaced_and_no_other() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("out");
        write_dir_atomically(&out, &files(&["a.txt", "sub/b.txt"])).unwrap();
        assert_eq!(manifest(&out).unwrap().len(), 2);
        // Replaced as a whole by another write.
        write_dir_atomically(&out, &files(&["c.txt"])).unwrap();
        assert!(out.join("c.txt").is_file() && !out.join("a.txt").exists());
        // A file someone added makes it not caudal's alone.
        std::fs::write(out.join("notes.tex"), "mine").unwrap();
        let e = write_dir_atomically(&out, &files(&["c.txt"])).unwrap_err();
        assert!(e.to_string().contains("notes.tex"), "{e}");
        assert_eq!(
            std::fs::read_to_string(out.join("notes.tex")).unwrap(),
            "mine"
        );
        // A directory without a manifest, and a file, are refused.
        let mine = t.path().join("mine");
        std::fs::create_dir(&mine).unwrap();
        std::fs::write(mine.join("thesis.tex"), "x").unwrap();
        let e = write_dir_atomically(&mine, &files(&["a.txt"])).unwrap_err();
        assert!(e.to_string().contains("did not write"), "{e}");
        assert!(mine.join("thesis.tex").is_file());
        let f = t.path().join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(write_dir_atomically(&f, &files(&["a.txt"])).is_err());
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "x");
        // An empty directory is fine.
        let empty = t.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        write_dir_atomically(&empty, &files(&["a.txt"])).unwrap();
    }

    #[test]
    fn files_replace_only_their_own() {
        let t = tempfile::tempdir().unwrap();
        std::fs::write(t.path().join("fitted.toml"), "a user's file").unwrap();
        let e =
            write_files_atomically(t.path(), &[("fitted.toml".into(), b"x".to_vec())]).unwrap_err();
        assert!(e.to_string().contains("did not write"), "{e}");
        assert_eq!(
            std::fs::read_to_string(t.path().join("fitted.toml")).unwrap(),
            "a user's file"
        );
        write_files_atomically(t.path(), &[("new.toml".into(), b"1".to_vec())]).unwrap();
        write_files_atomically(t.path(), &[("new.toml".into(), b"2".to_vec())]).unwrap();
        assert_eq!(
            std::fs::read_to_string(t.path().join("new.toml")).unwrap(),
            "2"
        );
        let m = manifest(t.path()).unwrap();
        assert!(m.contains("new.toml") && !m.contains("fitted.toml"));
    }

    #[test]
    fn leftovers_of_a_killed_write_are_removed_by_the_next() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("out");
        // PID 999999999 is not running: a leftover of a killed write, with its manifest.
        let dead = t.path().join(".out.tmp-999999999");
        std::fs::create_dir(&dead).unwrap();
        std::fs::write(dead.join(MANIFEST), MANIFEST_HEADER).unwrap();
        std::fs::write(dead.join("big.bin"), vec![0u8; 1000]).unwrap();
        // Not caudal's (no manifest): left alone.
        let other = t.path().join(".out.tmp-999999998");
        std::fs::create_dir(&other).unwrap();
        std::fs::write(other.join("x"), "x").unwrap();
        write_dir_atomically(&out, &files(&["a.txt"])).unwrap();
        assert!(!dead.exists());
        assert!(other.join("x").is_file());
        let names: Vec<String> = std::fs::read_dir(t.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            !names
                .iter()
                .any(|n| n.starts_with(".out.tmp-") && n != ".out.tmp-999999998"),
            "{names:?}"
        );
    }
}
