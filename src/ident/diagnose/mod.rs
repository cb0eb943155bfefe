//! `caudal diagnose`: where the sim-to-real gap lies, which unmodelled effect causes it, and
//! how far it shrinks, judged on runs the fits did not see, in the force domain
//! ([`force`]): the weak-form residual of [`crate::ident::weak`] against a frozen calibration
//! ([`library`] its discrepancy's terms), the catalog's effects as column groups ([`groups`]),
//! selected by null-calibrated forward selection with stability selection ([`stats`]). The
//! motion-domain gap map of the calibrated model's free runs is [`gap`]'s.

pub mod attribution;
pub mod calibration;
pub mod force;
pub mod gap;
pub mod groups;
pub mod library;
pub mod pipeline;
pub mod select;
pub mod settings;
pub mod stats;
pub mod structure;
pub mod transfer;

use crate::design::Design;
use crate::design::catalog::CATALOG;
use crate::ident::fit::DEFAULT_FREE;

/// The free coefficients of a design: the default set and the calibrated keys of the catalog
/// effects it enables (`design::catalog::Effect::calibrated`).
pub fn base_free(d: &Design) -> Vec<String> {
    let mut free: Vec<String> = DEFAULT_FREE.iter().map(|s| s.to_string()).collect();
    for e in CATALOG.iter().filter(|e| e.is_on(&d.effects)) {
        free.extend(e.calibrated.iter().map(|k| k.to_string()));
    }
    free
}
