//! The kernel's source as compiled: a prelude generated from Rust (the constants and kind codes,
//! and every shared struct's declaration from [`super::layout`]) followed by
//! `shaders/step.wgsl`, which declares neither.

use super::layout::{
    DIVERGED_GIMBAL_LOCK, DIVERGED_NON_FINITE, EFFECT_CURRENT, EFFECT_FIN_ARC, EFFECT_LARGE_ANGLE,
    EFFECT_PEDUNCLE, EFFECT_REACTIVE, EFFECT_SIDESLIP, EFFECT_SKIN_FRICTION, EFFECT_STALL,
    EFFECT_TAIL_INERTIA, EFFECT_TETHER, EFFECT_UNSTEADY, EFFECT_WAVE, TRANSMISSION_LINEAR,
    TRANSMISSION_RECORDED, WORKGROUP_SIZE, wgsl_structs,
};
use crate::model::caudal_fin::{STALL_SHARPNESS, WAGNER_INSTANT};
use crate::model::drag::DRAG_STATIONS;
use crate::model::effects::peduncle::PEDUNCLE_STATIONS;
use crate::model::frames::PITCH_LIMIT_RAD;
use crate::model::swimmer::{STATE_LEN, idx};

/// Which kernel a batch runs: every instance's effects off, or some instance's on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The thesis model alone: the catalog's branches compiled out (`EFFECTS_MASK` 0) and only
    /// the base state's first [`idx::LAG`] entries integrated, as the CPU step skips the
    /// catalog behind its one cached flag. For a batch in which no instance's flag word is
    /// set.
    Lean,
    /// Every term, the catalog's behind each instance's flags.
    Full,
}

/// The constants and structs the kernel shares with Rust, as WGSL, for the full kernel.
pub fn prelude() -> String {
    prelude_for(Kernel::Full)
}

/// The prelude of `kernel`: the lean one masks every effect flag to 0 (so the driver folds the
/// catalog's branches away) and integrates only the base state.
pub fn prelude_for(kernel: Kernel) -> String {
    let (mask, active) = match kernel {
        Kernel::Lean => (0u32, idx::LAG),
        Kernel::Full => (u32::MAX, STATE_LEN),
    };
    format!(
        "// Generated from Rust by engine::gpu::wgsl::prelude; do not edit.\n\
         const N_STATIONS: u32 = {DRAG_STATIONS}u;\n\
         const STATE_LEN: u32 = {STATE_LEN}u;\n\
         const STATE_ACTIVE: u32 = {active}u;\n\
         const EFFECTS_MASK: u32 = {mask}u;\n\
         const PITCH_LIMIT: f32 = {PITCH_LIMIT_RAD:?};\n\
         const WORKGROUP_SIZE: u32 = {WORKGROUP_SIZE}u;\n\
         const TRANSMISSION_LINEAR: u32 = {TRANSMISSION_LINEAR}u;\n\
         const TRANSMISSION_RECORDED: u32 = {TRANSMISSION_RECORDED}u;\n\
         const DIVERGED_GIMBAL_LOCK: u32 = {DIVERGED_GIMBAL_LOCK}u;\n\
         const DIVERGED_NON_FINITE: u32 = {DIVERGED_NON_FINITE}u;\n\
         const EFFECT_SKIN_FRICTION: u32 = {EFFECT_SKIN_FRICTION}u;\n\
         const EFFECT_SIDESLIP: u32 = {EFFECT_SIDESLIP}u;\n\
         const EFFECT_PEDUNCLE: u32 = {EFFECT_PEDUNCLE}u;\n\
         const EFFECT_STALL: u32 = {EFFECT_STALL}u;\n\
         const EFFECT_TETHER: u32 = {EFFECT_TETHER}u;\n\
         const EFFECT_WAVE: u32 = {EFFECT_WAVE}u;\n\
         const EFFECT_CURRENT: u32 = {EFFECT_CURRENT}u;\n\
         const EFFECT_TAIL_INERTIA: u32 = {EFFECT_TAIL_INERTIA}u;\n\
         const EFFECT_REACTIVE: u32 = {EFFECT_REACTIVE}u;\n\
         const EFFECT_UNSTEADY: u32 = {EFFECT_UNSTEADY}u;\n\
         const EFFECT_LARGE_ANGLE: u32 = {EFFECT_LARGE_ANGLE}u;\n\
         const EFFECT_FIN_ARC: u32 = {EFFECT_FIN_ARC}u;\n\
         const PEDUNCLE_STATIONS: u32 = {PEDUNCLE_STATIONS}u;\n\
         const STALL_SHARPNESS: f32 = {STALL_SHARPNESS:?};\n\
         const WAGNER_INSTANT: f32 = {WAGNER_INSTANT:?};\n\n{}",
        wgsl_structs()
    )
}

/// The whole kernel: the prelude, then `shaders/step.wgsl` (the full kernel).
pub fn source() -> String {
    source_for(Kernel::Full)
}

/// The whole of `kernel`.
pub fn source_for(kernel: Kernel) -> String {
    format!("{}\n{}", prelude_for(kernel), super::STEP_WGSL)
}

/// The kernel with the function probe (`shaders/probe.wgsl`) after it, for the
/// function-by-function tests ([`super::GpuRunner::probe`]).
pub fn probe_source() -> String {
    format!("{}\n{}", source(), super::PROBE_WGSL)
}
