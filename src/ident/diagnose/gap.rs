//! The gap map: a held-out residual (recorded minus replayed) split by channel, frequency band
//! and phase of the run, each cell's share of its channel's residual energy, beside the noise
//! floor: what the measurement noise alone would leave in that cell.
//!
//! - **Bands**, relative to the run's tail-beat frequency f: slow drift below f/2, the tail
//!   beat [f/2, 3f/2), its second harmonic [3f/2, 5f/2), and above. Each phase's frames are
//!   split into runs of consecutive frames; each run's residual is transformed (a direct DFT)
//!   and its energy summed per band (Parseval), its mean counted as slow drift.
//! - **Phases**, from the recorded commands (or, without them, the tail's motion): start-up
//!   (the first three tail beats, and until the speed reaches 80 % of its median while
//!   swimming), turning (|bias| above 0.1 rad or a yaw rate above 0.1 rad/s over a second),
//!   frequency sweep (the commanded frequency changing faster than 0.01 Hz/s), coasting (no
//!   tail beat after swimming), and steady swimming (the rest).
//! - **Noise floor**: white noise of the measured coordinates' standard deviation (estimated
//!   from the raw recording against its Savitzky-Golay smoothing), passed through the filters
//!   the recording applies (smoothing for x, y, ψ; differentiation for u, v, r), its expected
//!   energy in each cell from the filters' gains at the cell's frequencies.

use crate::ident::replay::{CHANNELS, Recording, Replayed};
use crate::model::swimmer::idx;
use crate::track::savgol::{DIFFERENTIATE, SMOOTH};

/// The frequency bands.
pub const BANDS: [&str; 4] = ["slow", "tail_beat", "second_harmonic", "above"];
pub use crate::ident::run_phases::{PHASES, phases, raw_noise, tail_beat_hz};

/// Residual energy per channel × phase × band (flattened in that order).
#[derive(Debug, Clone, PartialEq)]
pub struct Energies(pub Vec<f64>);

impl Energies {
    /// Zero energies.
    pub fn zero() -> Self {
        Self(vec![0.0; CHANNELS.len() * PHASES.len() * BANDS.len()])
    }
    /// Index of a cell.
    pub fn at(c: usize, p: usize, b: usize) -> usize {
        (c * PHASES.len() + p) * BANDS.len() + b
    }
    fn add(&mut self, o: &Energies) {
        for (a, b) in self.0.iter_mut().zip(&o.0) {
            *a += b;
        }
    }
}



fn band_of(f: f64, f0: f64) -> usize {
    if f < 0.5 * f0 {
        0
    } else if f < 1.5 * f0 {
        1
    } else if f < 2.5 * f0 {
        2
    } else {
        3
    }
}

/// Energy per band of each DFT bin of a segment of `n` frames: (band, weight) with weights
/// summing, over the bins, the segment's energy (Parseval, one-sided).
fn bins(n: usize, period_s: f64, f0: f64) -> Vec<(usize, f64)> {
    (0..n)
        .map(|j| {
            let jj = j.min(n - j);
            (
                band_of(jj as f64 / (n as f64 * period_s), f0),
                1.0 / n as f64,
            )
        })
        .collect()
}

fn dft_energy(x: &[f64], period_s: f64, f0: f64, out: &mut [f64; 4]) {
    let n = x.len();
    for (j, (band, w)) in bins(n, period_s, f0).into_iter().enumerate() {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let a = std::f64::consts::TAU * ((j * k) % n) as f64 / n as f64;
            re += v * a.cos();
            im -= v * a.sin();
        }
        out[band] += w * (re * re + im * im);
    }
}

/// Contiguous frame ranges of each phase, from frame `from`.
fn segments(ph: &[usize], from: usize) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    let mut a = from;
    for k in from + 1..=ph.len() {
        if k == ph.len() || ph[k] != ph[a] {
            if k - a >= 4 {
                out.push((ph[a], a, k));
            }
            a = k;
        }
    }
    out
}

/// The recorded value of channel `c` at frame `k`, and the state index it is replayed in.
fn channel(rec: &Recording, c: usize, k: usize) -> (f64, usize) {
    match c {
        0 => (rec.vel[0][k], idx::U),
        1 => (rec.vel[1][k], idx::V),
        2 => (rec.vel[2][k], idx::R),
        3 => (rec.pose[2][k], idx::PSI),
        4 => (rec.pose[0][k], idx::X),
        _ => (rec.pose[1][k], idx::Y),
    }
}

/// The residual energies of a replay of `rec`.
pub fn energies(rec: &Recording, rep: &Replayed) -> Energies {
    let ph = phases(rec);
    let f0 = tail_beat_hz(rec);
    let mut e = Energies::zero();
    let from = rec.start;
    // Only the frames the replay reached: a diverged replay's energy stops with it.
    let reach = rep
        .states
        .iter()
        .position(|s| !s.iter().all(|v| v.is_finite()) && rep.failure.is_some())
        .map_or(rec.len(), |k| k.max(from));
    for (p, a, b) in segments(&ph[..reach], from) {
        for c in 0..CHANNELS.len() {
            let x: Vec<f64> = (a..b)
                .map(|k| {
                    let (v, i) = channel(rec, c, k);
                    let r = v - rep.states[k][i];
                    if r.is_finite() { r } else { 0.0 }
                })
                .collect();
            let mut out = [0.0; 4];
            dft_energy(&x, rec.period_s, f0, &mut out);
            for (bnd, v) in out.iter().enumerate() {
                e.0[Energies::at(c, p, bnd)] += v;
            }
        }
    }
    e
}

/// The noise floor of `rec`'s cells: the expected residual energy of the recorded
/// measurement noise alone. `sigma` is the raw noise of x, y (m) and ψ (rad).
pub fn noise_floor(rec: &Recording, sigma: [f64; 3]) -> Energies {
    let ph = phases(rec);
    let f0 = tail_beat_hz(rec);
    let dt = rec.period_s;
    let gain = |w: &[f64], f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, c) in w.iter().enumerate() {
            let a = std::f64::consts::TAU * f * k as f64 * dt;
            re += c * a.cos();
            im += c * a.sin();
        }
        re * re + im * im
    };
    let h = SMOOTH.window / 2;
    let ws = SMOOTH.weights(0, h, dt);
    let wd = DIFFERENTIATE.weights(1, DIFFERENTIATE.window / 2, dt);
    let mut e = Energies::zero();
    for (p, a, b) in segments(&ph, rec.start) {
        let n = b - a;
        for j in 0..n {
            let jj = j.min(n - j);
            let f = jj as f64 / (n as f64 * dt);
            let band = band_of(f, f0);
            // Per-sample noise power in the bin: σ²|H(f)|² (one of n bins).
            let pos = gain(&ws, f);
            let vel = gain(&wd, f);
            let powers = [
                (sigma[0].powi(2) + sigma[1].powi(2)) / 2.0 * vel,
                (sigma[0].powi(2) + sigma[1].powi(2)) / 2.0 * vel,
                sigma[2].powi(2) * vel,
                sigma[2].powi(2) * pos,
                sigma[0].powi(2) * pos,
                sigma[1].powi(2) * pos,
            ];
            for (c, pw) in powers.iter().enumerate() {
                e.0[Energies::at(c, p, band)] += pw;
            }
        }
    }
    e
}


/// Sums energies over runs.
pub fn total(parts: &[Energies]) -> Energies {
    let mut e = Energies::zero();
    for p in parts {
        e.add(p);
    }
    e
}
