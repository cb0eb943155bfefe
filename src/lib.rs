//! caudal: design, simulate and identify compliant thunniform swimmers.
//!
//! The physics is that of Wahab (2008), *A Framework for Design, Modeling, and Identification
//! of Compliant Biomimetic Swimmers* (S.M. thesis, MIT), chapter 3. A swimmer is described by
//! a [`Design`] (TOML), lowered to a [`Swimmer`], advanced by one stepping loop (one instance,
//! or a batch on the CPU or GPU), and its runs are read and written in the swimmer-run/1
//! format ([`Run`]).
//!
//! From Rust, a design is loaded ([`load_design`], or [`Design::mcmastercarp`] for the built-in
//! prototype), edited by key ([`key`]), lowered ([`Design::swimmer`]) and simulated
//! ([`simulate`], [`summarize`]) or run as a batch ([`Backend::run`] on [`Job`]s, a sweep file's
//! instances by [`run_sweep`], a whole sweep in checkpointed chunks by [`execute_sweep`]); a
//! recorded collection is fitted by [`fit_collection`] and diagnosed by [`diagnose_collection`]; [`tank_runs`] records runs in caudal's independent tank model.
//! `examples/simulate.rs`, `examples/batch.rs` and `examples/fit.rs` do each
//! (`cargo run --release --example simulate`).
//!
//! **This face is the library's API.** Taken without default features (`caudal = { version =
//! "0.1", default-features = false }`), the crate is these names alone, with none of the command
//! line's dependencies. The `internals` feature (on by default, with the `cli` feature that
//! builds the `caudal` binary) makes the layers beneath it public modules, for the command
//! line, the Python package, the tests and the benchmarks; they carry no promise of stability.
//! The layers, each importing only from those above it (checked by `tests/all/layers.rs`):
//!
//! | layer | job |
//! |---|---|
//! | `model` | the physics, one concept a file, and the state vector |
//! | `io` | file formats and atomic output directories |
//! | `design` | the design schema, validation, lowering to a swimmer, inspection, the key registry |
//! | `engine` | jobs, backends, the stepping loop with observers, metrics, CPU and GPU runners |
//! | `track` | vision, Savitzky-Golay, splines, marker tracking |
//! | `truth` | the tank: a richer swimmer, pilot and rig that writes runs to test against (not the model) |
//! | `ident` | replay, Volterra identification, the coefficient fit, the diagnosis |
//! | `study` | the method against the tank: the gap-bench's cases and scoring, catalog equivalents |
//! | `sweep` | sweep files, running them, results and merging |
//! | `optimize` | design optimisation (CMA-ES, NSGA-II) on the batch runner, robust mode |
//! | `report` | plots, heatmaps, overlays and the HTML and text a person reads |
//!
//! The command line (`caudal`, its argument parsing, progress and exit codes) is the binary's
//! own (`src/cli/`): the library parses no arguments, prints nothing, and returns typed errors.
//!
//! The names most programs need are re-exported here:
//!
//! ```
//! use caudal::{Design, Mode, SimConfig, rest_state, simulate, summarize};
//!
//! // The built-in prototype with a larger fin, set through the design-key registry.
//! let mut design = Design::mcmastercarp();
//! caudal::key("caudal_fin.aspect_ratio")?.set(&mut design, 9.0)?;
//! design.validate(std::path::Path::new("<doctest>"))?;
//! let swimmer = design.swimmer();
//! let cfg = SimConfig {
//!     duration_s: 4.0,
//!     dt_s: 0.002,
//!     frame_rate_hz: 30.0,
//!     mode: Mode::Planar,
//!     inputs: design.default_inputs(),
//!     initial: rest_state(),
//! };
//! let trajectory = simulate(&swimmer, &cfg);
//! assert!(trajectory.failure.is_none());
//! // From rest, the tail's thrust sets the swimmer moving forward.
//! let s = summarize(&design, &swimmer, &cfg, &trajectory);
//! assert!(s.failure.is_none() && s.mean_speed_m_s > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]
// Without `internals` the layers are private and only what the face reaches is used: the
// command line's own helpers are unreachable by design there, not dead.
#![cfg_attr(not(feature = "internals"), allow(dead_code, unused_imports))]

// Designs: loading, the built-in prototype, keys.
pub use design::keys::{Key, key};
pub use design::{Design, DesignError, load as load_design};
// One swimmer, simulated.
pub use engine::simulate::{
    SimConfig, SimRequest, Summary, Trajectory, rest_state, simulate, summarize, summary_of,
};
pub use model::swimmer::{Inputs, Mode, State, Swimmer};
// Batches and sweeps.
pub use engine::simd::Precision;
pub use engine::{Backend, BackendChoice, BackendError, BatchConfig, Job, Outcome};
pub use sweep::{Column, METRIC_COLUMNS, Row, Sweep, SweepError, run as run_sweep, run_designs};
pub use sweep::{
    Event as SweepEvent, Finished as SweepFinished, Settings as SweepSettings,
    execute::execute as execute_sweep,
};
// Recorded runs (swimmer-run/1) and the tank's truth generator.
pub use io::run::{Kinematics, Run, RunError, collection as run_collection};
pub use truth::{Case as TankCase, GenerateError, generate as tank_runs};
// Fitting and diagnosing.
pub use ident::diagnose::pipeline::{
    DiagnoseError, DiagnoseOutcome, DiagnoseRequest, Fits, calibration_of, diagnose_collection,
    load_split,
};
pub use ident::fit::{
    DEFAULT_FREE, FIT_SCHEMA, FitError, FitOutcome, FitReport, FitRequest, fit_collection,
};
pub use ident::replay::Drive;

/// The layers: public modules with the `internals` feature (on by default, with the command
/// line), private behind the re-exports above without it.
macro_rules! layers {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {$(
        $(#[$doc])*
        #[cfg(feature = "internals")]
        pub mod $name;
        #[cfg(not(feature = "internals"))]
        mod $name;
    )*};
}

layers!(
    design, engine, ident, io, model, optimize, report, study, sweep, track, truth
);
