//! From frames to blobs (thesis section 5.1): Otsu's threshold on the 8-bit grayscale frame,
//! connected components of the pixels above it, and each blob's centroid and area.
//!
//! ## Reference
//!
//! Otsu, N. (1979), "A threshold selection method from gray-level histograms", IEEE Trans.
//! SMC 9(1). The histogram has one bin per grey level between the frame's minimum and maximum,
//! and the threshold t maximises the between-class variance, foreground being `I > t` (the
//! convention of scikit-image's `threshold_otsu`, against which this is checked).

use crate::io::markers::Blob;
use std::path::Path;

/// A grayscale frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Row-major intensities.
    pub pixels: Vec<u8>,
}

/// Reading a frame failed.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FrameError {
    /// The file.
    pub path: std::path::PathBuf,
    /// What is wrong.
    pub message: String,
}

impl Frame {
    /// Reads an 8-bit grayscale PNG.
    pub fn load(path: &Path) -> Result<Self, FrameError> {
        let img = image::open(path).map_err(|e| FrameError {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if !matches!(img.color(), image::ColorType::L8) {
            return Err(FrameError {
                path: path.to_path_buf(),
                message: format!("expected an 8-bit grayscale PNG, found {:?}", img.color()),
            });
        }
        let g = img.to_luma8();
        Ok(Self {
            width: g.width() as usize,
            height: g.height() as usize,
            pixels: g.into_raw(),
        })
    }
}

/// Otsu's threshold: foreground is `I > t`. `None` for a frame of one grey level.
pub fn otsu_threshold(pixels: &[u8]) -> Option<u8> {
    let mut hist = [0u64; 256];
    for &p in pixels {
        hist[p as usize] += 1;
    }
    let lo = hist.iter().position(|&c| c > 0)?;
    let hi = hist.iter().rposition(|&c| c > 0)?;
    if lo == hi {
        return None;
    }
    let total: f64 = pixels.len() as f64;
    let sum_all: f64 = (lo..=hi).map(|v| v as f64 * hist[v] as f64).sum();
    let (mut w1, mut s1) = (0.0, 0.0);
    let mut best = (f64::NEG_INFINITY, lo);
    for (t, &count) in hist.iter().enumerate().take(hi).skip(lo) {
        w1 += count as f64;
        s1 += t as f64 * count as f64;
        let w2 = total - w1;
        if w1 == 0.0 || w2 == 0.0 {
            continue;
        }
        let (m1, m2) = (s1 / w1, (sum_all - s1) / w2);
        let var = w1 * w2 * (m1 - m2) * (m1 - m2);
        if var > best.0 {
            best = (var, t);
        }
    }
    Some(best.1 as u8)
}

/// A connected blob of foreground pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// Pixel count.
    pub area: usize,
    /// Centroid column (pixel centres at integers).
    pub cx: f64,
    /// Centroid row.
    pub cy: f64,
    /// Intensity-weighted centroid column.
    pub wx: f64,
    /// Intensity-weighted centroid row.
    pub wy: f64,
}

/// 8-connected components of `I > t`, in order of their first pixel (row-major).
pub fn components(f: &Frame, t: u8) -> Vec<Component> {
    let (w, h) = (f.width, f.height);
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..w * h {
        if seen[start] || f.pixels[start] <= t {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut n, mut sx, mut sy, mut sw, mut swx, mut swy) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
        while let Some(k) = stack.pop() {
            let (x, y) = (k % w, k / w);
            let v = f.pixels[k] as f64;
            n += 1;
            sx += x as f64;
            sy += y as f64;
            sw += v;
            swx += v * x as f64;
            swy += v * y as f64;
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if !seen[j] && f.pixels[j] > t {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        out.push(Component {
            area: n,
            cx: sx / n as f64,
            cy: sy / n as f64,
            wx: swx / sw,
            wy: swy / sw,
        });
    }
    out
}

/// The blobs of one frame: Otsu's threshold, components of at least `min_area` pixels,
/// intensity-weighted centroids.
pub fn blobs(f: &Frame, frame: usize, t_s: f64, min_area: usize) -> Vec<Blob> {
    let Some(t) = otsu_threshold(&f.pixels) else {
        return Vec::new();
    };
    components(f, t)
        .into_iter()
        .filter(|c| c.area >= min_area)
        .map(|c| Blob {
            frame,
            t_s,
            px: c.wx,
            py: c.wy,
            area_px: c.area as f64,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-level image splits between its levels; a bimodal one between its modes.
    #[test]
    fn otsu_on_simple_histograms() {
        assert_eq!(otsu_threshold(&[10, 10, 200, 200]), Some(10));
        assert_eq!(otsu_threshold(&[7; 9]), None);
        let mut v = vec![20u8; 900];
        v.extend(vec![220u8; 100]);
        v.extend([21, 22, 219, 218]);
        let t = otsu_threshold(&v).unwrap();
        assert!((22..218).contains(&t), "{t}");
    }

    #[test]
    fn components_are_8_connected() {
        // Two diagonal pixels form one blob; a separate pixel another.
        let f = Frame {
            width: 5,
            height: 3,
            pixels: vec![9, 0, 0, 0, 0, 0, 9, 0, 0, 9, 0, 0, 0, 0, 0],
        };
        let c = components(&f, 0);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].area, 2);
        assert!((c[0].cx - 0.5).abs() < 1e-12 && (c[0].cy - 0.5).abs() < 1e-12);
        assert_eq!(c[1].area, 1);
        assert_eq!((c[1].cx, c[1].cy), (4.0, 1.0));
    }
}
