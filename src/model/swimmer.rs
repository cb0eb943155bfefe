//! The assembled swimmer (thesis section 3.8, eq. 3.56-3.61) and its 6-DOF equations of motion,
//! integrated by fixed-step RK4.
//!
//! Each load is a separate term with its own coefficients, summed in one place
//! ([`Swimmer::loads`]): hydrostatics (eq. 3.32), body drag (eq. 3.40), the caudal fin
//! (section 3.6) and the pectoral fins (section 3.7); the Coriolis terms of the rigid body
//! (eq. 3.14-3.21) and the Kirchhoff terms of the added mass (eq. 3.33-3.34) join them on the
//! right-hand side. The apparent mass matrix `M = M_RB + M_A` is inverted once, so the added
//! mass acts on the current acceleration (implicitly), never on the last step's:
//!
//! ```text
//! M·ν̇ = τ_hydrostatic + τ_drag + τ_caudal + τ_pectoral − C_RB(ν)ν − C_A(ν)ν
//! ⁱṙ = ᵇR_iᵀ·v      φ̇ = L⁻¹·ω (eq. 3.10)      phasė = 2π·f
//! ```
//!
//! **Planar mode** is the same model with heave, roll and pitch held (w = p = q = 0, z, φ, θ
//! fixed): the free rows (surge, sway, yaw) of the same equations, solved with the inverse of
//! the matching 3x3 block of M, as in the thesis' experiments.
//!
//! The state is `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, phase, x_α]` (see [`idx`]; x_α, the lagging half of the fin's effective angle, only under `unsteady_lift`).
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.2-3.8.

use super::added_mass::AddedMass;
use super::caudal_fin::{CaudalFin, FinLoad, FinMotion, TailCommand, Transmission};
use super::drag::BodyDrag;
use super::frames;
use super::hydrostatics::Hydrostatics;
use super::num::{Gather, Mask, Real};
use super::pectoral_fin::{PectoralCommand, PectoralFins, PectoralPitch};
use super::rigid_body::MassProperties;
use crate::model::effects::Effects;

pub use super::state::{Mode, STATE_LEN, State, idx};

/// The commands at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs<T = f64> {
    /// Tail command.
    pub tail: TailCommand<T>,
    /// Pectoral fin command.
    pub pectoral: PectoralCommand<T>,
}

crate::model::num::gather_fields!(Inputs { tail, pectoral });

/// Why a step could not be taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// |pitch| passed 85° (see [`frames`]).
    #[error("pitch passed ±85°, where the Euler-angle state and the model stop being valid")]
    GimbalLock,
    /// A state value became NaN or infinite.
    #[error("the state became non-finite (the simulation diverged)")]
    NonFinite,
}

/// Everything a step needs, computed once from the design.
#[derive(Debug, Clone, PartialEq)]
pub struct Swimmer<T = f64> {
    /// Rigid-body mass properties.
    pub mass: MassProperties<T>,
    /// Added mass.
    pub added_mass: AddedMass<T>,
    /// Weight and buoyancy.
    pub hydrostatics: Hydrostatics<T>,
    /// Body drag.
    pub body_drag: BodyDrag<T>,
    /// Caudal fin.
    pub caudal_fin: CaudalFin<T>,
    /// Tail plate to fin transmission.
    pub transmission: Transmission<T>,
    /// Pectoral fins, if the design has them.
    pub pectoral_fins: Option<PectoralFins<T>>,
    /// Body length (m), for BL/s and the Reynolds number.
    pub length_m: T,
    /// Kinematic viscosity (m²/s).
    pub nu_m2_s: T,
    /// The catalog's additive effects the design enables (none by default; set with
    /// [`Swimmer::set_effects`], read with [`Swimmer::effects`]).
    effects: Effects<T>,
    /// Whether any of them is on, cached: the thesis model's loads test this once.
    effects_on: bool,
    /// Whether the added-mass matrix has strip theory's pattern (the diagonal, (1,5) and (2,4)
    /// and their mirrors; every other entry zero), so the Kirchhoff terms skip the zero
    /// products. Set only when a SIMD pack is gathered, from the lanes' matrices as they are
    /// then; the scalar swimmer takes the dense products.
    added_mass_sparse: bool,
    m_inv: [[T; 6]; 6],
    m_inv_planar: [[T; 3]; 3],
}

/// Swimmers pack into lanes when they share a structure: the same optional terms (pectoral
/// fins, each effect, the fin's stall and lag) and transmission kind.
impl Gather for Swimmer {
    type Packed<V: Real> = Swimmer<V>;
    fn gather<V: Real>(items: &[&Self]) -> Option<Swimmer<V>> {
        macro_rules! g {
            ($f:ident) => {
                Gather::gather::<V>(&items.iter().map(|s| &s.$f).collect::<Vec<_>>())?
            };
        }
        Some(Swimmer {
            mass: g!(mass),
            added_mass: g!(added_mass),
            hydrostatics: g!(hydrostatics),
            body_drag: g!(body_drag),
            caudal_fin: g!(caudal_fin),
            transmission: g!(transmission),
            pectoral_fins: g!(pectoral_fins),
            length_m: g!(length_m),
            nu_m2_s: g!(nu_m2_s),
            effects: g!(effects),
            effects_on: items[0].effects_on,
            added_mass_sparse: items
                .iter()
                .all(|s| super::added_mass::has_strip_pattern(&s.added_mass.m)),
            m_inv: g!(m_inv),
            m_inv_planar: g!(m_inv_planar),
        })
    }
}

/// The loads of one evaluation, by term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads<T = f64> {
    /// The sum of all terms (right-hand side of M·ν̇).
    pub total: [T; 6],
    /// The caudal fin's load.
    pub fin: FinLoad<T>,
    /// The fin's motion.
    pub motion: FinMotion<T>,
}

impl<T: Real> Loads<T> {
    /// Lane `i`'s loads.
    #[inline]
    pub fn lane(&self, i: usize) -> Loads {
        Loads {
            total: super::num::lane_of(&self.total, i),
            fin: self.fin.lane(i),
            motion: self.motion.lane(i),
        }
    }
}

/// One RK4 step of every lane: the next state, the loads of the first stage, and where it
/// failed.
#[derive(Debug, Clone, Copy)]
pub struct Stepped<T: Real> {
    /// The state after the step (meaningless in a failed lane).
    pub next: [T; STATE_LEN],
    /// The loads at the step's start.
    pub loads: Loads<T>,
    /// Lanes whose pitch passed the limit in some stage.
    pub gimbal_lock: T::Mask,
    /// Lanes whose next state is not finite.
    pub non_finite: T::Mask,
}

/// The free rows in planar mode.
const PLANAR: [usize; 3] = [0, 1, 5];

impl Swimmer {
    /// Assembles the swimmer and inverts its apparent mass matrix; `None` if that matrix is
    /// not positive definite.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mass: MassProperties,
        added_mass: AddedMass,
        hydrostatics: Hydrostatics,
        body_drag: BodyDrag,
        caudal_fin: CaudalFin,
        transmission: Transmission,
        pectoral_fins: Option<PectoralFins>,
        length_m: f64,
        nu_m2_s: f64,
    ) -> Option<Self> {
        let m = apparent_mass(&mass, &added_mass);
        let full = nalgebra::SMatrix::<f64, 6, 6>::from_fn(|i, j| m[i][j]);
        // Symmetrise: M_RB and M_A are symmetric in exact arithmetic.
        let full = (full + full.transpose()) * 0.5;
        let chol = full.cholesky()?;
        let inv = chol.inverse();
        let planar = nalgebra::Matrix3::from_fn(|i, j| full[(PLANAR[i], PLANAR[j])]);
        let inv_p = planar.cholesky()?.inverse();
        Some(Self {
            mass,
            added_mass,
            hydrostatics,
            body_drag,
            caudal_fin,
            transmission,
            pectoral_fins,
            length_m,
            nu_m2_s,
            effects: Default::default(),
            effects_on: false,
            added_mass_sparse: false,
            m_inv: std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)])),
            m_inv_planar: std::array::from_fn(|i| std::array::from_fn(|j| inv_p[(i, j)])),
        })
    }

    /// Sets the catalog's additive effects.
    pub fn set_effects(&mut self, effects: Effects) {
        self.effects_on = effects.any();
        self.effects = effects;
    }

    /// The inverses of the apparent mass matrix and of its surge-sway-yaw block.
    pub fn inverse_mass_matrices(&self) -> ([[f64; 6]; 6], [[f64; 3]; 3]) {
        (self.m_inv, self.m_inv_planar)
    }

    /// The apparent mass matrix M_RB + M_A.
    pub fn apparent_mass(&self) -> [[f64; 6]; 6] {
        apparent_mass(&self.mass, &self.added_mass)
    }

    /// The time derivative of the state.
    #[inline]
    pub fn derivative(&self, s: &State, inp: &Inputs, mode: Mode) -> Result<State, StepError> {
        self.derivative_and_loads(s, inp, mode).map(|(d, _)| d)
    }

    /// The time derivative of the state and the loads it came from.
    #[inline]
    pub fn derivative_and_loads(
        &self,
        s: &State,
        inp: &Inputs,
        mode: Mode,
    ) -> Result<(State, Loads), StepError> {
        let (d, loads, locked) = self.derivative_lanes(s, inp, mode);
        if locked {
            Err(StepError::GimbalLock)
        } else {
            Ok((d, loads))
        }
    }

    /// One classical RK4 step of `dt` seconds with the inputs held over the step.
    #[inline]
    pub fn step_rk4(
        &self,
        s: &State,
        inp: &Inputs,
        mode: Mode,
        dt: f64,
    ) -> Result<State, StepError> {
        self.step_rk4_with_loads(s, inp, mode, dt).map(|(n, _)| n)
    }

    /// One RK4 step, also returning the loads at the step's start (its first stage), which
    /// the batch's power metrics use at no extra cost.
    #[inline]
    pub fn step_rk4_with_loads(
        &self,
        s: &State,
        inp: &Inputs,
        mode: Mode,
        dt: f64,
    ) -> Result<(State, Loads), StepError> {
        let st = self.rk4(s, inp, mode, dt);
        if st.gimbal_lock {
            Err(StepError::GimbalLock)
        } else if st.non_finite {
            Err(StepError::NonFinite)
        } else {
            Ok((st.next, st.loads))
        }
    }

    /// Kinetic energy of body and entrained fluid, ½νᵀ(M_RB + M_A)ν (J).
    pub fn kinetic_energy(&self, s: &State) -> f64 {
        let m = self.apparent_mass();
        let nu = &s[idx::U..idx::U + 6];
        let mut e = 0.0;
        for i in 0..6 {
            for j in 0..6 {
                e += nu[i] * m[i][j] * nu[j];
            }
        }
        0.5 * e
    }
}

/// The per-step physics, once, for any `Real`: `f64` is the reference, `Lanes`
/// the same lines on N instances at once.
impl<T: Real> Swimmer<T> {
    /// The catalog's additive effects.
    pub fn effects(&self) -> &Effects<T> {
        &self.effects
    }

    /// Every load term at state `s`, summed (eq. 3.56-3.61 with 3.14-3.15 and 3.33-3.34).
    #[inline(always)]
    pub fn loads(
        &self,
        s: &[T; STATE_LEN],
        inp: &Inputs<T>,
        mode: Mode,
        rot: &frames::Mat3<T>,
    ) -> Loads<T> {
        let motion = self.transmission.motion(&inp.tail, s[idx::PHASE]);
        let heading = match mode {
            Mode::Planar if self.effects_on => s[idx::PSI].sin_cos(),
            _ => (T::zero(), T::c(1.0)),
        };
        let pitch = self.pectoral_pitch(inp);
        self.loads_at(s, inp, mode, rot, motion, heading, pitch.as_ref())
    }

    /// The pectoral fins' pitch and its sines, where the swimmer has them: the command is
    /// held over a step, so [`Swimmer::rk4`] takes them once for its four evaluations.
    #[inline(always)]
    fn pectoral_pitch(&self, inp: &Inputs<T>) -> Option<PectoralPitch<T>> {
        self.pectoral_fins.as_ref().map(|_| inp.pectoral.pitch())
    }

    /// [`Swimmer::loads`] with the fin's motion at the state's tail phase given, in planar
    /// mode (sin ψ, cos ψ), which the effects' rotation takes (read only when one is on), and
    /// the pectoral fins' pitch ([`Swimmer::pectoral_pitch`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn loads_at(
        &self,
        s: &[T; STATE_LEN],
        inp: &Inputs<T>,
        mode: Mode,
        rot: &frames::Mat3<T>,
        motion: FinMotion<T>,
        (sp, cp): (T, T),
        pitch: Option<&PectoralPitch<T>>,
    ) -> Loads<T> {
        let (zero, one) = (T::zero(), T::c(1.0));
        let vg = [s[idx::U], s[idx::V], s[idx::W]];
        let w = [s[idx::P], s[idx::Q], s[idx::R]];
        // The catalog's terms: one test when none is on (the thesis model's fast path).
        let on = self.effects_on;
        // Planar mode passes no rotation: the effects that need one get yaw alone (φ = θ = 0).
        let yaw;
        let rot = match mode {
            Mode::Planar if on => {
                yaw = [[cp, sp, zero], [-sp, cp, zero], [zero, zero, one]];
                &yaw
            }
            _ => rot,
        };
        // The fluid's loads see the velocity relative to the water (ambient_current).
        let current = if on {
            self.effects.ambient_current.map(|c| c.in_body(rot))
        } else {
            None
        };
        let v = match current {
            Some(cb) => [vg[0] - cb[0], vg[1] - cb[1], vg[2] - cb[2]],
            None => vg,
        };
        let lagged = self.caudal_fin.unsteady.map(|_| s[idx::LAG]);
        let separated = self.caudal_fin.stall.map(|_| s[idx::SEP]);
        let fin = self
            .caudal_fin
            .load_at(v[0], v[1], w[2], &motion, lagged, separated);
        let mut total = match mode {
            Mode::Planar => {
                let [x, y, n] = self.body_drag.load_planar(v[0], v[1], w[2]);
                [x, y, zero, zero, zero, n]
            }
            Mode::SixDof => {
                let d = self.body_drag.load(v, w);
                let h = self.hydrostatics.load(rot);
                std::array::from_fn(|k| d[k] + h[k])
            }
        };
        total[0] += fin.fx;
        total[1] += fin.fy;
        total[5] += fin.n;
        if let Some(p) = &self.pectoral_fins {
            let l = match pitch {
                Some(pitch) => p.load_pitched(v, w, pitch),
                None => p.load(v, w, &inp.pectoral),
            };
            for k in 0..6 {
                total[k] += l[k];
            }
        }
        if on {
            let h_ddot = if self.effects.needs_heave_acceleration() {
                self.transmission
                    .heave_acceleration(&inp.tail, s[idx::PHASE])
            } else {
                zero
            };
            let e = self.effects.load(s[idx::X], v, vg, w, rot, &motion, h_ddot);
            for k in 0..6 {
                total[k] += e[k];
            }
        }
        if let Some(cb) = current {
            // −M_A·(ω × ᵇR_i·V, 0): the added mass follows the relative acceleration.
            let t = crate::model::effects::Current::turning(w, cb);
            let ma = &self.added_mass.m;
            for (j, tot) in total.iter_mut().enumerate() {
                *tot -= ma[j][0] * t[0] + ma[j][1] * t[1] + ma[j][2] * t[2];
            }
        }
        match mode {
            Mode::Planar => {
                // The same terms' free rows, without the products of held (zero) velocities;
                // the rigid body's at the ground velocity, the fluid's at the relative one.
                let c = self.mass.coriolis_planar(vg[0], vg[1], w[2]);
                let k = self.added_mass.kirchhoff_planar(v[0], v[1], w[2]);
                for (i, &row) in PLANAR.iter().enumerate() {
                    total[row] += k[i] - c[i];
                }
            }
            Mode::SixDof => {
                let c = self.mass.coriolis(vg, w);
                let k = if self.added_mass_sparse {
                    self.added_mass.kirchhoff_strip(v, w)
                } else {
                    self.added_mass.kirchhoff(v, w)
                };
                for j in 0..6 {
                    total[j] += k[j] - c[j];
                }
            }
        }
        Loads { total, fin, motion }
    }

    /// The time derivative of the state, the loads it came from, and the lanes whose pitch
    /// passed `frames::PITCH_LIMIT_RAD` (their derivative is meaningless).
    #[inline(always)]
    pub fn derivative_lanes(
        &self,
        s: &[T; STATE_LEN],
        inp: &Inputs<T>,
        mode: Mode,
    ) -> ([T; STATE_LEN], Loads<T>, T::Mask) {
        let motion = self.transmission.motion(&inp.tail, s[idx::PHASE]);
        let pitch = self.pectoral_pitch(inp);
        self.derivative_at(s, inp, mode, motion, pitch.as_ref())
    }

    /// [`Swimmer::derivative_lanes`] with the fin's motion at the state's tail phase and the
    /// pectoral fins' pitch given.
    #[inline(always)]
    fn derivative_at(
        &self,
        s: &[T; STATE_LEN],
        inp: &Inputs<T>,
        mode: Mode,
        motion: FinMotion<T>,
        pitch: Option<&PectoralPitch<T>>,
    ) -> ([T; STATE_LEN], Loads<T>, T::Mask) {
        let mut d = [T::zero(); STATE_LEN];
        d[idx::PHASE] = inp.tail.freq_hz * (2.0 * std::f64::consts::PI);
        // The fin's added states: Wagner's lagging half, and lift_stall's separated share,
        // whose rate comes with the fin's load (`CaudalFin::load_at`).
        let lag = |loads: &Loads<T>| {
            let f = &loads.fin;
            let lag = self
                .caudal_fin
                .unsteady
                .map_or(T::zero(), |u| u.rate(f.alpha, s[idx::LAG], f.speed));
            (lag, f.separation_rate)
        };
        match mode {
            Mode::Planar => {
                // The heading's sines, for the kinematics and the effects' rotation alike.
                let (sp, cp) = s[idx::PSI].sin_cos();
                let loads = self.loads_at(s, inp, mode, &identity(), motion, (sp, cp), pitch);
                let f = [loads.total[0], loads.total[1], loads.total[5]];
                for (i, &row) in PLANAR.iter().enumerate() {
                    let m = &self.m_inv_planar[i];
                    d[idx::U + row] = m[0] * f[0] + m[1] * f[1] + m[2] * f[2];
                }
                let (u, v) = (s[idx::U], s[idx::V]);
                d[idx::X] = u * cp - v * sp;
                d[idx::Y] = u * sp + v * cp;
                d[idx::PSI] = s[idx::R];
                (d[idx::LAG], d[idx::SEP]) = lag(&loads);
                (d, loads, T::Mask::splat(false))
            }
            Mode::SixDof => {
                let att = frames::Attitude::of(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
                let rot = frames::body_from_inertial_sc(&att);
                let loads = self.loads_at(s, inp, mode, &rot, motion, att.psi, pitch);
                for i in 0..6 {
                    let m = &self.m_inv[i];
                    let mut acc = m[0] * loads.total[0];
                    for (mj, tj) in m.iter().zip(&loads.total).skip(1) {
                        acc += *mj * *tj;
                    }
                    d[idx::U + i] = acc;
                }
                let p = frames::mul_transpose(&rot, [s[idx::U], s[idx::V], s[idx::W]]);
                d[idx::X..idx::X + 3].copy_from_slice(&p);
                let (e, locked) = frames::euler_rates_sc(
                    s[idx::THETA],
                    att.phi,
                    att.theta,
                    [s[idx::P], s[idx::Q], s[idx::R]],
                );
                d[idx::PHI..idx::PHI + 3].copy_from_slice(&e);
                (d[idx::LAG], d[idx::SEP]) = lag(&loads);
                (d, loads, locked)
            }
        }
    }

    /// One classical RK4 step of `dt` seconds with the inputs held over the step, in every
    /// lane.
    #[inline(always)]
    pub fn rk4(&self, s: &[T; STATE_LEN], inp: &Inputs<T>, mode: Mode, dt: f64) -> Stepped<T> {
        // The inputs are held over the step: the pectoral fins' pitch sines are taken once.
        let pitch = self.pectoral_pitch(inp);
        let pitch = pitch.as_ref();
        let start = self.transmission.motion(&inp.tail, s[idx::PHASE]);
        let (k1, loads, g1) = self.derivative_at(s, inp, mode, start, pitch);
        let s2 = axpy(s, 0.5 * dt, &k1);
        // The tail phase advances at the commanded rate whatever the state, so the two
        // midpoint stages share it exactly (the same sum of the same numbers) and the fin's
        // motion there.
        let mid = self.transmission.motion(&inp.tail, s2[idx::PHASE]);
        let (k2, _, g2) = self.derivative_at(&s2, inp, mode, mid, pitch);
        let (k3, _, g3) = self.derivative_at(&axpy(s, 0.5 * dt, &k2), inp, mode, mid, pitch);
        let s4 = axpy(s, dt, &k3);
        let end = self.transmission.motion(&inp.tail, s4[idx::PHASE]);
        let (k4, _, g4) = self.derivative_at(&s4, inp, mode, end, pitch);
        let h6 = dt / 6.0;
        let mut next = *s;
        let mut bad = T::Mask::splat(false);
        for i in 0..STATE_LEN {
            next[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * h6;
            bad = bad | !next[i].is_finite();
        }
        Stepped {
            next,
            loads,
            gimbal_lock: g1 | g2 | g3 | g4,
            non_finite: bad,
        }
    }
}

#[inline(always)]
fn identity<T: Real>() -> frames::Mat3<T> {
    let (z, o) = (T::zero(), T::c(1.0));
    [[o, z, z], [z, o, z], [z, z, o]]
}

fn apparent_mass(mass: &MassProperties, added: &AddedMass) -> [[f64; 6]; 6] {
    let rb = mass.mass_matrix();
    std::array::from_fn(|i| std::array::from_fn(|j| rb[i][j] + added.m[i][j]))
}

#[inline(always)]
fn axpy<T: Real>(s: &[T; STATE_LEN], h: f64, k: &[T; STATE_LEN]) -> [T; STATE_LEN] {
    std::array::from_fn(|i| s[i] + k[i] * h)
}
