//! The effect catalog in motion: each effect enabled alone changes the swimmer's motion in the
//! direction its physics says, and leaves it alone where its physics says nothing happens.

use caudal::design::{
    Design, LargeAngleSpec, PeduncleSpec, SideslipSpec, SkinFrictionSpec, StallSpec,
};
use caudal::engine::simulate::{SimConfig, rest_state, simulate, summarize};
use caudal::model::swimmer::{Mode, State, idx};

/// A planar run of the prototype at its own commands, from rest: steady speed, RMS of sway
/// and yaw rate over the last 10 s, and the summary.
fn run(d: &Design, seconds: f64) -> (f64, f64, f64, caudal::engine::simulate::Summary) {
    let sw = d.swimmer();
    let cfg = SimConfig {
        duration_s: seconds,
        dt_s: 0.002,
        frame_rate_hz: 30.0,
        mode: Mode::Planar,
        inputs: d.default_inputs(),
        initial: rest_state(),
    };
    let tr = simulate(&sw, &cfg);
    let s = summarize(d, &sw, &cfg, &tr);
    let tail: Vec<_> = tr.states[tr.states.len() - 300..].to_vec();
    let rms = |k: usize| (tail.iter().map(|x| x[k] * x[k]).sum::<f64>() / tail.len() as f64).sqrt();
    (s.steady_surge_speed_m_s, rms(idx::V), rms(idx::R), s)
}

fn base() -> Design {
    Design::mcmastercarp()
}

/// The state after `seconds` of the prototype's own commands from `initial` (planar).
fn state_after(d: &Design, initial: State, seconds: f64) -> State {
    let tr = simulate(
        &d.swimmer(),
        &SimConfig {
            duration_s: seconds,
            dt_s: 0.002,
            frame_rate_hz: 30.0,
            mode: Mode::Planar,
            inputs: d.default_inputs(),
            initial,
        },
    );
    *tr.states.last().unwrap()
}

/// Skin friction is a drag: the steady speed falls, and falls further at twice the friction.
#[test]
fn skin_friction_slows_the_swimmer() {
    let (u0, ..) = run(&base(), 40.0);
    let mut d = base();
    d.effects.skin_friction = Some(SkinFrictionSpec {
        scale: 1.0,
        transition_re: 5e5,
    });
    let (u1, ..) = run(&d, 40.0);
    d.effects.skin_friction.as_mut().unwrap().scale = 2.0;
    let (u2, ..) = run(&d, 40.0);
    eprintln!("skin friction: speed {u0:.4} -> {u1:.4} -> {u2:.4} m/s");
    assert!(u1 < u0 && u2 < u1, "{u0} {u1} {u2}");
}

/// The side force opposes sideslip: the body's sway oscillation shrinks as C_Yβ grows.
#[test]
fn sideslip_lift_resists_sway() {
    let (_, v0, ..) = run(&base(), 30.0);
    let mut d = base();
    d.effects.body_sideslip_lift = Some(SideslipSpec {
        cy_beta: 1.0,
        x_cp_m: 0.0,
    });
    let (_, v1, ..) = run(&d, 30.0);
    d.effects.body_sideslip_lift.as_mut().unwrap().cy_beta = 3.0;
    let (_, v2, ..) = run(&d, 30.0);
    eprintln!("sideslip lift: RMS sway {v0:.5} -> {v1:.5} -> {v2:.5} m/s");
    assert!(v1 < v0 && v2 < v1, "{v0} {v1} {v2}");
}

/// The peduncle's cross-flow drag resists its sections' motion through the water: with the
/// tail still, a coasting body loses its kinetic energy sooner (every section's force opposes
/// its own velocity); with the tail beating, it also resists the tail's sweep, which pushes the
/// body the other way, so the recoil (the yaw oscillation) grows.
#[test]
fn peduncle_drag_damps_the_body_and_resists_the_sweep() {
    let mut still = base();
    still.tail.amp_deg = 0.0;
    let mut init = rest_state();
    init[idx::U] = 0.2;
    init[idx::V] = 0.03;
    init[idx::R] = 0.5;
    let coast = |d: &Design| {
        let sw = d.swimmer();
        let states = simulate(
            &sw,
            &SimConfig {
                duration_s: 2.0,
                dt_s: 0.002,
                frame_rate_hz: 30.0,
                mode: Mode::Planar,
                inputs: d.default_inputs(),
                initial: init,
            },
        )
        .states;
        (
            sw.kinetic_energy(states.last().unwrap()),
            states.last().unwrap()[idx::R],
        )
    };
    let (e0, r0) = coast(&still);
    still.effects.peduncle_drag = Some(PeduncleSpec {
        cd: 1.2,
        height_m: 0.02,
    });
    let (e1, r1) = coast(&still);
    eprintln!(
        "peduncle drag, a still tail coasting 2 s: kinetic energy {e0:.4e} -> {e1:.4e} J, r {r0:.4} -> {r1:.4} rad/s"
    );
    assert!(e1 < e0, "it dissipates: {e0} {e1}");
    let (_, _, r0, _) = run(&base(), 30.0);
    let mut d = base();
    d.effects.peduncle_drag = Some(PeduncleSpec {
        cd: 1.2,
        height_m: 0.02,
    });
    let (_, _, r1, _) = run(&d, 30.0);
    eprintln!("peduncle drag, beating: RMS yaw rate {r0:.4} -> {r1:.4} rad/s");
    assert!(r1 > r0, "the recoil grows: {r0} {r1}");
}

/// Stall caps the fin's lift: with the stall angle below the run's peak angle of attack the
/// swimmer is slower, and slower again with a lower angle or less lift kept once separated;
/// with the angle well above the peak, nothing changes (the separated share is 1e-7 away).
#[test]
fn stall_below_the_peak_angle_of_attack_costs_thrust() {
    let (u0, .., s0) = run(&base(), 40.0);
    let peak = s0.max_angle_of_attack_deg;
    let with = |deg: f64, floor: f64| {
        let mut d = base();
        d.effects.lift_stall = Some(StallSpec {
            stall_deg: deg,
            floor,
            ..Default::default()
        });
        run(&d, 40.0).0
    };
    let u1 = with(0.6 * peak, 0.25);
    let u_lower = with(0.4 * peak, 0.25);
    let u_none_kept = with(0.6 * peak, 0.0);
    let u2 = with(peak + 15.0, 0.25);
    eprintln!(
        "stall: peak α {peak:.1}°, speed {u0:.4} -> {u1:.4} (stall at 60 %), {u_lower:.4} \
         (at 40 %), {u_none_kept:.4} (at 60 %, nothing kept) / {u2:.4} (above)"
    );
    assert!(u1 < 0.995 * u0, "{u0} {u1}");
    assert!(
        u_lower < u1 && u_none_kept < u1,
        "{u1} {u_lower} {u_none_kept}"
    );
    assert!((u2 - u0).abs() < 1e-4 * u0, "{u0} {u2}");
}

/// A tether to a dolly on the start line holds the swimmer back: it ends nearer the line, and
/// nearer still with a stiffer cable.
#[test]
fn tether_holds_the_swimmer_near_the_dolly() {
    let end_x = |d: &Design| state_after(d, rest_state(), 30.0)[idx::X];
    let x0 = end_x(&base());
    let mut d = base();
    d.effects.tether = Some(caudal::design::TetherSpec {
        stiffness_n_m: 0.002,
        damping_n_s_m: 0.0,
        anchor_x_m: 0.0,
        attach_x_m: 0.0,
        dolly_lag_s: 0.0,
    });
    let x1 = end_x(&d);
    d.effects.tether.as_mut().unwrap().stiffness_n_m = 0.01;
    let x2 = end_x(&d);
    eprintln!("tether: end x {x0:.3} -> {x1:.3} -> {x2:.3} m");
    assert!(x1 < x0 && x2 < x1 && x2 > 0.0, "{x0} {x1} {x2}");
}

/// A swimmer heading along the tank's y, its cable to a dolly on its own line x: with the dolly
/// right over it the cable is slack across the tank and pulls nothing; a dolly that lags behind
/// pulls it back along the tank, more the longer the lag (the steady pull is k·τ_d·ẏ).
#[test]
fn a_lagging_dolly_holds_the_swimmer_back_along_the_tank() {
    let end_y = |lag: f64| {
        let mut d = base();
        d.effects.tether = Some(caudal::design::TetherSpec {
            stiffness_n_m: 0.01,
            damping_n_s_m: 0.0,
            anchor_x_m: 0.0,
            attach_x_m: 0.0,
            dolly_lag_s: lag,
        });
        let mut init = rest_state();
        init[idx::PSI] = std::f64::consts::FRAC_PI_2;
        state_after(&d, init, 30.0)[idx::Y]
    };
    let (y0, y1, y2) = (end_y(0.0), end_y(0.5), end_y(2.0));
    eprintln!("dolly lag: end y {y0:.3} -> {y1:.3} -> {y2:.3} m");
    assert!(y1 < y0 && y2 < y1 && y2 > 0.0, "{y0} {y1} {y2}");
}

/// Wave drag slows a swimmer near the surface and fades with depth.
#[test]
fn wave_drag_slows_near_the_surface() {
    let (u0, ..) = run(&base(), 40.0);
    let at = |depth: f64| {
        let mut d = base();
        d.effects.wave_drag = Some(caudal::design::WaveDragSpec {
            cw: 0.5,
            depth_m: depth,
        });
        run(&d, 40.0).0
    };
    let (shallow, deep) = (at(0.0005), at(0.01));
    eprintln!("wave drag: speed {u0:.4}, at 0.5 mm {shallow:.4}, at 10 mm {deep:.4} m/s");
    assert!(shallow < deep && deep <= u0, "{u0} {shallow} {deep}");
    assert!(shallow < 0.99 * u0, "{u0} {shallow}");
}

/// Galilean invariance: in a uniform current, a swimmer that starts at rest relative to the
/// water follows exactly the still-water trajectory carried along by V·t, in 6-DOF (heading,
/// body velocities relative to the water, pitch and roll too), while its ground velocity is
/// the relative one plus the current.
#[test]
fn a_current_carries_the_still_water_motion_along() {
    use caudal::model::frames::{body_from_inertial, mul};
    let (vx, vy) = (0.03, -0.02);
    let mut d = base();
    d.tail.bias_deg = 5.0; // a turn, so the body-frame current turns
    let still = d.clone();
    d.effects.ambient_current = Some(caudal::design::CurrentSpec {
        x_m_s: vx,
        y_m_s: vy,
    });
    for mode in [Mode::Planar, Mode::SixDof] {
        let run = |d: &Design, carried: bool| {
            let sw = d.swimmer();
            let mut init = rest_state();
            init[idx::PSI] = 0.4;
            if carried {
                let cb = mul(&body_from_inertial(0.0, 0.0, 0.4), [vx, vy, 0.0]);
                init[idx::U] = cb[0];
                init[idx::V] = cb[1];
            }
            simulate(
                &sw,
                &SimConfig {
                    duration_s: 12.0,
                    dt_s: 0.002,
                    frame_rate_hz: 30.0,
                    mode,
                    inputs: d.default_inputs(),
                    initial: init,
                },
            )
            .states
        };
        let a = run(&still, false);
        let b = run(&d, true);
        let mut worst: f64 = 0.0;
        for (k, (sa, sb)) in a.iter().zip(&b).enumerate() {
            let t = k as f64 / 30.0;
            worst = worst
                .max((sb[idx::X] - sa[idx::X] - vx * t).abs())
                .max((sb[idx::Y] - sa[idx::Y] - vy * t).abs())
                .max((sb[idx::PSI] - sa[idx::PSI]).abs())
                .max((sb[idx::THETA] - sa[idx::THETA]).abs());
            let cb = mul(
                &body_from_inertial(sb[idx::PHI], sb[idx::THETA], sb[idx::PSI]),
                [vx, vy, 0.0],
            );
            for (i, c) in [(idx::U, cb[0]), (idx::V, cb[1]), (idx::W, cb[2])] {
                worst = worst.max((sb[i] - c - sa[i]).abs());
            }
        }
        eprintln!("{mode:?}: worst departure from the carried still-water motion {worst:.2e}");
        assert!(worst < 1e-9, "{mode:?}: {worst}");
        let turned = (a.last().unwrap()[idx::PSI] - 0.4).abs();
        assert!(turned > 0.1, "it turned by {turned}");
    }
}

/// The tail's recoil shakes the body: with the tail's mass in, the yaw oscillation grows.
#[test]
fn tail_inertia_adds_recoil() {
    let (_, _, r0, _) = run(&base(), 30.0);
    let mut d = base();
    d.effects.tail_inertia = Some(caudal::design::TailInertiaSpec {
        mass_kg: 0.05,
        fin_mass_kg: 0.0,
    });
    let (_, _, r1, _) = run(&d, 30.0);
    eprintln!("tail inertia: RMS yaw rate {r0:.4} -> {r1:.4} rad/s");
    assert!(r1 > r0, "{r0} {r1}");
}

/// The fin's own recoil (its plate's added mass, normal to its chord) shakes the body more:
/// on top of the tail's, the sway and yaw oscillations grow with the fin's mass.
#[test]
fn the_fins_plate_recoils_too() {
    let at = |fin: f64| {
        let mut d = base();
        d.effects.tail_inertia = Some(caudal::design::TailInertiaSpec {
            mass_kg: 0.02,
            fin_mass_kg: fin,
        });
        let (_, v, r, _) = run(&d, 30.0);
        (v, r)
    };
    let ((v0, r0), (v1, r1), (v2, r2)) = (at(0.0), at(0.03), at(0.06));
    eprintln!(
        "fin recoil: RMS sway {v0:.4} -> {v1:.4} -> {v2:.4} m/s, yaw rate {r0:.4} -> {r1:.4} -> {r2:.4} rad/s"
    );
    assert!(v2 > v1 && v1 > v0, "{v0} {v1} {v2}");
    assert!(r2 > r1 && r1 > r0, "{r0} {r1} {r2}");
}

/// Lighthill's reactive thrust of a beating peduncle is positive here (its tip's lateral
/// speed ḣ exceeds u·h/L_t): the swimmer goes faster, the more so the deeper the peduncle.
#[test]
fn reactive_thrust_speeds_the_swimmer_up() {
    let (u0, ..) = run(&base(), 40.0);
    let at = |h: f64| {
        let mut d = base();
        d.effects.body_reactive_thrust = Some(caudal::design::ReactiveSpec {
            height_m: h,
            scale: 1.0,
        });
        run(&d, 40.0).0
    };
    let (u1, u2) = (at(0.01), at(0.02));
    eprintln!("reactive thrust: speed {u0:.4} -> {u1:.4} (10 mm) -> {u2:.4} m/s (20 mm)");
    assert!(u1 > u0 && u2 > u1, "{u0} {u1} {u2}");
}

/// The fin's circulation lags its angle of attack: over the steady beats the effective angle
/// α_e peaks lower than the quasi-steady α (Theodorsen's |C(κ)| < 1), the more so the longer
/// the lag. (The speed moves too, but which way depends on the design: with the lift's phase
/// shifted and its peak, and so its induced drag, lowered, this prototype goes faster.) A
/// lagged swimmer still mirrors exactly under opposite biases, its lag state with it.
#[test]
fn unsteady_lift_lags_the_angle_of_attack() {
    let ratio = |k: f64| {
        let mut d = base();
        d.effects.unsteady_lift = Some(caudal::design::UnsteadySpec { lag_semichords: k });
        let sw = d.swimmer();
        let cfg = SimConfig {
            duration_s: 30.0,
            dt_s: 0.002,
            frame_rate_hz: 30.0,
            mode: Mode::Planar,
            inputs: d.default_inputs(),
            initial: rest_state(),
        };
        let tr = simulate(&sw, &cfg);
        let s = summarize(&d, &sw, &cfg, &tr);
        // α_e = α/2 + x from the state's lagging half x and the quasi-steady α there.
        let peak_e = tr.states[tr.states.len() - 300..]
            .iter()
            .map(|x| {
                let m = sw.transmission.motion(&cfg.inputs.tail, x[idx::PHASE]);
                let alpha = sw
                    .caudal_fin
                    .load(x[idx::U], x[idx::V], x[idx::R], &m)
                    .alpha;
                caudal::model::caudal_fin::Unsteady::effective(alpha, x[idx::LAG]).abs()
            })
            .fold(0.0, f64::max);
        (
            peak_e / s.max_angle_of_attack_deg.to_radians(),
            s.steady_surge_speed_m_s,
        )
    };
    let ((r1, u1), (r6, u6)) = (ratio(1.0), ratio(6.0));
    eprintln!(
        "unsteady lift: peak α_e / peak α {r1:.3} (1 semichord, {u1:.4} m/s), {r6:.3} (6, {u6:.4} m/s)"
    );
    assert!(r6 < r1 && r1 < 1.0 && r6 > 0.2, "{r1} {r6}");
    let mut d = base();
    d.effects.unsteady_lift = Some(caudal::design::UnsteadySpec {
        lag_semichords: 3.0,
    });
    let sw = d.swimmer();
    let go = |bias: f64, phase: f64| {
        let mut inputs = d.default_inputs();
        inputs.tail.bias_rad = bias.to_radians();
        let mut init = rest_state();
        init[idx::PHASE] = phase;
        simulate(
            &sw,
            &SimConfig {
                duration_s: 10.0,
                dt_s: 0.002,
                frame_rate_hz: 10.0,
                mode: Mode::Planar,
                inputs,
                initial: init,
            },
        )
        .states
    };
    let (a, b) = (go(6.0, 0.0), go(-6.0, std::f64::consts::PI));
    let lag_seen = a.iter().map(|s| s[idx::LAG].abs()).fold(0.0, f64::max);
    assert!(lag_seen > 0.05, "the lag state moves: {lag_seen}");
    for (sa, sb) in a.iter().zip(&b) {
        for k in [idx::X, idx::U] {
            assert!((sa[k] - sb[k]).abs() < 1e-9 * (1.0 + sa[k].abs()));
        }
        for k in [idx::Y, idx::PSI, idx::V, idx::R, idx::LAG] {
            assert!(
                (sa[k] + sb[k]).abs() < 1e-9 * (1.0 + sa[k].abs()),
                "state {k}"
            );
        }
    }
}

/// The fin's large-angle law (`[caudal_fin.large_angle]`). From rest the fin meets the flow at
/// tens of degrees, where the thesis' a·α grows without bound and the law's potential lift is
/// at most a/2 (at 45°): the swimmer starts slower. There the cross-flow normal force on the
/// chord adds thrust, so the start quickens as K_v grows. At the steady beat (peak α about 21°)
/// the two laws differ by a few per cent of the lift, and the steady speed by under 3 %. At a
/// tenth of the amplitude the swimmer is slow, so its fin still meets the flow at over 30°
/// (the heave rate against a small forward speed): there the law's bounded lift leaves it
/// slower (measured: 0.0186 m/s with the thesis' law, 0.0067 with this one at K_v = 0).
#[test]
fn the_large_angle_law_bounds_the_fins_lift_from_rest() {
    let with = |d: &Design, k_v: Option<f64>| {
        let mut d = d.clone();
        d.caudal_fin.large_angle = k_v.map(|k_v| LargeAngleSpec { k_v });
        d
    };
    let kvs = [None, Some(0.0), Some(1.2), Some(3.0)];
    // Surge speed 0.5 s from rest.
    let early: Vec<f64> = kvs
        .iter()
        .map(|&k| state_after(&with(&base(), k), rest_state(), 0.5)[idx::U])
        .collect();
    let steady: Vec<f64> = kvs
        .iter()
        .map(|&k| run(&with(&base(), k), 40.0).0)
        .collect();
    eprintln!(
        "large angle: speed at 0.5 s {early:.4?}, steady {steady:.4?} (linear, then K_v 0, 1.2, 3)"
    );
    assert!(
        early[0] > early[3] && early[3] > early[2] && early[2] > early[1],
        "{early:?}"
    );
    for u in &steady[1..] {
        assert!((u - steady[0]).abs() < 0.03 * steady[0], "{steady:?}");
    }
    let mut gentle = base();
    gentle.tail.amp_deg *= 0.1;
    let (g0, .., gs) = run(&gentle, 40.0);
    let g1 = run(&with(&gentle, Some(0.0)), 40.0).0;
    eprintln!(
        "large angle, a tenth of the amplitude: peak α {:.1}°, speed {g0:.5} -> {g1:.5}",
        gs.max_angle_of_attack_deg
    );
    assert!(gs.max_angle_of_attack_deg > 25.0 && g1 < g0, "{g0} {g1}");
}
