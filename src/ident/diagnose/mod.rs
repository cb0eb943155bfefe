//! `caudal diagnose`: where the sim-to-real gap lies, which unmodelled effect causes it, and
//! how far it shrinks, judged on runs the fits did not see.
//!
//! 1. **Parametric first**: the design's coefficients (the default free set, and those of the
//!    effects the design already enables) fitted on the training runs, equation error then
//!    output error, as `caudal fit` does.
//! 2. **Gap map** ([`gap`]): its held-out residual by channel × band × phase, with the noise
//!    floor.
//! 3. **Candidates**: each catalog effect the design does not enable, added and refitted with
//!    the base coefficients (output error from the parametric estimate), every fit's replays
//!    batched on the batch runner; its held-out NRMSE, its shrinkage per channel, and the
//!    share of each gap-map cell it removes.
//! 4. **Joint selection** ([`select`]): a lasso over all candidates at once (Clarabel), its
//!    support chosen by a held-out information criterion, then refitted jointly.
//! 5. **Verdict**: the effects when the joint fit beats the parametric one on the held-out runs
//!    by more than the criterion's penalty; otherwise "parametric only" if what remains is
//!    within a few noise floors, or "unexplained" if not.

pub mod gap;
pub mod select;

use crate::design::Design;
use crate::design::{
    CurrentSpec, PeduncleSpec, ReactiveSpec, SideslipSpec, SkinFrictionSpec, StallSpec,
    TailInertiaSpec, TetherSpec, UnsteadySpec, WaveDragSpec,
};
use crate::engine::Backend;
use crate::ident::fit::{
    DEFAULT_FREE, FitError, Problem, bulk_residuals, check_drive, equation_error, output_error,
    output_error_from,
};
use crate::ident::replay::{self, Drive, Recording, Replayed};
use crate::model::swimmer::Mode;
use gap::Energies;

/// A catalog effect as a diagnosis candidate: its coefficients to fit, and how to switch it on
/// at a neutral start.
pub struct Candidate {
    /// The catalog's name.
    pub name: &'static str,
    /// The design keys fitted with it.
    pub keys: &'static [&'static str],
    /// Switches it on at its start values; `mean_x` is the training runs' mean i x.
    pub enable: fn(&mut Design, f64),
}

impl Candidate {
    /// Whether the design already enables it: its first key has a value (the key registry's
    /// test, as `Problem::new` makes it).
    pub fn enabled(&self, d: &Design) -> bool {
        crate::design::keys::key(self.keys[0]).is_ok_and(|k| k.get(d).is_some())
    }
}

/// The ten candidates, in the catalog's order.
pub const CANDIDATES: [Candidate; 10] = [
    Candidate {
        name: "skin_friction",
        keys: &["effects.skin_friction.scale"],
        enable: |d, _| {
            d.effects.skin_friction = Some(SkinFrictionSpec {
                scale: 0.5,
                transition_re: 5e5,
            })
        },
    },
    Candidate {
        name: "lift_stall",
        keys: &["effects.lift_stall.stall_deg"],
        enable: |d, _| {
            d.effects.lift_stall = Some(StallSpec {
                stall_deg: 25.0,
                ..StallSpec::default()
            })
        },
    },
    Candidate {
        name: "unsteady_lift",
        keys: &["effects.unsteady_lift.lag_semichords"],
        enable: |d, _| {
            d.effects.unsteady_lift = Some(UnsteadySpec {
                lag_semichords: 1.0,
            })
        },
    },
    Candidate {
        name: "body_sideslip_lift",
        keys: &["effects.body_sideslip_lift.cy_beta"],
        enable: |d, _| {
            d.effects.body_sideslip_lift = Some(SideslipSpec {
                cy_beta: 0.2,
                x_cp_m: 0.0,
            })
        },
    },
    Candidate {
        name: "tether",
        keys: &[
            "effects.tether.stiffness_n_m",
            "effects.tether.damping_n_s_m",
            "effects.tether.anchor_x_m",
        ],
        enable: |d, x| {
            d.effects.tether = Some(TetherSpec {
                stiffness_n_m: 0.02,
                damping_n_s_m: 0.01,
                anchor_x_m: x,
                attach_x_m: 0.04,
                dolly_lag_s: 0.0,
            })
        },
    },
    Candidate {
        name: "ambient_current",
        keys: &[
            "effects.ambient_current.x_m_s",
            "effects.ambient_current.y_m_s",
        ],
        enable: |d, _| {
            d.effects.ambient_current = Some(CurrentSpec {
                x_m_s: 0.0,
                y_m_s: 0.0,
            })
        },
    },
    Candidate {
        name: "wave_drag",
        keys: &["effects.wave_drag.cw"],
        enable: |d, _| {
            d.effects.wave_drag = Some(WaveDragSpec {
                cw: 0.1,
                depth_m: 0.02,
            })
        },
    },
    Candidate {
        name: "body_reactive_thrust",
        keys: &["effects.body_reactive_thrust.scale"],
        enable: |d, _| {
            d.effects.body_reactive_thrust = Some(ReactiveSpec {
                height_m: 0.015,
                scale: 0.3,
            })
        },
    },
    Candidate {
        name: "tail_inertia",
        keys: &["effects.tail_inertia.mass_kg"],
        enable: |d, _| {
            d.effects.tail_inertia = Some(TailInertiaSpec {
                mass_kg: 0.005,
                fin_mass_kg: 0.0,
            })
        },
    },
    Candidate {
        name: "peduncle_drag",
        keys: &["effects.peduncle_drag.cd"],
        enable: |d, _| {
            d.effects.peduncle_drag = Some(PeduncleSpec {
                cd: 0.3,
                height_m: 0.015,
            })
        },
    },
];

/// One fitted model: its design, coefficients, and held-out performance.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// "parametric", an effect's name, or the joint set's names joined by "+".
    pub name: String,
    /// The effects it adds to the design.
    pub effects: Vec<String>,
    /// The fitted design.
    pub design: Design,
    /// Free coefficients and their values.
    pub coefficients: Vec<(String, f64)>,
    /// Output-error cost on the training runs.
    pub train_cost: f64,
    /// The same on the held-out runs.
    pub heldout_cost: f64,
    /// Training residual vector (u, v, r normalised, as the output error's).
    pub train_residuals: Vec<f64>,
    /// Held-out residual vector.
    pub heldout_residuals: Vec<f64>,
    /// Held-out free-run NRMSE per channel, mean over the held-out runs.
    pub heldout_nrmse: [f64; 6],
    /// Held-out residual energies by cell.
    pub energies: Energies,
    /// The held-out replays.
    pub replays: Vec<Replayed>,
}

/// What a diagnosis asks for.
pub struct Request<'a> {
    /// The training recordings.
    pub train: &'a [Recording],
    /// The held-out recordings.
    pub heldout: &'a [Recording],
    /// Raw noise of x, y, ψ per held-out recording.
    pub noise: &'a [[f64; 3]],
    /// The starting design.
    pub design: &'a Design,
    /// Output-error iterations of the parametric fit.
    pub base_iter: usize,
    /// Output-error iterations of each candidate's refit.
    pub candidate_iter: usize,
    /// Where the batches run.
    pub backend: &'a Backend,
    /// Progress lines.
    pub progress: &'a (dyn Fn(&str) + Sync),
    /// Each candidate's held-out criterion on a reference collection of the unchanged
    /// prototype (diagnosed from the same design): a candidate must explain these runs by more
    /// than it "explains" the reference, where nothing changed, to be credited.
    pub reference: Option<&'a std::collections::BTreeMap<String, f64>>,
    /// What drives the replayed fin in every fit and replay ([`Problem::drive`]).
    pub drive: Drive,
}

/// The verdict.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Verdict {
    /// "effects", "parametric_only" or "unexplained".
    pub kind: &'static str,
    /// The effects that explain the gap.
    pub effects: Vec<String>,
    /// The held-out information criterion of the chosen model against the parametric one.
    pub criterion: f64,
    /// Confidence 1/(1 + e^(−criterion/2)) (the criterion as a log Bayes factor; 0 without
    /// effects).
    pub confidence: f64,
    /// What remains of the residual energy over its noise floor with the chosen model: the
    /// largest ratio over u, v and r.
    pub remaining_over_noise: f64,
    /// The verdict in words.
    pub words: String,
}

/// A whole diagnosis.
pub struct Diagnosis {
    /// The parametric fit.
    pub base: Fitted,
    /// Each candidate refitted alone (those that could be fitted).
    pub candidates: Vec<Fitted>,
    /// Candidates that could not be fitted, and why.
    pub skipped: Vec<(String, String)>,
    /// The λ path of the joint selection.
    pub path: Vec<select::PathPoint>,
    /// The model the verdict rests on (the joint refit or one member of the support), else
    /// the joint refit of the selection if it chose anything.
    pub joint: Option<Fitted>,
    /// The held-out noise floor by cell.
    pub noise_floor: Energies,
    /// Effective independent samples of the held-out residual.
    pub n_eff: f64,
    /// The verdict.
    pub verdict: Verdict,
    /// Each candidate's held-out criterion against the parametric fit, alone.
    pub criteria: std::collections::BTreeMap<String, f64>,
    /// The calibrated design: the chosen model, or the parametric fit.
    pub calibrated: Design,
    /// What drove the replayed fin.
    pub drive: Drive,
}

/// The free coefficients of a design: the default set and those of the effects it enables.
pub fn base_free(d: &Design) -> Vec<String> {
    let mut free: Vec<String> = DEFAULT_FREE.iter().map(|s| s.to_string()).collect();
    for c in CANDIDATES.iter().filter(|c| c.enabled(d)) {
        free.extend(c.keys.iter().map(|k| k.to_string()));
    }
    free
}

fn evaluate(
    name: String,
    effects: Vec<String>,
    design: &Design,
    free: &[String],
    theta: &[f64],
    req: &Request,
) -> Result<Fitted, FitError> {
    let mut pb = Problem::new(design, free, req.train)?;
    pb.drive = req.drive;
    let fitted = pb.design_with(theta);
    let (train_cost, train_residuals) = bulk_residuals(&pb, &[theta.to_vec()], req.backend)?
        .pop()
        .expect("one candidate");
    let mut ph = Problem::new(design, free, req.heldout)?;
    ph.drive = req.drive;
    let (heldout_cost, heldout_residuals) = bulk_residuals(&ph, &[theta.to_vec()], req.backend)?
        .pop()
        .expect("one candidate");
    let sw = fitted.swimmer();
    let mut nrmse = [0.0; 6];
    let mut parts = Vec::new();
    let mut replays = Vec::new();
    for rec in req.heldout {
        let (s, inputs) = replay::prepare_held(&sw, rec, req.drive, fitted.caudal_fin.hc_x_m)?;
        let rep = replay::replay(&s, &inputs, rec, Mode::Planar, replay::steps_per_frame(rec));
        for (n, v) in nrmse.iter_mut().zip(rep.nrmse(rec)) {
            *n += v / req.heldout.len() as f64;
        }
        parts.push(gap::energies(rec, &rep));
        replays.push(rep);
    }
    Ok(Fitted {
        name,
        effects,
        design: fitted,
        coefficients: free.iter().cloned().zip(theta.iter().copied()).collect(),
        train_cost,
        heldout_cost,
        train_residuals,
        heldout_residuals,
        heldout_nrmse: nrmse,
        energies: gap::total(&parts),
        replays,
    })
}

/// Fits `effects` added to `base` (already fitted), all coefficients free from the base's
/// estimate and the effects' starts.
fn fit_with(
    base: &Fitted,
    effects: &[&Candidate],
    starts: &[(String, f64)],
    iters: usize,
    req: &Request,
) -> Result<Fitted, FitError> {
    let mean_x = {
        let xs: Vec<f64> = req
            .train
            .iter()
            .flat_map(|r| r.pose[0].iter().copied())
            .collect();
        xs.iter().sum::<f64>() / xs.len().max(1) as f64
    };
    let mut d = base.design.clone();
    let mut free: Vec<String> = base.coefficients.iter().map(|c| c.0.clone()).collect();
    for c in effects {
        (c.enable)(&mut d, mean_x);
        free.extend(c.keys.iter().map(|k| k.to_string()));
    }
    let mut pb = Problem::new(&d, &free, req.train)?;
    pb.drive = req.drive;
    let mut start = pb.start();
    for (k, name) in free.iter().enumerate() {
        if let Some((_, v)) = starts.iter().find(|(n, _)| n == name) {
            start[k] = *v;
        }
    }
    let (theta, _, _) = output_error_from(&pb, &start, iters, req.backend)?;
    let names: Vec<String> = effects.iter().map(|c| c.name.to_string()).collect();
    evaluate(names.join("+"), names, &d, &free, &theta, req)
}

/// Whether any of a model's effect coefficients ended at a physical bound: at the "off" end
/// the effect is absent, at the far end the data push it beyond the physical range (it is
/// standing in for something else). Such a model is not credited with the gap.
pub fn at_a_bound(f: &Fitted) -> bool {
    f.coefficients.iter().any(|(name, v)| {
        name.starts_with("effects.")
            && crate::ident::fit::KNOWN
                .iter()
                .find(|c| c.name == name)
                .is_some_and(|c| {
                    let tol = 1e-3 * (c.upper - c.lower);
                    *v <= c.lower + tol || *v >= c.upper - tol
                })
    })
}

/// The largest, over u, v and r, of a residual's energy over its noise floor.
fn over_noise(e: &Energies, floor: &Energies) -> f64 {
    let sum = |x: &Energies, c: usize| -> f64 {
        (0..gap::PHASES.len())
            .flat_map(|p| (0..gap::BANDS.len()).map(move |b| (p, b)))
            .map(|(p, b)| x.0[Energies::at(c, p, b)])
            .sum()
    };
    (0..3)
        .map(|c| sum(e, c) / sum(floor, c).max(1e-300))
        .fold(0.0, f64::max)
}

/// Runs a diagnosis.
pub fn diagnose(req: &Request) -> Result<Diagnosis, FitError> {
    let free = base_free(req.design);
    check_drive(req.design, req.train.iter().chain(req.heldout), req.drive)?;
    let mut pb = Problem::new(req.design, &free, req.train)?;
    pb.drive = req.drive;
    (req.progress)(&format!(
        "parametric fit of {} ({} coefficients) on {} training runs",
        req.design.name,
        free.len(),
        req.train.len()
    ));
    let qp = equation_error(&pb)?;
    let (theta, _, _) = output_error(
        &pb,
        &qp.theta,
        &vec![true; free.len()],
        req.base_iter,
        req.backend,
    )?;
    let base = evaluate(
        "parametric".into(),
        Vec::new(),
        req.design,
        &free,
        &theta,
        req,
    )?;
    let floors: Vec<Energies> = req
        .heldout
        .iter()
        .zip(req.noise)
        .map(|(r, s)| gap::noise_floor(r, *s))
        .collect();
    let noise_floor = gap::total(&floors);
    let todo: Vec<&Candidate> = CANDIDATES
        .iter()
        .filter(|c| !c.enabled(req.design))
        .collect();
    let mut candidates = Vec::new();
    let mut skipped = Vec::new();
    for (i, c) in todo.iter().enumerate() {
        (req.progress)(&format!("candidate {}/{}: {}", i + 1, todo.len(), c.name));
        match fit_with(&base, &[c], &[], req.candidate_iter, req) {
            Ok(f) if f.train_cost.is_finite() && f.heldout_cost.is_finite() => candidates.push(f),
            Ok(_) => skipped.push((c.name.to_string(), "its replays diverged".to_string())),
            Err(e) => skipped.push((c.name.to_string(), e.to_string())),
        }
    }
    let n_eff = select::effective_samples(&base.heldout_residuals);
    let columns: Vec<select::Column> = candidates
        .iter()
        .map(|f| select::Column {
            train: base
                .train_residuals
                .iter()
                .zip(&f.train_residuals)
                .map(|(a, b)| a - b)
                .collect(),
            heldout: base
                .heldout_residuals
                .iter()
                .zip(&f.heldout_residuals)
                .map(|(a, b)| a - b)
                .collect(),
            k: f.coefficients.len() - base.coefficients.len(),
        })
        .collect();
    (req.progress)("joint selection (lasso path, Clarabel)");
    let (path, chosen) = select::select(
        &base.train_residuals,
        &base.heldout_residuals,
        &columns,
        n_eff,
    )?;
    let joint = match chosen.len() {
        0 => None,
        1 => Some(candidates[chosen[0]].clone()),
        _ => {
            (req.progress)(&format!(
                "joint refit of {}",
                chosen
                    .iter()
                    .map(|&i| candidates[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(" + ")
            ));
            let effects: Vec<&Candidate> = chosen
                .iter()
                .filter_map(|&i| CANDIDATES.iter().find(|c| c.name == candidates[i].name))
                .collect();
            let starts: Vec<(String, f64)> = chosen
                .iter()
                .flat_map(|&i| candidates[i].coefficients.clone())
                .collect();
            fit_with(&base, &effects, &starts, req.candidate_iter, req).ok()
        }
    };
    let ss0 = base.heldout_cost;
    let k_of = |f: &Fitted| f.coefficients.len() - base.coefficients.len();
    // The joint refit and each member of the support refitted alone, judged on the held-out
    // runs by the criterion: the best of them, if any beats the parametric fit. (A joint
    // refit can end in a worse local minimum than one of its members.)
    let mut options: Vec<&Fitted> = joint.iter().collect();
    options.extend(chosen.iter().map(|&i| &candidates[i]));
    let criteria: std::collections::BTreeMap<String, f64> = candidates
        .iter()
        .map(|f| {
            (
                f.name.clone(),
                select::criterion(ss0, f.heldout_cost, k_of(f), n_eff),
            )
        })
        .collect();
    // Against a reference, every candidate is an option, credited with what it explains
    // beyond what it explains in the reference.
    if req.reference.is_some() {
        options.extend(candidates.iter());
    }
    let credit = |f: &Fitted| -> f64 {
        if at_a_bound(f) {
            return f64::NEG_INFINITY;
        }
        let c = select::criterion(ss0, f.heldout_cost, k_of(f), n_eff);
        let r: f64 = req.reference.map_or(0.0, |r| {
            f.effects
                .iter()
                .map(|e| r.get(e).copied().unwrap_or(0.0).max(0.0))
                .sum()
        });
        c - r
    };
    let judged = options
        .into_iter()
        .map(|f| (f, credit(f)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let verdict = match judged {
        Some((j, crit)) if crit > 0.0 => Verdict {
            kind: "effects",
            effects: j.effects.clone(),
            criterion: crit,
            confidence: 1.0 / (1.0 + (-crit / 2.0).exp()),
            remaining_over_noise: over_noise(&j.energies, &noise_floor),
            words: format!(
                "{} explain{} the gap: the held-out output error falls from {:.3} to {:.3} (criterion {:.1})",
                j.effects.join(" and "),
                if j.effects.len() == 1 { "s" } else { "" },
                ss0,
                j.heldout_cost,
                crit
            ),
        },
        other => {
            let remaining = over_noise(&base.energies, &noise_floor);
            let crit = other.map_or(0.0, |o| o.1);
            let worst = base.heldout_nrmse[..3].iter().copied().fold(0.0, f64::max);
            if remaining > UNEXPLAINED_OVER_NOISE && worst > NEGLIGIBLE_NRMSE {
                Verdict {
                    kind: "unexplained",
                    effects: Vec::new(),
                    criterion: crit,
                    confidence: 0.0,
                    remaining_over_noise: remaining,
                    words: format!(
                        "no candidate removes the gap beyond what noise allows, and the residual is {remaining:.0}x its noise floor: the gap map says where it lies"
                    ),
                }
            } else {
                Verdict {
                    kind: "parametric_only",
                    effects: Vec::new(),
                    criterion: crit,
                    confidence: 0.0,
                    remaining_over_noise: remaining,
                    words: format!(
                        "the refitted design explains the runs: no candidate beats it beyond what noise allows (held-out NRMSE of u, v, r at most {worst:.3}; residual {remaining:.1}x its noise floor)"
                    ),
                }
            }
        }
    };
    let chosen_model = judged.filter(|j| j.1 > 0.0).map(|j| j.0.clone());
    let calibrated = chosen_model
        .as_ref()
        .map_or_else(|| base.design.clone(), |j| j.design.clone());
    Ok(Diagnosis {
        base,
        candidates,
        skipped,
        path,
        joint: chosen_model.or(joint),
        noise_floor,
        n_eff,
        verdict,
        criteria,
        calibrated,
        drive: req.drive,
    })
}

/// The residual energy over its noise floor above which a gap no candidate removes is called
/// "unexplained" rather than noise the parametric fit leaves.
pub const UNEXPLAINED_OVER_NOISE: f64 = 10.0;

/// A held-out NRMSE of u, v and r all below this is no gap to explain, whatever the noise
/// floor (runs with little or no measurement noise have a floor near zero).
pub const NEGLIGIBLE_NRMSE: f64 = 0.1;
