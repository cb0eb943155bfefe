//! The weak-form generalised-force residual: the planar equations of motion (surge X, sway Y,
//! yaw N rows of thesis eq. 3.56-3.61, M·ν̇ = F) integrated against compact test functions φ
//! along a recorded trajectory,
//!
//! r = ∫ φ (M·ν̇ − F) dt = −∫ φ̇ M·ν dt − ∫ φ F dt,
//!
//! integrated by parts so that only the tracked, smoothed velocities enter (no second
//! derivative of a noisy position). F is every load the model has, evaluated at the recorded
//! state and the recorded fin motion; the model is never propagated open loop. Auxiliary
//! states (the circulation lag, the stall's separation) are integrated along the recorded
//! angle of attack.
//!
//! - **Test functions**: φ(t) = (1 − s²)⁴, s = (t − c)/(T/2), normalised to ∫φ dt = 1 so that
//!   a row is a mean force (N, N m) over the window; supports T of [`SUPPORTS_S`] (the
//!   tail-beat band and slow effects), centres T/2 apart.
//! - **Noise floor**: each row's standard deviation under the tracking noise, propagated by
//!   Monte Carlo: white noise at each raw column's own measured level
//!   ([`crate::ident::run_phases::raw_noise`]) added to the recorded kinematics, as many more
//!   frames dropped as the run itself lost (at random, so the gap filling's error is in the
//!   floor too), the recording prepared again with the same filters, the rows recomputed.
//!   [`NOISE_REPLICATES`] replicates: a row's variance from them is known to about
//!   √(2/32) = 25 %, to about 11 % after the smoothing over five neighbouring windows, and a
//!   gap-map cell's (a mean over tens of rows) to a few per cent. The floor is a yardstick:
//!   callers evaluate it on one reference design ([`floor_design`]), so that two model
//!   structures compared on a run are measured against the same floor.

use crate::design::Design;
use crate::ident::run_phases;
use crate::ident::replay::{self, Drive, Recording};
use crate::io::rng::Rng;
use crate::io::run::{REQUIRED_COLUMNS, Run};
use crate::model::swimmer::{Inputs, Mode, STATE_LEN, Swimmer, idx};
use rayon::prelude::*;

/// The test functions' supports (s): about the tail-beat period, and one for slow effects.
pub const SUPPORTS_S: [f64; 2] = [0.5, 1.5];
/// The force rows, in order.
pub const FORCE_CHANNELS: [&str; 3] = ["X", "Y", "N"];
/// The body-frame rows of the planar equations (surge, sway, yaw) in the 6-vector.
const ROWS: [usize; 3] = [0, 1, 5];
/// Euler sub-steps a frame for the auxiliary states.
const AUX_SUBSTEPS: usize = 8;
/// Monte Carlo replicates of the noise floor.
pub const NOISE_REPLICATES: usize = 32;

/// One test function on one recording.
#[derive(Debug, Clone)]
pub struct Window {
    /// Index of its recording.
    pub run: usize,
    /// Index into [`SUPPORTS_S`].
    pub support: usize,
    /// First frame.
    pub first: usize,
    /// φ at frames `first..first + phi.len()` (1/s).
    pub phi: Vec<f64>,
    /// φ̇ at the same frames (1/s²).
    pub dphi: Vec<f64>,
    /// The run's phase at the centre (index into [`run_phases::PHASES`]).
    pub phase: usize,
    /// Centre time (s from the run's first frame).
    pub centre_s: f64,
}

/// Every window over a set of recordings; row `3·w + c` is window `w`, channel `c`.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The windows, run by run, support by support.
    pub windows: Vec<Window>,
    /// Recordings it was laid over.
    pub runs: usize,
}

impl Layout {
    /// Windows over `recs`: each support's centres T/2 apart, within the frames where the
    /// differentiating filter is centred.
    pub fn new(recs: &[Recording]) -> Self {
        let mut windows = Vec::new();
        for (run, rec) in recs.iter().enumerate() {
            let dt = rec.period_s;
            let phases = run_phases::phases(rec);
            let lo = rec.start;
            let hi = rec.len().saturating_sub(rec.start + 1);
            for (support, &t_s) in SUPPORTS_S.iter().enumerate() {
                let half = ((0.5 * t_s / dt).round() as usize).max(2);
                let hop = half.max(1);
                let mut c = lo + half;
                while c + half <= hi {
                    let first = c - half;
                    let mut phi = Vec::with_capacity(2 * half + 1);
                    let mut dphi = Vec::with_capacity(2 * half + 1);
                    let h = half as f64 * dt;
                    for k in 0..=2 * half {
                        let s = (k as f64 - half as f64) / half as f64;
                        let a = 1.0 - s * s;
                        phi.push(a.powi(4));
                        dphi.push(-8.0 * s * a.powi(3) / h);
                    }
                    let norm: f64 = phi.iter().sum::<f64>() * dt;
                    phi.iter_mut().for_each(|p| *p /= norm);
                    dphi.iter_mut().for_each(|p| *p /= norm);
                    windows.push(Window {
                        run,
                        support,
                        first,
                        phi,
                        dphi,
                        phase: phases[c],
                        centre_s: rec.t[c],
                    });
                    c += hop;
                }
            }
        }
        Self {
            windows,
            runs: recs.len(),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        3 * self.windows.len()
    }

    /// The windows' indices of run `run`.
    pub fn of_run(&self, run: usize) -> impl Iterator<Item = usize> + '_ {
        self.windows
            .iter()
            .enumerate()
            .filter(move |(_, w)| w.run == run)
            .map(|(i, _)| i)
    }
}

/// Per frame of a recording: M·ν and F in the surge, sway and yaw rows.
pub struct FrameTerms {
    /// M·ν (N s, N m s).
    pub momentum: Vec<[f64; 3]>,
    /// Every load the model has (N, N m); NaN where it could not be evaluated.
    pub force: Vec<[f64; 3]>,
}

/// The recorded state at frame `k` (the tail phase is the time: a recorded fin's phase).
fn state_at(rec: &Recording, k: usize) -> [f64; STATE_LEN] {
    let mut s = [0.0; STATE_LEN];
    s[idx::X] = rec.pose[0][k];
    s[idx::Y] = rec.pose[1][k];
    s[idx::PSI] = rec.pose[2][k];
    s[idx::U] = rec.vel[0][k];
    s[idx::V] = rec.vel[1][k];
    s[idx::R] = rec.vel[2][k];
    s[idx::PHASE] = rec.t[k];
    s
}

/// The model's terms along `rec`, driven by the recorded fin.
pub fn frame_terms(design: &Design, rec: &Recording) -> FrameTerms {
    let n = rec.len();
    let nan = FrameTerms {
        momentum: vec![[f64::NAN; 3]; n],
        force: vec![[f64::NAN; 3]; n],
    };
    let sw0 = design.swimmer();
    let Ok((sw, inputs)) = replay::prepare(&sw0, rec, Drive::Fin, replay::FinStations::of(design))
    else {
        return nan;
    };
    let m = sw.apparent_mass();
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let aux = sw.caudal_fin.unsteady.is_some() || sw.caudal_fin.stall.is_some();
    let mut momentum = Vec::with_capacity(n);
    let mut force = Vec::with_capacity(n);
    let mut lag_sep = start_aux(&sw, rec, &inputs);
    for (k, inp) in inputs.iter().enumerate().take(n) {
        let mut s = state_at(rec, k);
        let nu = [s[idx::U], s[idx::V], 0.0, 0.0, 0.0, s[idx::R]];
        momentum.push(ROWS.map(|r| (0..6).map(|j| m[r][j] * nu[j]).sum()));
        s[idx::LAG] = lag_sep[0];
        s[idx::SEP] = lag_sep[1];
        let l = sw.loads(&s, inp, Mode::Planar, &id);
        force.push(ROWS.map(|r| l.total[r]));
        if aux && k + 1 < n {
            lag_sep = advance_aux(&sw, rec, inp, k, lag_sep);
        }
    }
    FrameTerms { momentum, force }
}

/// The lag's and separation's values at the first frame: steady at its angle of attack.
fn start_aux(sw: &Swimmer, rec: &Recording, inputs: &[Inputs]) -> [f64; 2] {
    if inputs.is_empty() {
        return [0.0, 1.0];
    }
    let s = replay::start_state(sw, rec, inputs, 0);
    let mut out = [s[idx::LAG], s[idx::SEP]];
    if sw.caudal_fin.unsteady.is_some() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let fin = sw.loads(&s, &inputs[0], Mode::Planar, &id).fin;
        out[0] = crate::model::caudal_fin::Unsteady::steady(fin.alpha);
    }
    out
}

/// The lag and separation from frame `k` to `k + 1`, the body's velocities interpolated.
fn advance_aux(
    sw: &Swimmer,
    rec: &Recording,
    inp: &Inputs,
    k: usize,
    mut ls: [f64; 2],
) -> [f64; 2] {
    let (a, b) = (state_at(rec, k), state_at(rec, k + 1));
    let h = rec.period_s / AUX_SUBSTEPS as f64;
    for j in 0..AUX_SUBSTEPS {
        let f = j as f64 / AUX_SUBSTEPS as f64;
        let mut s: [f64; STATE_LEN] = std::array::from_fn(|i| a[i] + f * (b[i] - a[i]));
        s[idx::LAG] = ls[0];
        s[idx::SEP] = ls[1];
        let Ok(d) = sw.derivative(&s, inp, Mode::Planar) else {
            return [f64::NAN; 2];
        };
        ls[0] += h * d[idx::LAG];
        ls[1] += h * d[idx::SEP];
    }
    ls
}

/// The residual rows of `design` over `recs` laid out by `layout` (N, N m; NaN where a
/// window could not be evaluated).
pub fn residual(design: &Design, recs: &[Recording], layout: &Layout) -> Vec<f64> {
    let terms: Vec<FrameTerms> = recs.par_iter().map(|r| frame_terms(design, r)).collect();
    rows_of(&terms, recs, layout, |t, k, c| {
        (t.momentum[k][c], t.force[k][c])
    })
}

/// [`residual`] and the rows' inertial part, −∫φ̇·M·ν (N, N m: the load a row's residual is a
/// share of), from one evaluation of the model's terms.
pub fn residual_and_load(
    design: &Design,
    recs: &[Recording],
    layout: &Layout,
) -> (Vec<f64>, Vec<f64>) {
    let terms: Vec<FrameTerms> = recs.par_iter().map(|r| frame_terms(design, r)).collect();
    (
        rows_of(&terms, recs, layout, |t, k, c| {
            (t.momentum[k][c], t.force[k][c])
        }),
        rows_of(&terms, recs, layout, |t, k, c| (t.momentum[k][c], 0.0)),
    )
}

/// Rows from per-frame (momentum, force) pairs: −∫φ̇·p − ∫φ·f.
fn rows_of(
    terms: &[FrameTerms],
    recs: &[Recording],
    layout: &Layout,
    at: impl Fn(&FrameTerms, usize, usize) -> (f64, f64) + Sync,
) -> Vec<f64> {
    let mut out = vec![0.0; layout.rows()];
    out.par_chunks_mut(3)
        .zip(layout.windows.par_iter())
        .for_each(|(row, w)| {
            let dt = recs[w.run].period_s;
            let t = &terms[w.run];
            for (c, r) in row.iter_mut().enumerate() {
                let mut acc = 0.0;
                for (i, (phi, dphi)) in w.phi.iter().zip(&w.dphi).enumerate() {
                    let (p, f) = at(t, w.first + i, c);
                    acc -= (dphi * p + phi * f) * dt;
                }
                *r = acc;
            }
        });
    out
}

/// A library feature in the weak form: `g` integrated against φ, or, for a rate feature,
/// −∫φ̇·g (the weak form of ġ).
pub fn weak_feature(
    rec_series: &[Vec<f64>],
    recs: &[Recording],
    layout: &Layout,
    rate: bool,
) -> Vec<f64> {
    let mut out = vec![0.0; layout.windows.len()];
    out.par_iter_mut()
        .zip(layout.windows.par_iter())
        .for_each(|(o, w)| {
            let dt = recs[w.run].period_s;
            let g = &rec_series[w.run];
            let mut acc = 0.0;
            for (i, (phi, dphi)) in w.phi.iter().zip(&w.dphi).enumerate() {
                let v = g[w.first + i];
                acc += if rate { -dphi * v } else { phi * v } * dt;
            }
            *o = acc;
        });
    out
}

/// Each row's noise floor (standard deviation, the rows' units) under the tracking noise of
/// `runs`, by Monte Carlo (see the module's notes). Each row's variance is smoothed over its
/// neighbours (two windows each side, same run, support and channel) and held above a tenth
/// of its group's median, so that a window the replicates happened to spare is not trusted
/// beyond its neighbours.
pub fn noise_floor(
    design: &Design,
    runs: &[(Recording, Run)],
    layout: &Layout,
    seed: u64,
) -> Vec<f64> {
    let recs: Vec<Recording> = runs.iter().map(|(r, _)| r.clone()).collect();
    let base = residual(design, &recs, layout);
    let mut var = vec![0.0; layout.rows()];
    let mut rng = Rng::new(seed);
    for _ in 0..NOISE_REPLICATES {
        let noisy: Vec<Recording> = runs
            .iter()
            .map(|(rec, run)| perturbed(rec, run, &mut rng))
            .collect();
        let r = residual(design, &noisy, layout);
        for ((v, a), b) in var.iter_mut().zip(&r).zip(&base) {
            let d = a - b;
            if d.is_finite() {
                *v += d * d / NOISE_REPLICATES as f64;
            }
        }
    }
    // Smooth within each (run, support, channel) sequence.
    let mut out = vec![0.0; var.len()];
    for run in 0..layout.runs {
        for support in 0..SUPPORTS_S.len() {
            let ws: Vec<usize> = layout
                .of_run(run)
                .filter(|&w| layout.windows[w].support == support)
                .collect();
            for c in 0..3 {
                let seq: Vec<f64> = ws.iter().map(|&w| var[3 * w + c]).collect();
                let mut sorted = seq.clone();
                sorted.sort_by(f64::total_cmp);
                let med = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
                for (i, &w) in ws.iter().enumerate() {
                    let (a, b) = (i.saturating_sub(2), (i + 3).min(seq.len()));
                    let m = seq[a..b].iter().sum::<f64>() / (b - a) as f64;
                    out[3 * w + c] = m.max(0.1 * med).max(1e-30).sqrt();
                }
            }
        }
    }
    out
}

/// The reference design a noise floor is evaluated on: `design` without its catalog effects
/// and calibration, each coefficient of `reference` (key, value) at that value, the fin's
/// thesis (linear) law. Every model structure built on one starting design then shares one
/// floor: a structure steep in a noisy input (a tail recoil term in the tail's acceleration)
/// does not raise its own yardstick.
pub fn floor_design(design: &Design, reference: &[(String, f64)]) -> Design {
    let mut d = design.clone();
    d.effects = Default::default();
    d.calibration = None;
    d.caudal_fin.large_angle = None;
    for (k, v) in reference {
        if let Ok(key) = crate::design::keys::key(k) {
            // A reference value the key refuses keeps the design's own (the floor is then
            // that design's, as before).
            let _ = key.set(&mut d, *v);
        }
    }
    d
}

/// `rec` prepared again from `run` with white noise at each column's measured level added and
/// as many further frames dropped, at random, as the run lost.
fn perturbed(rec: &Recording, run: &Run, rng: &mut Rng) -> Recording {
    let mut run = run.clone();
    let dt = rec.period_s;
    let n = run.kinematics.len();
    let lost = run
        .kinematics
        .column("x_m")
        .map_or(0, |c| c.iter().filter(|v| !v.is_finite()).count());
    let rate = lost as f64 / n.max(1) as f64;
    let dropped: Vec<bool> = (0..n).map(|_| rng.uniform() < rate).collect();
    for (name, col) in run.kinematics.columns.iter_mut() {
        // Every measured column (all but the time).
        if !REQUIRED_COLUMNS[1..].contains(&name.as_str()) {
            continue;
        }
        let s = run_phases::raw_noise(col, dt);
        for (v, drop) in col.iter_mut().zip(&dropped) {
            if *drop {
                *v = f64::NAN;
            } else if v.is_finite() {
                *v += s * rng.normal();
            }
        }
    }
    let mut out = Recording::standard(&run).unwrap_or_else(|_| rec.clone());
    out.name = rec.name.clone();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_test_functions_integrate_to_one_and_their_rates_to_zero() {
        let n = 300;
        let rec = Recording {
            name: "r".into(),
            period_s: 1.0 / 30.0,
            t: (0..n).map(|k| k as f64 / 30.0).collect(),
            pose: std::array::from_fn(|_| vec![0.0; n]),
            vel: std::array::from_fn(|_| vec![0.0; n]),
            acc: std::array::from_fn(|_| vec![0.0; n]),
            tail: std::array::from_fn(|_| vec![0.0; n]),
            commands: None,
            marker_body_x_m: None,
            filled: vec![false; n],
            start: 10,
        };
        let l = Layout::new(std::slice::from_ref(&rec));
        assert!(l.windows.len() > 20);
        for w in &l.windows {
            let s: f64 = w.phi.iter().sum::<f64>() * rec.period_s;
            let d: f64 = w.dphi.iter().sum::<f64>() * rec.period_s;
            assert!((s - 1.0).abs() < 1e-12);
            assert!(d.abs() < 1e-9, "{d}");
        }
        // −∫φ̇·t dt = ∫φ dt = 1: the weak form of ṫ = 1.
        let t = vec![rec.t.clone()];
        for v in weak_feature(&t, std::slice::from_ref(&rec), &l, true) {
            assert!((v - 1.0).abs() < 1e-3, "{v}");
        }
    }
}
