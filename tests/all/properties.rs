//! Invariants over random commands (proptest): mirror symmetry and frame invariance.

use caudal::design::Design;
use caudal::engine::simulate::{SimConfig, rest_state, simulate};
use caudal::model::swimmer::{Mode, State, idx};
use proptest::prelude::*;
use std::f64::consts::PI;

fn run(
    d: &Design,
    mode: Mode,
    freq: f64,
    amp_deg: f64,
    bias_deg: f64,
    initial: State,
) -> Vec<State> {
    let mut inputs = d.default_inputs();
    inputs.tail.freq_hz = freq;
    inputs.tail.amp_rad = amp_deg.to_radians();
    inputs.tail.bias_rad = bias_deg.to_radians();
    let cfg = SimConfig {
        duration_s: 6.0,
        dt_s: 0.004,
        frame_rate_hz: 5.0,
        mode,
        inputs,
        initial,
    };
    let tr = simulate(&d.swimmer(), &cfg);
    assert!(tr.failure.is_none());
    tr.states
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Bias +B from tail phase 0 mirrors bias −B from tail phase π (see tests/all/physics.rs).
    #[test]
    fn mirror_symmetry(freq in 0.3f64..2.0, amp in 0.0f64..30.0, bias in 0.0f64..20.0, six in any::<bool>()) {
        let d = Design::mcmastercarp();
        let mode = if six { Mode::SixDof } else { Mode::Planar };
        let a = run(&d, mode, freq, amp, bias, rest_state());
        let mut s0 = rest_state();
        s0[idx::PHASE] = PI;
        let b = run(&d, mode, freq, amp, -bias, s0);
        for (sa, sb) in a.iter().zip(&b) {
            for k in [idx::X, idx::Z, idx::THETA, idx::U, idx::W, idx::Q] {
                prop_assert!((sa[k] - sb[k]).abs() < 1e-9 * (1.0 + sa[k].abs()));
            }
            for k in [idx::Y, idx::PHI, idx::PSI, idx::V, idx::P, idx::R] {
                prop_assert!((sa[k] + sb[k]).abs() < 1e-9 * (1.0 + sa[k].abs()));
            }
        }
    }

    /// Starting somewhere else with another heading rotates and translates the path in the
    /// tank plane; the body-frame motion is unchanged.
    #[test]
    fn frame_invariance(freq in 0.3f64..2.0, amp in 5.0f64..30.0, bias in -15.0f64..15.0,
                        x0 in -1.0f64..1.0, y0 in -1.0f64..1.0, psi0 in -3.0f64..3.0) {
        let d = Design::mcmastercarp();
        let a = run(&d, Mode::Planar, freq, amp, bias, rest_state());
        let mut s0 = rest_state();
        s0[idx::X] = x0;
        s0[idx::Y] = y0;
        s0[idx::PSI] = psi0;
        let b = run(&d, Mode::Planar, freq, amp, bias, s0);
        let (s, c) = psi0.sin_cos();
        for (sa, sb) in a.iter().zip(&b) {
            let x = x0 + c * sa[idx::X] - s * sa[idx::Y];
            let y = y0 + s * sa[idx::X] + c * sa[idx::Y];
            prop_assert!((sb[idx::X] - x).abs() < 1e-9 && (sb[idx::Y] - y).abs() < 1e-9);
            prop_assert!((sb[idx::PSI] - psi0 - sa[idx::PSI]).abs() < 1e-9);
            for k in [idx::U, idx::V, idx::R] {
                prop_assert!((sa[k] - sb[k]).abs() < 1e-12);
            }
        }
    }
}
