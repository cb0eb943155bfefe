//! The assembled model against references outside the code: Lamb's added mass for a spheroidal
//! design, energy decay while coasting, mirror symmetry, planar = 6-DOF with the other axes
//! held, and RK4's fourth-order convergence.

use caudal::design::Design;
use caudal::engine::simulate::{SimConfig, rest_state, simulate};
use caudal::model::added_mass::LambCoefficients;
use caudal::model::swimmer::{Inputs, Mode, STATE_LEN, State, idx};
use std::f64::consts::PI;
use std::path::Path;

fn spheroid() -> Design {
    caudal::design::load(Path::new("tests/fixtures/spheroid.toml")).unwrap()
}

/// Lamb's coefficients for the spheroidal design (REFERENCES.md table at L/D = 5: k1 0.0591,
/// k2 0.8943, k' 0.6999), from strip theory plus the end correction. Tolerance: 2e-4
/// relative, the midpoint rule's error on 800 slices (see `added_mass.rs`) plus the
/// 4-decimal rounding of the table.
#[test]
fn spheroidal_design_has_lambs_added_mass() {
    let d = spheroid();
    let i = d.inspect();
    let (a, b) = (0.15_f64, 0.03_f64);
    let rho = 1000.0;
    let v = 4.0 / 3.0 * PI * a * b * b;
    let i_f = rho * v * (a * a + b * b) / 5.0;
    let (k1, k2, kp) = (0.0591, 0.8943, 0.6999);
    let m = i.added_mass;
    let rel = |x: f64, y: f64| (x - y).abs() / y;
    assert!(rel(m[0][0], k1 * rho * v) < 2e-3, "m11 {}", m[0][0]); // table has 3 figures
    assert!(rel(m[1][1], k2 * rho * v) < 2e-4, "m22 {}", m[1][1]);
    assert!(rel(m[2][2], k2 * rho * v) < 2e-4, "m33 {}", m[2][2]);
    assert!(rel(m[4][4], kp * i_f) < 2e-4, "m55 {}", m[4][4]);
    assert!(rel(m[5][5], kp * i_f) < 2e-4, "m66 {}", m[5][5]);
    assert!(
        m[1][5].abs() < 1e-6 * m[5][5],
        "fore-aft symmetric: no sway-yaw coupling"
    );
    // Without the end correction strip theory gives k2 = 1: the slender-body limit.
    let raw = i.added_mass_strip_uncorrected;
    assert!(rel(raw[1][1], rho * v) < 1e-4);
    // And the equivalent spheroid is the body itself.
    let k = LambCoefficients::of_prolate_spheroid(a, b);
    assert!(rel(i.lamb_k1_k2_kprime[1], k.k2) < 1e-4);
}

/// Kinetic energy of body and entrained fluid plus the hydrostatic potential energy
/// −W·z(r_m) + B·z(r_B), with z the inertial depth (down) of each centre.
fn coast(design: &Design, mode: Mode, initial: State, seconds: f64) -> Vec<f64> {
    use caudal::model::frames::{body_from_inertial, mul_transpose};
    let sw = design.swimmer();
    let cfg = SimConfig {
        duration_s: seconds,
        dt_s: 0.002,
        frame_rate_hz: 50.0,
        mode,
        inputs: Inputs::default(),
        initial,
    };
    let tr = simulate(&sw, &cfg);
    assert!(tr.failure.is_none(), "{mode:?}: {:?}", tr.failure);
    let h = sw.hydrostatics;
    tr.states
        .iter()
        .map(|s| {
            let r = body_from_inertial(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
            let zm = s[idx::Z] + mul_transpose(&r, h.com_m)[2];
            let zb = s[idx::Z] + mul_transpose(&r, h.cob_m)[2];
            sw.kinetic_energy(s) - h.weight_n * zm + h.buoyancy_n * zb
        })
        .collect()
}

/// Coasting with the tail still, the energy of body and entrained fluid (kinetic plus
/// hydrostatic potential) falls at every frame: drag dissipates, lift does no work, and the
/// Coriolis, Kirchhoff and hydrostatic terms conserve energy. Planar runs have no potential.
#[test]
fn coasting_loses_energy_monotonically() {
    let mut d = spheroid();
    let mut s0 = rest_state();
    s0[idx::U] = 0.3;
    s0[idx::V] = 0.05;
    s0[idx::R] = 0.8;
    let planar = coast(&d, Mode::Planar, s0, 8.0);
    // In 6-DOF: gravity, and ballast below the centreline so roll and pitch are restored
    // (a bare spheroid's Munk moment would tumble it), with out-of-plane rates to start.
    d.fluid.gravity_m_s2 = 9.81;
    d.mass.points.push(caudal::design::PointMassSpec {
        name: "ballast".into(),
        mass_kg: 0.15,
        position_m: [0.0, 0.0, 0.012],
    });
    s0[idx::U] = 0.12;
    s0[idx::W] = -0.02;
    s0[idx::P] = 0.6;
    s0[idx::Q] = -0.2;
    let ke0 = d.swimmer().kinetic_energy(&s0);
    let six = coast(&d, Mode::SixDof, s0, 8.0);
    for e in [&planar, &six] {
        for k in 1..e.len() {
            assert!(
                e[k] < e[k - 1],
                "energy rose at frame {k}: {} -> {}",
                e[k - 1],
                e[k]
            );
        }
    }
    // Most of the motion is damped out (planar has no potential energy).
    assert!(*planar.last().unwrap() < 0.2 * planar[0]);
    assert!(six[0] - six.last().unwrap() > 0.5 * ke0);
}

/// Without drag or fins, added mass and the rigid body only exchange energy: conserved to
/// RK4's accuracy over a tumbling coast (a check that the Munk moment and the Coriolis terms
/// are written with consistent signs).
#[test]
fn inviscid_coast_conserves_energy() {
    let mut d = spheroid();
    d.drag.lateral_scale = 0.0;
    d.drag.axial_scale = 0.0;
    d.caudal_fin.fin.lift_slope_scale = 0.0;
    d.pectoral_fins = None;
    d.mass.points.push(caudal::design::PointMassSpec {
        name: "offset".into(),
        mass_kg: 0.1,
        position_m: [0.03, 0.01, 0.01],
    });
    d.mass.mass_kg += 0.1;
    let mut s0 = rest_state();
    s0[idx::U] = 0.3;
    s0[idx::V] = 0.1;
    s0[idx::W] = -0.05;
    s0[idx::P] = 0.4;
    s0[idx::Q] = 0.2;
    s0[idx::R] = 0.6;
    let e = coast(&d, Mode::SixDof, s0, 8.0);
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / e[0];
    assert!(drift < 1e-6, "relative energy drift {drift}");
}

fn mirrored(s: &State, mode: Mode) -> State {
    let mut m = *s;
    for k in [idx::Y, idx::PSI, idx::V, idx::R] {
        m[k] = -m[k];
    }
    if mode == Mode::SixDof {
        m[idx::PHI] = -m[idx::PHI];
        m[idx::P] = -m[idx::P];
    }
    // The lagging half of the fin's effective angle (a state under unsteady_lift) mirrors too.
    m[idx::LAG] = -m[idx::LAG];
    // The separated share (under lift_stall) follows |α|: it does not change sign.
    m
}

fn run(design: &Design, mode: Mode, bias_deg: f64, phase0: f64, seconds: f64) -> Vec<State> {
    let sw = design.swimmer();
    let mut inputs = design.default_inputs();
    inputs.tail.bias_rad = bias_deg.to_radians();
    let mut initial = rest_state();
    initial[idx::PHASE] = phase0;
    let cfg = SimConfig {
        duration_s: seconds,
        dt_s: 0.002,
        frame_rate_hz: 10.0,
        mode,
        inputs,
        initial,
    };
    let tr = simulate(&sw, &cfg);
    assert!(tr.failure.is_none(), "{:?}", tr.failure);
    tr.states
}

/// Bias +B and −B give mirrored trajectories. The tail plate angle A·sin φ + B mirrors to
/// −A·sin φ − B = A·sin(φ + π) − B, so the mirrored run starts half a tail beat later.
#[test]
fn opposite_biases_mirror() {
    let d = Design::mcmastercarp();
    for mode in [Mode::Planar, Mode::SixDof] {
        for bias in [4.0, 11.0] {
            let a = run(&d, mode, bias, 0.0, 12.0);
            let b = run(&d, mode, -bias, PI, 12.0);
            for (sa, sb) in a.iter().zip(&b) {
                let m = mirrored(sb, mode);
                for k in (0..STATE_LEN).filter(|&k| k != idx::PHASE) {
                    assert!(
                        (sa[k] - m[k]).abs() < 1e-9 * (1.0 + sa[k].abs()),
                        "{mode:?} bias {bias}: state {k}: {} vs {}",
                        sa[k],
                        m[k]
                    );
                }
            }
            // It really turns.
            assert!(a.last().unwrap()[idx::PSI].abs() > 0.5);
        }
    }
}

/// On a design symmetric about the b x-b y plane, a 6-DOF run that starts planar stays planar
/// and equals the planar mode's run: planar mode is the same model with the other axes held.
#[test]
fn planar_mode_equals_six_dof_with_axes_held() {
    let d = spheroid();
    let a = run(&d, Mode::Planar, 6.0, 0.0, 10.0);
    let b = run(&d, Mode::SixDof, 6.0, 0.0, 10.0);
    for (sa, sb) in a.iter().zip(&b) {
        for k in [idx::Z, idx::PHI, idx::THETA, idx::W, idx::P, idx::Q] {
            assert_eq!(sb[k], 0.0, "held axis {k} moved in 6-DOF");
        }
        for k in [idx::X, idx::Y, idx::PSI, idx::U, idx::V, idx::R] {
            assert!(
                (sa[k] - sb[k]).abs() < 1e-10 * (1.0 + sa[k].abs()),
                "axis {k}: {} vs {}",
                sa[k],
                sb[k]
            );
        }
    }
}

/// Fixed-step RK4 converges at fourth order: halving the step divides the error by about 16.
#[test]
fn rk4_converges_at_fourth_order() {
    let d = Design::mcmastercarp();
    let sw = d.swimmer();
    let end = |dt: f64| {
        let cfg = SimConfig {
            duration_s: 3.0,
            dt_s: dt,
            frame_rate_hz: 1.0 / 3.0,
            mode: Mode::Planar,
            inputs: d.default_inputs(),
            initial: rest_state(),
        };
        *simulate(&sw, &cfg).states.last().unwrap()
    };
    let (a, b, c) = (end(0.02), end(0.01), end(0.005));
    let e1 = (a[idx::X] - b[idx::X]).abs() + (a[idx::Y] - b[idx::Y]).abs();
    let e2 = (b[idx::X] - c[idx::X]).abs() + (b[idx::Y] - c[idx::Y]).abs();
    let ratio = e1 / e2;
    assert!(
        (10.0..24.0).contains(&ratio),
        "error ratio {ratio} (expected about 16)"
    );
}
