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
        if cause.is::<caudal::io::output::OutputError>() {
            return OUTPUT;
        }
        // The output's errors inside a sweep's or an optimisation's (transparent, so not in
        // the chain themselves).
        use caudal::optimize::OptimizeError;
        use caudal::sweep::SweepError;
        let sweep = cause.downcast_ref::<SweepError>().or_else(|| {
            match cause.downcast_ref::<OptimizeError>() {
                Some(OptimizeError::Sweep(s)) => Some(s),
                _ => None,
            }
        });
        if matches!(sweep, Some(SweepError::Output(_)))
            || matches!(
                cause.downcast_ref::<OptimizeError>(),
                Some(OptimizeError::Output(_))
            )
        {
            return OUTPUT;
        }
        use caudal::report::ReportError;
        if let Some(ReportError::Write(_) | ReportError::Sweep(SweepError::Output(_))) =
            cause.downcast_ref::<ReportError>()
        {
            return OUTPUT;
        }
        if cause.is::<crate::cli::BelowAccuracy>() {
            return SOLVER;
        }
        use caudal::ident::diagnose::pipeline::DiagnoseError;
        use caudal::ident::fit::FitError;
        let fit = cause.downcast_ref::<FitError>().or_else(|| {
            match cause.downcast_ref::<DiagnoseError>() {
                Some(DiagnoseError::Fit(f)) => Some(f),
                _ => None,
            }
        });
        if matches!(fit, Some(FitError::Solver(_))) {
            return SOLVER;
        }
    }
    USAGE_OR_INPUT
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kinds a command line cannot easily provoke map to their codes: a gap-bench below
    /// its stated accuracy, and the solver failing outright, alone or inside a diagnosis.
    #[test]
    fn solver_failures_and_a_bench_below_its_accuracy_exit_4() {
        let e = anyhow::Error::new(crate::cli::BelowAccuracy {
            accuracy: 0.1,
            min: 0.5,
        });
        assert_eq!(code(&e), SOLVER);
        let solver = || caudal::ident::fit::FitError::Solver("status x".into());
        assert_eq!(code(&anyhow::Error::new(solver())), SOLVER);
        let d = caudal::ident::diagnose::pipeline::DiagnoseError::Fit(solver());
        assert_eq!(code(&anyhow::Error::new(d)), SOLVER);
        let settings = caudal::ident::fit::FitError::Settings("no runs".into());
        assert_eq!(code(&anyhow::Error::new(settings)), USAGE_OR_INPUT);
        let d = caudal::ident::diagnose::pipeline::DiagnoseError::NotCalibrated;
        assert_eq!(
            code(&anyhow::Error::new(d).context("diagnosing")),
            USAGE_OR_INPUT
        );
    }
}
