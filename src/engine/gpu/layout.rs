//! The lowered per-instance layout shared with `shaders/step.wgsl`: every constant the step
//! needs, computed once from the f64 [`Swimmer`] and rounded to f32, and the state and metric
//! accumulators the kernel keeps.
//!
//! **One source of truth.** Each struct is declared once, here, through `gpu_struct!`, which
//! also emits its WGSL declaration (member names, types and order taken from the Rust
//! declaration); the kernel's constants and kind codes come from Rust constants too
//! ([`super::wgsl::prelude`]). The shader file has no struct or constant of its own, and
//! `tests/all/shaders.rs` checks every member's offset, nested ones included, against naga's
//! layout of the assembled module.

use crate::engine::metrics::Windows;
use crate::model::drag::DRAG_STATIONS;
use crate::model::swimmer::{Inputs, STATE_LEN, State, Swimmer};
use bytemuck::Zeroable;

/// One member of a shared struct: name, WGSL type, Rust offset and size (bytes).
pub type Member = (&'static str, &'static str, usize, usize);

/// Declares a `#[repr(C)]` Pod struct and its WGSL twin: `NAME::MEMBERS` lists each member's
/// name, WGSL type, offset and size, `NAME::wgsl()` is the WGSL declaration. Member types are
/// `f32`, `u32`, arrays of them (`[f32; N]` becomes `array<f32, N>`), or other such structs.
#[macro_export]
macro_rules! gpu_struct {
    ($(#[$m:meta])* pub struct $name:ident { $( $(#[$fm:meta])* pub $f:ident : $t:ty ),* $(,)? }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name { $( $(#[$fm])* pub $f: $t ),* }

        impl $name {
            /// Each member: name, WGSL type, offset, size.
            pub const MEMBERS: &'static [$crate::engine::gpu::layout::Member] = &[
                $( (
                    stringify!($f),
                    stringify!($t),
                    std::mem::offset_of!($name, $f),
                    std::mem::size_of::<$t>(),
                ) ),*
            ];

            /// The WGSL declaration.
            pub fn wgsl() -> String {
                $crate::engine::gpu::layout::wgsl_struct(stringify!($name), Self::MEMBERS)
            }
        }
    };
}

/// A WGSL struct declaration from its Rust members.
pub fn wgsl_struct(name: &str, members: &[Member]) -> String {
    let mut out = format!("// generated from Rust engine::gpu::layout::{name}\nstruct {name} {{\n");
    for (field, ty, _, size) in members {
        let t = ty.replace(' ', "");
        let wgsl = match t.strip_prefix('[') {
            // [f32; N] or [u32; N]: the element count from the size (N may be a constant).
            Some(inner) => {
                let elem = inner.split(';').next().unwrap_or("f32");
                format!("array<{elem}, {}>", size / 4)
            }
            None => t,
        };
        out.push_str(&format!("    {field}: {wgsl},\n"));
    }
    out.push_str("}\n");
    out
}

gpu_struct! {
    /// The caudal fin's constants (Rust: `model::caudal_fin::CaudalFin`).
    pub struct CaudalGpu {
        /// Body-frame x of the hydrodynamic centre (m).
        pub x_m: f32,
        /// ½ρS (kg/m).
        pub half_rho_s: f32,
        /// Finite-wing lift slope (per rad).
        pub lift_slope: f32,
        /// Aspect ratio.
        pub aspect_ratio: f32,
        /// Oswald factor.
        pub oswald: f32,
        /// Zero-lift drag coefficient.
        pub cd0: f32,
        /// Body-frame x of the tail plate's pivot (m).
        pub pivot_x_m: f32,
    }
}

gpu_struct! {
    /// The linear transmission (Rust: `model::caudal_fin::LinearTransmission`).
    pub struct TransmissionGpu {
        /// Tail length L_t (m).
        pub tail_length_m: f32,
        /// Pitch/heave ratio κ.
        pub pitch_heave_ratio: f32,
        /// cos of the pitch phase lead.
        pub pitch_phase_cos: f32,
        /// sin of the pitch phase lead.
        pub pitch_phase_sin: f32,
        /// Static fin pitch per unit tail plate bias.
        pub pitch_bias_gain: f32,
    }
}

gpu_struct! {
    /// The pectoral fin pair (Rust: `model::pectoral_fin::PectoralFins`).
    pub struct PectoralGpu {
        /// Body-frame x of each fin's hydrodynamic centre (m).
        pub x_m: f32,
        /// |y| of each fin's hydrodynamic centre (m).
        pub y_m: f32,
        /// ½ρS of one fin (kg/m).
        pub half_rho_s_each: f32,
        /// Lift slope (per rad).
        pub lift_slope: f32,
        /// Aspect ratio.
        pub aspect_ratio: f32,
        /// Oswald factor.
        pub oswald: f32,
        /// Flat-plate drag coefficient.
        pub plate_cd: f32,
        /// Zero-lift drag coefficient.
        pub cd0: f32,
    }
}

gpu_struct! {
    /// The commands (Rust: `model::swimmer::Inputs`).
    pub struct InputsGpu {
        /// Tail frequency (Hz).
        pub freq_hz: f32,
        /// Tail plate amplitude (rad).
        pub amp_rad: f32,
        /// Tail plate bias (rad).
        pub bias_rad: f32,
        /// Pectoral collective pitch (rad).
        pub collective_rad: f32,
        /// Pectoral differential pitch (rad).
        pub differential_rad: f32,
    }
}

gpu_struct! {
    /// A compensated (Kahan) sum: the sum and its running compensation.
    pub struct KahanSum {
        /// The sum.
        pub sum: f32,
        /// The compensation (the low-order part lost so far).
        pub comp: f32,
    }
}

impl KahanSum {
    /// The compensated value in f64.
    pub fn value(&self) -> f64 {
        self.sum as f64 - self.comp as f64
    }
}

gpu_struct! {
    /// The metric sums (Rust: `engine::metrics::Accumulator`), by name.
    pub struct SumsGpu {
        /// Σu over the window.
        pub u: KahanSum,
        /// Σu over the window before.
        pub u_prev: KahanSum,
        /// Σ|(u, v)| over the window.
        pub speed: KahanSum,
        /// Σr over the window.
        pub r: KahanSum,
        /// ΣP_T over the window.
        pub thrust_power: KahanSum,
        /// ΣP_F over the window.
        pub fin_power: KahanSum,
        /// Σ squared tracking error of u.
        pub track_u: KahanSum,
        /// Of v.
        pub track_v: KahanSum,
        /// Of r.
        pub track_r: KahanSum,
    }
}

gpu_struct! {
    /// The effect catalog's enabled terms (Rust: `model::effects::Effects` and the caudal
    /// fin's `Stall`); a term is on where its bit of `flags` is set.
    pub struct EffectsGpu {
        /// [`EFFECT_SKIN_FRICTION`] | [`EFFECT_SIDESLIP`] | [`EFFECT_PEDUNCLE`] |
        /// [`EFFECT_STALL`] | [`EFFECT_TETHER`] | [`EFFECT_WAVE`] | [`EFFECT_CURRENT`] |
        /// [`EFFECT_TAIL_INERTIA`] | [`EFFECT_REACTIVE`] | [`EFFECT_UNSTEADY`] |
        /// [`EFFECT_LARGE_ANGLE`] | [`EFFECT_FIN_ARC`].
        pub flags: u32,
        /// Skin friction ½ρS_wet(1 + k)·scale (kg/m).
        pub skin_k: f32,
        /// Skin friction l/ν (s/m).
        pub skin_l_over_nu: f32,
        /// Skin friction transition Reynolds number.
        pub skin_re_tr: f32,
        /// Skin friction Prandtl's A.
        pub skin_a: f32,
        /// Sideslip ½ρS_ref·C_Yβ (kg/m).
        pub side_k: f32,
        /// Sideslip centre of pressure x (m).
        pub side_x_cp: f32,
        /// Peduncle ½ρC_d·h_p·Δx per station (kg/m).
        pub ped_k: f32,
        /// Peduncle first station's x (m).
        pub ped_x0: f32,
        /// Peduncle station spacing Δx (m; stations at x0 − iΔx).
        pub ped_dx: f32,
        /// Stall: the separation weight's logistic centre α_c (rad).
        pub stall_centre: f32,
        /// Stall: the potential lift's share lost once fully separated, 1 − r.
        pub stall_loss: f32,
        /// Stall: the separation lag's 2/(τ·c̄) (1/m).
        pub stall_two_over_tc: f32,
        /// Tether stiffness (N/m).
        pub tether_k: f32,
        /// Tether damping (N·s/m).
        pub tether_c: f32,
        /// Tether anchor line x (m).
        pub tether_anchor: f32,
        /// Tether attachment body x (m).
        pub tether_attach: f32,
        /// Tether dolly lag (s).
        pub tether_lag: f32,
        /// Wave drag ½ρA·C_w (kg/m).
        pub wave_k: f32,
        /// Wave drag 2gh (m²/s²).
        pub wave_two_g_h: f32,
        /// Current along the tank's x (m/s).
        pub current_x: f32,
        /// Along its y (m/s).
        pub current_y: f32,
        /// Tail inertia m_t (kg).
        pub tail_mass: f32,
        /// Tail inertia: the fin's mass with its plate's added mass m_f (kg).
        pub tail_fin_mass: f32,
        /// Reactive thrust m_a (kg/m).
        pub reactive_ma: f32,
        /// Unsteady lift 2/(k·c̄) (1/m).
        pub unsteady_two_over_kc: f32,
        /// The caudal fin's large-angle law, its cross-flow normal force K_v.
        pub large_angle_k_v: f32,
        /// The caudal fin's arc (`caudal_fin.arc`), its radius L_t (m).
        pub fin_arc_radius: f32,
    }
}

/// [`EffectsGpu::flags`] bit of `skin_friction` (the bits are `model::effects::flags`, which
/// the effect catalog's descriptions name).
pub const EFFECT_SKIN_FRICTION: u32 = flags::SKIN_FRICTION;
/// Of `body_sideslip_lift`.
pub const EFFECT_SIDESLIP: u32 = flags::SIDESLIP;
/// Of `peduncle_drag`.
pub const EFFECT_PEDUNCLE: u32 = flags::PEDUNCLE;
/// Of `lift_stall`.
pub const EFFECT_STALL: u32 = flags::STALL;
/// Of `tether`.
pub const EFFECT_TETHER: u32 = flags::TETHER;
/// Of `wave_drag`.
pub const EFFECT_WAVE: u32 = flags::WAVE;
/// Of `ambient_current`.
pub const EFFECT_CURRENT: u32 = flags::CURRENT;
/// Of `tail_inertia`.
pub const EFFECT_TAIL_INERTIA: u32 = flags::TAIL_INERTIA;
/// Of `body_reactive_thrust`.
pub const EFFECT_REACTIVE: u32 = flags::REACTIVE;
/// Of `unsteady_lift`.
pub const EFFECT_UNSTEADY: u32 = flags::UNSTEADY;
/// Of the caudal fin's large-angle law (`[caudal_fin.large_angle]`, not a catalog effect).
pub const EFFECT_LARGE_ANGLE: u32 = flags::LARGE_ANGLE;
/// Of the caudal fin's arc (`caudal_fin.arc`, not a catalog effect).
pub const EFFECT_FIN_ARC: u32 = flags::FIN_ARC;
use crate::model::caudal_fin::FinLaw;
use crate::model::effects::flags;

gpu_struct! {
    /// Per-instance constants.
    pub struct Params {
        /// Inverse apparent mass matrix, row-major.
        pub m_inv: [f32; 36],
        /// Inverse of its surge-sway-yaw block, row-major.
        pub m_inv_planar: [f32; 9],
        /// Added-mass matrix, row-major (for the Kirchhoff terms).
        pub m_a: [f32; 36],
        /// Rigid-body inertia about O_b, row-major.
        pub inertia: [f32; 9],
        /// Mass (kg).
        pub mass: f32,
        /// Centre of mass (m).
        pub com: [f32; 3],
        /// Centre of buoyancy (m).
        pub cob: [f32; 3],
        /// Weight (N).
        pub weight: f32,
        /// Buoyancy (N).
        pub buoyancy: f32,
        /// Axial drag ½ρC_D A (kg/m).
        pub k_axial: f32,
        /// Drag stations x (m).
        pub drag_x: [f32; DRAG_STATIONS],
        /// Lateral drag per station (kg/m).
        pub k_lateral: [f32; DRAG_STATIONS],
        /// Vertical drag per station (kg/m).
        pub k_vertical: [f32; DRAG_STATIONS],
        /// The caudal fin.
        pub caudal: CaudalGpu,
        /// The linear transmission.
        pub transmission: TransmissionGpu,
        /// Pectoral fins present (1) or not (0).
        pub has_pectoral: u32,
        /// The pectoral fins.
        pub pectoral: PectoralGpu,
        /// The commands.
        pub inputs: InputsGpu,
        /// First step of the averaging window.
        pub window_start: u32,
        /// First step of the window before it.
        pub prev_start: u32,
        /// Steps between surge samples.
        pub sample_every: u32,
        /// The tail phase at step 0 (rad).
        pub phase0: f32,
        /// Tail cycles per step f·dt, rounded once from f64: the kernel takes the phase at step
        /// k as phase0 + 2π·fract(k·f·dt), the exact solution of φ̇ = 2πf, instead of summing
        /// increments (which in f32 drifts by up to ε·2π per step).
        pub cycles_per_step: f32,
        /// [`TRANSMISSION_LINEAR`] or [`TRANSMISSION_RECORDED`] (a recorded fin motion, whose
        /// phase state is the time since the first sample).
        pub transmission_kind: u32,
        /// Recorded fin: first sample's index in the fin buffer (pairs θ, h).
        pub fin_offset: u32,
        /// Recorded fin: number of samples.
        pub fin_len: u32,
        /// Recorded fin: sample period (s).
        pub fin_period: f32,
        /// Tracking reference: first frame's index in the reference buffer (triples u, v, r).
        pub ref_offset: u32,
        /// Tracking reference: frames (0 for none).
        pub ref_len: u32,
        /// Tracking reference: steps per frame.
        pub ref_steps_per_frame: u32,
        /// The effect catalog's terms.
        pub effects: EffectsGpu,
        /// Explicit padding, to end the struct at 864 bytes, a multiple of 16.
        pub _padding: [u32; 2],
    }
}

gpu_struct! {
    /// An instance's state: the 15 state values padded to 16.
    pub struct GpuState {
        /// `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, phase, x_α, σ_d]`, then 1 unused.
        pub s: [f32; 16],
    }
}

gpu_struct! {
    /// Metric accumulators, compensated sums by name.
    pub struct GpuAcc {
        /// The sums.
        pub sums: SumsGpu,
        /// max |α| (rad).
        pub max_alpha: f32,
        /// max |hinge moment| of the fin about the tail plate's pivot (N·m).
        pub max_hinge_moment: f32,
        /// 0 while running; 1 + step index where it diverged.
        pub diverged_at: u32,
        /// [`DIVERGED_GIMBAL_LOCK`] or [`DIVERGED_NON_FINITE`].
        pub diverged_kind: u32,
        /// Frames compared with the reference, per channel u, v, r.
        pub tracked: [u32; 3],
        /// Explicit padding to a multiple of 8 bytes (104).
        pub _padding: [u32; 1],
    }
}

gpu_struct! {
    /// The per-dispatch uniform.
    pub struct RunUniform {
        /// First step of this dispatch.
        pub k0: u32,
        /// One past its last step.
        pub k1: u32,
        /// Number of instances.
        pub n: u32,
        /// 0 six-DOF, 1 planar.
        pub planar: u32,
        /// RK4 step (s).
        pub dt: f32,
        /// Surge samples kept per instance.
        pub n_samples: u32,
        /// Explicit padding (uniform arrays would need a 16-byte stride, so two scalars).
        pub _padding0: u32,
        /// Explicit padding.
        pub _padding1: u32,
    }
}

/// `Params::transmission_kind` of the linear transmission.
pub const TRANSMISSION_LINEAR: u32 = 0;
/// `Params::transmission_kind` of a recorded fin motion.
pub const TRANSMISSION_RECORDED: u32 = 1;
/// `GpuAcc::diverged_kind`: |pitch| passed the limit.
pub const DIVERGED_GIMBAL_LOCK: u32 = 1;
/// `GpuAcc::diverged_kind`: the state became non-finite.
pub const DIVERGED_NON_FINITE: u32 = 2;
/// Invocations per workgroup.
pub const WORKGROUP_SIZE: u32 = 64;

/// Every shared struct's WGSL declaration, nested ones first.
pub fn wgsl_structs() -> String {
    [
        CaudalGpu::wgsl(),
        TransmissionGpu::wgsl(),
        PectoralGpu::wgsl(),
        InputsGpu::wgsl(),
        EffectsGpu::wgsl(),
        KahanSum::wgsl(),
        SumsGpu::wgsl(),
        Params::wgsl(),
        GpuState::wgsl(),
        GpuAcc::wgsl(),
        RunUniform::wgsl(),
    ]
    .join("\n")
}

fn f32s<const N: usize>(x: &[f64]) -> [f32; N] {
    std::array::from_fn(|i| x[i] as f32)
}

impl Params {
    /// Lowers one instance starting from tail phase `phase0` with RK4 step `dt`.
    pub fn lower(sw: &Swimmer, inputs: &Inputs, w: &Windows, phase0: f64, dt: f64) -> Self {
        let (m_inv, m_inv_p) = sw.inverse_mass_matrices();
        let flat6 =
            |m: &[[f64; 6]; 6]| -> [f32; 36] { std::array::from_fn(|k| m[k / 6][k % 6] as f32) };
        let flat3 =
            |m: &[[f64; 3]; 3]| -> [f32; 9] { std::array::from_fn(|k| m[k / 3][k % 3] as f32) };
        let c = &sw.caudal_fin;
        let t = match &sw.transmission {
            crate::model::caudal_fin::Transmission::Linear(t) => *t,
            // The GPU runner refuses these before lowering (GpuRunner::run).
            crate::model::caudal_fin::Transmission::Volterra(_)
            | crate::model::caudal_fin::Transmission::Recorded(_) => {
                crate::model::caudal_fin::LinearTransmission::new(f64::NAN, f64::NAN, 0.0, f64::NAN)
            }
        };
        let (has_pectoral, pectoral) = match &sw.pectoral_fins {
            Some(p) => (
                1,
                PectoralGpu {
                    x_m: p.x_m as f32,
                    y_m: p.y_m as f32,
                    half_rho_s_each: p.half_rho_s_each as f32,
                    lift_slope: p.lift_slope_per_rad as f32,
                    aspect_ratio: p.aspect_ratio as f32,
                    oswald: p.oswald as f32,
                    plate_cd: p.plate_cd as f32,
                    cd0: p.cd0 as f32,
                },
            ),
            None => (0, PectoralGpu::zeroed()),
        };
        Self {
            m_inv: flat6(&m_inv),
            m_inv_planar: flat3(&m_inv_p),
            m_a: flat6(&sw.added_mass.m),
            inertia: flat3(&sw.mass.inertia_kg_m2),
            mass: sw.mass.mass_kg as f32,
            com: f32s(&sw.mass.com_m),
            cob: f32s(&sw.hydrostatics.cob_m),
            weight: sw.hydrostatics.weight_n as f32,
            buoyancy: sw.hydrostatics.buoyancy_n as f32,
            k_axial: sw.body_drag.k_axial as f32,
            drag_x: f32s(&sw.body_drag.x),
            k_lateral: f32s(&sw.body_drag.k_lateral),
            k_vertical: f32s(&sw.body_drag.k_vertical),
            caudal: CaudalGpu {
                x_m: c.x_m as f32,
                half_rho_s: c.half_rho_s as f32,
                lift_slope: c.lift_slope_per_rad as f32,
                aspect_ratio: c.aspect_ratio as f32,
                oswald: c.oswald as f32,
                cd0: c.cd0 as f32,
                pivot_x_m: c.pivot_x_m as f32,
            },
            transmission: TransmissionGpu {
                tail_length_m: t.tail_length_m as f32,
                pitch_heave_ratio: t.pitch_heave_ratio as f32,
                pitch_phase_cos: t.pitch_phase_cos as f32,
                pitch_phase_sin: t.pitch_phase_sin as f32,
                pitch_bias_gain: t.pitch_bias_gain as f32,
            },
            has_pectoral,
            pectoral,
            inputs: InputsGpu {
                freq_hz: inputs.tail.freq_hz as f32,
                amp_rad: inputs.tail.amp_rad as f32,
                bias_rad: inputs.tail.bias_rad as f32,
                collective_rad: inputs.pectoral.collective_rad as f32,
                differential_rad: inputs.pectoral.differential_rad as f32,
            },
            window_start: w.window_start as u32,
            prev_start: w.prev_start as u32,
            sample_every: w.sample_every as u32,
            // A recorded fin's phase is the time since its first sample: not wrapped.
            phase0: match sw.transmission {
                crate::model::caudal_fin::Transmission::Recorded(_) => phase0 as f32,
                _ => phase0.rem_euclid(std::f64::consts::TAU) as f32,
            },
            cycles_per_step: (inputs.tail.freq_hz * dt) as f32,
            transmission_kind: match sw.transmission {
                crate::model::caudal_fin::Transmission::Recorded(_) => TRANSMISSION_RECORDED,
                _ => TRANSMISSION_LINEAR,
            },
            fin_offset: 0,
            fin_len: 0,
            fin_period: match &sw.transmission {
                crate::model::caudal_fin::Transmission::Recorded(r) => r.period_s as f32,
                _ => 0.0,
            },
            ref_offset: 0,
            ref_len: 0,
            ref_steps_per_frame: 1,
            effects: effects_gpu(sw),
            _padding: [0; 2],
        }
    }
}

/// The effect catalog's terms of `sw`, rounded to f32.
fn effects_gpu(sw: &crate::model::swimmer::Swimmer) -> EffectsGpu {
    let mut g = EffectsGpu::zeroed();
    let e = sw.effects();
    if let Some(s) = &e.skin_friction {
        g.flags |= EFFECT_SKIN_FRICTION;
        g.skin_k = s.k as f32;
        g.skin_l_over_nu = s.l_over_nu as f32;
        g.skin_re_tr = s.transition_re as f32;
        g.skin_a = s.a as f32;
    }
    if let Some(s) = &e.body_sideslip_lift {
        g.flags |= EFFECT_SIDESLIP;
        g.side_k = s.k as f32;
        g.side_x_cp = s.x_cp_m as f32;
    }
    if let Some(p) = &e.peduncle_drag {
        g.flags |= EFFECT_PEDUNCLE;
        g.ped_k = p.k as f32;
        g.ped_x0 = p.x[0] as f32;
        g.ped_dx = (p.x[0] - p.x[1]) as f32;
    }
    if let Some(t) = &e.tether {
        g.flags |= EFFECT_TETHER;
        g.tether_k = t.stiffness as f32;
        g.tether_c = t.damping as f32;
        g.tether_anchor = t.anchor_x_m as f32;
        g.tether_attach = t.attach_x_m as f32;
        g.tether_lag = t.dolly_lag_s as f32;
    }
    if let Some(w) = &e.wave_drag {
        g.flags |= EFFECT_WAVE;
        g.wave_k = w.k as f32;
        g.wave_two_g_h = w.two_g_h as f32;
    }
    if let Some(c) = &e.ambient_current {
        g.flags |= EFFECT_CURRENT;
        g.current_x = c.v[0] as f32;
        g.current_y = c.v[1] as f32;
    }
    if let Some(t) = &e.tail_inertia {
        g.flags |= EFFECT_TAIL_INERTIA;
        g.tail_mass = t.mass_kg as f32;
        g.tail_fin_mass = t.fin_mass_kg as f32;
    }
    if let Some(r) = &e.body_reactive_thrust {
        g.flags |= EFFECT_REACTIVE;
        g.reactive_ma = r.m_a as f32;
    }
    if let Some(u) = &sw.caudal_fin.unsteady {
        g.flags |= EFFECT_UNSTEADY;
        g.unsteady_two_over_kc = u.two_over_kc as f32;
    }
    if let Some(s) = &sw.caudal_fin.stall {
        g.flags |= EFFECT_STALL;
        g.stall_centre = s.centre as f32;
        g.stall_loss = s.loss as f32;
        g.stall_two_over_tc = s.two_over_tc as f32;
    }
    match &sw.caudal_fin.law {
        FinLaw::Linear => {}
        FinLaw::LargeAngle(l) => {
            g.flags |= EFFECT_LARGE_ANGLE;
            g.large_angle_k_v = l.k_v as f32;
        }
    }
    if let Some(a) = &sw.caudal_fin.arc {
        g.flags |= EFFECT_FIN_ARC;
        g.fin_arc_radius = a.radius_m as f32;
    }
    g
}

impl GpuState {
    /// From an f64 state.
    pub fn from_state(s: &State) -> Self {
        let mut out = [0.0f32; 16];
        for (o, v) in out.iter_mut().zip(s) {
            *o = *v as f32;
        }
        Self { s: out }
    }

    /// To an f64 state.
    pub fn to_state(self) -> State {
        std::array::from_fn(|i| self.s[i] as f64)
    }
}

const _: () = assert!(STATE_LEN <= 16);
