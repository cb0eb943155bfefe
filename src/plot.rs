//! Plots a person can read at a glance: PNG, drawn with plotters and an embedded font (no
//! system font libraries needed).

use crate::model::swimmer::idx;
use crate::simulate::Trajectory;
use plotters::prelude::*;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the embedded font as "sans-serif" (once per process).
pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Plotting failed.
#[derive(Debug, thiserror::Error)]
#[error("plot: {0}")]
pub struct PlotError(pub String);

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// Encodes an RGB buffer as PNG.
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, w, h, image::ColorType::Rgb8)
        .map_err(pe)?;
    Ok(out)
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    equal_aspect: bool,
) -> Result<(), PlotError> {
    let (mut x0, mut x1) = range(series.iter().flat_map(|s| s.2.iter().map(|p| p.0)));
    let (mut y0, mut y1) = range(series.iter().flat_map(|s| s.2.iter().map(|p| p.1)));
    if equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let (sx, sy) = ((x1 - x0) / w as f64, (y1 - y0) / h as f64);
        let s = sx.max(sy);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        x0 = cx - 0.5 * s * w as f64;
        x1 = cx + 0.5 * s * w as f64;
        y0 = cy - 0.5 * s * h as f64;
        y1 = cy + 0.5 * s * h as f64;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(pe)?;
    for (name, color, pts) in series {
        let c = *color;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(pe)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

const BLUE_: RGBColor = RGBColor(31, 119, 180);
const ORANGE_: RGBColor = RGBColor(255, 127, 14);

/// The trajectory in the tank plane and u, v, r, ψ against time, as PNG bytes.
pub fn trajectory_png(tr: &Trajectory, title: &str) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = (1400u32, 900u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(pe)?;
        let (left, right) = root.split_horizontally(560);
        let ts = |k: usize, scale: f64| -> Vec<(f64, f64)> {
            tr.t.iter()
                .zip(&tr.states)
                .map(|(t, s)| (*t, s[k] * scale))
                .collect()
        };
        let xy: Vec<(f64, f64)> = tr.states.iter().map(|s| (s[idx::X], s[idx::Y])).collect();
        panel(
            &left,
            "trajectory of O_b",
            "i x [m]",
            "i y [m]",
            &[("O_b", BLUE_, xy)],
            true,
        )?;
        let rows = right.split_evenly((3, 1));
        panel(
            &rows[0],
            "body velocities",
            "t [s]",
            "[m/s]",
            &[
                ("u (surge)", BLUE_, ts(idx::U, 1.0)),
                ("v (sway)", ORANGE_, ts(idx::V, 1.0)),
            ],
            false,
        )?;
        panel(
            &rows[1],
            "yaw rate r",
            "t [s]",
            "r [deg/s]",
            &[("r", BLUE_, ts(idx::R, 180.0 / std::f64::consts::PI))],
            false,
        )?;
        panel(
            &rows[2],
            "heading ψ",
            "t [s]",
            "ψ [deg]",
            &[("ψ", BLUE_, ts(idx::PSI, 180.0 / std::f64::consts::PI))],
            false,
        )?;
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}
