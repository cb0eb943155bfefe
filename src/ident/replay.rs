//! Replaying a recorded run in the model: from the recorded initial state, driven by the
//! recorded caudal fin motion, by the recorded tail plate motion through the design's
//! identified transmission, or by the recorded commands; and the per-channel NRMSE between
//! the recording and the simulation (thesis figure 5-16). This is how a user sees the gap,
//! and what the fit's output-error stage minimises.

use super::volterra::nrmse;
use crate::io::run::{Kinematics, Run};
use crate::model::caudal_fin::{RecordedFin, TailCommand, Transmission};
use crate::model::swimmer::{Inputs, Mode, STATE_LEN, State, Swimmer, idx};
use crate::track::savgol::SavGol;
use crate::track::spline::fill_gaps;

/// What drives the replayed swimmer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Drive {
    /// The recorded caudal fin pitch and heave.
    Fin,
    /// The recorded tail plate angle through the design's identified (Volterra) transmission.
    TailPlate,
    /// The recorded pilot commands through the design's transmission.
    Commands,
}

impl Drive {
    /// Every drive, in the order `--help` lists them.
    pub const ALL: [Self; 3] = [Self::Fin, Self::TailPlate, Self::Commands];

    /// `fin`, `tail-plate` or `commands`.
    pub fn name(self) -> &'static str {
        match self {
            Drive::Fin => "fin",
            Drive::TailPlate => "tail-plate",
            Drive::Commands => "commands",
        }
    }
}

impl std::fmt::Display for Drive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Drive {
    type Err = String;

    /// From its [`name`](Self::name).
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|d| d.name()).collect();
                format!("`{s}`: expected one of {}", names.join(", "))
            })
    }
}

/// Replaying failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The run cannot be replayed.
    #[error("run {run}: {message}")]
    Run {
        /// The run's name.
        run: String,
        /// What is wrong.
        message: String,
    },
}

/// A recorded run prepared for replay and fitting: gaps filled by splines, coordinates
/// smoothed and differentiated by Savitzky-Golay filters.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Run name.
    pub name: String,
    /// Frame period (s).
    pub period_s: f64,
    /// Frame times from the first frame (s).
    pub t: Vec<f64>,
    /// x, y, ψ (filled, smoothed).
    pub pose: [Vec<f64>; 3],
    /// u, v, r.
    pub vel: [Vec<f64>; 3],
    /// u̇, v̇, ṙ.
    pub acc: [Vec<f64>; 3],
    /// θ_TP, h_TP, θ_CF, h_CF (filled, smoothed).
    pub tail: [Vec<f64>; 4],
    /// cmd_freq_hz, cmd_amp_rad, cmd_bias_rad, if recorded.
    pub commands: Option<[Vec<f64>; 3]>,
    /// Marker stations, if given.
    pub marker_body_x_m: Option<Vec<f64>>,
    /// Frames that were missing in any channel.
    pub filled: Vec<bool>,
    /// The first frame a replay starts from: the first where the differentiating filter is
    /// centred, so the initial velocities are not the noisy end-of-record estimates.
    pub start: usize,
}

/// The RK4 step replays and fits aim at (s): each frame is split into whole steps of at most
/// this.
pub const REPLAY_DT_S: f64 = 0.002;

/// RK4 steps per frame of a replay of `rec` (steps of at most [`REPLAY_DT_S`]).
pub fn steps_per_frame(rec: &Recording) -> usize {
    ((rec.period_s / REPLAY_DT_S).ceil() as usize).max(1)
}

impl Recording {
    /// Prepares a run with the filters tracking uses
    /// ([`crate::track::savgol::SMOOTH`], [`crate::track::savgol::DIFFERENTIATE`]).
    pub fn standard(run: &Run) -> Result<Self, ReplayError> {
        Self::from_run(
            run,
            crate::track::savgol::SMOOTH,
            crate::track::savgol::DIFFERENTIATE,
        )
    }

    /// Prepares a run; too short or unusable runs are an error naming the run.
    pub fn from_run(run: &Run, smooth: SavGol, differentiate: SavGol) -> Result<Self, ReplayError> {
        let k = &run.kinematics;
        let err = |m: String| ReplayError::Run {
            run: run.meta.name.clone(),
            message: m,
        };
        let n = k.len();
        if n < 2 * differentiate.window {
            return Err(err(format!(
                "{n} frames: too short to differentiate (at least {} needed)",
                2 * differentiate.window
            )));
        }
        let period = 1.0 / run.meta.frame_rate_hz;
        let t0 = k.column("t_s").expect("required column")[0];
        let t: Vec<f64> = k
            .column("t_s")
            .expect("required column")
            .iter()
            .map(|x| x - t0)
            .collect();
        let mut filled = vec![false; n];
        let mut prep = |name: &str, sg: SavGol| -> Result<Vec<f64>, ReplayError> {
            let c = k.column(name).expect("required column");
            let valid = c.iter().filter(|v| v.is_finite()).count();
            if valid < n / 2 {
                return Err(err(format!(
                    "column `{name}` has {valid} values in {n} frames: too few to replay"
                )));
            }
            let (f, gaps) = fill_gaps(&t, c);
            for (a, b) in filled.iter_mut().zip(gaps) {
                *a |= b;
            }
            Ok(sg.apply(&f, 0, period))
        };
        let pose = [
            prep("x_m", smooth)?,
            prep("y_m", smooth)?,
            prep("psi_rad", smooth)?,
        ];
        // The tail channels drive the fin in a replay, where their noise becomes noise in the
        // angle of attack (through the heave rate): they get the wider differentiating window.
        let tail = [
            prep("theta_tp_rad", differentiate)?,
            prep("h_tp_m", differentiate)?,
            prep("theta_cf_rad", differentiate)?,
            prep("h_cf_m", differentiate)?,
        ];
        let (xd, yd, r) = (
            differentiate.apply(&pose[0], 1, period),
            differentiate.apply(&pose[1], 1, period),
            differentiate.apply(&pose[2], 1, period),
        );
        let u: Vec<f64> = (0..n)
            .map(|i| pose[2][i].cos() * xd[i] + pose[2][i].sin() * yd[i])
            .collect();
        let v: Vec<f64> = (0..n)
            .map(|i| -pose[2][i].sin() * xd[i] + pose[2][i].cos() * yd[i])
            .collect();
        let acc = [
            differentiate.apply(&u, 1, period),
            differentiate.apply(&v, 1, period),
            differentiate.apply(&r, 1, period),
        ];
        let commands = match (
            k.column("cmd_freq_hz"),
            k.column("cmd_amp_rad"),
            k.column("cmd_bias_rad"),
        ) {
            (Some(f), Some(a), Some(b)) => {
                Some([fill_gaps(&t, f).0, fill_gaps(&t, a).0, fill_gaps(&t, b).0])
            }
            _ => None,
        };
        Ok(Self {
            name: run.meta.name.clone(),
            period_s: period,
            t,
            pose,
            vel: [u, v, r],
            acc,
            tail,
            commands,
            marker_body_x_m: run.meta.marker_body_x_m.clone(),
            filled,
            start: differentiate.window / 2,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// The frames `a..b`, every channel alike, with `start` as given.
    fn frames(&self, a: usize, b: usize, start: usize) -> Self {
        let cut = |v: &Vec<f64>| v[a..b].to_vec();
        Self {
            name: self.name.clone(),
            period_s: self.period_s,
            t: cut(&self.t),
            pose: self.pose.each_ref().map(cut),
            vel: self.vel.each_ref().map(cut),
            acc: self.acc.each_ref().map(cut),
            tail: self.tail.each_ref().map(cut),
            commands: self.commands.as_ref().map(|c| c.each_ref().map(cut)),
            marker_body_x_m: self.marker_body_x_m.clone(),
            filled: self.filled[a..b].to_vec(),
            start,
        }
    }

    /// The first `n` frames (all of them if there are fewer).
    pub fn truncated(&self, n: usize) -> Self {
        let n = n.min(self.len());
        self.frames(0, n, self.start.min(n.saturating_sub(1)))
    }

    /// The run from its first frame at or after `t0` (s from the first frame), its times
    /// counted from there: a coast cut from the swim before it. `None` if no frame is left.
    pub fn since(&self, t0: f64) -> Option<Self> {
        let k = self
            .t
            .iter()
            .position(|&t| t >= t0 - 1e-9 * self.period_s)?;
        // The velocities are the whole run's filter estimates, centred at every frame from the
        // original start on.
        let mut out = self.frames(k, self.len(), self.start.saturating_sub(k));
        let t0 = out.t[0];
        out.t.iter_mut().for_each(|t| *t -= t0);
        Some(out)
    }

    /// No frames.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The channels compared, in order.
pub const CHANNELS: [&str; 6] = ["u", "v", "r", "psi", "x", "y"];

/// A replayed run.
#[derive(Debug, Clone, PartialEq)]
pub struct Replayed {
    /// States at the recording's frames.
    pub states: Vec<State>,
    /// Why it stopped early, if it did.
    pub failure: Option<String>,
}

impl Replayed {
    /// NRMSE per channel of [`CHANNELS`] against the recording (1 = no better than the
    /// recording's mean; a run that stopped early counts its missing frames as NaN, so the
    /// NRMSE covers what it reached).
    pub fn nrmse(&self, rec: &Recording) -> [f64; 6] {
        let col = |k: usize| -> Vec<f64> {
            (0..rec.len())
                .map(|i| self.states.get(i).map_or(f64::NAN, |s| s[k]))
                .collect()
        };
        [
            nrmse(&rec.vel[0], &col(idx::U)),
            nrmse(&rec.vel[1], &col(idx::V)),
            nrmse(&rec.vel[2], &col(idx::R)),
            nrmse(&rec.pose[2], &col(idx::PSI)),
            nrmse(&rec.pose[0], &col(idx::X)),
            nrmse(&rec.pose[1], &col(idx::Y)),
        ]
    }
}

/// Where the replayed fin's recorded heave is read and where it acts: the fin's hydrodynamic
/// centre, and the design's marker 7 for runs whose run.toml gives no marker stations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinStations {
    /// The caudal fin's hydrodynamic centre (body x, m).
    pub hc_x_m: f64,
    /// Marker 7's undeformed station on the design (body x, m), if the design has markers.
    pub marker7_x_m: Option<f64>,
    /// Whether the fin's centre follows the recorded tail's chain (`caudal_fin.chain`).
    pub chain: bool,
}

impl FinStations {
    /// The stations of `design`.
    pub fn of(design: &crate::design::Design) -> Self {
        FinStations {
            hc_x_m: design.caudal_fin.hc_x_m,
            marker7_x_m: design
                .markers
                .as_ref()
                .and_then(|m| m.body_x_m.get(6).copied()),
            chain: design.caudal_fin.chain,
        }
    }
}

/// The swimmer and per-frame inputs for replaying `rec` with `drive`. The recorded h_CF is at
/// marker 7: moved to the fin's hydrodynamic centre by the run's own marker stations, or the
/// design's where the run gives none.
pub fn prepare(
    sw: &Swimmer,
    rec: &Recording,
    drive: Drive,
    fin: FinStations,
) -> Result<(Swimmer, Vec<Inputs>), ReplayError> {
    let hc_x_m = fin.hc_x_m;
    let err = |m: &str| ReplayError::Run {
        run: rec.name.clone(),
        message: m.to_string(),
    };
    let n = rec.len();
    let marker7 = rec
        .marker_body_x_m
        .as_ref()
        .map(|m| m[6])
        .or(fin.marker7_x_m);
    let d7 = marker7.map_or(0.0, |x7| hc_x_m - x7);
    // The tail plate's marker (5) to the fin's root marker (7), and that to the centre.
    let links_m = match (rec.marker_body_x_m.as_ref().and_then(|m| m.get(4)), marker7) {
        (Some(x5), Some(x7)) if fin.chain => [x5 - x7, x7 - hc_x_m],
        _ => [0.0; 2],
    };
    let recorded = |theta: Vec<f64>, h7: Vec<f64>| {
        let h = theta
            .iter()
            .zip(&h7)
            .map(|(th, h)| h + d7 * th.sin())
            .collect();
        driven_by(
            sw,
            RecordedFin {
                period_s: rec.period_s,
                theta_tp: rec.tail[0].clone(),
                theta,
                h,
                links_m,
            },
            n,
        )
    };
    Ok(match drive {
        Drive::Fin => recorded(rec.tail[2].clone(), rec.tail[3].clone()),
        Drive::TailPlate => {
            let Transmission::Volterra(v) = &sw.transmission else {
                return Err(err(
                    "--drive tail-plate needs the design's identified transmission ([tail] transmission = \"volterra\"): the linear one is defined by commands, not by a tail plate record",
                ));
            };
            if (v.pitch.sample_period_s - rec.period_s).abs() > 1e-9 * rec.period_s {
                return Err(err(
                    "the design's Volterra series were identified at another frame rate than this run's",
                ));
            }
            let lagged = |k: usize, kern: &crate::model::caudal_fin::VolterraKernel| {
                let u: Vec<f64> = (0..kern.lags)
                    .map(|i| rec.tail[0][k.saturating_sub(i)])
                    .collect();
                kern.eval_with_rate(&u, &vec![0.0; kern.lags]).0
            };
            let theta = (0..n).map(|k| lagged(k, &v.pitch)).collect();
            let h7 = (0..n).map(|k| lagged(k, &v.heave)).collect();
            recorded(theta, h7)
        }
        Drive::Commands => (sw.clone(), commanded(rec)?),
    })
}

/// `sw` with `fin` as its transmission, and `frames` inputs that run its tail phase as the
/// time since the fin's first sample (φ̇ = 1, [`Transmission::Recorded`]).
fn driven_by(sw: &Swimmer, fin: RecordedFin, frames: usize) -> (Swimmer, Vec<Inputs>) {
    let mut s = sw.clone();
    s.transmission = Transmission::Recorded(Box::new(fin));
    let inp = Inputs {
        tail: TailCommand {
            freq_hz: 1.0 / std::f64::consts::TAU,
            amp_rad: 0.0,
            bias_rad: 0.0,
        },
        ..Inputs::default()
    };
    (s, vec![inp; frames])
}

/// The recorded commands, one input a frame.
fn commanded(rec: &Recording) -> Result<Vec<Inputs>, ReplayError> {
    let Some(c) = &rec.commands else {
        return Err(ReplayError::Run {
            run: rec.name.clone(),
            message: "--drive commands needs the cmd_freq_hz, cmd_amp_rad and cmd_bias_rad columns"
                .into(),
        });
    };
    Ok((0..rec.len())
        .map(|k| Inputs {
            tail: TailCommand {
                freq_hz: c[0][k],
                amp_rad: c[1][k],
                bias_rad: c[2][k],
            },
            ..Inputs::default()
        })
        .collect())
}

/// As [`prepare`], for a batch job, whose inputs are held for the whole run: the commands'
/// drive becomes the fin motion they command through the design's transmission, sampled at
/// every replay step ([`steps_per_frame`] a frame) as a recorded fin. Each frame's command is
/// held over that frame and the tail phase advances at its frequency from 0 at the first
/// frame (as a pilot's logged commands are applied). The fin then moves as the model's
/// servo and tail would move it, free of the tracked fin's noise; the fin and tail-plate
/// drives are [`prepare`]'s.
pub fn prepare_held(
    sw: &Swimmer,
    rec: &Recording,
    drive: Drive,
    fin: FinStations,
) -> Result<(Swimmer, Vec<Inputs>), ReplayError> {
    if drive != Drive::Commands {
        return prepare(sw, rec, drive, fin);
    }
    let held = commanded(rec)?;
    if let Some(k) = held.iter().position(|i| {
        !(i.tail.freq_hz.is_finite() && i.tail.amp_rad.is_finite() && i.tail.bias_rad.is_finite())
    }) {
        return Err(ReplayError::Run {
            run: rec.name.clone(),
            message: format!("--drive commands: the commands at frame {k} are not finite numbers"),
        });
    }
    let spf = steps_per_frame(rec);
    let dt = rec.period_s / spf as f64;
    let n = held.len() * spf + 1;
    let (mut theta_tp, mut theta, mut h) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let mut phase = 0.0;
    let mut push = |cmd: &TailCommand, phase: f64| {
        let m = sw.transmission.motion(cmd, phase);
        theta_tp.push(m.theta_tp);
        theta.push(m.theta);
        h.push(m.h);
    };
    for i in &held {
        for _ in 0..spf {
            push(&i.tail, phase);
            phase += std::f64::consts::TAU * i.tail.freq_hz * dt;
        }
    }
    if let Some(last) = held.last() {
        push(&last.tail, phase);
    }
    let fin = RecordedFin {
        period_s: dt,
        theta_tp,
        theta,
        h,
        links_m: [0.0; 2],
    };
    Ok(driven_by(sw, fin, held.len()))
}

/// The recorded pose and velocities at frame `k`, the tail phase integrated over the frames
/// before it: where a replay (or one of its windows) starts. A whole replay starts at
/// `rec.start`, where the differentiating filter is centred, so the velocities are not the
/// noisy end-of-record estimates.
pub fn initial_state_at(rec: &Recording, inputs: &[Inputs], k: usize) -> State {
    let k0 = k.min(rec.len().saturating_sub(1));
    let mut s = [0.0; STATE_LEN];
    s[idx::X] = rec.pose[0][k0];
    s[idx::Y] = rec.pose[1][k0];
    s[idx::PSI] = rec.pose[2][k0];
    s[idx::U] = rec.vel[0][k0];
    s[idx::V] = rec.vel[1][k0];
    s[idx::R] = rec.vel[2][k0];
    s[idx::PHASE] = inputs[..k0]
        .iter()
        .map(|i| std::f64::consts::TAU * i.tail.freq_hz * rec.period_s)
        .sum();
    s
}

/// [`initial_state_at`] for the prepared swimmer `sw`: under `lift_stall` the fin's separated
/// share, which no camera measures, starts at its steady value at the frame's angle of attack
/// (as the derivative drives it: at α_e under `unsteady_lift`, whose lag starts at 0), so a
/// window that opens with the fin past its stall does not start attached and overshoot.
pub fn start_state(sw: &Swimmer, rec: &Recording, inputs: &[Inputs], k: usize) -> State {
    let mut s = initial_state_at(rec, inputs, k);
    if let Some(st) = &sw.caudal_fin.stall {
        let k0 = k.min(inputs.len().saturating_sub(1));
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let fin = sw.loads(&s, &inputs[k0], Mode::Planar, &id).fin;
        let al = match sw.caudal_fin.unsteady {
            Some(_) => crate::model::caudal_fin::Unsteady::effective(fin.alpha, s[idx::LAG]),
            None => fin.alpha,
        };
        s[idx::SEP] = st.steady(al);
    }
    s
}

/// Replays `rec` with the prepared swimmer and inputs through the engine's stepping loop, from
/// the recorded pose and velocities at frame `rec.start` (earlier frames are NaN), with
/// `steps_per_frame` RK4 steps a frame.
pub fn replay(
    sw: &Swimmer,
    inputs: &[Inputs],
    rec: &Recording,
    mode: Mode,
    steps_per_frame: usize,
) -> Replayed {
    use crate::engine::stepper::{Frames, PerFrame, advance};
    let k0 = rec.start.min(rec.len().saturating_sub(1));
    let spf = steps_per_frame.max(1) as u64;
    let dt = rec.period_s / spf as f64;
    let frames = rec.len() - 1 - k0;
    let mut obs = Frames::new(start_state(sw, rec, inputs, rec.start), spf, frames);
    let r = advance(
        sw,
        &PerFrame {
            inputs: &inputs[k0..],
            steps_per_frame: spf,
        },
        mode,
        dt,
        obs.states[0],
        frames as u64 * spf,
        &mut obs,
    );
    let mut states = vec![[f64::NAN; STATE_LEN]; k0];
    states.extend(obs.states);
    Replayed {
        states,
        failure: r
            .failure
            .map(|(k, e)| format!("at t = {:.3} s: {e}", rec.t[k0 + (k / spf) as usize])),
    }
}

/// The replay as a swimmer-run/1 kinematics table, by the engine's one kinematics writer
/// (h_CF at marker 7 of the recording, the tail plate channels NaN under a recorded fin).
pub fn kinematics(
    rp: &Replayed,
    rec: &Recording,
    sw: &Swimmer,
    inputs: &[Inputs],
    mode: Mode,
) -> Kinematics {
    crate::engine::record::kinematics(
        sw,
        mode,
        rec.marker_body_x_m.as_ref().map(|m| m[6]),
        &rec.t,
        &rp.states,
        &|f| inputs[f.min(inputs.len() - 1)],
    )
}

/// Replays `rec` in windows of `window_frames` frames (multiple shooting), each re-initialised
/// from the recorded pose and velocities at its first frame, through the engine's stepping
/// loop: the local dynamics without the heading drift an open-loop replay of a whole run
/// accumulates. Frames before `rec.start` are NaN; a window that fails leaves its frames NaN
/// and the replay records where.
pub fn replay_windowed(
    sw: &Swimmer,
    inputs: &[Inputs],
    rec: &Recording,
    mode: Mode,
    steps_per_frame: usize,
    window_frames: usize,
) -> Replayed {
    use crate::engine::stepper::{Frames, PerFrame, advance};
    let k0 = rec.start.min(rec.len().saturating_sub(1));
    let w = window_frames.max(1);
    let spf = steps_per_frame.max(1) as u64;
    let dt = rec.period_s / spf as f64;
    let mut states = vec![[f64::NAN; STATE_LEN]; rec.len()];
    let mut failure = None;
    let mut start = k0;
    while start < rec.len() {
        let frames = w.min(rec.len() - start);
        let s0 = start_state(sw, rec, inputs, start);
        let mut obs = Frames::new(s0, spf, frames);
        let r = advance(
            sw,
            &PerFrame {
                inputs: &inputs[start..],
                steps_per_frame: spf,
            },
            mode,
            dt,
            s0,
            (frames as u64 - 1) * spf,
            &mut obs,
        );
        if let Some((k, e)) = r.failure {
            failure.get_or_insert(format!(
                "window from t = {:.3} s, at t = {:.3} s: {e}",
                rec.t[start],
                rec.t[start + (k / spf) as usize]
            ));
        }
        for (i, s) in obs.states.into_iter().enumerate() {
            states[start + i] = s;
        }
        start += frames;
    }
    Replayed { states, failure }
}
