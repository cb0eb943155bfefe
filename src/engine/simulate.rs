//! Single-swimmer simulation: fixed-step RK4 from rest, frames sampled at the run's frame
//! rate, the steady-swimming summary, and the conversion to a swimmer-run/1 run.

use crate::design::Design;
use crate::engine::metrics::{Accumulator, Observe, Windows};
use crate::engine::stepper::{Frames, advance};
use crate::model::caudal_fin::FinMotion;
use crate::model::swimmer::{Inputs, Mode, STATE_LEN, State, StepError, Swimmer, idx};
use serde::Serialize;
use std::f64::consts::PI;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Simulated time (s, > 0).
    pub duration_s: f64,
    /// Requested RK4 step (s); adjusted down so a whole number of steps spans a frame.
    pub dt_s: f64,
    /// Output frame rate (Hz, default 30 as the thesis' camera).
    pub frame_rate_hz: f64,
    /// Degrees of freedom.
    pub mode: Mode,
    /// Commands, held for the whole run.
    pub inputs: Inputs,
    /// Initial state (default: at rest at the origin, heading along i x).
    pub initial: State,
}

impl SimConfig {
    /// RK4 steps per output frame and the step actually used (s).
    pub fn steps_per_frame(&self) -> (usize, f64) {
        let frame = 1.0 / self.frame_rate_hz;
        let n = (frame / self.dt_s).ceil().max(1.0) as usize;
        (n, frame / n as f64)
    }
}

/// What `caudal simulate` (and `caudal.simulate` in Python) is asked for one design: the
/// design's own command with any of its frequency, amplitude and bias replaced, held for the
/// whole run from rest at a heading.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRequest {
    /// Tail-beat frequency (Hz, 0 to 20); `None`: the design's `tail.freq_hz`.
    pub freq_hz: Option<f64>,
    /// Tail-plate amplitude (deg, 0 to 80); `None`: the design's `tail.amp_deg`.
    pub amp_deg: Option<f64>,
    /// Tail-plate bias (deg, -80 to 80; positive turns to port); `None`: the design's.
    pub bias_deg: Option<f64>,
    /// Simulated time (s, 1e-3 to 1e5).
    pub duration_s: f64,
    /// Requested RK4 step (s, 1e-6 to 0.1).
    pub dt_s: f64,
    /// Output frame rate (Hz, 0.1 to 1e4).
    pub frame_rate_hz: f64,
    /// Degrees of freedom.
    pub mode: Mode,
    /// Initial heading (deg from i x, -360 to 360).
    pub heading_deg: f64,
}

impl Default for SimRequest {
    /// The command line's defaults: the design's command, 30 s at 2 ms, 30 frames/s, 6-DOF.
    fn default() -> Self {
        SimRequest {
            freq_hz: None,
            amp_deg: None,
            bias_deg: None,
            duration_s: 30.0,
            dt_s: 0.002,
            frame_rate_hz: 30.0,
            mode: Mode::SixDof,
            heading_deg: 0.0,
        }
    }
}

impl SimRequest {
    /// The simulation of `design` this asks for, or what is out of range: the field's name,
    /// its value and the range expected, or the transmission's objection to the command.
    pub fn config(&self, design: &Design) -> Result<SimConfig, String> {
        let check = |name: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(format!("{name} = {v}: expected {lo} to {hi} {unit}"))
            }
        };
        let mut inputs = design.default_inputs();
        if let Some(f) = self.freq_hz {
            inputs.tail.freq_hz = check("freq_hz", f, 0.0, 20.0, "Hz")?;
        }
        if let Some(a) = self.amp_deg {
            inputs.tail.amp_rad = check("amp_deg", a, 0.0, 80.0, "deg")?.to_radians();
        }
        if let Some(b) = self.bias_deg {
            inputs.tail.bias_rad = check("bias_deg", b, -80.0, 80.0, "deg")?.to_radians();
        }
        check("duration_s", self.duration_s, 1e-3, 1e5, "s")?;
        check("dt_s", self.dt_s, 1e-6, 0.1, "s")?;
        check("frame_rate_hz", self.frame_rate_hz, 0.1, 1e4, "Hz")?;
        check("heading_deg", self.heading_deg, -360.0, 360.0, "deg")?;
        design
            .swimmer()
            .transmission
            .check(&inputs.tail, design.tail_length_m())
            .map_err(|m| format!("amp_deg/bias_deg: {m}"))?;
        let mut initial = rest_state();
        initial[idx::PSI] = self.heading_deg.to_radians();
        Ok(SimConfig {
            duration_s: self.duration_s,
            dt_s: self.dt_s,
            frame_rate_hz: self.frame_rate_hz,
            mode: self.mode,
            inputs,
            initial,
        })
    }
}

/// A simulated trajectory, one entry per frame, with the metrics accumulated at every step.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Frame times (s).
    pub t: Vec<f64>,
    /// States.
    pub states: Vec<State>,
    /// Fin motions.
    pub motions: Vec<FinMotion>,
    /// `Some((t, why))` if the run stopped early.
    pub failure: Option<(f64, StepError)>,
    /// RK4 step used (s).
    pub dt_s: f64,
    /// Steps taken in all (had the run not failed).
    pub steps: u64,
    /// The metrics, accumulated exactly as the batch runner does.
    pub acc: Accumulator,
    /// Their windows.
    pub windows: Windows,
}

/// Runs the simulation through the stepper (`engine::stepper`) with the metric and frame
/// observers; a step that fails ends the trajectory and is recorded, not raised.
pub fn simulate(sw: &Swimmer, cfg: &SimConfig) -> Trajectory {
    let (per_frame, dt) = cfg.steps_per_frame();
    let frames = (cfg.duration_s * cfg.frame_rate_hz).round().max(1.0) as usize;
    let steps = (frames * per_frame) as u64;
    let windows = Windows::new(steps, dt, cfg.inputs.tail.freq_hz);
    let mut acc = Accumulator::default();
    let mut obs = (
        Observe {
            windows: &windows,
            acc: &mut acc,
            reference: None,
            pivot_x_m: sw.caudal_fin.pivot_x_m,
        },
        Frames::new(cfg.initial, per_frame as u64, frames),
    );
    let r = advance(sw, &cfg.inputs, cfg.mode, dt, cfg.initial, steps, &mut obs);
    let states = obs.1.states;
    acc.diverged = r.failure;
    let t = (0..states.len())
        .map(|f| f as f64 / cfg.frame_rate_hz)
        .collect();
    let motions = states
        .iter()
        .map(|s| sw.transmission.motion(&cfg.inputs.tail, s[idx::PHASE]))
        .collect();
    Trajectory {
        t,
        states,
        motions,
        failure: r.failure.map(|(k, e)| (k as f64 * dt, e)),
        dt_s: dt,
        steps,
        acc,
        windows,
    }
}

/// The steady-swimming summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Design name.
    pub design: String,
    /// "6dof" or "planar".
    pub mode: String,
    /// Tail command.
    pub freq_hz: f64,
    /// Tail plate amplitude (deg).
    pub amp_deg: f64,
    /// Tail plate bias (deg).
    pub bias_deg: f64,
    /// Caudal fin heave amplitude H_To (m).
    pub heave_amplitude_m: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// The averaging window at the end of the run (s), whole tail beats.
    pub window_s: f64,
    /// Mean surge speed u over the window (m/s).
    pub steady_surge_speed_m_s: f64,
    /// The same in body lengths per second.
    pub steady_surge_speed_bl_s: f64,
    /// Whether the mean over the window differs from the window before by under 2 %.
    pub steady: bool,
    /// Mean speed over ground |(u, v)| in the window (m/s).
    pub mean_speed_m_s: f64,
    /// The thesis' Strouhal number H_To·ω/ū (eq. 3.47).
    pub strouhal_thesis: f64,
    /// The conventional Strouhal number 2·f·H_To/ū (peak-to-peak excursion).
    pub strouhal_conventional: f64,
    /// Body Reynolds number ū·l/ν.
    pub reynolds_length: f64,
    /// Mean yaw rate in the window (rad/s; positive turns to starboard, +b y).
    pub mean_yaw_rate_rad_s: f64,
    /// Mean turning radius, mean speed over |mean yaw rate| (m), for biased runs.
    pub turning_radius_m: Option<f64>,
    /// Mean thrust power F_x·u of the caudal fin (W).
    pub thrust_power_w: f64,
    /// Mean power the tail spends heaving the fin, −F_y·ḣ (W).
    pub fin_power_w: f64,
    /// Propulsive efficiency, mean thrust power over mean fin power.
    pub propulsive_efficiency: f64,
    /// Mechanical cost of transport, mean fin power over (mass × ū) (J/(kg·m)).
    pub cost_of_transport_j_kg_m: f64,
    /// Time at which u first reaches 90 % of the steady speed (s, sampled at 10 Hz).
    pub time_to_90pct_s: Option<f64>,
    /// Peak |angle of attack| of the caudal fin in the window (deg).
    pub max_angle_of_attack_deg: f64,
    /// Peak torque the tail servo holds in the window: the moment of the fin's load about the
    /// tail plate's pivot (N·m; the tail's own inertia left out).
    pub servo_torque_n_m: f64,
    /// Peak tail plate rate the servo must give, amplitude × 2πf of the commanded
    /// θ_TP = bias + amp·sin(2πft) (rad/s; NaN under a recorded fin).
    pub servo_rate_rad_s: f64,
    /// `null`, or why and when the run stopped early.
    pub failure: Option<String>,
}

/// The derived metrics of one instance from its accumulated sums.
pub fn summary_of(
    design_name: &str,
    sw: &Swimmer,
    inputs: &Inputs,
    mode: Mode,
    acc: &Accumulator,
    windows: &Windows,
    dt: f64,
) -> Summary {
    let f = inputs.tail.freq_hz;
    let h = sw.transmission.heave_amplitude_m(inputs.tail.amp_rad);
    let m = acc.finish(windows, dt);
    let nan = f64::NAN;
    let u = m.map_or(nan, |m| m.mean_u_m_s);
    let r = m.map_or(nan, |m| m.mean_r_rad_s);
    let speed = m.map_or(nan, |m| m.mean_speed_m_s);
    let biased = inputs.tail.bias_rad != 0.0 || inputs.pectoral.differential_rad != 0.0;
    let (pt, pf) = m.map_or((nan, nan), |m| (m.thrust_power_w, m.fin_power_w));
    Summary {
        design: design_name.to_string(),
        mode: match mode {
            Mode::SixDof => "6dof".into(),
            Mode::Planar => "planar".into(),
        },
        freq_hz: f,
        amp_deg: inputs.tail.amp_rad.to_degrees(),
        bias_deg: inputs.tail.bias_rad.to_degrees(),
        heave_amplitude_m: h,
        duration_s: windows.steps as f64 * dt,
        dt_s: dt,
        window_s: m.map_or(nan, |m| m.window_s),
        steady_surge_speed_m_s: u,
        steady_surge_speed_bl_s: u / sw.length_m,
        steady: m.is_some_and(|m| m.steady),
        mean_speed_m_s: speed,
        strouhal_thesis: h * 2.0 * PI * f / u,
        strouhal_conventional: 2.0 * f * h / u,
        reynolds_length: u * sw.length_m / sw.nu_m2_s,
        mean_yaw_rate_rad_s: r,
        turning_radius_m: (biased && r.abs() > 1e-9).then(|| speed / r.abs()),
        thrust_power_w: pt,
        fin_power_w: pf,
        propulsive_efficiency: pt / pf,
        cost_of_transport_j_kg_m: pf / (sw.mass.mass_kg * u),
        time_to_90pct_s: m.and_then(|m| m.time_to_90pct_s),
        max_angle_of_attack_deg: m.map_or(nan, |m| m.max_alpha_rad.to_degrees()),
        servo_torque_n_m: m.map_or(nan, |m| m.max_hinge_moment_n_m),
        servo_rate_rad_s: match sw.transmission {
            crate::model::caudal_fin::Transmission::Recorded(_) => nan,
            _ => inputs.tail.amp_rad.abs() * 2.0 * PI * f,
        },
        failure: acc
            .diverged
            .map(|(k, e)| format!("at t = {:.4} s: {e}", k as f64 * dt)),
    }
}

/// Summarises a trajectory.
pub fn summarize(design: &Design, sw: &Swimmer, cfg: &SimConfig, tr: &Trajectory) -> Summary {
    summary_of(
        &design.name,
        sw,
        &cfg.inputs,
        cfg.mode,
        &tr.acc,
        &tr.windows,
        tr.dt_s,
    )
}

/// At rest at the origin, heading along i x, tail phase 0.
pub fn rest_state() -> State {
    [0.0; STATE_LEN]
}
