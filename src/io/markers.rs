//! `markers.csv`: raw marker blobs in distorted pixels, one row a blob, in frame order; a
//! frame with no rows was dropped.

use super::table::RunError;
use std::fmt::Write as _;
use std::path::Path;

/// One blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Frame index from 0.
    pub frame: usize,
    /// Frame time (s).
    pub t_s: f64,
    /// Centroid, distorted pixels (origin top-left, px right).
    pub px: f64,
    /// Centroid, distorted pixels (py down).
    pub py: f64,
    /// Area (pixels).
    pub area_px: f64,
}

/// The header this format names.
pub const HEADER: &str = "frame,t_s,px,py,area_px";

/// Parses `markers.csv`; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Blob>, RunError> {
    let e = |line: usize, column: Option<usize>, message: String| RunError::Csv {
        path: path.to_path_buf(),
        line,
        column,
        message,
    };
    let (names, lines) = super::table::csv_lines(text, path)?;
    let header = names.join(",");
    let col = |n: &str| names.iter().position(|h| *h == n);
    let idx: Vec<usize> = ["frame", "t_s", "px", "py", "area_px"]
        .iter()
        .map(|n| {
            col(n).ok_or_else(|| {
                e(
                    1,
                    None,
                    format!(
                        "bad header: required column `{n}` is missing (found {})",
                        header.trim()
                    ),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let mut out: Vec<Blob> = Vec::new();
    for (lineno, line) in lines {
        let f = super::table::csv_fields(&line, lineno, names.len(), path)?;
        let num = |k: usize| -> Result<f64, RunError> {
            let c = idx[k];
            let s = f[c].trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    e(
                        lineno,
                        Some(c + 1),
                        format!(
                            "column `{}`: expected a finite number, found `{s}`",
                            names[c]
                        ),
                    )
                })
        };
        let frame_f = num(0)?;
        if frame_f < 0.0 || frame_f.fract() != 0.0 {
            return Err(e(
                lineno,
                Some(idx[0] + 1),
                format!(
                    "column `frame`: expected a whole frame index, found `{}`",
                    f[idx[0]].trim()
                ),
            ));
        }
        let b = Blob {
            frame: frame_f as usize,
            t_s: num(1)?,
            px: num(2)?,
            py: num(3)?,
            area_px: num(4)?,
        };
        if let Some(prev) = out.last() {
            if b.frame < prev.frame {
                return Err(e(
                    lineno,
                    Some(idx[0] + 1),
                    format!(
                        "frames must be in order, but {} follows {}",
                        b.frame, prev.frame
                    ),
                ));
            }
            if b.frame == prev.frame && b.t_s != prev.t_s {
                return Err(e(
                    lineno,
                    Some(idx[1] + 1),
                    format!(
                        "frame {} has two times, {} and {}",
                        b.frame, prev.t_s, b.t_s
                    ),
                ));
            }
            if b.frame > prev.frame && b.t_s <= prev.t_s {
                return Err(e(
                    lineno,
                    Some(idx[1] + 1),
                    format!(
                        "time must increase with the frame, but {} follows {}",
                        b.t_s, prev.t_s
                    ),
                ));
            }
        }
        out.push(b);
    }
    Ok(out)
}

/// Reads `markers.csv`.
pub fn load(path: &Path) -> Result<Vec<Blob>, RunError> {
    let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

/// `markers.csv` text (numbers in their shortest exact form).
pub fn to_csv(blobs: &[Blob]) -> String {
    let mut out = String::from(HEADER);
    out.push('\n');
    for b in blobs {
        let _ = writeln!(out, "{},{},{},{},{}", b.frame, b.t_s, b.px, b.py, b.area_px);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let text = "frame,t_s,px,py,area_px\n0,0,1.5,2.5,20\n0,0,3,4,18\n2,0.0666,5,6,21\n";
        let b = parse(text, Path::new("m.csv")).unwrap();
        assert_eq!(b.len(), 3);
        assert_eq!(parse(&to_csv(&b), Path::new("again.csv")).unwrap(), b);
        let e = parse(&text.replace("area_px", "area"), Path::new("m.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.csv:1") && e.contains("`area_px`"), "{e}");
        let e = parse(&text.replace("0,0,3,4,18", "0,0,3,4"), Path::new("m.csv"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.csv:3") && e.contains("expected 5 fields"),
            "{e}"
        );
        let e = parse(&text.replace("2,0.0666", "0,0.0666"), Path::new("m.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.csv:4") && e.contains("two times"), "{e}");
        let e = parse(
            &text.replace("0,0,3,4,18", "0,0,x,4,18"),
            Path::new("m.csv"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("m.csv:3:3") && e.contains("`px`"), "{e}");
        let e = parse(&text.replace("2,0.0666", "1.5,0.0666"), Path::new("m.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("whole frame index"), "{e}");
    }
}
