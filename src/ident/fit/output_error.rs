//! The output-error stage: whole replays of the training runs as batches on the batch runner,
//! minimised by a bounded Levenberg-Marquardt method whose every step is a Clarabel QP.

use super::equation_error::solve_bounded_ls;
use super::{Coefficient, FitError, Problem};
use crate::design::Design;
use crate::engine::{Backend, BatchConfig, Job, Reference};
use crate::ident::replay::{self, Recording};
use crate::model::swimmer::Mode;

/// Σ over recordings and channels u, v, r of NRMSE² of a replay with coefficients θ. (The
/// heading and position integrate every small forcing error of an open-loop replay, so on a
/// straight run they drift far more than they vary; the velocities do not.)
pub fn cost(pb: &Problem, theta: &[f64], recs: &[Recording]) -> f64 {
    bulk_cost_on(pb, &[theta.to_vec()], recs, &Backend::Cpu).map_or(f64::INFINITY, |c| c[0])
}

pub use crate::ident::replay::steps_per_frame;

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
    Ok(evaluate(pb, candidates, recs, backend, false)?
        .into_iter()
        .map(|e| e.cost)
        .collect())
}

/// The cost and the residual vector of each candidate (see [`output_error`]), the residuals in
/// one order for all candidates: each training run's measured frames of u, then v, then r,
/// each error divided by the channel's spread and the square root of its frame count, so that
/// their squares sum to the cost. An invalid or diverged candidate costs infinity.
pub fn bulk_residuals(
    pb: &Problem,
    candidates: &[Vec<f64>],
    backend: &Backend,
) -> Result<Vec<(f64, Vec<f64>)>, FitError> {
    Ok(evaluate(pb, candidates, pb.train, backend, true)?
        .into_iter()
        .map(|e| (e.cost, e.residuals))
        .collect())
}

/// A candidate's output error: its cost and, when asked for, its residual vector.
struct Evaluated {
    /// Σ over recordings and channels of NRMSE² (infinite for an invalid or diverged
    /// candidate).
    cost: f64,
    /// The residuals e/(σ_c √n_c) at every measured frame and channel of every recording, in
    /// one order for all candidates, so that their squares sum to `cost`.
    residuals: Vec<f64>,
}

/// Every candidate replayed on every recording: one batch per recording, one instance per
/// candidate, the tracking error accumulated (and with `residuals` recorded) as it steps.
fn evaluate(
    pb: &Problem,
    candidates: &[Vec<f64>],
    recs: &[Recording],
    backend: &Backend,
    residuals: bool,
) -> Result<Vec<Evaluated>, FitError> {
    let mut out: Vec<Evaluated> = candidates
        .iter()
        .map(|_| Evaluated {
            cost: 0.0,
            residuals: Vec::new(),
        })
        .collect();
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
        // The replays of this recording: the whole run from k0, or (multiple shooting) windows
        // of equal length, each from the recorded state at its first frame (a last, shorter
        // window is left out, so that the batch's instances share one duration).
        let total = rec.len() - k0;
        let len = pb.shooting_frames.map_or(total, |w| w.clamp(2, total));
        let starts: Vec<usize> = (0..total / len).map(|w| k0 + w * len).collect();
        let references: Vec<std::sync::Arc<Reference>> = starts
            .iter()
            .map(|&a| {
                std::sync::Arc::new(Reference {
                    steps_per_frame: spf as u64,
                    uvr: (a..a + len)
                        .map(|k| [rec.vel[0][k], rec.vel[1][k], rec.vel[2][k]])
                        .collect(),
                    record: residuals,
                })
            })
            .collect();
        let mut slots = Vec::new();
        let mut jobs = Vec::new();
        for (i, d) in designs.iter().enumerate() {
            let Some(d) = d else {
                out[i].cost = f64::INFINITY;
                continue;
            };
            let Ok((sw, inputs)) =
                replay::prepare_held(&d.swimmer(), rec, pb.drive, replay::FinStations::of(d))
            else {
                out[i].cost = f64::INFINITY;
                continue;
            };
            for (&a, r) in starts.iter().zip(&references) {
                let mut job = Job::new(
                    sw.clone(),
                    inputs[0],
                    replay::start_state(&sw, rec, &inputs, a),
                );
                job.reference = Some(r.clone());
                jobs.push(job);
            }
            slots.push(i);
        }
        let dt = rec.period_s / spf as f64;
        let cfg = BatchConfig {
            mode: Mode::Planar,
            dt_s: dt,
            duration_s: ((len - 1) * spf) as f64 * dt,
        };
        let outcomes = backend
            .run(&jobs, &cfg, &|_, _| {})
            .map_err(|e| FitError::Solver(format!("output-error batch: {e}")))?;
        // Per channel: the measured frames (window, frame) and the recording's spread over them.
        let measured: [Vec<(usize, usize)>; 3] = std::array::from_fn(|c| {
            (0..starts.len())
                .flat_map(|w| (1..len).map(move |f| (w, f)))
                .filter(|&(w, f)| references[w].uvr[f][c].is_finite())
                .collect()
        });
        let spread: [f64; 3] = std::array::from_fn(|c| {
            let v: Vec<f64> = measured[c]
                .iter()
                .map(|&(w, f)| references[w].uvr[f][c])
                .collect();
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt()
        });
        for (chunk, &i) in outcomes.chunks(starts.len().max(1)).zip(&slots) {
            if chunk.iter().any(|o| o.acc.diverged.is_some()) {
                out[i].cost = f64::INFINITY;
                continue;
            }
            for (c, sd) in spread.iter().enumerate().filter(|&(c, _)| pb.channels[c]) {
                let (sse, frames) = chunk.iter().fold((0.0, 0u64), |(s, n), o| {
                    (s + o.acc.tracking[c], n + o.acc.tracked_frames[c])
                });
                out[i].cost += sse / frames.max(1) as f64 / (sd * sd).max(1e-30);
            }
            if residuals {
                for c in (0..3).filter(|&c| pb.channels[c]) {
                    let w = 1.0 / (spread[c].max(1e-15) * (measured[c].len().max(1) as f64).sqrt());
                    for &(win, f) in &measured[c] {
                        let e = chunk[win].acc.residuals.get(f).map_or(f64::NAN, |r| r[c]);
                        if !e.is_finite() {
                            out[i].cost = f64::INFINITY;
                        }
                        out[i].residuals.push(e * w);
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Each coefficient's scale: the size of change that matters (a tenth of its physical range,
/// at most 1), for finite-difference steps, the prior and the reports.
fn scales(pb: &Problem) -> Vec<f64> {
    pb.free
        .iter()
        .map(|c| (0.1 * (c.upper - c.lower)).clamp(1e-3, 1.0))
        .collect()
}

/// `theta` with coefficient `j` moved by a forward-difference step (backward at its upper
/// bound), and the signed step.
fn perturbed(pb: &Problem, theta: &[f64], j: usize, scale: &[f64]) -> (Vec<f64>, f64) {
    let h = 1e-3 * scale[j];
    let step = if theta[j] + h <= pb.free[j].upper {
        h
    } else {
        -h
    };
    let mut t = theta.to_vec();
    t[j] += step;
    (t, step)
}

/// The residual vector at an estimate and its Jacobian (forward differences, one batch), in
/// the coefficients' own units, with their scales.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobian {
    /// The residuals at the estimate.
    pub residuals: Vec<f64>,
    /// ∂r/∂θ, residuals by coefficients.
    pub matrix: nalgebra::DMatrix<f64>,
    /// Each coefficient's scale.
    pub scale: Vec<f64>,
}

/// The Jacobian of the residuals at `theta`; `None` if the estimate or a perturbation does not
/// replay (diverges, or is not a valid design).
pub fn jacobian(
    pb: &Problem,
    theta: &[f64],
    backend: &Backend,
) -> Result<Option<Jacobian>, FitError> {
    let p = pb.free.len();
    let scale = scales(pb);
    let mut cands = vec![theta.to_vec()];
    let mut steps = Vec::new();
    for j in 0..p {
        let (t, h) = perturbed(pb, theta, j, &scale);
        cands.push(t);
        steps.push(h);
    }
    let e = evaluate(pb, &cands, pb.train, backend, true)?;
    let n = e[0].residuals.len();
    if n == 0
        || !e
            .iter()
            .all(|x| x.cost.is_finite() && x.residuals.len() == n)
    {
        return Ok(None);
    }
    let matrix = nalgebra::DMatrix::from_fn(n, p, |i, j| {
        (e[j + 1].residuals[i] - e[0].residuals[i]) / steps[j]
    });
    Ok(Some(Jacobian {
        residuals: e.into_iter().next().expect("the estimate").residuals,
        matrix,
        scale,
    }))
}

/// The output-error stage: a bounded Levenberg-Marquardt minimisation of the replays'
/// output error over the identifiable coefficients (`mask`), from the equation-error estimate
/// `qp` and from the starting design at once (equation error is biased towards zero for
/// coefficients of noisy regressors, which can leave its estimate in another basin); the better
/// end point wins. Returns θ, its cost and the iterations taken (the most of the two starts).
///
/// Each iteration, for every start still moving:
///
/// 1. the Jacobian J of the residual vector r by forward differences: the start and its p
///    perturbations of every start are **one batch** per training run on `backend`;
/// 2. three trial steps δ(μ) for μ ∈ {μ_k/4, μ_k, 4μ_k}, each the bounded least squares
///    `minimise ‖J·δ + r‖² + μ‖D·δ‖²  subject to  lower ≤ θ + δ ≤ upper`, a **Clarabel QP**,
///    with D² = diag(JᵀJ) (Marquardt's scaling);
/// 3. the trial points of every start as one batch; the best one is taken if it lowers the
///    cost, and μ adapted from the ratio ρ of actual to predicted reduction (ρ > 0.75: μ/3;
///    ρ < 0.25: 2μ); otherwise μ grows eightfold.
///
/// A start stops when its step is below 1e-4 of every coefficient's scale, when its cost falls
/// by less than 1e-6 relative, or when μ passes 1e8 (no step lowers the cost).
pub fn output_error(
    pb: &Problem,
    qp: &[f64],
    mask: &[bool],
    max_iter: usize,
    backend: &Backend,
) -> Result<(Vec<f64>, f64, usize), FitError> {
    let (ends, iterations) = levenberg_marquardt(
        pb,
        vec![(qp.to_vec(), mask.to_vec()), (pb.start(), mask.to_vec())],
        max_iter,
        backend,
    )?;
    let best = ends
        .into_iter()
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .expect("two starts");
    Ok((best.theta, best.cost, iterations))
}

/// The output error from one start, every coefficient free: the estimate, its cost and the
/// iterations taken.
pub fn output_error_from(
    pb: &Problem,
    start: &[f64],
    max_iter: usize,
    backend: &Backend,
) -> Result<(Vec<f64>, f64, usize), FitError> {
    let (ends, iterations) = levenberg_marquardt(
        pb,
        vec![(start.to_vec(), vec![true; start.len()])],
        max_iter,
        backend,
    )?;
    let end = ends.into_iter().next().expect("one start");
    Ok((end.theta, end.cost, iterations))
}

/// Where one start of [`levenberg_marquardt`] ended.
pub(super) struct End {
    /// The coefficients.
    pub theta: Vec<f64>,
    /// The output-error cost there (the data's, without the prior).
    pub cost: f64,
    /// The cost with the weak prior: what the method minimised.
    pub objective: f64,
}

/// The bounded Levenberg-Marquardt method of [`output_error`] from several starts at once,
/// each with its own mask of free coefficients (the others held at the start's values): every
/// start's perturbations are one batch, every start's trial points another. Returns where each
/// start ended, in order, and the iterations taken.
pub(super) fn levenberg_marquardt(
    pb: &Problem,
    starts: Vec<(Vec<f64>, Vec<bool>)>,
    max_iter: usize,
    backend: &Backend,
) -> Result<(Vec<End>, usize), FitError> {
    let p = pb.free.len();
    let scale = scales(pb);
    struct Start {
        theta: Vec<f64>,
        r: Vec<f64>,
        cost: f64,
        mu: f64,
        moving: bool,
        /// The weak prior's weight λ (set from the data's sensitivity at each iteration).
        lambda: f64,
        /// The coefficients it moves.
        free: Vec<usize>,
    }
    // The weak prior toward the nominal design (a Tikhonov term): λ‖(θ − θ₀)/s‖², λ = 1e-4 of
    // the largest squared singular value of the scaled sensitivity. A combination the data
    // determine is theirs; one they do not (a sensitivity under 1/100 of the best) is
    // regularised toward θ₀ rather than left free to wander, but what it ends at is not a
    // measurement: `sensitivity` names it as not determined. (A prior of fixed weight, 0.01-1
    // per scale unit squared, pulls the determined coefficients too: it raises the held-out
    // NRMSE on open-nominal from 0.20/0.54/0.24 to 0.17-0.58/0.71-0.97/0.31-0.66.)
    let theta0 = pb.start();
    let prior = |theta: &[f64], lambda: f64| -> f64 {
        lambda
            * theta
                .iter()
                .zip(&theta0)
                .zip(&scale)
                .map(|((t, t0), s)| ((t - t0) / s).powi(2))
                .sum::<f64>()
    };
    let thetas: Vec<Vec<f64>> = starts.iter().map(|s| s.0.clone()).collect();
    let first = evaluate(pb, &thetas, pb.train, backend, true)?;
    let mut st: Vec<Start> = starts
        .into_iter()
        .zip(first)
        .map(|((theta, mask), e)| {
            let free: Vec<usize> = (0..p).filter(|&j| mask[j]).collect();
            Start {
                theta,
                moving: e.cost.is_finite() && !free.is_empty(),
                r: e.residuals,
                cost: e.cost,
                mu: 1e-3,
                lambda: 0.0,
                free,
            }
        })
        .collect();
    let mut iterations = 0;
    while iterations < max_iter && st.iter().any(|s| s.moving) {
        iterations += 1;
        // 1. Perturbations of every moving start, one batch.
        let mut cands = Vec::new();
        let mut steps = Vec::new();
        for s in st.iter().filter(|s| s.moving) {
            for &j in &s.free {
                let (t, h) = perturbed(pb, &s.theta, j, &scale);
                cands.push(t);
                steps.push(h);
            }
        }
        let evals = evaluate(pb, &cands, pb.train, backend, true)?;
        // 2. Trial steps per start.
        let mut trials: Vec<(usize, f64, Vec<f64>, f64)> = Vec::new(); // start, μ, θ, predicted
        let mut k = 0;
        for (si, s) in st.iter_mut().enumerate() {
            if !s.moving {
                continue;
            }
            let free = s.free.clone();
            let n = s.r.len();
            let mut jac = nalgebra::DMatrix::zeros(n, free.len());
            let mut ok = true;
            for (col, _) in free.iter().enumerate() {
                let e = &evals[k + col];
                if !e.cost.is_finite() || e.residuals.len() != n {
                    ok = false;
                    break;
                }
                for i in 0..n {
                    jac[(i, col)] = (e.residuals[i] - s.r[i]) / steps[k + col];
                }
            }
            k += free.len();
            if !ok {
                continue;
            }
            let r = nalgebra::DVector::from_vec(s.r.clone());
            let d2: Vec<f64> = (0..free.len())
                .map(|c| jac.column(c).norm_squared().max(1e-12))
                .collect();
            let scaled =
                nalgebra::DMatrix::from_fn(n, free.len(), |i, c| jac[(i, c)] * scale[free[c]]);
            let smax = scaled.singular_values().max();
            s.lambda = 1e-4 * smax * smax;
            let m = free.len();
            for mu in [s.mu / 4.0, s.mu, 4.0 * s.mu] {
                // Rows: the data, the prior, the damping.
                let mut a = nalgebra::DMatrix::zeros(n + 2 * m, m);
                a.view_mut((0, 0), (n, m)).copy_from(&jac);
                let mut b = nalgebra::DVector::zeros(n + 2 * m);
                b.rows_mut(0, n).copy_from(&(-&r));
                for (c, &j) in free.iter().enumerate() {
                    let w = s.lambda.sqrt() / scale[j];
                    a[(n + c, c)] = w;
                    b[n + c] = -w * (s.theta[j] - theta0[j]);
                    a[(n + m + c, c)] = (mu * d2[c]).sqrt();
                }
                let bounds: Vec<Coefficient> = free
                    .iter()
                    .map(|&j| Coefficient {
                        name: pb.free[j].name,
                        lower: pb.free[j].lower - s.theta[j],
                        upper: pb.free[j].upper - s.theta[j],
                    })
                    .collect();
                // A damping whose step QP Clarabel cannot solve (it stalls, "insufficient
                // progress", on a nearly singular system) is left out of the trials; a start
                // none of whose trials solve stops where it is (step 3).
                let Ok((delta, _)) = solve_bounded_ls(&a, &b, &bounds) else {
                    continue;
                };
                let dv = nalgebra::DVector::from_vec(delta.clone());
                let mut t = s.theta.clone();
                for (c, &j) in free.iter().enumerate() {
                    t[j] = (t[j] + delta[c]).clamp(pb.free[j].lower, pb.free[j].upper);
                }
                let predicted = s.cost + prior(&s.theta, s.lambda)
                    - (&jac * &dv + &r).norm_squared()
                    - prior(&t, s.lambda);
                trials.push((si, mu, t, predicted));
            }
        }
        // 3. Trial points, one batch; the best per start.
        let thetas: Vec<Vec<f64>> = trials.iter().map(|t| t.2.clone()).collect();
        let tried = evaluate(pb, &thetas, pb.train, backend, true)?;
        for (si, s) in st.iter_mut().enumerate() {
            if !s.moving {
                continue;
            }
            let objective = |cost: f64, theta: &[f64]| cost + prior(theta, s.lambda);
            let best = trials
                .iter()
                .zip(&tried)
                .filter(|(t, _)| t.0 == si)
                .min_by(|a, b| objective(a.1.cost, &a.0.2).total_cmp(&objective(b.1.cost, &b.0.2)));
            let Some(((_, mu, theta, predicted), e)) = best else {
                s.moving = false;
                continue;
            };
            let (now, then) = (objective(s.cost, &s.theta), objective(e.cost, theta));
            if then < now {
                let rho = (now - then) / predicted.max(1e-300);
                let step = theta
                    .iter()
                    .zip(&s.theta)
                    .zip(&scale)
                    .map(|((a, b), sc)| (a - b).abs() / sc)
                    .fold(0.0, f64::max);
                let gain = (now - then) / now.max(1e-300);
                s.mu = if rho > 0.75 {
                    mu / 3.0
                } else if rho < 0.25 {
                    2.0 * mu
                } else {
                    *mu
                };
                s.theta = theta.clone();
                s.cost = e.cost;
                s.r = e.residuals.clone();
                if step < 1e-4 || gain < 1e-6 {
                    s.moving = false;
                }
            } else {
                s.mu *= 8.0;
                if s.mu > 1e8 {
                    s.moving = false;
                }
            }
        }
    }
    Ok((
        st.into_iter()
            .map(|s| End {
                objective: s.cost + prior(&s.theta, s.lambda),
                theta: s.theta,
                cost: s.cost,
            })
            .collect(),
        iterations,
    ))
}
