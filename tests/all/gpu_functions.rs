//! The WGSL kernel function by function against its Rust twins: at 500 random designs, tail
//! gains, commands and states (a fifth of them driven by a recorded fin motion, so the kernel's
//! Catmull-Rom spline is compared with `caudal_fin.rs`'s), every device function's outputs
//! from `shaders/probe.wgsl` against the f64 function it mirrors:
//!
//! | WGSL | Rust |
//! |---|---|
//! | `fin_motion` (linear and recorded, with `recorded`) | `Transmission::motion` |
//! | `caudal_load` | `CaudalFin::load` |
//! | `pectoral_load` | `PectoralFins::load` |
//! | `drag_planar`, `drag_vertical` | `BodyDrag::load_planar`, `BodyDrag::load` rows 2, 4 |
//! | `coriolis` | `MassProperties::coriolis` |
//! | `kirchhoff` | `AddedMass::kirchhoff` |
//! | `derivative` (6-DOF and planar; frames and hydrostatics inline) | `Swimmer::derivative` |
//! | `effects_load` (rows X, Y, N) and `caudal_load`'s stall and large-angle law | `Effects::load`, `Stall::blend`, `LargeAngle::coefficients` |
//!
//! A third of the instances have every effect of the catalog on, at random coefficients, and
//! the fin's large-angle law.
//!
//! ## Tolerance
//!
//! The planar derivative is compared on planar states (heave, roll, pitch and their rates
//! zero), half of the instances; everything else on all.
//!
//! Each function is a short chain (at most a 16-station sum, one atan2, a 6x6 product) of f32
//! operations on inputs and constants rounded once to f32 (ε = 6e-8), so its error is a few
//! hundred ε of the largest output of that function, plus what WGSL's transcendental functions
//! give (implementation-defined; a few ulp on lavapipe). The derivative multiplies the loads by
//! the inverse apparent mass matrix, whose condition number (about 50 for these designs) scales
//! that. Allowed: 1e-4 of the function's largest |output| for the loads and motion, 1e-3 for the
//! derivative, relative to the largest |output| of the same unit from the same function (forces
//! and moments, positions and angles apart), plus a small absolute floor in that unit (for
//! angles 1e-6 rad: an angle of attack is a difference of two angles of ~0.3 rad, each good to
//! a few ulp of f32's sin, cos and atan2). A load that depends on an angle of attack adds that
//! angle's error (2e-6 rad) times its slope in the angle to its floor. The derivative's lag
//! rate is a difference of two angles times a gain U·2/(k c̄) of up to a few hundred per
//! second, from the kernel's own fin motion: it adds that angle error, and what the fin
//! motion's allowance (1e-4 of its pitch and heave-rate amplitudes) moves α by, times the gain.
//! The phase rate 2πf must agree to 1e-6. The test prints
//! the worst ratio to the allowance per group.
//!
//! Under `CI=true` a missing adapter fails the test; elsewhere it says loudly that it did not
//! run.

use caudal::design::Design;
use caudal::design::keys::key;
use caudal::engine::Job;
use caudal::engine::gpu::{GpuRunner, PROBE_OUT};
use caudal::model::caudal_fin::{RecordedFin, Transmission};
use caudal::model::swimmer::{Mode, STATE_LEN, idx};

use crate::common;

use common::Rng;

fn runner() -> Option<GpuRunner> {
    common::gpu_runner("GPU function test")
}

/// Random designs (through the key registry), commands and states.
fn jobs(n: usize, seed: u64) -> Vec<Job> {
    let base = Design::mcmastercarp();
    let mut rng = Rng::new(seed);
    let ranges = [
        ("caudal_fin.aspect_ratio", 3.0, 10.0),
        ("caudal_fin.sweep_le_deg", 0.0, 50.0),
        ("caudal_fin.taper", 0.1, 0.8),
        ("caudal_fin.oswald", 0.6, 1.0),
        ("caudal_fin.cd0", 0.0, 0.05),
        ("tail.freq_hz", 0.4, 2.0),
        ("tail.amp_deg", 5.0, 30.0),
        ("tail.bias_deg", -10.0, 10.0),
        ("tail.pitch_heave_ratio", 1.0, 3.0),
        ("tail.pitch_phase_deg", 60.0, 120.0),
        ("drag.lateral_scale", 0.5, 2.0),
        ("drag.axial_scale", 0.5, 2.0),
        ("added_mass.scale.sway", 0.5, 1.5),
        ("added_mass.scale.yaw", 0.5, 1.5),
        ("pectoral_fins.collective_deg", -10.0, 10.0),
        ("pectoral_fins.differential_deg", -10.0, 10.0),
        ("pectoral_fins.cd0", 0.0, 0.05),
    ];
    (0..n)
        .map(|i| {
            let mut d = base.clone();
            for (k, lo, hi) in ranges {
                key(k).unwrap().set(&mut d, rng.range(lo, hi)).unwrap();
            }
            if i % 7 == 3 {
                d.pectoral_fins = None;
            }
            if i % 3 == 1 {
                // Every effect of the catalog, at random coefficients (a transition Reynolds
                // number low enough that both friction laws are met).
                // (their own stream, so the other draws are those of the instances without)
                common::set_every_effect(&mut d, &mut Rng::new(0xeffec7 + i as u64), false);
            }
            d.validate(std::path::Path::new("random")).unwrap();
            let mut sw = d.swimmer();
            let mut s = [0.0; STATE_LEN];
            s[idx::PHI] = rng.range(-0.5, 0.5);
            s[idx::THETA] = rng.range(-0.5, 0.5);
            s[idx::PSI] = rng.range(-3.0, 3.0);
            s[idx::U] = rng.range(0.02, 0.3);
            s[idx::V] = rng.range(-0.1, 0.1);
            s[idx::W] = rng.range(-0.05, 0.05);
            s[idx::P] = rng.range(-0.5, 0.5);
            s[idx::Q] = rng.range(-0.5, 0.5);
            s[idx::R] = rng.range(-0.5, 0.5);
            s[idx::PHASE] = rng.range(0.0, std::f64::consts::TAU);
            if sw.caudal_fin.unsteady.is_some() {
                // The lag state, from its own stream.
                s[idx::LAG] = Rng::new(0xa1fa + i as u64).range(-0.4, 0.4);
            }
            if sw.caudal_fin.stall.is_some() {
                // The separated share, from its own stream.
                s[idx::SEP] = Rng::new(0x5e9a + i as u64).range(0.0, 1.0);
            }
            if i % 2 == 1 {
                // A planar state: heave, roll and pitch held at zero, as planar runs keep them
                // (the planar equations drop the products of held velocities).
                for k in [idx::Z, idx::PHI, idx::THETA, idx::W, idx::P, idx::Q] {
                    s[k] = 0.0;
                }
            }
            if i % 5 == 0 {
                // A recorded fin motion: smooth random samples; the phase is the time.
                let period = 1.0 / 30.0;
                let (a, b, c) = (rng.range(0.1, 0.4), rng.range(0.005, 0.03), rng.uniform());
                let k = 60;
                sw.transmission = Transmission::Recorded(Box::new(RecordedFin {
                    period_s: period,
                    theta_tp: vec![0.0; k],
                    links_m: [0.0; 2],
                    theta: (0..k).map(|j| a * (0.4 * j as f64 + c).sin()).collect(),
                    h: (0..k)
                        .map(|j| b * (0.4 * j as f64 + c + 1.5).cos())
                        .collect(),
                }));
                s[idx::PHASE] = rng.range(0.0, (k - 1) as f64 * period);
            }
            Job::new(sw, d.default_inputs(), s)
        })
        .collect()
}

/// The velocity relative to the water (`swimmer.rs` loads, `relative_velocity` in WGSL).
fn relative(
    sw: &caudal::model::swimmer::Swimmer,
    v: [f64; 3],
    rot: &caudal::model::frames::Mat3,
) -> [f64; 3] {
    match sw.effects().ambient_current {
        Some(c) => {
            let cb = c.in_body(rot);
            [v[0] - cb[0], v[1] - cb[1], v[2] - cb[2]]
        }
        None => v,
    }
}

/// The Rust twin of each probe slot, in `shaders/probe.wgsl`'s order.
fn cpu_probe(j: &Job) -> [f64; PROBE_OUT] {
    let sw = &j.swimmer;
    let s = &j.initial;
    let v = [s[idx::U], s[idx::V], s[idx::W]];
    let w = [s[idx::P], s[idx::Q], s[idx::R]];
    let mut o = [f64::NAN; PROBE_OUT];
    let m = sw.transmission.motion(&j.inputs.tail, s[idx::PHASE]);
    o[0..4].copy_from_slice(&[m.theta_tp, m.h, m.h_dot, m.theta]);
    let f = sw.caudal_fin.load_at(
        v[0],
        v[1],
        w[2],
        &m,
        sw.caudal_fin.unsteady.map(|_| s[idx::LAG]),
        sw.caudal_fin.stall.map(|_| s[idx::SEP]),
    );
    o[4..8].copy_from_slice(&[f.fx, f.fy, f.n, f.alpha]);
    let pl = sw
        .pectoral_fins
        .as_ref()
        .map_or([0.0; 6], |p| p.load(v, w, &j.inputs.pectoral));
    o[8..14].copy_from_slice(&pl);
    o[14..17].copy_from_slice(&sw.body_drag.load_planar(v[0], v[1], w[2]));
    let full = sw.body_drag.load(v, w);
    o[17..19].copy_from_slice(&[full[2], full[4]]);
    o[19..25].copy_from_slice(&sw.mass.coriolis(v, w));
    o[25..31].copy_from_slice(&sw.added_mass.kirchhoff(v, w));
    o[31..46].copy_from_slice(&sw.derivative(s, &j.inputs, Mode::SixDof).unwrap());
    o[46] = 0.0;
    o[47..62].copy_from_slice(&sw.derivative(s, &j.inputs, Mode::Planar).unwrap());
    o[62] = 0.0;
    let rot = caudal::model::frames::body_from_inertial(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
    let vr = relative(sw, v, &rot);
    let hdd = sw
        .transmission
        .heave_acceleration(&j.inputs.tail, s[idx::PHASE]);
    let e = sw.effects().load(s[idx::X], vr, v, w, &rot, &m, hdd);
    o[63..68].copy_from_slice(&[e[0], e[1], e[2], e[4], e[5]]);
    o[68] = hdd;
    o
}

/// The largest |θ_TP|, |h|, |ḣ|, |θ| of the fin motion over a cycle around the probed phase
/// (for a recorded motion, over ±4 samples around the probed time).
fn motion_amplitudes(j: &Job) -> [f64; 4] {
    let ph = j.initial[idx::PHASE];
    let phases: Vec<f64> = match &j.swimmer.transmission {
        Transmission::Recorded(r) => (-4..=4)
            .map(|k| (ph + k as f64 * r.period_s).max(0.0))
            .collect(),
        _ => (0..8)
            .map(|k| ph + k as f64 * std::f64::consts::FRAC_PI_4)
            .collect(),
    };
    let mut out = [0.0f64; 4];
    for p in phases {
        let m = j.swimmer.transmission.motion(&j.inputs.tail, p);
        for (o, v) in out.iter_mut().zip([m.theta_tp, m.h, m.h_dot, m.theta]) {
            *o = o.max(v.abs());
        }
    }
    out
}

/// The largest |ḧ| around the probed phase (as [`motion_amplitudes`]).
fn heave_acceleration_amplitude(j: &Job) -> f64 {
    let ph = j.initial[idx::PHASE];
    let phases: Vec<f64> = match &j.swimmer.transmission {
        Transmission::Recorded(r) => (-4..=4)
            .map(|k| (ph + k as f64 * r.period_s).max(0.0))
            .collect(),
        _ => (0..8)
            .map(|k| ph + k as f64 * std::f64::consts::FRAC_PI_4)
            .collect(),
    };
    phases
        .iter()
        .map(|p| {
            j.swimmer
                .transmission
                .heave_acceleration(&j.inputs.tail, *p)
                .abs()
        })
        .fold(0.0, f64::max)
}

/// dF/dα·δα of the caudal and pectoral fins for δα = 2e-6 rad: an angle of attack is the
/// difference of two angles of order 0.3 rad (the fin's pitch and the flow's direction), each
/// good to a few ulp of f32's sin, cos and atan2, so where α itself is small its relative error
/// and so the lift's is large although the absolute error is not.
fn angle_floors(j: &Job) -> (f64, f64, f64, f64) {
    const DALPHA: f64 = 2e-6;
    let sw = &j.swimmer;
    let s = &j.initial;
    let m = sw.transmission.motion(&j.inputs.tail, s[idx::PHASE]);
    let cf = &sw.caudal_fin;
    let vx = s[idx::U] - s[idx::R] * m.h + cf.arc.map_or(0.0, |a| a.x_dot(m.h, m.h_dot));
    let vy = s[idx::V] + s[idx::R] * cf.x_m + m.h_dot;
    // The large-angle law's normal force adds at most 2·K_v to the load's slope in α (its
    // lift K_v·sin α·|sin α|·cos α and drag K_v·|sin α|³ each change by under 1.2·K_v per rad).
    let slope = cf.lift_slope_per_rad
        + match cf.law {
            caudal::model::caudal_fin::FinLaw::Linear => 0.0,
            caudal::model::caudal_fin::FinLaw::LargeAngle(l) => 2.0 * l.k_v,
        };
    let caudal = cf.half_rho_s * (vx * vx + vy * vy) * slope * DALPHA;
    // The lag rate (α − α_e)·U·2/(k c̄) carries α's error times its gain U·2/(k c̄). The
    // derivative takes the fin's motion from its own fin_motion, allowed 1e-4 of the pitch and
    // heave-rate amplitudes (above): α = θ − atan2(V_y, V_x) moves by that pitch error and by
    // the heave rate's error over U.
    let amp = motion_amplitudes(j);
    let speed = (vx * vx + vy * vy).sqrt();
    let lag = cf.unsteady.map_or(0.0, |u| {
        u.two_over_kc * (speed * (DALPHA + 1e-4 * amp[3]) + 1e-4 * amp[2])
    });
    // The separation rate (σ(α) − σ_d)·U·2/(τ c̄) carries the same error of α through σ's slope,
    // at most M/4 (the logistic's steepest).
    let sep = cf.stall.map_or(0.0, |st| {
        let ds = caudal::model::caudal_fin::STALL_SHARPNESS / 4.0;
        st.two_over_tc * ds * (speed * (DALPHA + 1e-4 * amp[3]) + 1e-4 * amp[2])
    });
    let pectoral = sw.pectoral_fins.as_ref().map_or(0.0, |p| {
        let uk = s[idx::U].abs() + s[idx::R].abs() * p.y_m;
        let wk = s[idx::W].abs() + s[idx::P].abs() * p.y_m + s[idx::Q].abs() * p.x_m.abs();
        2.0 * p.half_rho_s_each * (uk * uk + wk * wk) * p.lift_slope_per_rad * DALPHA
    });
    (caudal, pectoral, lag, sep)
}

#[test]
fn every_device_function_matches_its_rust_twin() {
    let Some(gpu) = runner() else { return };
    let jobs = jobs(500, 0x5eed_f00d);
    let got = gpu.probe(&jobs).unwrap();
    assert_eq!(got.len(), jobs.len());
    // Each function's outputs in groups of one unit: (name, slots, relative allowance on the
    // group's largest |value|, absolute floor in the group's unit).
    let d6 = |k: usize| 31 + k;
    let dp = |k: usize| 47 + k;
    let functions: Vec<(&str, Vec<usize>, f64, f64)> = vec![
        ("fin_motion: pitch angles [rad]", vec![0, 3], 1e-4, 1e-6),
        ("fin_motion: heave [m]", vec![1], 1e-4, 1e-9),
        ("fin_motion: heave rate [m/s]", vec![2], 1e-4, 1e-9),
        ("caudal_load: force [N]", vec![4, 5], 1e-4, 1e-9),
        ("caudal_load: moment [N m]", vec![6], 1e-4, 1e-10),
        ("caudal_load: alpha [rad]", vec![7], 1e-4, 1e-5),
        ("pectoral_load: force", vec![8, 9, 10], 1e-4, 1e-9),
        ("pectoral_load: moment", vec![11, 12, 13], 1e-4, 1e-10),
        ("drag_planar: force", vec![14, 15], 1e-4, 1e-9),
        ("drag_planar: moment", vec![16], 1e-4, 1e-10),
        ("drag_vertical: force", vec![17], 1e-4, 1e-9),
        ("drag_vertical: moment", vec![18], 1e-4, 1e-10),
        ("coriolis: force", vec![19, 20, 21], 1e-4, 1e-9),
        ("coriolis: moment", vec![22, 23, 24], 1e-4, 1e-10),
        ("kirchhoff: force", vec![25, 26, 27], 1e-4, 1e-9),
        ("kirchhoff: moment", vec![28, 29, 30], 1e-4, 1e-10),
        (
            "derivative 6-DOF: position rate",
            vec![d6(0), d6(1), d6(2)],
            1e-4,
            1e-9,
        ),
        (
            "derivative 6-DOF: angle rate",
            vec![d6(3), d6(4), d6(5)],
            1e-4,
            1e-7,
        ),
        (
            "derivative 6-DOF: acceleration",
            vec![d6(6), d6(7), d6(8)],
            1e-3,
            1e-7,
        ),
        (
            "derivative 6-DOF: angular acc.",
            vec![d6(9), d6(10), d6(11)],
            1e-3,
            1e-6,
        ),
        ("derivative 6-DOF: phase rate", vec![d6(12)], 1e-6, 0.0),
        ("derivative 6-DOF: lag rate", vec![d6(13)], 1e-3, 1e-6),
        (
            "derivative 6-DOF: separation rate",
            vec![d6(14)],
            1e-3,
            1e-6,
        ),
        ("derivative 6-DOF: gimbal flag", vec![46], 0.0, 0.0),
        (
            "derivative planar: position rate",
            vec![dp(0), dp(1), dp(2)],
            1e-4,
            1e-9,
        ),
        (
            "derivative planar: angle rate",
            vec![dp(3), dp(4), dp(5)],
            1e-4,
            1e-7,
        ),
        (
            "derivative planar: acceleration",
            vec![dp(6), dp(7), dp(8)],
            1e-3,
            1e-7,
        ),
        (
            "derivative planar: angular acc.",
            vec![dp(9), dp(10), dp(11)],
            1e-3,
            1e-6,
        ),
        ("derivative planar: phase rate", vec![dp(12)], 1e-6, 0.0),
        ("derivative planar: lag rate", vec![dp(13)], 1e-3, 1e-6),
        (
            "derivative planar: separation rate",
            vec![dp(14)],
            1e-3,
            1e-6,
        ),
        ("derivative planar: gimbal flag", vec![62], 0.0, 0.0),
        ("effects_load: force [N]", vec![63, 64, 65], 1e-4, 1e-9),
        ("effects_load: moment [N m]", vec![66, 67], 1e-4, 1e-10),
        ("heave_acceleration [m/s2]", vec![68], 1e-4, 1e-7),
    ];
    assert_eq!(
        functions.iter().map(|f| f.1.len()).sum::<usize>(),
        69,
        "every probe slot is compared"
    );
    let mut worst = vec![0.0f64; functions.len()];
    let mut recorded = 0;
    for (i, (j, g)) in jobs.iter().zip(&got).enumerate() {
        let c = cpu_probe(j);
        let is_recorded = matches!(j.swimmer.transmission, Transmission::Recorded(_));
        recorded += usize::from(is_recorded);
        let planar_state = i % 2 == 1;
        let (cf_force, pf_force, lag_rate, sep_rate) = angle_floors(j);
        let amp = motion_amplitudes(j);
        // The effects' loads take the fin's heave rate from fin_motion, which is allowed an
        // error of 1e-4 of its amplitude (above): what that moves them by is their floor.
        let (ef_force, ef_moment) = {
            let s0 = &j.initial;
            let (v, w) = (
                [s0[idx::U], s0[idx::V], s0[idx::W]],
                [s0[idx::P], s0[idx::Q], s0[idx::R]],
            );
            let m = j
                .swimmer
                .transmission
                .motion(&j.inputs.tail, s0[idx::PHASE]);
            let mut m2 = m;
            m2.h_dot += 1e-4 * amp[2];
            let hdd = j
                .swimmer
                .transmission
                .heave_acceleration(&j.inputs.tail, s0[idx::PHASE]);
            let hdd2 = hdd + 1e-4 * heave_acceleration_amplitude(j);
            let rot = caudal::model::frames::body_from_inertial(
                s0[idx::PHI],
                s0[idx::THETA],
                s0[idx::PSI],
            );
            let x = s0[idx::X];
            let (a, b) = (
                j.swimmer
                    .effects()
                    .load(x, relative(&j.swimmer, v, &rot), v, w, &rot, &m, hdd),
                j.swimmer
                    .effects()
                    .load(x, relative(&j.swimmer, v, &rot), v, w, &rot, &m2, hdd2),
            );
            ((a[1] - b[1]).abs(), (a[5] - b[5]).abs())
        };
        // The accelerations carry the effects' allowed error (1e-4 of each load and its
        // fin-rate floor, as their own check below allows) through the apparent mass's
        // inverse: with a strong tether or current the effects' loads are large, and the
        // accelerations a small balance of them.
        let (ef_acc, ef_ang) = {
            let allowed = [
                1e-4 * c[63].abs() + ef_force,
                1e-4 * c[64].abs() + ef_force,
                1e-4 * c[65].abs() + ef_force,
                0.0,
                1e-4 * c[66].abs() + ef_moment,
                1e-4 * c[67].abs() + ef_moment,
            ];
            let m = j.swimmer.apparent_mass();
            let rows: &[usize] = if planar_state {
                &[0, 1, 5]
            } else {
                &[0, 1, 2, 3, 4, 5]
            };
            let inv =
                nalgebra::DMatrix::from_fn(rows.len(), rows.len(), |a, b| m[rows[a]][rows[b]])
                    .try_inverse()
                    .expect("an apparent mass is invertible");
            let mut out = [0.0f64; 6];
            for (a, &ra) in rows.iter().enumerate() {
                out[ra] = rows
                    .iter()
                    .enumerate()
                    .map(|(b, &rb)| inv[(a, b)].abs() * allowed[rb])
                    .sum();
            }
            (
                out[0].max(out[1]).max(out[2]),
                out[3].max(out[4]).max(out[5]),
            )
        };
        for (fi, (name, slots, rel, floor)) in functions.iter().enumerate() {
            // A load that is linear in an angle of attack carries that angle's f32 error.
            let floor = floor
                + match *name {
                    "caudal_load: force [N]" => cf_force,
                    // x_T·F_y − h·F_x can cancel: the force's allowance times the lever arm.
                    "caudal_load: moment [N m]" => {
                        (cf_force + rel * c[4].abs().max(c[5].abs()))
                            * j.swimmer.caudal_fin.x_m.abs()
                    }
                    "pectoral_load: force" => pf_force,
                    "pectoral_load: moment" => pf_force * 0.2,
                    "effects_load: force [N]" => ef_force,
                    "effects_load: moment [N m]" => ef_moment,
                    "derivative 6-DOF: lag rate" | "derivative planar: lag rate" => lag_rate,
                    "derivative 6-DOF: separation rate" | "derivative planar: separation rate" => {
                        sep_rate
                    }
                    "derivative 6-DOF: acceleration" | "derivative planar: acceleration" => ef_acc,
                    "derivative 6-DOF: angular acc." | "derivative planar: angular acc." => ef_ang,
                    _ => 0.0,
                };
            // The planar derivative is defined on planar states only.
            if name.contains("planar:") && !planar_state {
                continue;
            }
            // The fin motion oscillates: its f32 phase error scales with the amplitude, not
            // with the value at this instant (a heave rate near its zero crossing).
            let scale = if name.starts_with("fin_motion") {
                slots.iter().map(|&k| amp[k]).fold(0.0, f64::max)
            } else if name.starts_with("heave_acceleration") {
                heave_acceleration_amplitude(j)
            } else {
                slots.iter().map(|&k| c[k].abs()).fold(0.0, f64::max)
            };
            let allow = rel * scale + floor;
            for &k in slots {
                // The kernel does not carry the recorded tail plate angle (loads never use it).
                if k == 0 && is_recorded {
                    continue;
                }
                let e = (g[k] as f64 - c[k]).abs();
                assert!(
                    e <= allow,
                    "instance {i}: {name} slot {k} GPU {} vs CPU {} (allowed {allow:e})",
                    g[k],
                    c[k]
                );
                if allow > 0.0 {
                    worst[fi] = worst[fi].max(e / allow);
                }
            }
        }
    }
    assert!(recorded >= 50, "only {recorded} recorded-fin instances");
    let with_effects = jobs.iter().filter(|j| j.swimmer.effects().any()).count();
    assert!(
        with_effects >= 150,
        "only {with_effects} instances with the effects on"
    );
    eprintln!(
        "GPU functions on {}: worst error / allowance",
        gpu.adapter_name()
    );
    for ((name, ..), w) in functions.iter().zip(&worst) {
        eprintln!("  {name:<34} {w:.3}");
    }
}
