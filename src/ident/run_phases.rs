//! A recorded run's phases (start-up, steady swimming, turning, coasting, a frequency sweep),
//! its tail-beat frequency and its raw measurement noise: what the weak-form residual
//! ([`crate::ident::weak`]) and the diagnosis' gap map both classify and weigh by.
//!
//! The phases come from the recorded commands (or, without them, the tail's motion): start-up
//! (the first three tail beats, and until the speed reaches 80 % of its median while
//! swimming), turning (|bias| above 0.1 rad or a yaw rate above 0.1 rad/s over a second),
//! frequency sweep (the commanded frequency changing faster than 0.01 Hz/s), coasting (no
//! tail beat after swimming), and steady swimming (the rest).

use crate::ident::replay::Recording;
use crate::track::savgol::SMOOTH;

/// The phases of a run.
pub const PHASES: [&str; 5] = ["start_up", "steady", "turning", "coasting", "sweep"];

/// The phase of each frame of `rec`.
pub fn phases(rec: &Recording) -> Vec<usize> {
    let n = rec.len();
    let fps = 1.0 / rec.period_s;
    let (amp, freq, bias): (Vec<f64>, Vec<f64>, Vec<f64>) = match &rec.commands {
        Some([f, a, b]) => (a.clone(), f.clone(), b.clone()),
        None => {
            // The tail plate's envelope and mean over a second stand in for the commands.
            let w = (fps as usize).max(1);
            let env: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    let s = &rec.tail[0][k.saturating_sub(w / 2)..(k + w / 2 + 1).min(n)];
                    let mean = s.iter().sum::<f64>() / s.len() as f64;
                    let amp = s.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
                    (amp, mean)
                })
                .collect();
            let f0 = tail_beat_hz(rec);
            (
                env.iter().map(|e| e.0).collect(),
                vec![f0; n],
                env.iter().map(|e| e.1).collect(),
            )
        }
    };
    let swimming: Vec<bool> = amp.iter().map(|a| *a > 0.02).collect();
    let f0 = tail_beat_hz(rec);
    let first = swimming.iter().position(|s| *s).unwrap_or(n);
    let mut u_swim: Vec<f64> = (0..n)
        .filter(|&k| swimming[k])
        .map(|k| rec.vel[0][k])
        .collect();
    u_swim.sort_by(f64::total_cmp);
    let u_med = u_swim.get(u_swim.len() / 2).copied().unwrap_or(0.0);
    let beats = first + (3.0 / f0 * fps) as usize;
    let reached = (first..n)
        .find(|&k| rec.vel[0][k] >= 0.8 * u_med)
        .unwrap_or(n);
    let startup_end = beats.max(reached).min(first + (10.0 * fps) as usize);
    let sec = fps as usize;
    (0..n)
        .map(|k| {
            if k < first || (swimming[k] && k < startup_end) {
                return 0;
            }
            if !swimming[k] {
                return 3;
            }
            let (a, b) = (k.saturating_sub(sec / 2), (k + sec / 2).min(n - 1));
            let r_mean = rec.vel[2][a..=b].iter().sum::<f64>() / (b - a + 1) as f64;
            if bias[k].abs() > 0.1 || r_mean.abs() > 0.1 {
                return 2;
            }
            let df = (freq[b] - freq[a]) / ((b - a).max(1) as f64 * rec.period_s);
            if df.abs() > 0.01 { 4 } else { 1 }
        })
        .collect()
}

/// The run's tail-beat frequency (Hz): the median commanded frequency while swimming, or the
/// tail's dominant frequency without commands.
pub fn tail_beat_hz(rec: &Recording) -> f64 {
    if let Some([f, a, _]) = &rec.commands {
        let mut v: Vec<f64> = f
            .iter()
            .zip(a)
            .filter(|(_, a)| **a > 0.02)
            .map(|(f, _)| *f)
            .filter(|f| f.is_finite() && *f > 0.0)
            .collect();
        v.sort_by(f64::total_cmp);
        if let Some(m) = v.get(v.len() / 2) {
            return *m;
        }
    }
    let x = &rec.tail[2];
    let n = x.len();
    let fs = 1.0 / rec.period_s;
    let mean = x.iter().sum::<f64>() / n as f64;
    (1..n / 2)
        .map(|j| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, v) in x.iter().enumerate() {
                let a = std::f64::consts::TAU * (j * k) as f64 / n as f64;
                re += (v - mean) * a.cos();
                im += (v - mean) * a.sin();
            }
            (j as f64 * fs / n as f64, re * re + im * im)
        })
        .filter(|(f, _)| *f > 0.2)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(1.0, |p| p.0)
}

/// The raw noise of x, y and ψ in a run's kinematics: the spread of the raw values about
/// their Savitzky-Golay smoothing, corrected for the smoother's own share, E[(x − Hx)²] =
/// σ²(1 − 2h₀ + Σh²) for white noise.
pub fn raw_noise(x: &[f64], dt: f64) -> f64 {
    let clean: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    if clean.len() < SMOOTH.window * 2 {
        return 0.0;
    }
    let s = SMOOTH.apply(&clean, 0, dt);
    let h = SMOOTH.window / 2;
    let w = SMOOTH.weights(0, h, dt);
    let factor = 1.0 - 2.0 * w[h] + w.iter().map(|v| v * v).sum::<f64>();
    let inner = &clean[h..clean.len() - h];
    let sm = &s[h..s.len() - h];
    let ss: f64 = inner.iter().zip(sm).map(|(a, b)| (a - b).powi(2)).sum();
    (ss / inner.len() as f64 / factor.max(1e-6)).sqrt()
}
