//! caudal: design, simulate and identify compliant thunniform swimmers.
//!
//! The physics is that of Wahab (2008), *A Framework for Design, Modeling, and Identification
//! of Compliant Biomimetic Swimmers* (S.M. thesis, MIT), chapter 3: [`model`]. A swimmer is
//! described by a [`design::Design`] (TOML), simulated by [`simulate`], and its runs are
//! written in the swimmer-run/1 format of [`data::run`].

pub mod batch;
pub mod data;
pub mod design;
pub mod model;
pub mod plot;
pub mod simulate;
pub mod sweep;
