//! Output directories and files written atomically: everything goes to a temporary sibling
//! that is renamed into place, so a failed or interrupted write leaves no half-written result.

use crate::io::run::RunError;
use std::collections::BTreeMap;
use std::path::Path;

/// Writes `files` (names may contain `/` for sub-directories) into `dir` through a temporary
/// sibling directory renamed into place; an existing `dir` is replaced only once everything
/// is written.
pub fn write_dir_atomically(dir: &Path, files: &BTreeMap<&str, Vec<u8>>) -> Result<(), RunError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| RunError::Io { path: p, source }
    };
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    let base = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = parent.join(format!(".{base}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    let result = (|| {
        for (name, bytes) in files {
            let p = tmp.join(name);
            if let Some(sub) = p.parent() {
                std::fs::create_dir_all(sub).map_err(io(sub))?;
            }
            std::fs::write(&p, bytes).map_err(io(&p))?;
        }
        if dir.exists() {
            let old = parent.join(format!(".{base}.old-{}", std::process::id()));
            std::fs::rename(dir, &old).map_err(io(dir))?;
            std::fs::rename(&tmp, dir).map_err(io(dir))?;
            std::fs::remove_dir_all(&old).map_err(io(&old))?;
        } else {
            std::fs::rename(&tmp, dir).map_err(io(dir))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}
