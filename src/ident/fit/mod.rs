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

mod equation_error;
mod output_error;
mod paired;
mod profile;
mod uncertainty;

pub use equation_error::{Estimate, QpResult, bounded_qp, equation_error};
pub use output_error::{
    Jacobian, bulk_cost, bulk_residuals, cost, jacobian, output_error, output_error_from,
    steps_per_frame,
};
pub use paired::subtract_reference;
pub use profile::{CHI2_1_95, Profile, least_certain, profiles};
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

/// The coefficients `caudal fit` knows, with their physical bounds: drags non-negative; added-
/// mass scales non-negative (the apparent mass matrix M_RB + D^½ M_A D^½ then stays positive
/// definite); the caudal fin's lift slope at most its section's (the upper bound on its scale
/// is set per design, a0/a); Oswald factor in [0.3, 1].
pub const KNOWN: [Coefficient; 27] = [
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
    // The effect catalog's coefficients (the design must enable the effect).
    Coefficient {
        name: "effects.skin_friction.scale",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "effects.body_sideslip_lift.cy_beta",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "effects.body_sideslip_lift.x_cp_m",
        lower: -20.0,
        upper: 20.0,
    },
    Coefficient {
        name: "effects.peduncle_drag.cd",
        lower: 0.0,
        upper: 5.0,
    },
    Coefficient {
        name: "effects.lift_stall.stall_deg",
        lower: 5.0,
        upper: 45.0,
    },
    Coefficient {
        name: "effects.lift_stall.cd90",
        lower: 0.01,
        upper: 3.0,
    },
    Coefficient {
        name: "effects.tether.stiffness_n_m",
        lower: 0.0,
        upper: 100.0,
    },
    Coefficient {
        name: "effects.tether.damping_n_s_m",
        lower: 0.0,
        upper: 100.0,
    },
    Coefficient {
        name: "effects.tether.anchor_x_m",
        lower: -100.0,
        upper: 100.0,
    },
    Coefficient {
        name: "effects.tether.dolly_lag_s",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "effects.wave_drag.cw",
        lower: 0.0,
        upper: 2.0,
    },
    Coefficient {
        name: "effects.ambient_current.x_m_s",
        lower: -2.0,
        upper: 2.0,
    },
    Coefficient {
        name: "effects.ambient_current.y_m_s",
        lower: -2.0,
        upper: 2.0,
    },
    Coefficient {
        name: "effects.tail_inertia.mass_kg",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "effects.body_reactive_thrust.scale",
        lower: 0.0,
        upper: 5.0,
    },
    Coefficient {
        name: "effects.unsteady_lift.lag_semichords",
        lower: 0.1,
        upper: 20.0,
    },
    Coefficient {
        name: "caudal_fin.large_angle.k_v",
        lower: 0.0,
        upper: 3.0,
    },
];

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
                return Err(FitError::Settings(format!(
                    "--free {name}: expected some of {}",
                    KNOWN.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
                )));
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
            if c.name == "effects.body_sideslip_lift.x_cp_m" {
                // On the body.
                c.lower = design.body.nose_x_m - design.body.length_m;
                c.upper = design.body.nose_x_m;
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
    let sw: Swimmer = d.swimmer();
    recs.iter()
        .map(|rec| {
            let e = match replay::prepare(&sw, rec, Drive::Fin, d.caudal_fin.hc_x_m) {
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

/// What `caudal fit` asks for.
pub struct FitRequest<'a> {
    /// A collection of runs (or one run).
    pub collection: &'a std::path::Path,
    /// The starting design.
    pub design: &'a Design,
    /// Runs to fit on; empty: all but the held-out ones.
    pub train: &'a [String],
    /// Runs to hold out; empty: the last run.
    pub test: &'a [String],
    /// Coefficients to fit; empty: [`DEFAULT_FREE`].
    pub free: &'a [String],
    /// Output-error iterations per start (0 skips the stage).
    pub max_iter: usize,
    /// Where the output-error batches run.
    pub backend: &'a Backend,
    /// The validation windows (s) of the multiple-shooting report beside the free-running one.
    pub window_s: f64,
    /// Fit the output error on those windows (multiple shooting) instead of whole runs.
    pub shooting: bool,
    /// Paired runs: a collection of the same runs without the change under study; the
    /// starting design's residual on each is subtracted from its twin ([`subtract_reference`]).
    pub reference: Option<&'a std::path::Path>,
    /// Fit (and hold out) each run only from this time on (s from its first frame), its twin
    /// in `reference` cut alike: a coast without the swim before it.
    pub from_s: Option<f64>,
    /// The channels u, v, r the fit compares ([`Problem::channels`]).
    pub channels: [bool; 3],
}

/// Each run from `t0` on ([`Recording::from_time`]); a run with fewer than 10 frames left is
/// an error that names it.
pub fn cut_from(recs: Vec<Recording>, t0: f64, what: &str) -> Result<Vec<Recording>, FitError> {
    recs.into_iter()
        .map(|r| {
            let end = r.t.last().copied().unwrap_or(0.0);
            match r.from_time(t0) {
                Some(c) if c.len() >= 10 => Ok(c),
                _ => Err(FitError::Settings(format!(
                    "--from-s {t0}: {what} run `{}` ends at {end:.2} s, leaving fewer than 10 frames",
                    r.name
                ))),
            }
        })
        .collect()
}

/// Everything `caudal fit` prints and writes.
pub struct FitOutcome {
    /// The free coefficients with their bounds.
    pub free: Vec<Coefficient>,
    /// The equation-error stage.
    pub qp: QpResult,
    /// The output-error estimate, in `free`'s order.
    pub theta: Vec<f64>,
    /// Its cost and the iterations taken.
    pub output_error: (f64, usize),
    /// The fitted design (named `<design>-fitted`).
    pub fitted: Design,
    /// Training and held-out run names.
    pub runs: (Vec<String>, Vec<String>),
    /// Held-out NRMSE per channel, averaged over the held-out runs, per stage (nominal, qp,
    /// output_error).
    pub heldout: Vec<(&'static str, BTreeMap<String, f64>)>,
    /// The same in windows of [`FitRequest::window_s`] re-initialised from the recording.
    pub heldout_windowed: Vec<(&'static str, BTreeMap<String, f64>)>,
    /// `fit.json`.
    pub json: serde_json::Value,
    /// The first held-out recording with its nominal and fitted replays, if a run was held
    /// out.
    pub overlay: Option<(Recording, Vec<(String, replay::Replayed)>)>,
    /// Wall time (s).
    pub wall_s: f64,
    /// The directions of the coefficients the training runs determine at the estimate, and
    /// those they do not (held near the nominal design by the weak prior), strongest first.
    pub directions: Vec<Direction>,
    /// The output-error estimate's standard deviations, correlations and active bounds.
    pub uncertainty: Uncertainty,
    /// Profile-likelihood intervals of the two least certain coefficients.
    pub profiles: Vec<Profile>,
}

/// Levenberg-Marquardt iterations for each profile point's refit (they start from the
/// conditional means, close to their optimum).
pub const PROFILE_ITERATIONS: usize = 4;

fn mean_nrmse(m: &BTreeMap<String, BTreeMap<String, f64>>) -> BTreeMap<String, f64> {
    replay::CHANNELS
        .iter()
        .map(|c| {
            (
                c.to_string(),
                m.values().map(|r| r[*c]).sum::<f64>() / m.len().max(1) as f64,
            )
        })
        .collect()
}

/// Every run of a collection (or the one run a run directory holds), prepared for fitting,
/// each named by its directory.
pub fn recordings(
    collection: &std::path::Path,
) -> Result<Vec<(Recording, crate::io::run::Run)>, FitError> {
    let bad = |m: String| FitError::Settings(m);
    let mut recs = Vec::new();
    let dirs = crate::io::run::collection(collection).map_err(|e| bad(e.to_string()))?;
    for dir in dirs {
        let run = crate::io::run::Run::load(&dir).map_err(|e| bad(e.to_string()))?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or(run.meta.name.clone());
        let mut rec = Recording::standard(&run)?;
        rec.name = name;
        recs.push((rec, run));
    }
    Ok(recs)
}

/// A collection's runs split as `caudal fit` and `caudal diagnose` split them: held out the
/// `test` runs (default: the last run), trained on the `train` runs (default: all the others),
/// each recording with the run it was prepared from. `what` names the caller in the error
/// for a collection of one run.
#[allow(clippy::type_complexity, reason = "the two halves of the split")]
pub fn split_collection(
    collection: &std::path::Path,
    train: &[String],
    test: &[String],
    what: &str,
) -> Result<
    (
        Vec<(Recording, crate::io::run::Run)>,
        Vec<(Recording, crate::io::run::Run)>,
    ),
    FitError,
> {
    let bad = |m: String| FitError::Settings(m);
    let recs = recordings(collection)?;
    for n in train.iter().chain(test) {
        if !recs.iter().any(|(r, _)| &r.name == n) {
            return Err(bad(format!("run `{n}` is not in {}", collection.display())));
        }
    }
    let test_names: Vec<String> = if test.is_empty() {
        if recs.len() < 2 {
            return Err(bad(format!(
                "{}: {what} needs at least two runs (one held out); give --test to choose",
                collection.display()
            )));
        }
        vec![recs[recs.len() - 1].0.name.clone()]
    } else {
        test.to_vec()
    };
    let (held, rest): (Vec<_>, Vec<_>) = recs
        .into_iter()
        .partition(|(r, _)| test_names.contains(&r.name));
    let fit = rest
        .into_iter()
        .filter(|(r, _)| train.is_empty() || train.contains(&r.name))
        .collect();
    Ok((fit, held))
}

/// Runs the whole fit of a collection: recordings, the split, both stages, the reports.
pub fn fit_collection(req: &FitRequest) -> Result<FitOutcome, FitError> {
    let started = std::time::Instant::now();
    let (fit_recs, held) = split_collection(req.collection, req.train, req.test, "a fit")?;
    let mut fit_recs: Vec<Recording> = fit_recs.into_iter().map(|(r, _)| r).collect();
    let mut held: Vec<Recording> = held.into_iter().map(|(r, _)| r).collect();
    if fit_recs.is_empty() {
        return Err(FitError::Settings(format!(
            "{}: no run is left to fit on (every run is held out)",
            req.collection.display()
        )));
    }
    if let Some(t0) = req.from_s {
        fit_recs = cut_from(fit_recs, t0, "training")?;
        held = cut_from(held, t0, "held-out")?;
    }
    let window_frames =
        |recs: &[Recording]| ((req.window_s / recs[0].period_s).round() as usize).max(2);
    if let Some(dir) = req.reference {
        let mut reference: Vec<Recording> = recordings(dir)?.into_iter().map(|(r, _)| r).collect();
        if let Some(t0) = req.from_s {
            reference = cut_from(reference, t0, "reference")?;
        }
        let w = req.shooting.then(|| window_frames(&fit_recs));
        fit_recs = subtract_reference(req.design, &reference, &fit_recs, w)?;
        held = subtract_reference(req.design, &reference, &held, w)?;
    }
    let free: Vec<String> = if req.free.is_empty() {
        DEFAULT_FREE.iter().map(|s| s.to_string()).collect()
    } else {
        req.free.to_vec()
    };
    let d = req.design;
    if !req.channels.iter().any(|&c| c) {
        return Err(FitError::Settings(
            "--channels: expected at least one of u, v, r".into(),
        ));
    }
    let mut pb = Problem::new(d, &free, &fit_recs)?;
    pb.channels = req.channels;
    if req.shooting {
        pb.shooting_frames = Some(window_frames(&fit_recs));
    }
    let qp = equation_error(&pb)?;
    // Every coefficient is free in the output error: what the data cannot tell apart is held
    // near the nominal design by the weak prior, never frozen as a group.
    let mask = vec![true; pb.free.len()];
    let (theta, oe_cost, iters) = if req.max_iter > 0 {
        output_error(&pb, &qp.theta, &mask, req.max_iter, req.backend)?
    } else {
        (qp.theta.clone(), f64::NAN, 0)
    };
    // One Jacobian at the estimate serves the directions and the uncertainty.
    let jac = jacobian(&pb, &theta, req.backend)?;
    let unc = uncertainty_of(&pb, &theta, jac.as_ref());
    let directions = jac
        .as_ref()
        .map_or_else(Vec::new, |j| directions(&pb, &theta, j, &unc));
    // Profile-likelihood intervals of the two least certain coefficients.
    let profiles = match (&jac, req.max_iter > 0) {
        (Some(j), true) => profiles(
            &pb,
            &theta,
            j,
            &unc,
            &least_certain(&pb, &unc, 2),
            PROFILE_ITERATIONS,
            req.backend,
        )?,
        _ => Vec::new(),
    };
    let designs = [
        ("nominal", d.clone()),
        ("qp", pb.design_with(&qp.theta)),
        ("output_error", pb.design_with(&theta)),
    ];
    let mut train_r = BTreeMap::new();
    let mut held_r = BTreeMap::new();
    let mut held_w = BTreeMap::new();
    for (name, dd) in &designs {
        train_r.insert(name.to_string(), report(dd, &fit_recs));
        held_r.insert(name.to_string(), report(dd, &held));
        held_w.insert(
            name.to_string(),
            report_windowed(dd, &held, Some(req.window_s)),
        );
    }
    let mut free_json = serde_json::Map::new();
    for (c, v) in pb.free.iter().zip(&theta) {
        let e = &qp.free[c.name];
        free_json.insert(
            c.name.to_string(),
            serde_json::json!({"value": v, "qp_value": e.value, "lower": c.lower, "upper": c.upper, "std": e.std, "identifiable": e.identifiable, "at_bound": e.at_bound, "vif": e.vif, "note": e.note}),
        );
    }
    // The held-out overlay's replays (recorded, nominal and fitted), for the report.
    let overlay = held.first().map(|h| {
        let sims: Vec<(String, replay::Replayed)> = designs
            .iter()
            .filter(|(n, _)| *n != "qp")
            .filter_map(|(n, dd)| {
                let (s, inp) =
                    replay::prepare(&dd.swimmer(), h, Drive::Fin, dd.caudal_fin.hc_x_m).ok()?;
                Some((
                    n.to_string(),
                    replay::replay(&s, &inp, h, Mode::Planar, steps_per_frame(h)),
                ))
            })
            .collect();
        (h.clone(), sims)
    });
    let wall_s = started.elapsed().as_secs_f64();
    let train_names: Vec<String> = fit_recs.iter().map(|r| r.name.clone()).collect();
    let held_names: Vec<String> = held.iter().map(|r| r.name.clone()).collect();
    let fitted_channels: Vec<&str> = ["u", "v", "r"]
        .into_iter()
        .zip(req.channels)
        .filter_map(|(c, on)| on.then_some(c))
        .collect();
    let json = serde_json::json!({
        "design": d.name, "free": free_json,
        "free_order": pb.free.iter().map(|c| c.name).collect::<Vec<_>>(), "solver_status": qp.status, "equations": qp.equations,
        "equation_residual_rms": {"nominal": qp.residual_rms[0], "qp": qp.residual_rms[1]},
        "output_error": {"cost": oe_cost, "iterations": iters, "backend": req.backend.name(), "adapter": req.backend.adapter()},
        "train_runs": train_names, "heldout_runs": held_names,
        "train": train_r.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect::<BTreeMap<_, _>>(),
        "heldout": held_r.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect::<BTreeMap<_, _>>(),
        "heldout_windowed": held_w.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect::<BTreeMap<_, _>>(),
        "window_s": req.window_s, "shooting": req.shooting,
        "from_s": req.from_s,
        "channels": fitted_channels,
        "reference": req.reference.map(|p| p.display().to_string()),
        "per_run": {"train": train_r, "heldout": held_r, "heldout_windowed": held_w},
        "directions": directions,
        "uncertainty": unc,
        "profiles": profiles,
        "wall_s": wall_s,
    });
    let mut fitted = designs[2].1.clone();
    fitted.name = format!("{}-fitted", d.name);
    Ok(FitOutcome {
        heldout: designs
            .iter()
            .map(|(n, _)| (*n, mean_nrmse(&held_r[*n])))
            .collect(),
        heldout_windowed: designs
            .iter()
            .map(|(n, _)| (*n, mean_nrmse(&held_w[*n])))
            .collect(),
        free: pb.free.clone(),
        qp,
        theta,
        output_error: (oe_cost, iters),
        fitted,
        runs: (train_names, held_names),
        json,
        overlay,
        wall_s,
        directions,
        uncertainty: unc,
        profiles,
    })
}
