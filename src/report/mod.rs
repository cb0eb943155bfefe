//! What a person reads: plots, heatmaps, overlays, HTML reports and text summaries.

pub mod diagnosis_report;
pub mod figures;
pub mod gap_bench;
pub mod optimize;
pub mod plot;
pub mod sweep;

/// What went wrong producing a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The sweep itself.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// Drawing a figure.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// Writing the output.
    #[error(transparent)]
    Write(#[from] crate::io::output::OutputError),
    /// The optimisation.
    #[error(transparent)]
    Optimize(#[from] crate::optimize::OptimizeError),
}
