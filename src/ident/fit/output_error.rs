//! The output-error stage: whole replays of the training runs as batches on the batch runner,
//! minimised by compass search.

use super::{FitError, Problem};
use crate::design::Design;
use crate::engine::{Backend, BatchConfig, Job, Reference};
use crate::ident::replay::{self, Drive, Recording};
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
