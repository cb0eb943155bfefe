//! Fitting hydrodynamic coefficients to recorded runs: a bounded equation-error least squares
//! solved as a Clarabel QP, refined by output-error minimisation over whole training runs, with
//! per-channel NRMSE on training and held-out runs.
//!
//! ## Equation error
//!
//! In planar mode the equations of motion at each measured frame read
//! `e(θ) = M(θ)·ν̇ − τ(ν, fin; θ) = 0` (surge, sway, yaw rows), with ν, ν̇ from the
//! Savitzky-Golay derivatives of the track and the fin driven by its recorded motion. With the
//! nonlinear parts (induced drag, the sway-yaw added-mass coupling) held at their current
//! values, e is affine in the free coefficients θ, so its Jacobian J comes exactly from the
//! model itself (one evaluation per coefficient, no second copy of the physics), and
//!
//! ```text
//! minimise ‖W^½ (J θ − (J θ₀ − e(θ₀)))‖²   subject to  lower ≤ θ ≤ upper
//! ```
//!
//! is a QP: P = 2JᵀWJ, q = −2JᵀW b, with the bounds as a nonnegative cone (Clarabel's form
//! Ax + s = b, s ≥ 0). W weights each row by the inverse mean square of its nominal residual,
//! so surge, sway and yaw count alike. The solve is repeated from the new estimate (three
//! times) to update the held parts. The covariance σ²(JᵀWJ)⁻¹ gives standard deviations; a
//! coefficient whose regressor is nearly collinear with the others (variance inflation factor
//! above 30) or whose relative standard deviation exceeds 50 % is reported as not identifiable
//! and kept at its starting value.
//!
//! ## Output error
//!
//! Equation error on differentiated, noisy data is biased (errors in variables), so the
//! estimate is refined by minimising Σ over training runs and channels u, v, r of NRMSE² of
//! whole replays, by a bounded Levenberg-Marquardt method: the residual vector of every
//! candidate comes from the batch runner ([`bulk_residuals`]: the start points, their finite-
//! difference perturbations, and the trial points as batches), and every step is a Clarabel QP
//! (see [`output_error`]).
//!
//! ## Reference
//!
//! Goodarzi & Stellato (2024), Clarabel: an interior-point solver for conic programs with
//! quadratic objectives; Ljung (1999), *System Identification*, §7 (prediction and output
//! error); Marquardt (1963), An algorithm for least-squares estimation of nonlinear
//! parameters, J. SIAM 11(2); Nocedal & Wright (2006), *Numerical Optimization*, §10.3
//! (Levenberg-Marquardt as a trust region).

mod collection;
mod equation_error;
mod output_error;
mod paired;
mod profile;
mod report;
mod uncertainty;

pub use collection::{
    FitOutcome, FitRequest, PROFILE_ITERATIONS, check_drive, cut_from, fit_collection, recordings,
    split_collection,
};
pub use equation_error::{Estimate, QpResult, bounded_qp, equation_error};
pub use output_error::{
    Jacobian, bulk_cost, bulk_residuals, cost, jacobian, output_error, output_error_from,
    steps_per_frame,
};
pub use paired::{subtract_reference, subtract_reference_driven};
pub use profile::{CHI2_1_95, Profile, least_certain, profiles};
pub use report::{
    EquationResidual, FIT_SCHEMA, FitReport, FreeCoefficient, OutputErrorStage, PerRun, StageNrmse,
};
pub use uncertainty::{
    Direction, Uncertainty, directions, sensitivity, uncertainty, uncertainty_of,
};

use super::replay::{self, Drive, Recording};
use crate::design::Design;
use crate::design::keys;
use crate::engine::Backend;
use crate::model::swimmer::{Mode, Swimmer};
use std::collections::BTreeMap;

/// A coefficient that can be fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficient {
    /// Its design key (see `design::keys`).
    pub name: &'static str,
    /// Physical lower bound.
    pub lower: f64,
    /// Physical upper bound.
    pub upper: f64,
}

impl Coefficient {
    /// `lower` or `upper` where `v` sits on that physical bound (within a millionth of the
    /// range), else `None`.
    pub fn bound_side(&self, v: f64) -> Option<&'static str> {
        let tol = 1e-6 * (self.upper - self.lower);
        if v <= self.lower + tol {
            Some("lower")
        } else if v >= self.upper - tol {
            Some("upper")
        } else {
            None
        }
    }
}

/// The coefficients `caudal fit` knows, with their physical bounds: drags non-negative; added-
/// mass scales non-negative (the apparent mass matrix M_RB + D^½ M_A D^½ then stays positive
/// definite); the caudal fin's lift slope at most its section's (the upper bound on its scale
/// is set per design, a0/a); Oswald factor in [0.3, 1].
const BASE: [Coefficient; 11] = [
    Coefficient {
        name: "drag.axial_scale",
        lower: 0.0,
        upper: 100.0,
    },
    Coefficient {
        name: "drag.lateral_scale",
        lower: 0.0,
        upper: 100.0,
    },
    Coefficient {
        name: "drag.aft_scale",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "added_mass.scale.surge",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "added_mass.scale.sway",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "added_mass.scale.yaw",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "caudal_fin.lift_slope_scale",
        lower: 0.05,
        upper: 2.0,
    },
    Coefficient {
        name: "caudal_fin.oswald",
        lower: 0.3,
        upper: 1.0,
    },
    Coefficient {
        name: "pectoral_fins.cd0",
        lower: 0.0,
        upper: 1.0,
    },
    Coefficient {
        name: "caudal_fin.cd0",
        lower: 0.0,
        upper: 1.0,
    },
    Coefficient {
        name: "caudal_fin.large_angle.k_v",
        lower: 0.0,
        upper: 3.0,
    },
];

/// Every coefficient `caudal fit --free` takes: the base model's ([`DEFAULT_FREE`] and the
/// rest above) and each catalog effect's fittable keys
/// (`design::catalog::Effect::fittable`) at their registry bounds, narrowed per design where
/// other keys set them ([`Problem::new`]).
pub static KNOWN: std::sync::LazyLock<Vec<Coefficient>> = std::sync::LazyLock::new(|| {
    let mut v = BASE.to_vec();
    for e in &crate::design::catalog::CATALOG {
        for &name in e.fittable {
            let k = keys::key(name).expect("a catalog key is registered");
            v.push(Coefficient {
                name: k.name,
                lower: k.bounds[0],
                upper: k.bounds[1],
            });
        }
    }
    v
});

/// The default free set: what a user should fit first. The body's axial and cross-flow drag
/// (surge and sway/yaw damping), the caudal fin's lift slope (its thrust and side force), and
/// the sway and yaw added mass (the inertia of turning). Left out: the surge added mass (a
/// near-steady surge speed barely excites it) and the pectoral fins' profile drag (in
/// straight swimming it acts like u², exactly as the axial drag does, so the two are not
/// separable: fitting both leaves both at their starting values).
pub const DEFAULT_FREE: [&str; 5] = [
    "drag.axial_scale",
    "drag.lateral_scale",
    "caudal_fin.lift_slope_scale",
    "added_mass.scale.sway",
    "added_mass.scale.yaw",
];

/// What went wrong fitting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// A free coefficient the fit does not know.
    #[error("free coefficient `{name}`: not one caudal fit knows{}; it knows {}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), KNOWN.iter().map(|c| c.name).collect::<Vec<_>>().join(", "))]
    UnknownCoefficient {
        /// The name given.
        name: String,
        /// The closest fittable name, if one is close.
        suggestion: Option<String>,
    },
    /// A run cannot be used.
    #[error(transparent)]
    Replay(#[from] replay::ReplayError),
    /// The solver failed outright (not a convergence outcome).
    #[error("Clarabel: {0}")]
    Solver(String),
}

fn get(d: &Design, name: &str) -> f64 {
    keys::key(name)
        .ok()
        .and_then(|k| k.get(d))
        .unwrap_or(f64::NAN)
}

fn set(d: &mut Design, name: &str, v: f64) {
    // Problem::new checked that every free name is a key the design has.
    if let Ok(k) = keys::key(name) {
        let _ = k.set(d, v);
    }
}

/// A fit problem: the base design, the free coefficients and the training recordings.
pub struct Problem<'a> {
    /// Starting design.
    pub design: &'a Design,
    /// Free coefficients with their bounds.
    pub free: Vec<Coefficient>,
    /// Training recordings.
    pub train: &'a [Recording],
    /// Multiple shooting: fit the output error on windows of this many frames, each
    /// re-initialised from the recording, instead of on whole free-running replays.
    pub shooting_frames: Option<usize>,
    /// The channels u, v, r the output error compares (all three unless told): a coast, whose
    /// sway and yaw barely vary, is fitted on u alone.
    pub channels: [bool; 3],
    /// What drives the replayed fin in both stages ([`replay::prepare_held`]): the tracked fin
    /// (the default), the tracked tail plate through the design's identified transmission, or
    /// the logged commands through the design's transmission.
    pub drive: Drive,
}

impl<'a> Problem<'a> {
    /// Checks the free names against [`KNOWN`] and the design; tightens the lift-slope bound to
    /// the section's slope.
    pub fn new(
        design: &'a Design,
        free: &[String],
        train: &'a [Recording],
    ) -> Result<Self, FitError> {
        if train.is_empty() {
            return Err(FitError::Settings("no training runs".into()));
        }
        let mut out = Vec::new();
        for name in free {
            let Some(mut c) = KNOWN.iter().copied().find(|c| c.name == name) else {
                return Err(FitError::UnknownCoefficient {
                    name: name.clone(),
                    suggestion: KNOWN
                        .iter()
                        .map(|c| (keys::edit_distance(c.name, name), c.name))
                        .filter(|(d, k)| *d <= 3.max(k.len() / 5))
                        .min()
                        .map(|(_, k)| k.to_string()),
                });
            };
            if name.starts_with("pectoral_fins") && design.pectoral_fins.is_none() {
                return Err(FitError::Settings(format!(
                    "--free {name}: the design has no pectoral fins"
                )));
            }
            if let Some(effect) = name
                .strip_prefix("effects.")
                .and_then(|r| r.split('.').next())
                && keys::key(name).is_ok_and(|k| k.get(design).is_none())
            {
                return Err(FitError::Settings(format!(
                    "--free {name}: the design does not enable [effects.{effect}]"
                )));
            }
            if c.name == "effects.body_sideslip_lift.x_cp_m"
                && let Ok(k) = keys::key(name)
            {
                // On the body.
                [c.lower, c.upper] = crate::design::catalog::bounds_in(design, k);
            }
            if c.name == "caudal_fin.lift_slope_scale" {
                let p = design.caudal_planform();
                let a = p.lift_slope_per_rad(design.caudal_fin.fin.section_lift_slope_per_rad);
                c.upper = c
                    .upper
                    .min(design.caudal_fin.fin.section_lift_slope_per_rad / a);
            }
            if out.iter().any(|o: &Coefficient| o.name == c.name) {
                return Err(FitError::Settings(format!("--free {name}: given twice")));
            }
            out.push(c);
        }
        Ok(Self {
            design,
            free: out,
            train,
            shooting_frames: None,
            channels: [true; 3],
            drive: Drive::Fin,
        })
    }

    /// The design with coefficients θ.
    pub fn design_with(&self, theta: &[f64]) -> Design {
        let mut d = self.design.clone();
        for (c, v) in self.free.iter().zip(theta) {
            set(&mut d, c.name, *v);
        }
        d
    }

    /// The starting values.
    pub fn start(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|c| get(self.design, c.name).clamp(c.lower, c.upper))
            .collect()
    }
}

/// NRMSE per channel ([`replay::CHANNELS`]) of each recording replayed with design `d`.
pub fn report(d: &Design, recs: &[Recording]) -> BTreeMap<String, BTreeMap<String, f64>> {
    report_windowed(d, recs, None)
}

/// As [`report`], with the replays in windows of `window_s` (multiple shooting, each window
/// re-initialised from the recording) when given, else free-running over whole runs.
pub fn report_windowed(
    d: &Design,
    recs: &[Recording],
    window_s: Option<f64>,
) -> BTreeMap<String, BTreeMap<String, f64>> {
    report_driven(d, recs, window_s, Drive::Fin)
}

/// As [`report_windowed`], the fin driven by `drive` ([`replay::prepare_held`]).
pub fn report_driven(
    d: &Design,
    recs: &[Recording],
    window_s: Option<f64>,
    drive: Drive,
) -> BTreeMap<String, BTreeMap<String, f64>> {
    let sw: Swimmer = d.swimmer();
    recs.iter()
        .map(|rec| {
            let e = match replay::prepare_held(&sw, rec, drive, replay::FinStations::of(d)) {
                Ok((s, inputs)) => match window_s {
                    None => replay::replay(&s, &inputs, rec, Mode::Planar, steps_per_frame(rec))
                        .nrmse(rec),
                    Some(w) => replay::replay_windowed(
                        &s,
                        &inputs,
                        rec,
                        Mode::Planar,
                        steps_per_frame(rec),
                        ((w / rec.period_s).round() as usize).max(2),
                    )
                    .nrmse(rec),
                },
                Err(_) => [f64::NAN; 6],
            };
            (
                rec.name.clone(),
                replay::CHANNELS
                    .iter()
                    .zip(e)
                    .map(|(c, v)| (c.to_string(), v))
                    .collect(),
            )
        })
        .collect()
}
