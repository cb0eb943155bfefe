//! The tank swimmer's state, its servo, its viscoelastic joints and the fixed-step RK4 that
//! advances it, frame by frame, under the pilot's stick.
//!
//! - **Servo** (tail plate joint φ1): a digital position loop refreshed at 50 Hz (a hobby
//!   servo's PWM frame), a deadband, proportional-derivative torque limited by the motor's
//!   linear torque-speed line τ ≤ τ_stall (1 − φ̇/ω_0), and the rotor's inertia reflected
//!   through the gears. τ_stall and ω_0 are the design's `[servo]` limits.
//! - **Joints φ2, φ3**: a standard linear solid (Zener) each: a spring k∞ in parallel with a
//!   Maxwell arm k1 + c1, plus a small Kelvin damper; the Maxwell arm's spring deflection
//!   φ − φ_m is a state, φ̇_m = (k1/c1)(φ − φ_m) (Lakes 2009, ch. 2).
//! - **Controller**: the robot's own oscillator θ_set = bias + amp·sin(phase), φ̇ase = 2πf.
//! - **Dolly**: the camera operator keeps the dolly over the swimmer, ẏ_d = (y − y_d)/τ_d.

use super::body::{Chain, NQ, Pose};
use super::loads::{Aux, FinState, Loads};

/// State layout: q, q̇, the two Maxwell states, Jones' two lag states, the separation point,
/// the dolly's i y, the controller's phase.
pub const NS: usize = 2 * NQ + 7;
const MAXWELL: usize = 2 * NQ;
const WAGNER: usize = MAXWELL + 2;
const SEPARATION: usize = WAGNER + 2;
const DOLLY: usize = SEPARATION + 1;
const PHASE: usize = DOLLY + 1;

/// The servo's position loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo {
    /// Proportional gain (N m/rad) and derivative gain (N m s/rad).
    pub kp: f64,
    /// Derivative gain (N m s/rad).
    pub kd: f64,
    /// Stall torque (N m) and no-load rate (rad/s).
    pub stall_torque: f64,
    /// No-load rate (rad/s).
    pub no_load_rate: f64,
    /// Deadband (rad).
    pub deadband: f64,
    /// Setpoint refresh period (s).
    pub refresh_s: f64,
}

impl Servo {
    /// The torque for setpoint error `e` at joint rate `rate`.
    pub fn torque(&self, e: f64, rate: f64) -> f64 {
        let p = if e.abs() > self.deadband {
            self.kp * (e - self.deadband * e.signum())
        } else {
            0.0
        };
        let tau = p - self.kd * rate;
        let x = rate / self.no_load_rate;
        let hi = self.stall_torque * (1.0 - x).clamp(0.0, 1.0);
        let lo = -self.stall_torque * (1.0 + x).clamp(0.0, 1.0);
        tau.clamp(lo, hi)
    }
}

/// A viscoelastic joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// Equilibrium stiffness k∞ (N m/rad).
    pub k_inf: f64,
    /// Maxwell arm stiffness k1 (N m/rad) and relaxation time c1/k1 (s).
    pub k1: f64,
    /// Maxwell relaxation time (s).
    pub relax_s: f64,
    /// Kelvin damping (N m s/rad).
    pub c: f64,
}

/// The pilot's stick as the robot applies it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stick {
    /// Tail beat frequency (Hz).
    pub freq_hz: f64,
    /// Amplitude (rad).
    pub amp_rad: f64,
    /// Bias (rad).
    pub bias_rad: f64,
}

/// The whole tank swimmer.
#[derive(Debug, Clone, PartialEq)]
pub struct Tank {
    /// Links and inertia.
    pub chain: Chain,
    /// Loads and effects.
    pub loads: Loads,
    /// The tail servo.
    pub servo: Servo,
    /// Joints φ2, φ3.
    pub joints: [Joint; 2],
    /// Dolly lag (s).
    pub dolly_lag_s: f64,
}

/// One state of the tank swimmer.
pub type TankState = [f64; NS];

impl Tank {
    /// A state at rest at (x, y) heading ψ, the dolly over it.
    pub fn rest(&self, x: f64, y: f64, psi: f64) -> TankState {
        let mut s = [0.0; NS];
        s[0] = x;
        s[1] = y;
        s[2] = psi;
        s[SEPARATION] = 1.0;
        s[DOLLY] = y;
        s
    }

    fn split(s: &TankState) -> ([f64; NQ], [f64; NQ]) {
        let mut q = [0.0; NQ];
        let mut qd = [0.0; NQ];
        q.copy_from_slice(&s[..NQ]);
        qd.copy_from_slice(&s[NQ..2 * NQ]);
        (q, qd)
    }

    /// The auxiliary states the loads read.
    pub fn aux(&self, s: &TankState) -> Aux {
        Aux {
            wagner: [s[WAGNER], s[WAGNER + 1]],
            separation: s[SEPARATION],
            dolly: [s[DOLLY], (s[1] - s[DOLLY]) / self.dolly_lag_s],
        }
    }

    /// The controller's tail plate setpoint.
    pub fn setpoint(s: &TankState, stick: &Stick) -> f64 {
        stick.bias_rad + stick.amp_rad * s[PHASE].sin()
    }

    /// The state's rate for servo setpoint `set` and stick `stick`; None if the mass matrix
    /// failed.
    pub fn rate(&self, s: &TankState, set: f64, stick: &Stick) -> Option<(TankState, FinState)> {
        let (q, qd) = Self::split(s);
        let pose = Pose::new(&self.chain, &q, &qd);
        let aux = self.aux(s);
        let (mut qext, fin) = self.loads.generalised(&self.chain, &pose, &aux);
        qext[3] += self.servo.torque(set - q[3], qd[3]);
        let mut ds = [0.0; NS];
        for (j, joint) in self.joints.iter().enumerate() {
            let (phi, rate, m) = (q[4 + j], qd[4 + j], s[MAXWELL + j]);
            qext[4 + j] -= joint.k_inf * phi + joint.k1 * (phi - m) + joint.c * rate;
            ds[MAXWELL + j] = (phi - m) / joint.relax_s;
        }
        let qdd = self
            .chain
            .accelerations(&pose, &qext, self.loads.mean_current())?;
        ds[..NQ].copy_from_slice(&qd);
        ds[NQ..2 * NQ].copy_from_slice(&qdd);
        let (wagner, sep) = self.loads.aux_rates(&aux, &fin);
        ds[WAGNER] = wagner[0];
        ds[WAGNER + 1] = wagner[1];
        ds[SEPARATION] = sep;
        ds[DOLLY] = aux.dolly[1];
        ds[PHASE] = std::f64::consts::TAU * stick.freq_hz;
        Some((ds, fin))
    }

    /// One RK4 step of `dt`; None if the state went non-finite or the mass matrix failed.
    pub fn step(&self, s: &TankState, set: f64, stick: &Stick, dt: f64) -> Option<TankState> {
        let add = |a: &TankState, k: &TankState, h: f64| -> TankState {
            std::array::from_fn(|i| a[i] + h * k[i])
        };
        let (k1, _) = self.rate(s, set, stick)?;
        let (k2, _) = self.rate(&add(s, &k1, 0.5 * dt), set, stick)?;
        let (k3, _) = self.rate(&add(s, &k2, 0.5 * dt), set, stick)?;
        let (k4, _) = self.rate(&add(s, &k3, dt), set, stick)?;
        let out: TankState =
            std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Link angles relative to the body: tail plate φ1 and fin core φ1 + φ2 + φ3 (rad).
    pub fn tail_angles(s: &TankState) -> (f64, f64) {
        (s[3], s[3] + s[4] + s[5])
    }

    /// The pose of a state.
    pub fn pose(&self, s: &TankState) -> Pose {
        let (q, qd) = Self::split(s);
        Pose::new(&self.chain, &q, &qd)
    }

    /// The dolly's i y (m).
    pub fn dolly(s: &TankState) -> f64 {
        s[DOLLY]
    }

    /// Total kinetic energy of links and water (J), for the tests' energy balance.
    pub fn kinetic_energy(&self, s: &TankState) -> f64 {
        let pose = self.pose(s);
        let mut e = 0.5 * self.chain.rotor_inertia * s[NQ + 3] * s[NQ + 3];
        for (k, l) in self.chain.links.iter().enumerate() {
            let g = pose.point(k, l.xi_g);
            let v = pose.to_link(k, pose.velocity(&pose.jacobian(k, g)));
            let w = pose.beta_dot[k];
            let [m11, m22, m26, m66] = l.added;
            e += 0.5 * (l.mass * (v[0] * v[0] + v[1] * v[1]) + l.inertia * w * w);
            e += 0.5 * (m11 * v[0] * v[0] + m22 * v[1] * v[1] + 2.0 * m26 * v[1] * w + m66 * w * w);
        }
        e
    }
}
