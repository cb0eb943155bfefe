//! What a person reads: plots, heatmaps, overlays, text summaries, and the writers that
//! assemble each command's output directory.

pub mod plot;
