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
//! | [`ident`] | replay, Volterra identification, the coefficient fit |
//! | [`sweep`] | sweep files, running them, results and merging |
//! | [`optimize`] | design optimisation (CMA-ES, NSGA-II) on the batch runner, robust mode |
//! | [`report`] | plots, text and the output directories of each command |

pub mod design;
pub mod engine;
pub mod ident;
pub mod io;
pub mod model;
pub mod optimize;
pub mod report;
pub mod sweep;
pub mod track;
pub mod truth;
