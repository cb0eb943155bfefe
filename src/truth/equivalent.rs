//! The catalog's equivalent of a tank effect where no closed form maps the tank's richer form
//! onto the catalog's: the catalog coefficient that best reproduces the tank's own loads on the
//! tank's own motion. A fit of the model to the tank's runs is then judged against it (as the
//! sideslip's is against `Loads::sideslip_equivalent`).
//!
//! `lift_stall`: the tank separates its fin's flow by Beddoes' two-exponential separation
//! point f(α), lagged 3 semichords, and scales the potential lift by Kirchhoff's
//! ((1 + √f)/2)² (`loads`); the catalog blends the potential lift linearly to a floor r by a
//! lagged logistic share (`model::caudal_fin::Stall`). Its equivalent stall angle (and floor)
//! is the one whose share, driven frame by frame by the tank's own angle of attack and fin
//! speed, changes the tank's potential lift and its induced drag most nearly as the tank's
//! stall does, in least squares over a case's runs.

use super::{Case, FPS, TruthError, run_seed, simulate, tank};
use crate::model::caudal_fin::{DEFAULT_STALL_LAG_SEMICHORDS, Stall};

/// One frame of the tank's fin: its |α|, its potential lift q·C_L,p and that lift's induced
/// drag unstalled (N), what the tank's stall changes in them (N), and its rate of semichords
/// travelled 2U/c̄ (1/s).
#[derive(Debug, Clone, Copy)]
pub struct StallFrame {
    /// |α| (rad).
    pub alpha: f64,
    /// q·C_L,p (N).
    pub lift: f64,
    /// q·k_i·C_L,p² (N).
    pub induced: f64,
    /// The stall's change of the lift (N).
    pub d_lift: f64,
    /// The stall's change of the induced drag (N).
    pub d_drag: f64,
    /// 2U/c̄ (1/s).
    pub semichord_rate: f64,
}

/// The tank's fin frames of each of `case`'s runs from `from_s` on (its pilot's own seeds, as
/// [`super::generate`] draws them for `case.seed`), with the case's effects (the stall among
/// them; without it the changes are 0).
pub fn stall_frames(case: &Case, from_s: f64) -> Result<Vec<Vec<StallFrame>>, TruthError> {
    let t = tank(&case.design, &case.effects);
    let fin = t.loads.fin;
    let ki = 1.0 / (std::f64::consts::PI * fin.oswald * fin.aspect);
    let skip = (from_s * FPS).round() as usize;
    case.runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let frames = simulate(
                &t,
                &case.design,
                r,
                &case.pilot,
                FPS,
                run_seed(case.seed, k),
            )?;
            Ok(frames
                .iter()
                .skip(skip)
                .map(|fr| {
                    let aux = t.aux(&fr.state);
                    let fs = t.loads.generalised(&t.chain, &t.pose(&fr.state), &aux).1;
                    let kirchhoff = ((1.0 + aux.separation.clamp(0.0, 1.0).sqrt()) / 2.0).powi(2);
                    let q = 0.5 * t.loads.rho * fs.speed * fs.speed * fin.area;
                    let lift = q * fin.lift_slope * fs.alpha.sin() * fs.alpha.cos();
                    let induced = ki * lift * lift / q.max(1e-12);
                    StallFrame {
                        alpha: fs.alpha.abs(),
                        lift,
                        induced,
                        d_lift: lift * (kirchhoff - 1.0),
                        d_drag: induced * (kirchhoff * kirchhoff - 1.0),
                        semichord_rate: 2.0 * fs.speed / fin.mac,
                    }
                })
                .collect())
        })
        .collect()
}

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
