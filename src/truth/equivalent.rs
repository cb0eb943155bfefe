//! What the tank's effects do to its own loads on its own motion, frame by frame, for setting
//! the catalog's forms beside the tank's where no closed form maps one onto the other
//! (`study::equivalent` finds the catalog's equivalent coefficients from them).
//!
//! `lift_stall`: the tank separates its fin's flow by Beddoes' two-exponential separation
//! point f(α), lagged 3 semichords, and scales the potential lift by Kirchhoff's
//! ((1 + √f)/2)² (`loads`).

use super::{Case, FPS, TruthError, run_seed, simulate, tank};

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
