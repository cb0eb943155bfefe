//! Identification from recorded runs: replay in the model, the finite Volterra series of the
//! tail (thesis section 5.3), and the fit of hydrodynamic coefficients.

pub mod diagnose;
pub mod fit;
pub mod replay;
pub mod run_phases;
pub mod volterra;
pub mod weak;
