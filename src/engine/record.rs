//! The one writer of the kinematics of every run the project writes (simulations, sweep
//! trajectories, replays), in the swimmer-run/1 format.
//!
//! Columns: `t_s, x_m, y_m, psi_rad, theta_tp_rad, h_tp_m, theta_cf_rad, h_cf_m`, the commands
//! `cmd_freq_hz, cmd_amp_rad, cmd_bias_rad` when commands drive the fin, then the model's body
//! velocities `u_m_s, v_m_s, r_rad_s` and in 6-DOF `z_m, roll_rad, pitch_rad`.
//!
//! - θ_CF is the fin pitch; h_CF is the lateral displacement of marker 7 (on the fin's rigid
//!   core, ahead of its hydrodynamic centre) when marker stations are known, as the format
//!   defines it, else of the hydrodynamic centre.
//! - h_TP (marker 5) is 0 when the model's tail plate drives the fin (its anterior body is
//!   rigid and the plate turns about its own station, marker 5's); θ_TP is the commanded plate
//!   angle. When a recorded fin motion drives the model (a replay), the model computes neither
//!   tail plate channel, and both are NaN (missing), never invented.

use crate::design::Design;
use crate::engine::simulate::{SimConfig, Trajectory};
use crate::io::run::{Kinematics, Run, RunFluid, RunMeta};
use crate::model::caudal_fin::Transmission;
use crate::model::swimmer::{Inputs, Mode, State, Swimmer, idx};

/// The kinematics of `states` at times `t` (one per frame) of swimmer `sw`, the inputs of
/// frame `f` from `inputs(f)`; `marker7_x_m` is marker 7's body-frame x, if known.
pub fn kinematics(
    sw: &Swimmer,
    mode: Mode,
    marker7_x_m: Option<f64>,
    t: &[f64],
    states: &[State],
    inputs: &dyn Fn(usize) -> Inputs,
) -> Kinematics {
    let n = states.len().min(t.len());
    let d7 = marker7_x_m.map_or(0.0, |x7| x7 - sw.caudal_fin.x_m);
    let recorded = matches!(sw.transmission, Transmission::Recorded(_));
    let motions: Vec<_> = (0..n)
        .map(|f| {
            sw.transmission
                .motion(&inputs(f).tail, states[f][idx::PHASE])
        })
        .collect();
    let col = |k: usize| states[..n].iter().map(|s| s[k]).collect::<Vec<f64>>();
    let missing = || vec![f64::NAN; n];
    let mut columns = vec![
        ("t_s".to_string(), t[..n].to_vec()),
        ("x_m".into(), col(idx::X)),
        ("y_m".into(), col(idx::Y)),
        ("psi_rad".into(), col(idx::PSI)),
        (
            "theta_tp_rad".into(),
            if recorded {
                missing()
            } else {
                motions.iter().map(|m| m.theta_tp).collect()
            },
        ),
        (
            "h_tp_m".into(),
            if recorded { missing() } else { vec![0.0; n] },
        ),
        (
            "theta_cf_rad".into(),
            motions.iter().map(|m| m.theta).collect(),
        ),
        (
            "h_cf_m".into(),
            motions.iter().map(|m| m.h + d7 * m.theta.sin()).collect(),
        ),
    ];
    if !recorded {
        let cmd = |g: fn(&Inputs) -> f64| (0..n).map(|f| g(&inputs(f))).collect::<Vec<f64>>();
        columns.push(("cmd_freq_hz".into(), cmd(|i| i.tail.freq_hz)));
        columns.push(("cmd_amp_rad".into(), cmd(|i| i.tail.amp_rad)));
        columns.push(("cmd_bias_rad".into(), cmd(|i| i.tail.bias_rad)));
    }
    columns.push(("u_m_s".into(), col(idx::U)));
    columns.push(("v_m_s".into(), col(idx::V)));
    columns.push(("r_rad_s".into(), col(idx::R)));
    if mode == Mode::SixDof {
        columns.push(("z_m".into(), col(idx::Z)));
        columns.push(("roll_rad".into(), col(idx::PHI)));
        columns.push(("pitch_rad".into(), col(idx::THETA)));
    }
    Kinematics { columns }
}

/// A simulated trajectory as a swimmer-run/1 run (kinematics by [`kinematics`]).
pub fn to_run(design: &Design, sw: &Swimmer, cfg: &SimConfig, tr: &Trajectory, name: &str) -> Run {
    let markers = design.markers.as_ref().map(|m| m.body_x_m.clone());
    let kinematics = kinematics(
        sw,
        cfg.mode,
        markers.as_ref().map(|m| m[6]),
        &tr.t,
        &tr.states,
        &|_| cfg.inputs,
    );
    Run {
        meta: RunMeta {
            name: name.to_string(),
            design: Some(design.name.clone()),
            frame_rate_hz: cfg.frame_rate_hz,
            fluid: RunFluid {
                density_kg_m3: design.fluid.density_kg_m3,
                kinematic_viscosity_m2_s: design.fluid.kinematic_viscosity_m2_s,
            },
            tank: None,
            marker_body_x_m: markers,
            notes: Some(format!(
                "simulated by caudal {} ({} RK4, dt = {} s)",
                env!("CARGO_PKG_VERSION"),
                if cfg.mode == Mode::Planar {
                    "planar"
                } else {
                    "6-DOF"
                },
                tr.dt_s
            )),
            extra: toml::Table::new(),
        },
        kinematics,
    }
}
