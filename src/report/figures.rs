//! The figures of recorded runs: the tracked kinematics (thesis figures 5-2 to 5-10), the
//! overlay of recorded and replayed runs (figure 5-16), a Volterra series against its
//! measurement (figures 5-11 to 5-14).

use crate::ident::replay::{Recording, Replayed};
use crate::model::swimmer::idx;
use crate::report::plot::{Panel, PlotError, panels_png};
use crate::track::TrackOutput;

/// The plots of thesis figures 5-2 to 5-10: heading, body-frame marker displacements,
/// tail plate angle, caudal fin pitch, camera kinematics, body velocities.
pub fn tracking_png(o: &TrackOutput) -> Result<Vec<u8>, PlotError> {
    let tr = &o.tracked;
    let t = &tr.t;
    let ts = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..t.len()).map(|k| (t[k], f(k))).collect()
    };
    let deg = 180.0 / std::f64::consts::PI;
    let col = |name: &str| o.derived.kinematics.column(name).unwrap_or(&[]).to_vec();
    let (u, v, r) = (col("u_m_s"), col("v_m_s"), col("r_rad_s"));
    let panels = vec![
        Panel {
            title: "heading ψ (fig. 5-2)".into(),
            x_label: "t [s]".into(),
            y_label: "ψ [deg]".into(),
            series: vec![("ψ".into(), ts(&|k| tr.psi[k] * deg))],
        },
        Panel {
            title: "lateral marker displacement in Σb (fig. 5-3)".into(),
            x_label: "t [s]".into(),
            y_label: "b y [mm]".into(),
            series: [0usize, 3, 4, 5, 6, 7]
                .iter()
                .map(|&i| (format!("marker {}", i + 1), ts(&|k| tr.body[k][i].1 * 1e3)))
                .collect(),
        },
        Panel {
            title: "tail plate angle θ_TP (fig. 5-9)".into(),
            x_label: "t [s]".into(),
            y_label: "[deg]".into(),
            series: vec![("θ_TP".into(), ts(&|k| tr.tail[k].0 * deg))],
        },
        Panel {
            title: "caudal fin pitch θ_CF (fig. 5-7)".into(),
            x_label: "t [s]".into(),
            y_label: "[deg]".into(),
            series: vec![("θ_CF".into(), ts(&|k| tr.tail[k].2 * deg))],
        },
        Panel {
            title: "camera position in Σi (fig. 5-10)".into(),
            x_label: "t [s]".into(),
            y_label: "[m]".into(),
            series: vec![
                ("i x_c".into(), ts(&|k| tr.camera[k].0)),
                ("i y_c".into(), ts(&|k| tr.camera[k].1)),
            ],
        },
        Panel {
            title: "body velocities (SG derivatives)".into(),
            x_label: "t [s]".into(),
            y_label: "[m/s], [rad/s]".into(),
            series: vec![
                ("u".into(), ts(&|k| u[k])),
                ("v".into(), ts(&|k| v[k])),
                ("r".into(), ts(&|k| r[k])),
            ],
        },
    ];
    panels_png(&format!("{}: tracked kinematics", o.meta.name), &panels, 2)
}

/// Overlay of recorded (dashed in the thesis; here the first series) and simulated x, y, ψ,
/// u, v, r against time, like thesis figure 5-16.
pub fn overlay_png(
    title: &str,
    rec: &Recording,
    sims: &[(&str, &Replayed)],
) -> Result<Vec<u8>, PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let chan: [(&str, &str, usize, &Vec<f64>, f64); 6] = [
        ("x", "i x [m]", idx::X, &rec.pose[0], 1.0),
        ("y", "i y [m]", idx::Y, &rec.pose[1], 1.0),
        ("ψ", "ψ [deg]", idx::PSI, &rec.pose[2], deg),
        ("u", "u [m/s]", idx::U, &rec.vel[0], 1.0),
        ("v", "v [m/s]", idx::V, &rec.vel[1], 1.0),
        ("r", "r [deg/s]", idx::R, &rec.vel[2], deg),
    ];
    let panels: Vec<Panel> = chan
        .iter()
        .map(|(name, label, k, measured, scale)| {
            let mut series = vec![(
                "recorded".to_string(),
                rec.t
                    .iter()
                    .zip(measured.iter())
                    .map(|(t, v)| (*t, v * scale))
                    .collect(),
            )];
            for (sname, rp) in sims {
                series.push((
                    sname.to_string(),
                    rp.states
                        .iter()
                        .zip(&rec.t)
                        .map(|(s, t)| (*t, s[*k] * scale))
                        .collect(),
                ));
            }
            Panel {
                title: name.to_string(),
                x_label: "t [s]".into(),
                y_label: label.to_string(),
                series,
            }
        })
        .collect();
    panels_png(title, &panels, 2)
}

/// Measured against estimated for an identified Volterra series (figures 5-11 to 5-14).
pub fn volterra_png(id: &crate::ident::volterra::Identified) -> Result<Vec<u8>, PlotError> {
    let m = &id.model;
    let (name, input, measured, estimate) = &id.shown;
    let t: Vec<f64> = (0..input.len()).map(|k| k as f64 / id.rate_hz).collect();
    let pts = |v: &[f64]| t.iter().zip(v).map(|(a, b)| (*a, *b)).collect::<Vec<_>>();
    let panels = vec![
        Panel {
            title: format!("{}: measured and estimated ({name})", m.output),
            x_label: "t [s]".into(),
            y_label: m.output.clone(),
            series: vec![
                ("measured".into(), pts(measured)),
                ("Volterra estimate".into(), pts(estimate)),
            ],
        },
        Panel {
            title: format!("input {}", m.input),
            x_label: "t [s]".into(),
            y_label: m.input.clone(),
            series: vec![(m.input.clone(), pts(input))],
        },
    ];
    panels_png(
        &format!(
            "Volterra series {} -> {}: {} lags, degree {} (figs. 5-11 to 5-14)",
            m.input, m.output, m.lags, m.degree
        ),
        &panels,
        1,
    )
}
