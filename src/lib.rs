//! caudal: design, simulate and identify compliant thunniform swimmers.
//!
//! The physics is that of Wahab (2008), *A Framework for Design, Modeling, and Identification
//! of Compliant Biomimetic Swimmers* (S.M. thesis, MIT), chapter 3: [`model`]. A swimmer is
//! described by a [`design::Design`] (TOML), advanced by the one stepping loop of [`engine`]
//! (one instance, or a batch on the CPU or GPU), and its runs are read and written in the
//! swimmer-run/1 format of [`io::run`].
//!
//! From Rust, a design is loaded ([`design::load`], or [`design::Design::mcmastercarp`] for the
//! built-in prototype), edited by key ([`design::keys`]), lowered to a
//! [`model::swimmer::Swimmer`] and simulated ([`engine::simulate::simulate`]) or run as a batch
//! ([`engine::Backend::run`] on [`engine::Job`]s); recorded collections are fitted by
//! [`ident::fit::fit_collection`]. `examples/simulate.rs`, `examples/batch.rs` and
//! `examples/fit.rs` do each (`cargo run --release --example simulate`).
//!
//! Layers, each importing only from those above it in this list (checked by `tests/all/layers.rs`):
//!
//! | layer | job |
//! |---|---|
//! | [`model`] | the physics, one concept a file, and the state vector |
//! | [`io`] | file formats and atomic output directories |
//! | [`design`] | the design schema, validation, lowering to a swimmer, inspection, the key registry |
//! | [`engine`] | jobs, backends, the stepping loop with observers, metrics, CPU and GPU runners |
//! | [`track`] | vision, Savitzky-Golay, splines, marker tracking |
//! | [`truth`] | the tank: a richer swimmer, pilot and rig that writes runs to test against (not the model) |
//! | [`ident`] | replay, Volterra identification, the coefficient fit, the diagnosis |
//! | [`study`] | the method against the tank: the gap-bench's cases and scoring, catalog equivalents |
//! | [`sweep`] | sweep files, running them, results and merging |
//! | [`optimize`] | design optimisation (CMA-ES, NSGA-II) on the batch runner, robust mode |
//! | [`report`] | plots, heatmaps, overlays and the HTML and text a person reads |
//!
//! The command line (`caudal`, its argument parsing, progress and exit codes) is the binary's
//! own (`src/cli/`): the library parses no arguments, prints nothing, and returns typed errors.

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

pub use design::keys::key;
pub use design::{Design, DesignError, load as load_design};
pub use engine::simulate::{SimConfig, Summary, Trajectory, rest_state, simulate, summarize};
pub use engine::{Backend, BackendChoice, BatchConfig, Job};
pub use ident::diagnose::pipeline::{DiagnoseError, Fits, calibration_of, load_split};
pub use ident::fit::{FitError, FitRequest, fit_collection};
pub use io::run::Run;
pub use model::swimmer::{Inputs, Mode, State, Swimmer};

pub mod design;
pub mod engine;
pub mod ident;
pub mod io;
pub mod model;
pub mod optimize;
pub mod report;
pub mod study;
pub mod sweep;
pub mod track;
pub mod truth;
