//! Plots a person can read at a glance: PNG, drawn with plotters and an embedded font (no
//! system font libraries needed).

use crate::engine::simulate::Trajectory;
use crate::model::swimmer::idx;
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

/// A perceptually ordered colour map (viridis, by its 9 anchor colours), t in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const C: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    RGBColor(
        lerp(C[i].0, C[i + 1].0),
        lerp(C[i].1, C[i + 1].1),
        lerp(C[i].2, C[i + 1].2),
    )
}

/// A heatmap of `values[ix·ny + iy]` over `xs` × `ys` (None: no value, drawn grey), with a
/// colour bar and the best cell outlined, as PNG bytes.
#[allow(clippy::too_many_arguments)]
pub fn heatmap_png(
    title: &str,
    x_label: &str,
    xs: &[f64],
    y_label: &str,
    ys: &[f64],
    values: &[Option<f64>],
    value_label: &str,
    best: Option<(usize, usize)>,
) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = (1100u32, 760u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let (lo, hi) = range(values.iter().flatten().copied());
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let titled;
        let title = match best {
            Some(_) => {
                titled = format!("{title} (red: the best)");
                titled.as_str()
            }
            None => title,
        };
        let root = root.titled(title, ("sans-serif", 18)).map_err(pe)?;
        let (main, bar) = root.split_horizontally(960);
        let edges = |v: &[f64]| -> Vec<f64> {
            let n = v.len();
            if n == 1 {
                return vec![v[0] - 0.5, v[0] + 0.5];
            }
            let mut e = vec![v[0] - 0.5 * (v[1] - v[0])];
            for k in 0..n - 1 {
                e.push(0.5 * (v[k] + v[k + 1]));
            }
            e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
            e
        };
        let (ex, ey) = (edges(xs), edges(ys));
        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(ex[0]..ex[xs.len()], ey[0]..ey[ys.len()])
            .map_err(pe)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(pe)?;
        let ny = ys.len();
        chart
            .draw_series(
                (0..xs.len())
                    .flat_map(|ix| (0..ny).map(move |iy| (ix, iy)))
                    .map(|(ix, iy)| {
                        let c = match values[ix * ny + iy] {
                            Some(v) => viridis((v - lo) / (hi - lo)),
                            None => RGBColor(200, 200, 200),
                        };
                        Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], c.filled())
                    }),
            )
            .map_err(pe)?;
        // The best cell outlined in red; the title says so, no legend over the data.
        if let Some((ix, iy)) = best {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])],
                    RED.stroke_width(3),
                )))
                .map_err(pe)?;
        }
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(12)
            .margin_bottom(52)
            .margin_right(60)
            .y_label_area_size(0)
            .right_y_label_area_size(56)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(pe)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(value_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(pe)?;
        let n = 100;
        cb.draw_series((0..n).map(|k| {
            let a = lo + (hi - lo) * k as f64 / n as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis(k as f64 / (n - 1) as f64).filled(),
            )
        }))
        .map_err(pe)?;
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}

/// A panel of line series for [`panels_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// (legend, points) per series.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Panels in a grid of `cols` columns, as PNG bytes; NaN points are left out.
pub fn panels_png(title: &str, panels: &[Panel], cols: usize) -> Result<Vec<u8>, PlotError> {
    register_font();
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (700 * cols as u32, 300 * rows as u32 + 40);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(pe)?;
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(panels) {
            let series: Vec<Series<'_>> = p
                .series
                .iter()
                .enumerate()
                .map(|(k, (name, pts))| {
                    let pts = pts
                        .iter()
                        .copied()
                        .filter(|(x, y)| x.is_finite() && y.is_finite())
                        .collect();
                    (name.as_str(), PALETTE[k % PALETTE.len()], pts)
                })
                .collect();
            panel(area, &p.title, &p.x_label, &p.y_label, &series, false)?;
        }
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}

/// A group of points for [`scatter_png`]: legend, colour index into the palette (or `None`
/// for grey), marker radius (px) and the points.
pub type ScatterGroup = (String, Option<usize>, u32, Vec<(f64, f64)>);

/// A scatter plot of point groups (later groups drawn on top), with an optional line joining
/// the points of the last group in x order (a Pareto front), as PNG bytes.
pub fn scatter_png(
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[ScatterGroup],
    join_last: bool,
) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = (900u32, 640u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let (x0, x1) = range(
            groups
                .iter()
                .flat_map(|g| g.3.iter().filter(finite).map(|p| p.0)),
        );
        let (y0, y1) = range(
            groups
                .iter()
                .flat_map(|g| g.3.iter().filter(finite).map(|p| p.1)),
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(pe)?;
        for (k, (name, colour, r, pts)) in groups.iter().enumerate() {
            let c = colour.map_or(RGBColor(170, 170, 170), |i| PALETTE[i % PALETTE.len()]);
            let r = *r as i32;
            let pts: Vec<(f64, f64)> = pts.iter().filter(finite).copied().collect();
            if join_last && k + 1 == groups.len() {
                let mut line = pts.clone();
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart
                    .draw_series(LineSeries::new(line, c.stroke_width(2)))
                    .map_err(pe)?;
            }
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, r, c.filled())))
                .map_err(pe)?
                .label(name.as_str())
                .legend(move |(x, y)| Circle::new((x + 9, y), r.max(3), c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(pe)?;
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}

/// A labelled count matrix (rows × columns of `counts`), each cell shaded by its share of its
/// row and printed with its count, each row's right answer (`expected`, a column index)
/// outlined, as PNG bytes: a confusion or isolation matrix.
pub fn matrix_png(
    title: &str,
    row_desc: &str,
    rows: &[String],
    col_desc: &str,
    cols: &[String],
    counts: &[Vec<usize>],
    expected: &[Option<usize>],
) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (left, top, cell_w, cell_h) = (190i32, 150i32, 96i32, 40i32);
    let w = (left + cell_w * cols.len().max(1) as i32 + 30) as u32;
    let h = (top + cell_h * rows.len().max(1) as i32 + 60) as u32;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let text = |size: u32| TextStyle::from(("sans-serif", size).into_font());
        root.draw(&Text::new(title.to_string(), (12, 10), text(18)))
            .map_err(pe)?;
        root.draw(&Text::new(
            format!(
                "rows: {row_desc}; columns: {col_desc}; shade: share of the row; outlined: the right answer"
            ),
            (12, 36),
            text(13),
        ))
        .map_err(pe)?;
        for (j, c) in cols.iter().enumerate() {
            let x = left + cell_w * j as i32 + 6;
            let style = text(13).transform(FontTransform::Rotate270);
            root.draw(&Text::new(c.clone(), (x + cell_w / 2 - 8, top - 6), style))
                .map_err(pe)?;
        }
        for (i, r) in rows.iter().enumerate() {
            let y = top + cell_h * i as i32;
            let right = expected.get(i).copied().flatten();
            root.draw(&Text::new(r.clone(), (12, y + cell_h / 2 - 7), text(14)))
                .map_err(pe)?;
            let total: usize = counts[i].iter().sum();
            for j in 0..cols.len() {
                let n = counts[i].get(j).copied().unwrap_or(0);
                let share = if total > 0 { n as f64 / total as f64 } else { 0.0 };
                let x = left + cell_w * j as i32;
                let shade = (255.0 - 200.0 * share).round() as u8;
                let fill = RGBColor(shade, shade, 255);
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell_w - 2, y + cell_h - 2)],
                    fill.filled(),
                ))
                .map_err(pe)?;
                if right == Some(j) {
                    root.draw(&Rectangle::new(
                        [(x, y), (x + cell_w - 2, y + cell_h - 2)],
                        RGBColor(200, 30, 30).stroke_width(2),
                    ))
                    .map_err(pe)?;
                }
                if n > 0 {
                    let colour = if share > 0.6 { WHITE } else { BLACK };
                    root.draw(&Text::new(
                        n.to_string(),
                        (x + cell_w / 2 - 6, y + cell_h / 2 - 8),
                        text(16).color(&colour),
                    ))
                    .map_err(pe)?;
                }
            }
        }
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}
