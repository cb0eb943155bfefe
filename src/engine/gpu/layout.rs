//! The lowered per-instance layout shared with `shaders/step.wgsl`: every constant the step
//! needs, computed once from the f64 [`Swimmer`] and rounded to f32, and the state and metric
//! accumulators the kernel keeps. Declared once here as `#[repr(C)]` Pod structs; the WGSL
//! structs of the same names mirror them, and a test checks every member's offset with naga.

use crate::engine::metrics::Windows;
use crate::model::drag::DRAG_STATIONS;
use crate::model::swimmer::{Inputs, STATE_LEN, State, Swimmer};
use bytemuck::{Pod, Zeroable};

/// Per-instance constants (WGSL `Params`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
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
    /// Caudal fin: x, ½ρS, lift slope, AR, Oswald, C_D0.
    pub caudal: [f32; 6],
    /// Linear transmission: tail length, pitch/heave ratio, cos φ_T, sin φ_T, bias gain.
    pub transmission: [f32; 5],
    /// Pectoral fins present (1) or not (0).
    pub has_pectoral: u32,
    /// Pectoral fins: x, |y|, ½ρS/2, lift slope, AR, Oswald, plate C_D, C_D0.
    pub pectoral: [f32; 8],
    /// Commands: tail frequency (Hz), amplitude, bias, collective, differential (rad).
    pub inputs: [f32; 5],
    /// First step of the averaging window.
    pub window_start: u32,
    /// First step of the window before it.
    pub prev_start: u32,
    /// Steps between surge samples.
    pub sample_every: u32,
    /// The tail phase at step 0 (rad).
    pub phase0: f32,
    /// Tail cycles per step f·dt, rounded once from f64: the kernel takes the phase at step k
    /// as phase0 + 2π·fract(k·f·dt), the exact solution of φ̇ = 2πf, instead of summing
    /// increments (which in f32 drifts by up to ε·2π per step).
    pub cycles_per_step: f32,
    /// 0: the linear transmission; 1: a recorded fin motion (replay), whose phase state is
    /// the time since the first sample.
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
    /// Explicit padding to a multiple of 16 bytes (752).
    pub _padding: [u32; 3],
}

/// An instance's state (WGSL `InstanceState`): the 13 state values padded to 16.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuState {
    /// `[x, y, z, φ, θ, ψ, u, v, w, p, q, r, phase]`, then 3 unused.
    pub s: [f32; 16],
}

/// Metric accumulators (WGSL `Acc`), compensated (Kahan) sums as (sum, compensation) pairs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuAcc {
    /// Σu, Σu(previous window), Σ|(u,v)|, Σr, ΣP_T, ΣP_F, then the squared tracking errors of
    /// u, v, r, as (sum, compensation) pairs.
    pub sums: [f32; 18],
    /// max |α| (rad).
    pub max_alpha: f32,
    /// 0 while running; 1 + step index where it diverged.
    pub diverged_at: u32,
    /// 1 gimbal lock, 2 non-finite.
    pub diverged_kind: u32,
    /// Frames compared with the reference, per channel u, v, r.
    pub tracked: [u32; 3],
    /// Explicit padding to 96 bytes.
    pub _padding: [u32; 2],
}

/// The per-dispatch uniform (WGSL `Run`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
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
                f32s(&[
                    p.x_m,
                    p.y_m,
                    p.half_rho_s_each,
                    p.lift_slope_per_rad,
                    p.aspect_ratio,
                    p.oswald,
                    p.plate_cd,
                    p.cd0,
                ]),
            ),
            None => (0, [0.0; 8]),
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
            caudal: f32s(&[
                c.x_m,
                c.half_rho_s,
                c.lift_slope_per_rad,
                c.aspect_ratio,
                c.oswald,
                c.cd0,
            ]),
            transmission: f32s(&[
                t.tail_length_m,
                t.pitch_heave_ratio,
                t.pitch_phase_cos,
                t.pitch_phase_sin,
                t.pitch_bias_gain,
            ]),
            has_pectoral,
            pectoral,
            inputs: f32s(&[
                inputs.tail.freq_hz,
                inputs.tail.amp_rad,
                inputs.tail.bias_rad,
                inputs.pectoral.collective_rad,
                inputs.pectoral.differential_rad,
            ]),
            window_start: w.window_start as u32,
            prev_start: w.prev_start as u32,
            sample_every: w.sample_every as u32,
            // A recorded fin's phase is the time since its first sample: not wrapped.
            phase0: match sw.transmission {
                crate::model::caudal_fin::Transmission::Recorded(_) => phase0 as f32,
                _ => phase0.rem_euclid(std::f64::consts::TAU) as f32,
            },
            cycles_per_step: (inputs.tail.freq_hz * dt) as f32,
            transmission_kind: u32::from(matches!(
                sw.transmission,
                crate::model::caudal_fin::Transmission::Recorded(_)
            )),
            fin_offset: 0,
            fin_len: 0,
            fin_period: match &sw.transmission {
                crate::model::caudal_fin::Transmission::Recorded(r) => r.period_s as f32,
                _ => 0.0,
            },
            ref_offset: 0,
            ref_len: 0,
            ref_steps_per_frame: 1,
            _padding: [0; 3],
        }
    }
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
    pub fn to_state(&self) -> State {
        std::array::from_fn(|i| self.s[i] as f64)
    }
}

const _: () = assert!(STATE_LEN <= 16);
