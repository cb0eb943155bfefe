//! Exit codes, one per kind of failure, so scripts and job arrays can tell them apart:
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success (a sweep with diverged instances succeeds: they are flagged in its results) |
//! | 2 | usage or input error: bad arguments, an unreadable or invalid design, sweep, run or camera file, no GPU when `--backend gpu` asks for one |
//! | 3 | divergence: the simulation or replay left the model's domain (the output says when and why) |
//! | 4 | solver failure: the fit's solver or identification failed, or a gap-bench scored below its `--min-accuracy` |
//! | 5 | output error: an output path is in the way (caudal never replaces what it did not write) or writing failed |

/// Usage or input error.
pub const USAGE_OR_INPUT: i32 = 2;
/// Divergence.
pub const DIVERGED: i32 = 3;
/// Solver failure.
pub const SOLVER: i32 = 4;
/// Output error.
pub const OUTPUT: i32 = 5;

/// A single run diverged: what was written, and why it stopped.
#[derive(Debug, thiserror::Error)]
#[error("{what} diverged {why}")]
pub struct Diverged {
    /// What diverged.
    pub what: String,
    /// When and why.
    pub why: String,
}

/// The exit code for an error of a command.
pub fn code(e: &anyhow::Error) -> i32 {
    for cause in e.chain() {
        if cause.is::<Diverged>() {
            return DIVERGED;
        }
        if cause.is::<crate::io::output::OutputError>() {
            return OUTPUT;
        }
        if cause.is::<crate::report::commands::BelowAccuracy>() {
            return SOLVER;
        }
        if let Some(f) = cause.downcast_ref::<crate::ident::fit::FitError>()
            && matches!(f, crate::ident::fit::FitError::Solver(_))
        {
            return SOLVER;
        }
    }
    USAGE_OR_INPUT
}
