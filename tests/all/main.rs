//! The integration tests, one binary: each module is one subject (the physics, the batch
//! runners, the GPU kernels, parsing, tracking, fitting, diagnosis, ...). `common` holds the
//! fixtures they make for themselves.

mod batch;
mod cli;
mod common;
mod design_errors;
mod diagnose;
mod effects;
mod fit;
mod gap_bench;
mod gpu_agreement;
mod gpu_functions;
mod layers;
mod optimize;
mod parsers;
mod peers;
mod physics;
mod properties;
mod run_format;
mod safety;
mod shaders;
mod simd;
mod sweep;
mod sweep_resume;
mod tracking;
mod truth;
mod truth_forms;
mod truth_recovery;
mod volterra;
