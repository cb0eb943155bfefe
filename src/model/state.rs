//! The state vector `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, phase, x_α]`, its indices, and which
//! degrees of freedom are free. x_α, the lagging half of the caudal fin's effective angle of
//! attack α_e = α/2 + x_α, is a state only under the `unsteady_lift` effect (it stays 0
//! otherwise).

/// Indices into the state vector.
pub mod idx {
    /// Inertial x (m).
    pub const X: usize = 0;
    /// Inertial y (m).
    pub const Y: usize = 1;
    /// Inertial z (m, down).
    pub const Z: usize = 2;
    /// Roll φ (rad).
    pub const PHI: usize = 3;
    /// Pitch θ (rad).
    pub const THETA: usize = 4;
    /// Heading ψ (rad).
    pub const PSI: usize = 5;
    /// Surge u (m/s).
    pub const U: usize = 6;
    /// Sway v (m/s).
    pub const V: usize = 7;
    /// Heave w (m/s).
    pub const W: usize = 8;
    /// Roll rate p (rad/s).
    pub const P: usize = 9;
    /// Pitch rate q (rad/s).
    pub const Q: usize = 10;
    /// Yaw rate r (rad/s).
    pub const R: usize = 11;
    /// Tail phase φ_tail (rad).
    pub const PHASE: usize = 12;
    /// The lagging half x of the caudal fin's effective angle of attack α_e = α/2 + x (rad),
    /// under `unsteady_lift` (`Unsteady`).
    pub const LAG: usize = 13;
    /// The caudal fin's separated share σ_d under `lift_stall` (`Stall`), 0 attached to 1
    /// fully separated.
    pub const SEP: usize = 14;
}

/// Length of the state vector.
pub const STATE_LEN: usize = 15;

/// The state `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, phase, x_α, σ_d]`.
pub type State = [f64; STATE_LEN];

/// Which degrees of freedom are free; written `6dof` or `planar` in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// All six.
    #[default]
    #[serde(rename = "6dof")]
    SixDof,
    /// Surge, sway and yaw; heave, roll and pitch held.
    #[serde(rename = "planar")]
    Planar,
}

impl Mode {
    /// `6dof` or `planar`, as in files.
    pub fn name(self) -> &'static str {
        match self {
            Mode::SixDof => "6dof",
            Mode::Planar => "planar",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
