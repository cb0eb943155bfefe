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
//! whole replays, by a compass search whose 2p candidates per iteration are evaluated as one
//! batch ([`bulk_cost`], in parallel).
//!
//! ## Reference
//!
//! Goodarzi & Stellato (2024), Clarabel: an interior-point solver for conic programs with
//! quadratic objectives; Ljung (1999), *System Identification*, §7 (prediction and output
//! error).

use super::replay::{self, Drive, Recording};
use crate::engine::{Backend, BatchConfig, Job, Reference};
use crate::design::Design;
use crate::model::swimmer::{Mode, Swimmer, idx};
use serde::Serialize;
use std::collections::BTreeMap;

/// A coefficient that can be fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficient {
    /// Name (the design key, or added_mass.surge|sway|yaw).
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
pub const KNOWN: [Coefficient; 9] = [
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
        name: "added_mass.surge",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "added_mass.sway",
        lower: 0.0,
        upper: 10.0,
    },
    Coefficient {
        name: "added_mass.yaw",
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
];

/// The default free set.
pub const DEFAULT_FREE: [&str; 7] = [
    "drag.axial_scale",
    "drag.lateral_scale",
    "added_mass.surge",
    "added_mass.sway",
    "added_mass.yaw",
    "caudal_fin.lift_slope_scale",
    "pectoral_fins.cd0",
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
    match name {
        "drag.axial_scale" => d.drag.axial_scale,
        "drag.lateral_scale" => d.drag.lateral_scale,
        "added_mass.surge" => d.added_mass.scale[0],
        "added_mass.sway" => d.added_mass.scale[1],
        "added_mass.yaw" => d.added_mass.scale[5],
        "caudal_fin.lift_slope_scale" => d.caudal_fin.fin.lift_slope_scale,
        "caudal_fin.oswald" => d.caudal_fin.fin.oswald,
        "caudal_fin.cd0" => d.caudal_fin.fin.cd0,
        "pectoral_fins.cd0" => d.pectoral_fins.as_ref().map_or(0.0, |p| p.fin.cd0),
        _ => f64::NAN,
    }
}

fn set(d: &mut Design, name: &str, v: f64) {
    match name {
        "drag.axial_scale" => d.drag.axial_scale = v,
        "drag.lateral_scale" => d.drag.lateral_scale = v,
        "added_mass.surge" => d.added_mass.scale[0] = v,
        "added_mass.sway" => d.added_mass.scale[1] = v,
        "added_mass.yaw" => d.added_mass.scale[5] = v,
        "caudal_fin.lift_slope_scale" => d.caudal_fin.fin.lift_slope_scale = v,
        "caudal_fin.oswald" => d.caudal_fin.fin.oswald = v,
        "caudal_fin.cd0" => d.caudal_fin.fin.cd0 = v,
        "pectoral_fins.cd0" => {
            if let Some(p) = &mut d.pectoral_fins {
                p.fin.cd0 = v
            }
        }
        _ => {}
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

/// The equation errors (surge, sway, yaw rows) at every usable frame of the recordings.
#[allow(
    clippy::needless_range_loop,
    reason = "k indexes several per-frame series at once"
)]
fn equation_errors(design: &Design, recs: &[Recording]) -> Vec<[f64; 3]> {
    let sw = design.swimmer();
    let m = sw.apparent_mass();
    let rows = [0usize, 1, 5];
    let mut out = Vec::new();
    for rec in recs {
        let Ok((swr, inputs)) = replay::prepare(&sw, rec, Drive::Fin, design.caudal_fin.hc_x_m)
        else {
            continue;
        };
        let margin = 6;
        for k in margin..rec.len().saturating_sub(margin) {
            if rec.filled[k] {
                continue;
            }
            let mut s = [0.0; crate::model::swimmer::STATE_LEN];
            s[idx::U] = rec.vel[0][k];
            s[idx::V] = rec.vel[1][k];
            s[idx::R] = rec.vel[2][k];
            s[idx::PSI] = rec.pose[2][k];
            s[idx::PHASE] = rec.t[k];
            let loads = swr.loads(
                &s,
                &inputs[k],
                Mode::Planar,
                &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            );
            let acc = [rec.acc[0][k], 0.0, 0.0, 0.0, 0.0, 0.0];
            let mut nud = acc;
            nud[1] = rec.acc[1][k];
            nud[5] = rec.acc[2][k];
            let mut e = [0.0; 3];
            for (i, &r) in rows.iter().enumerate() {
                let mnu: f64 = (0..6).map(|j| m[r][j] * nud[j]).sum();
                e[i] = mnu - loads.total[r];
            }
            out.push(e);
        }
    }
    out
}

/// One coefficient's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Value (the starting value when not identifiable).
    pub value: f64,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Standard deviation from the equation-error covariance.
    pub std: f64,
    /// Whether the data pin it down.
    pub identifiable: bool,
    /// Whether the estimate sits on a bound.
    pub at_bound: bool,
    /// Variance inflation factor of its regressor.
    pub vif: f64,
    /// Why it is flagged, if it is.
    pub note: Option<String>,
}

/// The equation-error stage's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QpResult {
    /// Clarabel's status of the last solve.
    pub status: String,
    /// Per coefficient.
    pub free: BTreeMap<String, Estimate>,
    /// The values, in the problem's order (unidentifiable ones at their start).
    #[serde(skip)]
    pub theta: Vec<f64>,
    /// RMS weighted residual before and after.
    pub residual_rms: [f64; 2],
    /// Equations used.
    pub equations: usize,
}

fn solve_bounded_ls(
    jw: &nalgebra::DMatrix<f64>,
    bw: &nalgebra::DVector<f64>,
    free: &[Coefficient],
) -> Result<(Vec<f64>, String), FitError> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };
    let p = free.len();
    let jtj = jw.transpose() * jw;
    let jtb = jw.transpose() * bw;
    let dense: Vec<Vec<f64>> = (0..p)
        .map(|i| (0..p).map(|j| 2.0 * jtj[(i, j)]).collect())
        .collect();
    let pm = CscMatrix::from(&dense).to_triu();
    let q: Vec<f64> = (0..p).map(|i| -2.0 * jtb[i]).collect();
    // θ ≤ upper and −θ ≤ −lower.
    let mut a = vec![vec![0.0; p]; 2 * p];
    let mut b = vec![0.0; 2 * p];
    for i in 0..p {
        a[i][i] = 1.0;
        b[i] = free[i].upper;
        a[p + i][i] = -1.0;
        b[p + i] = -free[i].lower;
    }
    let am = CscMatrix::from(&a);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| FitError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&pm, &q, &am, &b, &[NonnegativeConeT(2 * p)], settings)
        .map_err(|e| FitError::Solver(format!("{e:?}")))?;
    solver.solve();
    let status = solver.solution.status;
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved | SolverStatus::MaxIterations => {}
        other => return Err(FitError::Solver(format!("status {other:?}"))),
    }
    Ok((solver.solution.x.clone(), format!("{status:?}")))
}

/// The equation-error stage.
pub fn equation_error(pb: &Problem) -> Result<QpResult, FitError> {
    let p = pb.free.len();
    let mut theta = pb.start();
    let e0 = equation_errors(&pb.design_with(&theta), pb.train);
    let n = e0.len();
    if n < 10 * p {
        return Err(FitError::Settings(format!(
            "{n} usable frames in the training runs for {p} coefficients: need at least {}",
            10 * p
        )));
    }
    let w: [f64; 3] = std::array::from_fn(|r| {
        let ms = e0.iter().map(|e| e[r] * e[r]).sum::<f64>() / n as f64;
        1.0 / ms.max(1e-30)
    });
    let weighted = |e: &[[f64; 3]]| -> nalgebra::DVector<f64> {
        nalgebra::DVector::from_fn(3 * e.len(), |i, _| e[i / 3][i % 3] * w[i % 3].sqrt())
    };
    let rms = |v: &nalgebra::DVector<f64>| (v.norm_squared() / v.len() as f64).sqrt();
    let r_before = rms(&weighted(&e0));
    let mut status = String::new();
    let mut jw = nalgebra::DMatrix::zeros(3 * n, p);
    for _ in 0..3 {
        let base = pb.design_with(&theta);
        let ew = weighted(&equation_errors(&base, pb.train));
        for j in 0..p {
            let c = pb.free[j];
            let h = 1e-3 * (c.upper - c.lower).clamp(1e-6, 1.0);
            let mut t2 = theta.clone();
            let dir = if t2[j] + h <= c.upper { 1.0 } else { -1.0 };
            t2[j] += dir * h;
            let e2 = weighted(&equation_errors(&pb.design_with(&t2), pb.train));
            for i in 0..3 * n {
                jw[(i, j)] = (e2[i] - ew[i]) / (dir * h);
            }
        }
        // e(θ) ≈ e(θ0) + J(θ − θ0) → minimise ‖Jθ − (Jθ0 − e0)‖².
        let b = &jw * nalgebra::DVector::from_vec(theta.clone()) - &ew;
        let (x, s) = solve_bounded_ls(&jw, &b, &pb.free)?;
        status = s;
        theta = x
            .iter()
            .zip(&pb.free)
            .map(|(v, c)| v.clamp(c.lower, c.upper))
            .collect();
    }
    let final_e = weighted(&equation_errors(&pb.design_with(&theta), pb.train));
    let r_after = rms(&final_e);
    // Uncertainty and identifiability.
    let jtj = jw.transpose() * &jw;
    let dof = (3 * n).saturating_sub(p).max(1) as f64;
    let sigma2 = final_e.norm_squared() / dof;
    let cov = jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| nalgebra::DMatrix::from_element(p, p, f64::INFINITY));
    let mut free = BTreeMap::new();
    let start = pb.start();
    for j in 0..p {
        let c = pb.free[j];
        let std = (sigma2 * cov[(j, j)]).abs().sqrt();
        // VIF from the regressor's R² on the others: (JᵀJ)⁻¹_jj · (JᵀJ)_jj for centred-free
        // columns is 1/(1 − R²) when the columns are scaled alike.
        let vif = cov[(j, j)] * jtj[(j, j)];
        let at_bound = (theta[j] - c.lower).abs() < 1e-6 * (1.0 + c.lower.abs())
            || (c.upper - theta[j]).abs() < 1e-6 * (1.0 + c.upper.abs());
        // Relative to the value, or to a tenth of the range for a value near zero.
        let rel = std / theta[j].abs().max(0.1 * (c.upper - c.lower).min(1.0));
        let identifiable = vif.is_finite() && vif < 30.0 && (rel < 0.5 || at_bound);
        let note = if !identifiable {
            let partner = (0..p)
                .filter(|&k| k != j)
                .max_by(|&a, &b| {
                    let ca = (cov[(j, a)] / (cov[(j, j)] * cov[(a, a)]).sqrt()).abs();
                    let cb = (cov[(j, b)] / (cov[(j, j)] * cov[(b, b)]).sqrt()).abs();
                    ca.total_cmp(&cb)
                })
                .map(|k| pb.free[k].name);
            Some(format!(
                "not identifiable from these runs (VIF {vif:.0}, relative std {:.0} %{}); kept at its starting value {}",
                100.0 * rel,
                partner.map_or(String::new(), |k| format!(", most collinear with {k}")),
                start[j]
            ))
        } else if at_bound {
            Some("at its bound: the data push it beyond the physical range".into())
        } else {
            None
        };
        free.insert(
            c.name.to_string(),
            Estimate {
                value: if identifiable { theta[j] } else { start[j] },
                lower: c.lower,
                upper: c.upper,
                std,
                identifiable,
                at_bound,
                vif,
                note,
            },
        );
    }
    let theta_out: Vec<f64> = pb.free.iter().map(|c| free[c.name].value).collect();
    Ok(QpResult {
        status,
        free,
        theta: theta_out,
        residual_rms: [r_before, r_after],
        equations: 3 * n,
    })
}

/// Σ over recordings and channels u, v, r of NRMSE² of a replay with coefficients θ. (The
/// heading and position integrate every small forcing error of an open-loop replay, so on a
/// straight run they drift far more than they vary; the velocities do not.)
pub fn cost(pb: &Problem, theta: &[f64], recs: &[Recording]) -> f64 {
    bulk_cost_on(pb, &[theta.to_vec()], recs, &Backend::Cpu).map_or(f64::INFINITY, |c| c[0])
}

/// Steps per frame for a replay at about 2 ms.
pub fn steps_per_frame(rec: &Recording) -> usize {
    ((rec.period_s / 0.002).ceil() as usize).max(1)
}

/// Costs of many candidates at once: each training run becomes one batch of replays, one
/// instance per candidate, whose tracking errors the batch runner accumulates as it steps.
pub fn bulk_cost(
    pb: &Problem,
    candidates: &[Vec<f64>],
    backend: &Backend,
) -> Result<Vec<f64>, FitError> {
    bulk_cost_on(pb, candidates, pb.train, backend)
}

fn bulk_cost_on(
    pb: &Problem,
    candidates: &[Vec<f64>],
    recs: &[Recording],
    backend: &Backend,
) -> Result<Vec<f64>, FitError> {
    let mut total = vec![0.0; candidates.len()];
    let designs: Vec<Option<Design>> = candidates
        .iter()
        .map(|t| {
            let d = pb.design_with(t);
            d.validate(std::path::Path::new("candidate"))
                .is_ok()
                .then_some(d)
        })
        .collect();
    for rec in recs {
        let spf = steps_per_frame(rec);
        let k0 = rec.start.min(rec.len().saturating_sub(1));
        let reference = std::sync::Arc::new(Reference {
            steps_per_frame: spf as u64,
            uvr: (k0..rec.len())
                .map(|k| [rec.vel[0][k], rec.vel[1][k], rec.vel[2][k]])
                .collect(),
        });
        let mut slots = Vec::new();
        let mut jobs = Vec::new();
        for (i, d) in designs.iter().enumerate() {
            let Some(d) = d else {
                total[i] = f64::INFINITY;
                continue;
            };
            let Ok((sw, inputs)) =
                replay::prepare(&d.swimmer(), rec, Drive::Fin, d.caudal_fin.hc_x_m)
            else {
                total[i] = f64::INFINITY;
                continue;
            };
            let mut job = Job::new(sw, inputs[0], replay::initial_state(rec, &inputs));
            job.reference = Some(reference.clone());
            jobs.push(job);
            slots.push(i);
        }
        let dt = rec.period_s / spf as f64;
        let cfg = BatchConfig {
            mode: Mode::Planar,
            dt_s: dt,
            duration_s: ((rec.len() - 1 - k0) * spf) as f64 * dt,
        };
        let outcomes = backend
            .run(&jobs, &cfg, &|_, _| {})
            .map_err(|e| FitError::Solver(format!("output-error batch: {e}")))?;
        let spread: [f64; 3] = std::array::from_fn(|c| {
            let v: Vec<f64> = reference.uvr[1..]
                .iter()
                .map(|m| m[c])
                .filter(|x| x.is_finite())
                .collect();
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt()
        });
        for (o, &i) in outcomes.iter().zip(&slots) {
            if o.acc.diverged.is_some() {
                total[i] = f64::INFINITY;
                continue;
            }
            for ((sse, frames), sd) in o.acc.tracking.iter().zip(o.acc.tracked_frames).zip(spread) {
                total[i] += sse / frames.max(1) as f64 / (sd * sd).max(1e-30);
            }
        }
    }
    Ok(total)
}

/// The output-error stage: compass searches over the identifiable coefficients (`mask`) from
/// the equation-error estimate `qp` and from the starting design, each iteration's 2p
/// candidates evaluated as one batch on `backend`; the better end point wins (equation error is
/// biased towards zero for coefficients of noisy regressors, which can leave its estimate in
/// another basin). Returns θ, its cost and the iterations taken.
pub fn output_error(
    pb: &Problem,
    qp: &[f64],
    mask: &[bool],
    max_iter: usize,
    backend: &Backend,
) -> Result<(Vec<f64>, f64, usize), FitError> {
    let a = compass(pb, qp, mask, max_iter, backend)?;
    let b = compass(pb, &pb.start(), mask, max_iter, backend)?;
    let it = a.2 + b.2;
    Ok(if b.1 < a.1 {
        (b.0, b.1, it)
    } else {
        (a.0, a.1, it)
    })
}

fn compass(
    pb: &Problem,
    start: &[f64],
    mask: &[bool],
    max_iter: usize,
    backend: &Backend,
) -> Result<(Vec<f64>, f64, usize), FitError> {
    let mut theta = start.to_vec();
    let mut best = bulk_cost(pb, std::slice::from_ref(&theta), backend)?[0];
    let mut step: Vec<f64> = pb
        .free
        .iter()
        .zip(start)
        .map(|(c, v)| (0.25 * v.abs()).max(0.05 * (c.upper - c.lower).min(1.0)))
        .collect();
    let mut it = 0;
    while it < max_iter {
        it += 1;
        let mut cands = Vec::new();
        for j in 0..theta.len() {
            if !mask[j] {
                continue;
            }
            for s in [-1.0, 1.0] {
                let mut t = theta.clone();
                t[j] = (t[j] + s * step[j]).clamp(pb.free[j].lower, pb.free[j].upper);
                if t[j] != theta[j] {
                    cands.push(t);
                }
            }
        }
        if cands.is_empty() {
            break;
        }
        let costs = bulk_cost(pb, &cands, backend)?;
        let (k, c) = costs
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, c)| (k, *c))
            .expect("candidates");
        if c < best {
            best = c;
            theta = cands[k].clone();
        } else {
            for s in step.iter_mut() {
                *s *= 0.5;
            }
            if step
                .iter()
                .zip(&theta)
                .zip(mask)
                .filter(|(_, m)| **m)
                .all(|((s, v), _)| *s < 0.01 * v.abs().max(0.01))
            {
                break;
            }
        }
    }
    Ok((theta, best, it))
}

/// NRMSE per channel ([`replay::CHANNELS`]) of each recording replayed with design `d`.
pub fn report(d: &Design, recs: &[Recording]) -> BTreeMap<String, BTreeMap<String, f64>> {
    let sw: Swimmer = d.swimmer();
    recs.iter()
        .map(|rec| {
            let e = match replay::prepare(&sw, rec, Drive::Fin, d.caudal_fin.hc_x_m) {
                Ok((s, inputs)) => {
                    replay::replay(&s, &inputs, rec, Mode::Planar, steps_per_frame(rec)).nrmse(rec)
                }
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
    /// `fit.json`.
    pub json: serde_json::Value,
    /// The held-out overlay (recorded, nominal and fitted), if a run was held out.
    pub plot: Option<Vec<u8>>,
    /// Wall time (s).
    pub wall_s: f64,
}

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

/// Runs the whole fit of a collection: recordings, the split, both stages, the reports.
pub fn fit_collection(req: &FitRequest) -> Result<FitOutcome, FitError> {
    use crate::track::savgol::SavGol;
    let started = std::time::Instant::now();
    let bad = |m: String| FitError::Settings(m);
    let mut recs = Vec::new();
    let dirs = crate::io::run::collection(req.collection).map_err(|e| bad(e.to_string()))?;
    for dir in dirs {
        let run = crate::io::run::Run::load(&dir).map_err(|e| bad(e.to_string()))?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or(run.meta.name.clone());
        let mut rec = Recording::from_run(
            &run,
            SavGol {
                window: 7,
                order: 3,
            },
            SavGol {
                window: 11,
                order: 3,
            },
        )?;
        rec.name = name;
        recs.push(rec);
    }
    for n in req.train.iter().chain(req.test) {
        if !recs.iter().any(|r| &r.name == n) {
            return Err(bad(format!(
                "run `{n}` is not in {}",
                req.collection.display()
            )));
        }
    }
    let test_names: Vec<String> = if req.test.is_empty() {
        if recs.len() < 2 {
            return Err(bad(format!(
                "{}: a fit needs at least two runs (one held out); give --test to choose",
                req.collection.display()
            )));
        }
        vec![recs[recs.len() - 1].name.clone()]
    } else {
        req.test.to_vec()
    };
    let (held, fit_recs): (Vec<Recording>, Vec<Recording>) =
        recs.into_iter().partition(|r| test_names.contains(&r.name));
    let fit_recs: Vec<Recording> = fit_recs
        .into_iter()
        .filter(|r| req.train.is_empty() || req.train.contains(&r.name))
        .collect();
    let free: Vec<String> = if req.free.is_empty() {
        DEFAULT_FREE.iter().map(|s| s.to_string()).collect()
    } else {
        req.free.to_vec()
    };
    let d = req.design;
    let pb = Problem::new(d, &free, &fit_recs)?;
    let qp = equation_error(&pb)?;
    let mask: Vec<bool> = pb
        .free
        .iter()
        .map(|c| qp.free[c.name].identifiable)
        .collect();
    let (theta, oe_cost, iters) = if req.max_iter > 0 {
        output_error(&pb, &qp.theta, &mask, req.max_iter, req.backend)?
    } else {
        (qp.theta.clone(), f64::NAN, 0)
    };
    let designs = [
        ("nominal", d.clone()),
        ("qp", pb.design_with(&qp.theta)),
        ("output_error", pb.design_with(&theta)),
    ];
    let mut train_r = BTreeMap::new();
    let mut held_r = BTreeMap::new();
    for (name, dd) in &designs {
        train_r.insert(name.to_string(), report(dd, &fit_recs));
        held_r.insert(name.to_string(), report(dd, &held));
    }
    let mut free_json = serde_json::Map::new();
    for (c, v) in pb.free.iter().zip(&theta) {
        let e = &qp.free[c.name];
        free_json.insert(
            c.name.to_string(),
            serde_json::json!({"value": v, "qp_value": e.value, "lower": c.lower, "upper": c.upper, "std": e.std, "identifiable": e.identifiable, "at_bound": e.at_bound, "vif": e.vif, "note": e.note}),
        );
    }
    let plot = match held.first() {
        Some(h) => {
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
            let refs: Vec<(&str, &replay::Replayed)> =
                sims.iter().map(|(n, r)| (n.as_str(), r)).collect();
            Some(
                replay::overlay_png(
                    &format!(
                        "held-out {}: recorded, nominal and fitted (fig. 5-16)",
                        h.name
                    ),
                    h,
                    &refs,
                )
                .map_err(|e| bad(e.to_string()))?,
            )
        }
        None => None,
    };
    let wall_s = started.elapsed().as_secs_f64();
    let train_names: Vec<String> = fit_recs.iter().map(|r| r.name.clone()).collect();
    let held_names: Vec<String> = held.iter().map(|r| r.name.clone()).collect();
    let json = serde_json::json!({
        "design": d.name, "free": free_json, "solver_status": qp.status, "equations": qp.equations,
        "equation_residual_rms": {"nominal": qp.residual_rms[0], "qp": qp.residual_rms[1]},
        "output_error": {"cost": oe_cost, "iterations": iters, "backend": req.backend.name(), "adapter": req.backend.adapter()},
        "train_runs": train_names, "heldout_runs": held_names,
        "train": train_r.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect::<BTreeMap<_, _>>(),
        "heldout": held_r.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect::<BTreeMap<_, _>>(),
        "per_run": {"train": train_r, "heldout": held_r},
        "wall_s": wall_s,
    });
    let mut fitted = designs[2].1.clone();
    fitted.name = format!("{}-fitted", d.name);
    Ok(FitOutcome {
        heldout: designs
            .iter()
            .map(|(n, _)| (*n, mean_nrmse(&held_r[*n])))
            .collect(),
        free: pb.free.clone(),
        qp,
        theta,
        output_error: (oe_cost, iters),
        fitted,
        runs: (train_names, held_names),
        json,
        plot,
        wall_s,
    })
}
