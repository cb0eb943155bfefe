//! The catalog's equivalent of a tank effect where no closed form maps the tank's richer form
//! onto the catalog's: the catalog coefficient that best reproduces the tank's own loads on the
//! tank's own motion (`truth::equivalent`). A fit of the model to the tank's runs is judged
//! against it, as the sideslip's is against `truth::loads::Loads::sideslip_equivalent`.
//!
//! `lift_stall`: the catalog blends the potential lift linearly to a floor r by a lagged
//! logistic share (`model::caudal_fin::Stall`); its equivalent stall angle (and floor) is the
//! one whose share, driven frame by frame by the tank's own angle of attack and fin speed,
//! changes the tank's potential lift and its induced drag most nearly as the tank's stall
//! does, in least squares over a case's runs.

use crate::model::caudal_fin::{DEFAULT_STALL_LAG_SEMICHORDS, Stall};
use crate::truth::FPS;
use crate::truth::equivalent::StallFrame;

/// The catalog's stall at angle `deg`, floor r and lag `tau` semichords, its separated share
/// driven by each run's frames (midpoint steps, eight a frame, α and the speed interpolated;
/// the share starting at its steady value), against the tank's changes: the squared misfit
/// over the tank's squared change.
pub fn stall_misfit(runs: &[Vec<StallFrame>], deg: f64, floor: f64, tau: f64) -> f64 {
    // On a unit chord the share's gain 2/(τ·c̄)·U is the semichord rate over τ.
    let st = Stall::new(deg.to_radians(), floor, tau, 1.0);
    let h = 1.0 / FPS / 8.0;
    let (mut e, mut e0) = (0.0, 0.0);
    for frames in runs.iter().filter(|f| !f.is_empty()) {
        let mut x = st.steady(frames[0].alpha);
        for (k, f) in frames.iter().enumerate() {
            let g = st.factor(x);
            e += (f.lift * (g - 1.0) - f.d_lift).powi(2)
                + (f.induced * (g * g - 1.0) - f.d_drag).powi(2);
            e0 += f.d_lift.powi(2) + f.d_drag.powi(2);
            let Some(n) = frames.get(k + 1) else { break };
            let at = |w: f64| {
                (
                    f.alpha + (n.alpha - f.alpha) * w,
                    (f.semichord_rate + (n.semichord_rate - f.semichord_rate) * w) / 2.0,
                )
            };
            for j in 0..8 {
                let (a0, u0) = at(j as f64 / 8.0);
                let (am, um) = at((j as f64 + 0.5) / 8.0);
                let mid = x + 0.5 * h * st.rate(a0, x, u0);
                x += h * st.rate(am, mid, um);
            }
        }
    }
    e / e0
}

/// The floors [`stall_equivalent`] searches when it is not given one.
pub const STALL_FLOORS: [f64; 6] = [0.2, 0.25, 0.3, 0.36, 0.45, 0.55];

/// The catalog's equivalent stall angle (0.5° steps over 5-40°) on `runs` at the default lag,
/// at `floor`, or at the best of [`STALL_FLOORS`]: (angle in degrees, floor, misfit).
pub fn stall_equivalent(runs: &[Vec<StallFrame>], floor: Option<f64>) -> (f64, f64, f64) {
    let floors = floor.map_or(STALL_FLOORS.to_vec(), |f| vec![f]);
    stall_equivalent_lagged(runs, &floors, DEFAULT_STALL_LAG_SEMICHORDS)
}

/// [`stall_equivalent`] over `floors` at lag `tau` semichords.
pub fn stall_equivalent_lagged(
    runs: &[Vec<StallFrame>],
    floors: &[f64],
    tau: f64,
) -> (f64, f64, f64) {
    let mut best = (f64::NAN, f64::NAN, f64::INFINITY);
    for &floor in floors {
        for k in 10..=80 {
            let deg = k as f64 * 0.5;
            let m = stall_misfit(runs, deg, floor, tau);
            if m < best.2 {
                best = (deg, floor, m);
            }
        }
    }
    best
}
