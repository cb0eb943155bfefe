//! The frozen discrepancy δ's library: physics-shaped functions of the recorded state and
//! tail kinematics, each a candidate term of what the calibrated model still misses on an
//! effect-free collection, in the weak form of [`crate::ident::weak`].
//!
//! Port-starboard mirror symmetry (y → −y: v, r, ψ, h, θ change sign, u does not) makes the
//! surge row X even in the odd quantities and the sway and yaw rows Y, N odd, so a turn one way
//! informs the other: X takes [`EVEN`], Y and N take [`ODD`]. A term marked *rate* enters as
//! the weak form of its time derivative, −∫φ̇·g dt (an added-mass or recoil term without a
//! second derivative of noisy data).
//!
//! | term | rows | what it stands for |
//! |---|---|---|
//! | d(u)/dt | X | surge inertia (added mass) |
//! | u, u\|u\| | X | linear and quadratic axial drag |
//! | v², r², v·r | X | Munk and Coriolis products of the apparent masses |
//! | θ², ḣ², θ·ḣ, u·θ², u²·θ², u·θ·ḣ | X | the fin's thrust and induced drag from its pitch and heave (the quasi-steady lift ∝ u²·(θ − ḣ/u) tilted by ḣ/u, and its square) |
//! | θ̇·ḣ, θ̇² | X | the fin's reactive (added-mass) thrust |
//! | d(v)/dt, d(r)/dt | Y, N | sway and yaw inertia |
//! | v, r, v\|v\|, r\|r\|, u·v, u·r | Y, N | cross-flow drags, Munk moment, sideslip lift |
//! | θ, θ̇, ḣ, d(ḣ)/dt | Y, N | the fin's quasi-static and reactive (added-mass) loads |
//! | u·θ, u·ḣ, u²·θ, ḣ\|ḣ\| | Y, N | the fin's circulatory lift and cross-flow drag |
//! | u·θ̇, d(u·θ)/dt | Y, N | the fin's reactive load convected by the flow (Lighthill's (∂/∂t + u ∂/∂x) of ḣ − u·θ) |
//!
//! θ and h are the tracked caudal fin's pitch and heave (θ_CF, h_CF), their rates the
//! recording's differentiating filter's.

/// The per-frame quantities the library reads, for one recording.
pub struct Kin {
    /// u, v, r (m/s, rad/s).
    pub u: Vec<f64>,
    /// Sway.
    pub v: Vec<f64>,
    /// Yaw rate.
    pub r: Vec<f64>,
    /// Fin pitch θ_CF (rad).
    pub th: Vec<f64>,
    /// Fin heave h_CF (m).
    pub h: Vec<f64>,
    /// θ̇ (rad/s).
    pub thd: Vec<f64>,
    /// ḣ (m/s).
    pub hd: Vec<f64>,
}

impl Kin {
    /// From a recording.
    pub fn of(rec: &crate::ident::replay::Recording) -> Self {
        let d = |x: &[f64]| crate::track::savgol::DIFFERENTIATE.apply(x, 1, rec.period_s);
        Self {
            u: rec.vel[0].clone(),
            v: rec.vel[1].clone(),
            r: rec.vel[2].clone(),
            th: rec.tail[2].clone(),
            h: rec.tail[3].clone(),
            thd: d(&rec.tail[2]),
            hd: d(&rec.tail[3]),
        }
    }

    /// The envelope's quantities at frame `k`, in [`ENVELOPE`]'s order.
    pub fn envelope_at(&self, k: usize) -> [f64; 7] {
        [
            self.u[k],
            self.v[k],
            self.r[k],
            self.th[k],
            self.h[k],
            self.thd[k],
            self.hd[k],
        ]
    }
}

/// The quantities whose calibration range is kept as the discrepancy's envelope.
pub const ENVELOPE: [&str; 7] = ["u", "v", "r", "theta", "h", "theta_dot", "h_dot"];

/// A library term.
pub struct Term {
    /// Its name.
    pub name: &'static str,
    /// Whether it enters as the weak form of its derivative.
    pub rate: bool,
    /// Its value at a frame.
    pub f: fn(&Kin, usize) -> f64,
}

macro_rules! term {
    ($name:expr, $rate:expr, |$k:ident, $i:ident| $e:expr) => {
        Term {
            name: $name,
            rate: $rate,
            f: |$k: &Kin, $i: usize| $e,
        }
    };
}

/// The surge row's terms (even under the mirror).
pub const EVEN: [Term; 14] = [
    term!("d(u)/dt", true, |k, i| k.u[i]),
    term!("u", false, |k, i| k.u[i]),
    term!("u|u|", false, |k, i| k.u[i] * k.u[i].abs()),
    term!("v^2", false, |k, i| k.v[i] * k.v[i]),
    term!("r^2", false, |k, i| k.r[i] * k.r[i]),
    term!("v*r", false, |k, i| k.v[i] * k.r[i]),
    term!("theta^2", false, |k, i| k.th[i] * k.th[i]),
    term!("hdot^2", false, |k, i| k.hd[i] * k.hd[i]),
    term!("theta*hdot", false, |k, i| k.th[i] * k.hd[i]),
    term!("u*theta^2", false, |k, i| k.u[i] * k.th[i] * k.th[i]),
    term!("u^2*theta^2", false, |k, i| k.u[i]
        * k.u[i]
        * k.th[i]
        * k.th[i]),
    term!("u*theta*hdot", false, |k, i| k.u[i] * k.th[i] * k.hd[i]),
    term!("thetadot*hdot", false, |k, i| k.thd[i] * k.hd[i]),
    term!("thetadot^2", false, |k, i| k.thd[i] * k.thd[i]),
];

/// The sway and yaw rows' terms (odd under the mirror).
pub const ODD: [Term; 18] = [
    term!("d(v)/dt", true, |k, i| k.v[i]),
    term!("d(r)/dt", true, |k, i| k.r[i]),
    term!("v", false, |k, i| k.v[i]),
    term!("r", false, |k, i| k.r[i]),
    term!("v|v|", false, |k, i| k.v[i] * k.v[i].abs()),
    term!("r|r|", false, |k, i| k.r[i] * k.r[i].abs()),
    term!("u*v", false, |k, i| k.u[i] * k.v[i]),
    term!("u*r", false, |k, i| k.u[i] * k.r[i]),
    term!("theta", false, |k, i| k.th[i]),
    term!("theta_dot", false, |k, i| k.thd[i]),
    term!("hdot", false, |k, i| k.hd[i]),
    term!("d(hdot)/dt", true, |k, i| k.hd[i]),
    term!("u*theta", false, |k, i| k.u[i] * k.th[i]),
    term!("u*hdot", false, |k, i| k.u[i] * k.hd[i]),
    term!("u^2*theta", false, |k, i| k.u[i] * k.u[i] * k.th[i]),
    term!("hdot|hdot|", false, |k, i| k.hd[i] * k.hd[i].abs()),
    term!("u*theta_dot", false, |k, i| k.u[i] * k.thd[i]),
    term!("d(u*theta)/dt", true, |k, i| k.u[i] * k.th[i]),
];

/// The terms of force row `c` (0 X, 1 Y, 2 N).
pub fn terms(c: usize) -> &'static [Term] {
    if c == 0 { &EVEN } else { &ODD }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mirror y → −y flips v, r, θ, h and their rates; X's terms must not change, Y's and
    /// N's must change sign.
    #[test]
    fn the_library_respects_the_mirror_symmetry() {
        let k = Kin {
            u: vec![0.13],
            v: vec![0.021],
            r: vec![-0.31],
            th: vec![0.2],
            h: vec![-0.011],
            thd: vec![1.3],
            hd: vec![0.07],
        };
        let m = Kin {
            u: vec![0.13],
            v: vec![-0.021],
            r: vec![0.31],
            th: vec![-0.2],
            h: vec![0.011],
            thd: vec![-1.3],
            hd: vec![-0.07],
        };
        for t in &EVEN {
            assert_eq!((t.f)(&k, 0), (t.f)(&m, 0), "{}", t.name);
        }
        for t in &ODD {
            assert_eq!((t.f)(&k, 0), -(t.f)(&m, 0), "{}", t.name);
            assert!((t.f)(&k, 0) != 0.0, "{}", t.name);
        }
    }
}
