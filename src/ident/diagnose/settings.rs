//! The diagnosis' settings: the bootstrap's and the folds' block lengths, the stability
//! selection's resamples and threshold, the nulls' quantile, δ's ridge grid, and the forward
//! selection's limits. Below every stage that reads them.

/// Moving-block bootstrap block length (s).
pub const BLOCK_S: f64 = 3.0;
/// Stability selection: resamples, and the inclusion frequency a group needs.
pub const RESAMPLES: usize = 40;
/// A group is chosen when selected in at least this fraction of resamples.
pub const MIN_FREQUENCY: f64 = 0.7;
/// Two groups whose column spaces, the parametric group projected out, are closer than this
/// angle's cosine on the runs are one equivalence class.
pub const EQUIVALENT_COS: f64 = 0.95;
/// The null percentile a statistic must exceed.
pub const NULL_QUANTILE: f64 = 0.99;
/// Ridge grid of δ (relative to the mean squared standardised term).
pub(super) const RIDGE_GRID: [f64; 9] = [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0];
/// Block cross-validation of the calibration: folds, and their blocks' length (s).
pub const FOLDS: usize = 4;
/// The blocks dealt to the folds (s).
pub const FOLD_BLOCK_S: f64 = 4.0;
/// A group must remove at least this share of the residual energy left when it is tried: a
/// large residual of a form no catalog group has would otherwise let several wrong groups
/// each take a slice above the effect-free null.
pub const MIN_SHARE: f64 = 0.1;
/// The longest forward selection.
pub(super) const MAX_GROUPS: usize = 4;
