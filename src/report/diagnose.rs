//! What `caudal diagnose` writes: `diagnosis.json`, `calibrated.toml`, the gap map as a
//! figure, the overlay of recorded, fitted and fitted-with-effect runs, and `report.html`, one
//! self-contained page (figures embedded) with the verdict on top.

use crate::ident::diagnose::gap::{BANDS, Energies, PHASES};
use crate::ident::diagnose::{Diagnosis, Fitted};
use crate::ident::replay::{CHANNELS, Recording};
use crate::report::plot::{PlotError, encode_png, register_font};
use plotters::prelude::*;
use std::collections::BTreeMap;

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// Words for the channels, phases and bands.
fn channel_word(c: usize) -> &'static str {
    [
        "surge (u)",
        "sway (v)",
        "yaw rate (r)",
        "heading (ψ)",
        "x",
        "y",
    ][c]
}
fn phase_word(p: usize) -> &'static str {
    [
        "during start-up",
        "in steady swimming",
        "while turning",
        "while coasting",
        "in the frequency sweep",
    ][p]
}
fn band_word(b: usize) -> &'static str {
    [
        "slow drift",
        "at the tail-beat frequency",
        "at its second harmonic",
        "above the second harmonic",
    ][b]
}

/// One cell of the gap map.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Cell {
    /// Channel, phase and band names.
    pub channel: &'static str,
    /// Phase.
    pub phase: &'static str,
    /// Band.
    pub band: &'static str,
    /// Residual energy (the channel's units squared × frames).
    pub energy: f64,
    /// Share of the channel's residual energy.
    pub share: f64,
    /// What the measurement noise alone would leave there.
    pub noise_floor: f64,
    /// energy / noise floor.
    pub over_noise: f64,
}

/// The gap map's cells.
pub fn cells(e: &Energies, floor: &Energies) -> Vec<Cell> {
    let mut out = Vec::new();
    for (c, cname) in CHANNELS.iter().enumerate() {
        let total: f64 = (0..PHASES.len())
            .flat_map(|p| (0..BANDS.len()).map(move |b| (p, b)))
            .map(|(p, b)| e.0[Energies::at(c, p, b)])
            .sum();
        for (p, pname) in PHASES.iter().enumerate() {
            for (b, bname) in BANDS.iter().enumerate() {
                let i = Energies::at(c, p, b);
                out.push(Cell {
                    channel: cname,
                    phase: pname,
                    band: bname,
                    energy: e.0[i],
                    share: if total > 0.0 { e.0[i] / total } else { 0.0 },
                    noise_floor: floor.0[i],
                    over_noise: if floor.0[i] > 0.0 {
                        e.0[i] / floor.0[i]
                    } else {
                        f64::INFINITY
                    },
                });
            }
        }
    }
    out
}

/// The largest cells in words: per channel u, v, r, ψ its largest cell, when it is more than
/// three times its noise floor, largest share first.
pub fn in_words(cells: &[Cell]) -> Vec<String> {
    let mut best: Vec<(usize, &Cell)> = (0..4)
        .filter_map(|c| {
            cells
                .iter()
                .filter(|x| x.channel == CHANNELS[c] && x.energy > 0.0)
                .max_by(|a, b| a.share.total_cmp(&b.share))
                .filter(|x| x.over_noise > 3.0)
                .map(|x| (c, x))
        })
        .collect();
    best.sort_by(|a, b| b.1.share.total_cmp(&a.1.share));
    best.iter()
        .map(|(c, x)| {
            let p = PHASES.iter().position(|n| *n == x.phase).unwrap_or(0);
            let b = BANDS.iter().position(|n| *n == x.band).unwrap_or(0);
            format!(
                "{:.0} % of the {} error is {} {}, {:.0}x the noise floor",
                100.0 * x.share,
                channel_word(*c),
                band_word(b),
                phase_word(p),
                x.over_noise
            )
        })
        .collect()
}

/// The gap map as a heatmap: a row per channel, a column per phase and band, each cell's
/// colour its share of the channel's residual energy, its text the share and the multiple
/// of the noise floor.
pub fn gap_map_png(cells: &[Cell], title: &str) -> Result<Vec<u8>, PlotError> {
    register_font();
    let (w, h) = (1400u32, 560u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (left, top) = (150i32, 90i32);
        let cw = (w as i32 - left - 20) / (PHASES.len() * BANDS.len()) as i32;
        let ch = (h as i32 - top - 30) / CHANNELS.len() as i32;
        root.draw(&Text::new(title.to_string(), (10, 10), ("sans-serif", 20)))
            .map_err(pe)?;
        for (p, pname) in PHASES.iter().enumerate() {
            let x = left + (p * BANDS.len()) as i32 * cw;
            root.draw(&Text::new(
                pname.replace('_', " "),
                (x + 4, top - 50),
                ("sans-serif", 16),
            ))
            .map_err(pe)?;
            for (b, label) in ["slow", "f", "2f", ">2f"].iter().enumerate() {
                root.draw(&Text::new(
                    *label,
                    (x + b as i32 * cw + 6, top - 24),
                    ("sans-serif", 13),
                ))
                .map_err(pe)?;
            }
        }
        for (c, name) in CHANNELS.iter().enumerate() {
            root.draw(&Text::new(
                channel_word(c).to_string(),
                (10, top + c as i32 * ch + ch / 2 - 8),
                ("sans-serif", 15),
            ))
            .map_err(pe)?;
            for (p, pname) in PHASES.iter().enumerate() {
                for (b, bname) in BANDS.iter().enumerate() {
                    let cell = cells
                        .iter()
                        .find(|x| x.channel == *name && x.phase == *pname && x.band == *bname);
                    let Some(cell) = cell else { continue };
                    let x0 = left + (p * BANDS.len() + b) as i32 * cw;
                    let y0 = top + c as i32 * ch;
                    let s = cell.share.clamp(0.0, 1.0);
                    let colour = if cell.energy <= 0.0 {
                        RGBColor(235, 235, 235)
                    } else {
                        RGBColor(
                            255,
                            (255.0 * (1.0 - 0.85 * s.sqrt())) as u8,
                            (255.0 * (1.0 - s.sqrt())) as u8,
                        )
                    };
                    root.draw(&Rectangle::new(
                        [(x0, y0), (x0 + cw - 2, y0 + ch - 2)],
                        colour.filled(),
                    ))
                    .map_err(pe)?;
                    if cell.energy > 0.0 && cell.share >= 0.005 {
                        root.draw(&Text::new(
                            format!("{:.0}%", 100.0 * cell.share),
                            (x0 + 4, y0 + 6),
                            ("sans-serif", 13),
                        ))
                        .map_err(pe)?;
                        let over = if cell.over_noise.is_finite() {
                            format!("{:.0}x", cell.over_noise)
                        } else {
                            "-".into()
                        };
                        root.draw(&Text::new(over, (x0 + 4, y0 + ch / 2), ("sans-serif", 12)))
                            .map_err(pe)?;
                    }
                }
            }
        }
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}

/// Standard base64 (RFC 4648) for embedding PNGs in the HTML report.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn channel_map(v: &[f64; 6]) -> BTreeMap<String, f64> {
    CHANNELS
        .iter()
        .map(|c| c.to_string())
        .zip(v.iter().copied())
        .collect()
}

/// Shrinkage per channel of `f` against the parametric fit: 1 − NRMSE_f / NRMSE_base.
pub fn shrinkage(f: &Fitted, base: &Fitted) -> [f64; 6] {
    std::array::from_fn(|c| 1.0 - f.heldout_nrmse[c] / base.heldout_nrmse[c])
}

fn fitted_json(f: &Fitted, base: &Fitted) -> serde_json::Value {
    let removed: Vec<f64> = base
        .energies
        .0
        .iter()
        .zip(&f.energies.0)
        .map(|(b, e)| if *b > 0.0 { 1.0 - e / b } else { 0.0 })
        .collect();
    serde_json::json!({
        "name": f.name,
        "effects": f.effects,
        "coefficients": f.coefficients.iter().cloned().collect::<BTreeMap<String, f64>>(),
        "train_cost": f.train_cost,
        "heldout_cost": f.heldout_cost,
        "heldout_nrmse": channel_map(&f.heldout_nrmse),
        "shrinkage": channel_map(&shrinkage(f, base)),
        "cell_removed": removed,
    })
}

/// diagnosis.json.
pub fn json(d: &Diagnosis, runs: (&[String], &[String]), wall_s: f64) -> serde_json::Value {
    let cells = cells(&d.base.energies, &d.noise_floor);
    let noise: BTreeMap<String, f64> = CHANNELS
        .iter()
        .map(|n| {
            let t: f64 = cells
                .iter()
                .filter(|x| x.channel == *n)
                .map(|x| x.noise_floor)
                .sum();
            (n.to_string(), t)
        })
        .collect();
    serde_json::json!({
        "format": "caudal-diagnosis/1",
        "verdict": d.verdict,
        "gap_map_in_words": in_words(&cells),
        "parametric": fitted_json(&d.base, &d.base),
        "candidates": d.candidates.iter().map(|c| fitted_json(c, &d.base)).collect::<Vec<_>>(),
        "skipped": d.skipped.iter().map(|(n, why)| serde_json::json!({"name": n, "why": why})).collect::<Vec<_>>(),
        "joint": d.joint.as_ref().map(|j| fitted_json(j, &d.base)),
        "selection": {"path": d.path, "n_eff": d.n_eff},
        "gap_map": cells,
        "noise_floor": noise,
        "cell_order": "channel x phase x band, as gap_map",
        "train_runs": runs.0,
        "heldout_runs": runs.1,
        "calibrated_design": d.calibrated.name,
        "drive": d.drive,
        "wall_s": wall_s,
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// report.html: the verdict, the gap map, the overlay and the candidates' table.
pub fn html(d: &Diagnosis, gap_png: &[u8], overlay_png: Option<&[u8]>, title: &str) -> String {
    let cells = cells(&d.base.energies, &d.noise_floor);
    let mut h = String::new();
    h.push_str(&format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{t}</title><style>body{{font-family:sans-serif;max-width:1450px;margin:2em auto;color:#222}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}th{{background:#eee}}.v{{font-size:1.3em;padding:1em;background:#f4f4ff;border-left:6px solid #446}}</style></head><body><h1>{t}</h1>",
        t = esc(title)
    ));
    let v = &d.verdict;
    h.push_str(&format!(
        "<div class=\"v\"><b>Verdict: {}</b>{}<br>{}<br>confidence {:.2}; residual after it {:.1}x the noise floor</div>",
        v.kind.replace('_', " "),
        if v.effects.is_empty() { String::new() } else { format!(": {}", esc(&v.effects.join(", "))) },
        esc(&v.words),
        v.confidence,
        v.remaining_over_noise
    ));
    h.push_str("<h2>Where the gap lies (parametric fit, held-out runs)</h2><ul>");
    for w in in_words(&cells) {
        h.push_str(&format!("<li>{}</li>", esc(&w)));
    }
    h.push_str("</ul>");
    h.push_str(&format!(
        "<img alt=\"gap map\" src=\"data:image/png;base64,{}\" width=\"1400\">",
        base64(gap_png)
    ));
    if let Some(p) = overlay_png {
        h.push_str(&format!(
            "<h2>Held-out run: recorded, fitted, fitted with the verdict's effects</h2><img alt=\"overlay\" src=\"data:image/png;base64,{}\" width=\"1400\">",
            base64(p)
        ));
    }
    h.push_str("<h2>Candidates (each added alone and refitted)</h2><table><tr><th>model</th><th>held-out cost</th>");
    for c in CHANNELS {
        h.push_str(&format!("<th>NRMSE {c}</th><th>shrinkage {c}</th>"));
    }
    h.push_str("<th>coefficients</th></tr>");
    let mut rows: Vec<&Fitted> = vec![&d.base];
    rows.extend(d.candidates.iter());
    if let Some(j) = &d.joint {
        rows.push(j);
    }
    for f in rows {
        let s = shrinkage(f, &d.base);
        h.push_str(&format!(
            "<tr><td style=\"text-align:left\">{}</td><td>{:.4}</td>",
            esc(&f.name),
            f.heldout_cost
        ));
        for (n, sh) in f.heldout_nrmse.iter().zip(s) {
            h.push_str(&format!("<td>{n:.3}</td><td>{:+.0} %</td>", 100.0 * sh));
        }
        let coefs: Vec<String> = f
            .coefficients
            .iter()
            .filter(|(n, _)| f.name == "parametric" || n.starts_with("effects."))
            .map(|(n, v)| format!("{n} = {v:.4}"))
            .collect();
        h.push_str(&format!(
            "<td style=\"text-align:left\">{}</td></tr>",
            esc(&coefs.join(", "))
        ));
    }
    h.push_str("</table>");
    for (n, why) in &d.skipped {
        h.push_str(&format!("<p>{}: not fitted ({})</p>", esc(n), esc(why)));
    }
    h.push_str("</body></html>\n");
    h
}

/// The overlay of the first held-out run: recorded, parametric and the verdict's model.
pub fn overlay_png(d: &Diagnosis, rec: &Recording) -> Option<Vec<u8>> {
    let mut sims: Vec<(&str, &crate::ident::replay::Replayed)> =
        vec![("fitted", d.base.replays.first()?)];
    let chosen = d.joint.as_ref().filter(|_| d.verdict.kind == "effects");
    let label = chosen.map(|j| format!("fitted + {}", j.effects.join(" + ")));
    if let (Some(j), Some(l)) = (chosen, label.as_deref()) {
        sims.push((l, j.replays.first()?));
    }
    crate::report::figures::overlay_png(&format!("{}: held out", rec.name), rec, &sims).ok()
}
