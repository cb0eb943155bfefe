//! What `caudal diagnose` writes: `diagnosis.json`, `calibrated.toml`, the force-domain gap
//! map and the motion-domain one as figures, the overlay of recorded, calibrated and
//! calibrated-with-effect runs, and `report.html`, one self-contained page (figures embedded)
//! that fits the page width, with the verdict on top.

use crate::ident::diagnose::force::{CalibrationReport, Diagnosis, ForceCell};
use crate::ident::diagnose::gap::{BANDS, Energies, PHASES};
use crate::ident::diagnose::pipeline::DiagnoseOutcome;
use crate::ident::replay::{CHANNELS, Recording};
use crate::report::plot::{PlotError, encode_png, register_font};
use plotters::prelude::*;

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
            let over = if x.over_noise < OVER_NOISE_SHOWN {
                format!("{:.0}x the noise floor", x.over_noise)
            } else {
                "more than 10⁴ times the noise floor".to_string()
            };
            format!(
                "{:.0} % of the {} error is {} {}, {over}",
                100.0 * x.share,
                channel_word(*c),
                band_word(b),
                phase_word(p),
            )
        })
        .collect()
}

/// Past this multiple of its noise floor a cell is reported only as "over" it: where the
/// recording's filters all but remove the noise (a position's slow drift, a rate's coast) the
/// floor is near zero and the ratio says nothing more.
const OVER_NOISE_SHOWN: f64 = 1e4;

/// A multiple of the noise floor as a cell of a map has room for: `3.2x`, `48x`, `>1e4x`.
fn times(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x < 10.0 {
        format!("{x:.1}x")
    } else if x < OVER_NOISE_SHOWN {
        format!("{x:.0}x")
    } else {
        ">1e4x".into()
    }
}

/// An energy as a cell has room for: `0.42`, `87.3`, `4e7`.
fn short(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x.abs() < 1000.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.0e}")
    }
}

/// The change of a residual from `before` to `after` as a share: `−42%` removed, `+17%`
/// added, `+>999%` past that.
fn change(before: f64, after: f64) -> String {
    let r = after / before - 1.0;
    if !r.is_finite() {
        "-".into()
    } else if r <= 0.0 {
        format!("−{:.0}%", -100.0 * r)
    } else if r < 9.995 {
        format!("+{:.0}%", 100.0 * r)
    } else {
        "+>999%".into()
    }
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
                        let over = times(cell.over_noise);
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

/// The force-domain gap map as a heatmap: a row per force row (X, Y, N), a column per support
/// and phase; each cell's colour its share of the row's held-out residual energy before the
/// chosen effects, its text the energy a row (noise floors²) and the share the effects remove.
pub fn force_map_png(cells: &[ForceCell], title: &str) -> Result<Vec<u8>, PlotError> {
    register_font();
    let supports = crate::ident::weak::SUPPORTS_S;
    let channels = crate::ident::weak::FORCE_CHANNELS;
    let (w, h) = (1400u32, 420u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (left, top) = (150i32, 90i32);
        let cw = (w as i32 - left - 20) / (PHASES.len() * supports.len()) as i32;
        let ch = (h as i32 - top - 20) / channels.len() as i32;
        root.draw(&Text::new(title.to_string(), (10, 10), ("sans-serif", 20)))
            .map_err(pe)?;
        for (p, pname) in PHASES.iter().enumerate() {
            let x = left + (p * supports.len()) as i32 * cw;
            root.draw(&Text::new(
                pname.replace('_', " "),
                (x + 4, top - 50),
                ("sans-serif", 16),
            ))
            .map_err(pe)?;
            for (s, sup) in supports.iter().enumerate() {
                root.draw(&Text::new(
                    format!("{sup} s"),
                    (x + s as i32 * cw + 6, top - 24),
                    ("sans-serif", 13),
                ))
                .map_err(pe)?;
            }
        }
        for (c, name) in channels.iter().enumerate() {
            let total: f64 = cells
                .iter()
                .filter(|x| x.channel == *name)
                .map(|x| x.before * x.rows as f64)
                .sum();
            let label = ["X (surge)", "Y (sway)", "N (yaw)"][c];
            root.draw(&Text::new(
                label,
                (10, top + c as i32 * ch + ch / 2 - 8),
                ("sans-serif", 15),
            ))
            .map_err(pe)?;
            for (p, pname) in PHASES.iter().enumerate() {
                for (s, sup) in supports.iter().enumerate() {
                    let Some(cell) = cells.iter().find(|x| {
                        x.channel == *name && x.phase == *pname && (x.support_s - sup).abs() < 1e-9
                    }) else {
                        continue;
                    };
                    let share = if total > 0.0 {
                        cell.before * cell.rows as f64 / total
                    } else {
                        0.0
                    };
                    let x0 = left + (p * supports.len() + s) as i32 * cw;
                    let y0 = top + c as i32 * ch;
                    let q = share.clamp(0.0, 1.0).sqrt();
                    root.draw(&Rectangle::new(
                        [(x0, y0), (x0 + cw - 2, y0 + ch - 2)],
                        RGBColor(
                            255,
                            (255.0 * (1.0 - 0.85 * q)) as u8,
                            (255.0 * (1.0 - q)) as u8,
                        )
                        .filled(),
                    ))
                    .map_err(pe)?;
                    root.draw(&Text::new(
                        format!("{:.0}% · {}", 100.0 * share.clamp(0.0, 1.0), short(cell.before)),
                        (x0 + 4, y0 + 6),
                        ("sans-serif", 13),
                    ))
                    .map_err(pe)?;
                    if cell.before > 0.0 {
                        root.draw(&Text::new(
                            change(cell.before, cell.after),
                            (x0 + 4, y0 + ch / 2),
                            ("sans-serif", 12),
                        ))
                        .map_err(pe)?;
                    }
                }
            }
        }
        root.present().map_err(pe)?;
    }
    encode_png(&buf, w, h)
}

/// diagnosis.json.
pub fn json(
    d: &Diagnosis,
    calibration: Option<&CalibrationReport>,
    runs: (&[String], &[String]),
    wall_s: f64,
) -> serde_json::Value {
    let cells = cells(&d.motion.0, &d.motion.1);
    let per = |v: &[[f64; 2]]| -> serde_json::Value {
        serde_json::Value::Array(
            v.iter()
                .map(|[b, a]| serde_json::json!({"before": b, "after": a}))
                .collect(),
        )
    };
    serde_json::json!({
        "format": "caudal-diagnosis/2",
        "method": "weak-form force residual against a frozen calibration",
        "training_runs": runs.0,
        "heldout_runs": runs.1,
        "verdict": d.verdict,
        "groups": d.groups,
        "parametric": {"statistic": d.parametric[0], "null_p99": d.parametric[1], "mahalanobis2": d.parametric[2], "chi2_p99": d.parametric[3]},
        "energy_after_parametric": {"value": d.energy[0], "null_p99": d.energy[1]},
        "isolability": {"groups": d.isolability_names, "cosine": d.isolability},
        "coefficients": d.coefficients,
        "shrinkage": {
            "force": {"channels": crate::ident::weak::FORCE_CHANNELS, "energy_per_row": per(&d.shrinkage.force)},
            "free_run_nrmse": {"channels": CHANNELS, "values": per(&d.shrinkage.free_run)},
            "windowed_nrmse": {"channels": CHANNELS, "window_s": 2.0, "values": per(&d.shrinkage.windowed)},
        },
        "force_gap_map": d.gap_map,
        "motion_gap_map": cells,
        "outside_envelope": {"training_windows": d.outside_envelope[0], "heldout_windows": d.outside_envelope[1]},
        "rows": {"training": d.rows[0], "heldout": d.rows[1]},
        "calibration": calibration,
        "wall_s": wall_s,
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// report.html: the verdict, the force and motion gap maps, the overlay, the groups, the
/// isolability table, the coefficients and the shrinkage.
pub fn html(
    d: &Diagnosis,
    force_png: &[u8],
    motion_png: &[u8],
    overlay_png: Option<&[u8]>,
    title: &str,
) -> String {
    let mut h = String::new();
    h.push_str(&format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width\"><title>{t}</title><style>body{{font-family:sans-serif;max-width:1450px;margin:1em auto;padding:0 1em;color:#222}}img{{max-width:100%;height:auto}}.t{{overflow-x:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}th{{background:#eee}}td.l{{text-align:left}}.v{{font-size:1.2em;padding:1em;background:#f4f4ff;border-left:6px solid #446}}</style></head><body><h1>{t}</h1>",
        t = esc(title)
    ));
    let v = &d.verdict;
    h.push_str(&format!(
        "<div class=\"v\"><b>Verdict: {}</b>{}<br>{}{}</div>",
        v.kind.replace('_', " "),
        if v.effects.is_empty() {
            String::new()
        } else {
            format!(": {}", esc(&v.effects.join(", ")))
        },
        esc(&v.words),
        v.cautions
            .iter()
            .map(|c| format!("<br><b>Caution:</b> {}", esc(c)))
            .collect::<String>(),
    ));
    h.push_str(&format!(
        "<p>{} training rows, {} held-out rows; windows outside the calibration's envelope: {} training, {} held out.</p>",
        d.rows[0], d.rows[1], d.outside_envelope[0], d.outside_envelope[1]
    ));
    h.push_str("<h2>Where the gap lies: force residual on the held-out runs</h2><p>Share of each row's residual energy (after the frozen discrepancy and the parametric shift), energy a row in noise floors², and the share the chosen effects remove.</p>");
    h.push_str(&format!(
        "<img alt=\"force gap map\" src=\"data:image/png;base64,{}\">",
        base64(force_png)
    ));
    h.push_str("<h2>In motion: the calibrated model's free runs on the held-out runs</h2><ul>");
    for w in in_words(&cells(&d.motion.0, &d.motion.1)) {
        h.push_str(&format!("<li>{}</li>", esc(&w)));
    }
    h.push_str("</ul>");
    h.push_str(&format!(
        "<img alt=\"motion gap map\" src=\"data:image/png;base64,{}\">",
        base64(motion_png)
    ));
    if let Some(p) = overlay_png {
        h.push_str(&format!(
            "<h2>Held-out run: recorded, calibrated, calibrated with the verdict's effects</h2><img alt=\"overlay\" src=\"data:image/png;base64,{}\">",
            base64(p)
        ));
    }
    h.push_str("<h2>Candidate groups</h2><div class=\"t\"><table><tr><th>group</th><th>statistic</th><th>null 99 %</th><th>null percentile</th><th>inclusion frequency</th><th>bootstrap z</th><th>best shape</th><th>chosen</th></tr>");
    for g in &d.groups {
        if !g.null_p99.is_finite() {
            // No null: its load leaves no trace on these runs (wave drag at this Froude number).
            h.push_str(&format!(
                "<tr><td class=\"l\">{}</td><td colspan=\"7\" class=\"l\">not observable on these runs (its load leaves no trace)</td></tr>",
                esc(&g.name)
            ));
            continue;
        }
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.2}</td><td>{:.1}</td><td class=\"l\">{}</td><td>{}</td></tr>",
            esc(&g.name), g.statistic, g.null_p99, g.null_percentile, g.inclusion_frequency, g.bootstrap_z, esc(&g.shape), if g.chosen { "yes" } else { "" }
        ));
    }
    h.push_str(&format!(
        "<tr><td class=\"l\">parametric</td><td>{:.3}</td><td>{:.3}</td><td colspan=\"6\" class=\"l\">shift {:.1} prior std² (χ² 99 %: {:.1})</td></tr></table></div>",
        d.parametric[0], d.parametric[1], d.parametric[2], d.parametric[3]
    ));
    h.push_str("<h2>Isolability</h2><p>Cosine of the smallest angle between two groups' columns on the training runs, the parametric group projected out: at 0.95 or more the two are one equivalence class here.</p><div class=\"t\"><table><tr><th></th>");
    // Column heads written upwards, so the table is as narrow as its numbers.
    for n in &d.isolability_names {
        h.push_str(&format!(
            "<th style=\"writing-mode:vertical-rl;transform:rotate(180deg);text-align:left\">{}</th>",
            esc(n)
        ));
    }
    h.push_str("</tr>");
    for (n, row) in d.isolability_names.iter().zip(&d.isolability) {
        h.push_str(&format!("<tr><th>{}</th>", esc(n)));
        for c in row {
            let bg = if *c >= crate::ident::diagnose::force::EQUIVALENT_COS {
                " style=\"background:#fcc\""
            } else {
                ""
            };
            if c.is_finite() {
                h.push_str(&format!("<td{bg}>{c:.2}</td>"));
            } else {
                // A group not observable on these runs.
                h.push_str("<td>–</td>");
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table></div><h2>Fitted coefficients</h2><p>The parametric group's are shifts from the calibrated design's values (calibrated.toml holds the values).</p><div class=\"t\"><table><tr><th>group</th><th>coefficient</th><th>value</th><th>5-95 %</th></tr>");
    for c in &d.coefficients {
        let (name, value, lo, hi) = if c.group == "parametric" {
            (
                format!("{} (shift)", c.name),
                format!("{:+.4}", c.value),
                format!("{:+.4}", c.interval[0]),
                format!("{:+.4}", c.interval[1]),
            )
        } else {
            (
                c.name.clone(),
                format!("{:.4}", c.value),
                format!("{:.4}", c.interval[0]),
                format!("{:.4}", c.interval[1]),
            )
        };
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{value}</td><td>[{lo}, {hi}]</td></tr>",
            esc(&c.group),
            esc(&name)
        ));
    }
    h.push_str("</table></div><h2>How far it shrinks (held-out runs)</h2><div class=\"t\"><table><tr><th>channel</th><th>before</th><th>after</th></tr>");
    for (c, [b, a]) in crate::ident::weak::FORCE_CHANNELS
        .iter()
        .zip(&d.shrinkage.force)
    {
        h.push_str(&format!(
            "<tr><td class=\"l\">force {c} (energy a row)</td><td>{b:.3}</td><td>{a:.3}</td></tr>"
        ));
    }
    for (c, [b, a]) in CHANNELS.iter().zip(&d.shrinkage.windowed) {
        h.push_str(&format!(
            "<tr><td class=\"l\">{c}: windowed NRMSE (2 s)</td><td>{b:.3}</td><td>{a:.3}</td></tr>"
        ));
    }
    for (c, [b, a]) in CHANNELS.iter().zip(&d.shrinkage.free_run) {
        h.push_str(&format!(
            "<tr><td class=\"l\">{c}: free-run NRMSE</td><td>{b:.3}</td><td>{a:.3}</td></tr>"
        ));
    }
    h.push_str("</table></div></body></html>\n");
    h
}

/// The overlay of the first held-out run: recorded, calibrated and with the verdict's effects.
pub fn overlay_png(d: &Diagnosis, rec: &Recording) -> Option<Vec<u8>> {
    let mut sims: Vec<(&str, &crate::ident::replay::Replayed)> =
        vec![("calibrated", d.overlay.first()?)];
    let label = format!("calibrated + {}", d.verdict.effects.join(" + "));
    if d.verdict.kind == "effects"
        && let Some(a) = d.overlay.get(1)
    {
        sims.push((&label, a));
    }
    crate::report::figures::overlay_png(&format!("{}: held out", rec.name), rec, &sims).ok()
}

/// The files of a diagnosis' output directory, less calibrated.toml and discrepancy.json.
pub fn files(
    d: &Diagnosis,
    calibration: Option<&CalibrationReport>,
    heldout: &[Recording],
    runs: (&[String], &[String]),
    wall_s: f64,
    what: &str,
) -> Result<std::collections::BTreeMap<String, Vec<u8>>, PlotError> {
    let force_png = force_map_png(
        &d.gap_map,
        &format!(
            "Force gap map of {what} (held out): share of each row's residual energy · energy a row"
        ),
    )?;
    let motion_png = gap_map_png(
        &cells(&d.motion.0, &d.motion.1),
        &format!(
            "Motion gap map of {what}: the calibrated model's free runs (share and x noise floor)"
        ),
    )?;
    let overlay = heldout.first().and_then(|h| overlay_png(d, h));
    let mut files = std::collections::BTreeMap::new();
    files.insert(
        "diagnosis.json".to_string(),
        (serde_json::to_string_pretty(&json(d, calibration, runs, wall_s)).map_err(pe)? + "\n")
            .into_bytes(),
    );
    files.insert(
        "report.html".to_string(),
        html(
            d,
            &force_png,
            &motion_png,
            overlay.as_deref(),
            &format!("caudal diagnose: {what}"),
        )
        .into_bytes(),
    );
    files.insert("gap_map.png".to_string(), force_png);
    files.insert("motion_gap_map.png".to_string(), motion_png);
    if let Some(o) = overlay {
        files.insert("overlay.png".to_string(), o);
    }
    Ok(files)
}

/// Every file of `caudal diagnose`'s output directory for `o` (a diagnosis of `what`):
/// [`files`], `calibrated.toml` and, when it calibrated, `discrepancy.json`.
pub fn directory(
    o: &DiagnoseOutcome,
    what: &str,
) -> Result<std::collections::BTreeMap<String, Vec<u8>>, PlotError> {
    let d = &o.diagnosis;
    let mut files = files(
        d,
        o.calibration.as_ref(),
        &o.heldout,
        (&o.train_runs, &o.heldout_runs),
        o.wall_s,
        what,
    )?;
    if let Some(delta) = &o.discrepancy {
        files.insert(
            "discrepancy.json".into(),
            (serde_json::to_string_pretty(delta).map_err(pe)? + "\n").into_bytes(),
        );
    }
    files.insert(
        "calibrated.toml".to_string(),
        format!(
            "# {} by caudal diagnose on {what}: verdict {} {:?} (see diagnosis.json)\n{}",
            if o.discrepancy.is_some() {
                "Calibrated"
            } else {
                "Diagnosed"
            },
            d.verdict.kind,
            d.verdict.effects,
            o.calibrated_design.to_toml()
        )
        .into_bytes(),
    );
    Ok(files)
}
