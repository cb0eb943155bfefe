//! Paired runs: fitting what a change did, not what the model misses in every run.
//!
//! A lab that wants one effect's coefficient (a tether's stiffness, a current's speed) can
//! record each run twice with the same pilot programme: once with the change under study (the
//! cable attached, the pump on) and once without it, the *reference*. The model's replay of a
//! reference run leaves a residual d_R = y_R − ŷ_R that has nothing to do with the change:
//! the baseline physics the model lacks (a compliant tail, richer fluid loads). The paired
//! fit assumes that residual carries over to the twin, y_E ≈ ŷ_E(θ) + d_R, and fits θ on
//! y_E − d_R. Without the subtraction, every free coefficient competes to absorb d_R, and the
//! effect's coefficient comes back biased by whatever part of d_R looks like its signature.
//!
//! The residual is taken on the fitted channels (u, v, r) and the same replays the output
//! error uses: whole free-running replays, or (multiple shooting) windows re-initialised from
//! the recorded state, with the same window boundaries, so that each window of the twin has
//! its own reference window's residual removed and starts from the twin's recorded state
//! (the residual is zero at a window's first frame).
//!
//! The assumption fails where the change moves the swimmer into states the reference never
//! visited (then d_R is the residual of other states); the shooting windows keep the
//! comparison local, which is why the paired fit is best run with `--shooting`. It is the
//! control run of any experiment, applied to the model's error instead of to the data.

use super::FitError;
use crate::design::Design;
use crate::ident::replay::{self, Drive, Recording};
use crate::model::swimmer::{Mode, idx};

/// Each of `recs` less `design`'s residual on its twin in `reference` (the run of the same
/// name), on u, v and r: from whole replays, or windows of `window_frames` frames (multiple
/// shooting) as the output error replays them. A run longer than its twin is cut to the
/// twin's length (past it there is no residual to remove). A twin the design cannot replay
/// to its end is an error: its residual is unknown from there on.
pub fn subtract_reference(
    design: &Design,
    reference: &[Recording],
    recs: &[Recording],
    window_frames: Option<usize>,
) -> Result<Vec<Recording>, FitError> {
    subtract_reference_driven(design, reference, recs, window_frames, Drive::Fin)
}

/// As [`subtract_reference`], the twins' fins driven by `drive` ([`replay::prepare_held`]).
pub fn subtract_reference_driven(
    design: &Design,
    reference: &[Recording],
    recs: &[Recording],
    window_frames: Option<usize>,
    drive: Drive,
) -> Result<Vec<Recording>, FitError> {
    let bad = |m: String| FitError::Settings(m);
    let sw = design.swimmer();
    recs.iter()
        .map(|e| {
            let r = reference.iter().find(|r| r.name == e.name).ok_or_else(|| {
                bad(format!(
                    "paired fit: run `{}` has no run of that name in the reference collection",
                    e.name
                ))
            })?;
            if (r.period_s - e.period_s).abs() > 1e-9 * e.period_s {
                return Err(bad(format!(
                    "paired fit: run `{}` is recorded at {} s per frame, its reference at {}",
                    e.name, e.period_s, r.period_s
                )));
            }
            let mut out = e.truncated(r.len());
            // The twin from the run's first replayed frame, so that the windows fall where
            // the run's do.
            let mut r = r.truncated(out.len());
            r.start = out.start;
            let (s, inputs) =
                replay::prepare_held(&sw, &r, drive, replay::FinStations::of(design))?;
            let spf = replay::steps_per_frame(&r);
            let rep = match window_frames {
                Some(w) => replay::replay_windowed(&s, &inputs, &r, Mode::Planar, spf, w),
                None => replay::replay(&s, &inputs, &r, Mode::Planar, spf),
            };
            if let Some(why) = &rep.failure {
                return Err(bad(format!(
                    "paired fit: the starting design's replay of reference run `{}` failed {why}",
                    r.name
                )));
            }
            for (c, k) in [idx::U, idx::V, idx::R].into_iter().enumerate() {
                // Before the first replayed frame nothing is compared.
                for f in r.start..out.len() {
                    out.vel[c][f] -= r.vel[c][f] - rep.states[f][k];
                }
            }
            Ok(out)
        })
        .collect()
}
