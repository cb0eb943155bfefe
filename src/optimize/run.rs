//! Running an optimisation: generations as batches, the studies (nominal, robust, comparison
//! design); the work directory that lets `--resume` go on is [`super::work`].

use super::cmaes::{CmaEs, Fitness, Stop, reflect};
use super::nsga2::Nsga2;
pub use super::work::{Work, work_dir};
use super::{Metric, OptimizeError, Problem, Statistic};
use crate::design::Design;
use crate::engine::{Backend, BatchConfig};
use crate::sweep::{Column, Row, run_designs};
use serde::Serialize;

/// The constraint values of one evaluation (under the nominal coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Constraints {
    /// Conventional Strouhal number.
    pub strouhal: f64,
    /// Caudal fin area (m²).
    pub fin_area_m2: f64,
    /// Peak servo torque (N·m).
    pub servo_torque_n_m: f64,
    /// Peak servo rate (rad/s).
    pub servo_rate_rad_s: f64,
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Generation (from 0, over restarts).
    pub generation: usize,
    /// Its index in the generation.
    pub candidate: usize,
    /// Normalised coordinates.
    #[serde(skip)]
    pub u: Vec<f64>,
    /// Variable values.
    pub values: Vec<f64>,
    /// Each objective in its own units under the nominal coefficients.
    pub objectives: Vec<f64>,
    /// Each objective's robust statistic over the coefficient samples (robust study only).
    pub robust: Option<Vec<f64>>,
    /// What the optimiser minimised, per objective (or the weighted sum, alone).
    #[serde(skip)]
    pub minimised: Vec<f64>,
    /// Total relative constraint violation (0: feasible; infinite: failed).
    pub violation: f64,
    /// The constraint values.
    pub constraints: Constraints,
    /// Why it failed, if it did (invalid design, diverged, metric undefined).
    pub failure: Option<String>,
}

/// Best and median per generation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenerationStat {
    /// Generation.
    pub generation: usize,
    /// Simulated candidates so far (unique points).
    pub evaluations: usize,
    /// The best feasible minimised value so far (first objective for a Pareto study).
    pub best_so_far: f64,
    /// Feasible candidates in this generation.
    pub feasible: usize,
    /// Candidates in this generation.
    pub size: usize,
}

/// One optimisation of one design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// `nominal`, `robust` or `compare`.
    pub name: String,
    /// The design optimised.
    pub design: String,
    /// Every evaluation, in order.
    pub evaluations: Vec<Evaluation>,
    /// Unique simulated candidates.
    pub simulated: usize,
    /// Per generation.
    pub generations: Vec<GenerationStat>,
    /// The best feasible evaluation (single objective), index into `evaluations`.
    pub best: Option<usize>,
    /// The feasible non-dominated evaluations (Pareto), indices.
    pub front: Vec<usize>,
    /// Why it stopped.
    pub stop: String,
    /// Wall time (s).
    pub wall_s: f64,
}

/// The whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Studies in order: nominal, then robust and compare where asked.
    pub studies: Vec<Study>,
    /// Each objective's value for the base design (the weights' reference).
    pub reference: Vec<f64>,
    /// With a robust study: each optimum under the other's conditions, `[nominal optimum,
    /// robust optimum]` × `[nominal value, robust statistic]` of the first objective.
    pub robust_comparison: Option<[[f64; 2]; 2]>,
    /// Batches taken from the work directory on `--resume`.
    pub resumed_batches: usize,
}

/// Evaluates candidates (normalised points) of one study in one batch.
struct Evaluator<'a> {
    pb: &'a Problem,
    base: Design,
    cfg: BatchConfig,
    backend: &'a Backend,
    /// Coefficient sets: the estimate first, then the draws (robust study), or none.
    coefficient_sets: Vec<Vec<f64>>,
    reference: Vec<f64>,
    progress: &'a (dyn Fn(&str) + Sync),
}

/// `v`'s statistic over samples of a minimised quantity (larger is worse).
fn statistic(v: &[f64], s: Statistic, q: f64) -> f64 {
    match s {
        Statistic::Mean => v.iter().sum::<f64>() / v.len().max(1) as f64,
        Statistic::Worst => v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        Statistic::Quantile => {
            let mut w = v.to_vec();
            w.sort_by(f64::total_cmp);
            // The (1 − q) quantile, linear between order statistics.
            let pos = (1.0 - q) * (w.len() - 1) as f64;
            let (i, f) = (pos.floor() as usize, pos.fract());
            w[i] + f * (w[(i + 1).min(w.len() - 1)] - w[i])
        }
    }
}

impl Evaluator<'_> {
    fn metric(&self, row: &Row, m: Metric) -> Option<f64> {
        let (c, _) = m.column();
        row.get(c).filter(|x| x.is_finite())
    }

    fn violation(&self, d: &Design, row: &Row) -> (f64, Constraints) {
        let c = &self.pb.spec.constraints;
        let nan = f64::NAN;
        let cons = Constraints {
            strouhal: row.get(Column::StrouhalConventional).unwrap_or(nan),
            fin_area_m2: d.caudal_planform().area_m2,
            servo_torque_n_m: row.get(Column::ServoTorque).unwrap_or(nan),
            servo_rate_rad_s: row.get(Column::ServoRate).unwrap_or(nan),
        };
        let band = |x: f64, b: Option<[f64; 2]>| match b {
            None => 0.0,
            Some(_) if !x.is_finite() => f64::INFINITY,
            Some([lo, hi]) => (lo - x).max(0.0) / lo + (x - hi).max(0.0) / hi,
        };
        let mut v = band(cons.strouhal, c.strouhal) + band(cons.fin_area_m2, c.fin_area_m2);
        if self.pb.servo
            && let Some(s) = &d.servo
        {
            v += (cons.servo_torque_n_m / s.torque_limit_n_m - 1.0).max(0.0);
            v += (cons.servo_rate_rad_s / s.rate_limit_rad_s - 1.0).max(0.0);
        }
        (v, cons)
    }

    /// The designs of a candidate: one per coefficient set.
    fn designs(&self, u: &[f64]) -> Result<Vec<Design>, String> {
        let d = self.pb.design_at(&self.base, u)?;
        if self.coefficient_sets.is_empty() {
            return Ok(vec![d]);
        }
        let keys = &self.pb.robust.as_ref().expect("robust").keys;
        self.coefficient_sets
            .iter()
            .map(|set| {
                let mut e = d.clone();
                for (k, v) in keys.iter().zip(set) {
                    k.set(&mut e, *v).map_err(|x| x.to_string())?;
                }
                Ok(e)
            })
            .collect()
    }

    fn evaluate(
        &self,
        work: &mut Work,
        generation_no: usize,
        us: &[Vec<f64>],
    ) -> Result<Vec<Evaluation>, OptimizeError> {
        let per = self.coefficient_sets.len().max(1);
        let prepared: Vec<Result<Vec<Design>, String>> =
            us.iter().map(|u| self.designs(u)).collect();
        let mut flat = Vec::new();
        let mut points = Vec::new();
        for (u, p) in us.iter().zip(&prepared) {
            if let Ok(ds) = p {
                for d in ds {
                    flat.push(d.clone());
                    points.push(self.pb.values(u));
                }
            }
        }
        let labels: Vec<(usize, Vec<f64>)> = points.iter().cloned().enumerate().collect();
        let cfg = self.cfg;
        let name = self.base.name.clone();
        let rows = work.batch(points, || {
            run_designs(&name, &flat, labels, &cfg, self.backend, &|_, _| {})
                .map_err(OptimizeError::from)
        })?;
        let objectives = &self.pb.spec.objective;
        let robust = self.pb.robust.as_ref();
        let mut out = Vec::with_capacity(us.len());
        let mut k = 0;
        for (i, (u, p)) in us.iter().zip(prepared).enumerate() {
            let values = self.pb.values(u);
            let nan_cons = Constraints {
                strouhal: f64::NAN,
                fin_area_m2: f64::NAN,
                servo_torque_n_m: f64::NAN,
                servo_rate_rad_s: f64::NAN,
            };
            let ds = match p {
                Ok(ds) => ds,
                Err(e) => {
                    out.push(Evaluation {
                        generation: generation_no,
                        candidate: i,
                        u: u.clone(),
                        values,
                        objectives: vec![f64::NAN; objectives.len()],
                        robust: None,
                        minimised: vec![f64::INFINITY; self.minimised_len()],
                        violation: f64::INFINITY,
                        constraints: nan_cons,
                        failure: Some(format!("invalid design: {e}")),
                    });
                    continue;
                }
            };
            let rs = &rows[k..k + per];
            k += per;
            // Per sample: each objective minimised, and the violation.
            let mut failure = None;
            let mut per_sample: Vec<Vec<f64>> = Vec::new();
            let mut violation: f64 = 0.0;
            let mut cons = nan_cons;
            for (s, (d, r)) in ds.iter().zip(rs).enumerate() {
                if let Some(f) = &r.failure {
                    failure.get_or_insert(format!("diverged {f}"));
                }
                let (v, c) = self.violation(d, r);
                if s == 0 {
                    cons = c;
                }
                violation = violation.max(v);
                per_sample.push(
                    objectives
                        .iter()
                        .map(|o| {
                            let (_, max) = o.metric.column();
                            match self.metric(r, o.metric) {
                                Some(x) if max => -x,
                                Some(x) => x,
                                None => {
                                    failure.get_or_insert(format!("{} undefined", o.metric.name()));
                                    f64::INFINITY
                                }
                            }
                        })
                        .collect(),
                );
            }
            let sign = |j: usize| {
                if objectives[j].metric.column().1 {
                    -1.0
                } else {
                    1.0
                }
            };
            let nominal: Vec<f64> = (0..objectives.len())
                .map(|j| sign(j) * per_sample[0][j])
                .collect();
            let (stat, robust_vals) = match robust {
                Some(r) if per > 1 => {
                    let s: Vec<f64> = (0..objectives.len())
                        .map(|j| {
                            let v: Vec<f64> = per_sample[1..].iter().map(|x| x[j]).collect();
                            statistic(&v, r.statistic, r.quantile)
                        })
                        .collect();
                    let natural = (0..objectives.len()).map(|j| sign(j) * s[j]).collect();
                    (s, Some(natural))
                }
                _ => (per_sample[0].clone(), None),
            };
            if failure.is_some() {
                violation = f64::INFINITY;
            }
            out.push(Evaluation {
                generation: generation_no,
                candidate: i,
                u: u.clone(),
                values,
                objectives: nominal,
                robust: robust_vals,
                minimised: self.combine(&stat),
                violation,
                constraints: cons,
                failure,
            });
        }
        Ok(out)
    }

    fn minimised_len(&self) -> usize {
        if self.pb.pareto {
            self.pb.spec.objective.len()
        } else {
            1
        }
    }

    /// What the optimiser sees: the objectives (Pareto), or their weighted sum relative to the
    /// base design's values.
    fn combine(&self, m: &[f64]) -> Vec<f64> {
        if self.pb.pareto {
            return m.to_vec();
        }
        if m.len() == 1 {
            return m.to_vec();
        }
        vec![
            self.pb
                .spec
                .objective
                .iter()
                .zip(m)
                .zip(&self.reference)
                .map(|((o, v), r)| o.weight.unwrap_or(1.0) * v / r.abs().max(1e-300))
                .sum(),
        ]
    }
}

/// Runs the optimisation: the nominal study, then the robust one and the comparison design
/// where the file asks for them. `progress` gets a line per generation.
pub fn optimize(
    pb: &Problem,
    backend: &Backend,
    work: &mut Work,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Outcome, OptimizeError> {
    let cfg = BatchConfig {
        mode: pb.spec.mode,
        dt_s: pb.spec.dt_s,
        duration_s: pb.spec.duration_s,
    };
    let estimate: Vec<Vec<f64>> = pb
        .robust
        .as_ref()
        .map(|r| vec![r.estimate.clone()])
        .unwrap_or_default();
    let mut ev = Evaluator {
        pb,
        base: pb.base.clone(),
        cfg,
        backend,
        coefficient_sets: estimate.clone(),
        reference: Vec::new(),
        progress,
    };
    // The base design's own values: the weights' reference.
    let u0: Vec<f64> = pb
        .variables
        .iter()
        .map(|v| v.normalised(v.key.get(&pb.base).unwrap_or(v.spec.lower)))
        .collect();
    let base_eval = ev.evaluate(work, 0, std::slice::from_ref(&u0))?;
    ev.reference = base_eval[0].objectives.clone();
    let mut studies = vec![study(&ev, work, "nominal", &u0)?];
    let mut robust_comparison = None;
    if let Some(r) = &pb.robust {
        let mut sets = estimate.clone();
        sets.extend(r.draws.iter().cloned());
        ev.coefficient_sets = sets;
        // Warm-started from the nominal optimum: the robust one is usually near it, and the
        // comparison below then measures what robustness costs rather than search luck.
        let start = studies[0]
            .best
            .map_or(u0.clone(), |b| studies[0].evaluations[b].u.clone());
        let s = study(&ev, work, "robust", &start)?;
        // Each optimum under the other's conditions.
        let (nom, rob) = (&studies[0], &s);
        if let (Some(a), Some(b)) = (nom.best, rob.best) {
            let pick = [nom.evaluations[a].u.clone(), rob.evaluations[b].u.clone()];
            let both = ev.evaluate(work, 0, &pick)?;
            robust_comparison = Some([
                [
                    both[0].objectives[0],
                    both[0].robust.as_ref().map_or(f64::NAN, |v| v[0]),
                ],
                [
                    both[1].objectives[0],
                    both[1].robust.as_ref().map_or(f64::NAN, |v| v[0]),
                ],
            ]);
        }
        studies.push(s);
        ev.coefficient_sets = estimate.clone();
    }
    if let Some(c) = &pb.compare {
        // The comparison design as it is: its own coefficients, not the fit's.
        ev.base = c.clone();
        ev.coefficient_sets = Vec::new();
        studies.push(study(&ev, work, "compare", &u0)?);
    }
    Ok(Outcome {
        studies,
        reference: ev.reference.clone(),
        robust_comparison,
        resumed_batches: work.resumed,
    })
}

/// One study: CMA-ES with IPOP restarts, or NSGA-II; every generation one batch. Points
/// already evaluated in this study (a grid variable's values repeat) are not simulated again.
fn study(ev: &Evaluator, work: &mut Work, name: &str, u0: &[f64]) -> Result<Study, OptimizeError> {
    let started = std::time::Instant::now();
    let pb = ev.pb;
    let n = pb.variables.len();
    let mut evaluations: Vec<Evaluation> = Vec::new();
    let mut seen: std::collections::HashMap<Vec<u64>, usize> = std::collections::HashMap::new();
    let mut generations = Vec::new();
    let mut simulated = 0;
    let mut best_so_far = f64::INFINITY;
    let key = |u: &[f64]| -> Vec<u64> { pb.values(u).iter().map(|v| v.to_bits()).collect() };
    // Evaluates a generation, reusing earlier evaluations of the same values.
    let mut run_gen = |generation_no: usize,
                       us: Vec<Vec<f64>>,
                       evaluations: &mut Vec<Evaluation>,
                       simulated: &mut usize,
                       work: &mut Work|
     -> Result<Vec<Evaluation>, OptimizeError> {
        let fresh: Vec<Vec<f64>> = {
            let mut f: Vec<Vec<f64>> = Vec::new();
            for u in &us {
                let k = key(u);
                if !seen.contains_key(&k) && !f.iter().any(|v| key(v) == k) {
                    f.push(u.clone());
                }
            }
            f
        };
        let new = if fresh.is_empty() {
            Vec::new()
        } else {
            ev.evaluate(work, generation_no, &fresh)?
        };
        *simulated += new.len();
        for e in new {
            seen.insert(key(&e.u), evaluations.len());
            evaluations.push(e);
        }
        Ok(us
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let mut e = evaluations[seen[&key(u)]].clone();
                e.generation = generation_no;
                e.candidate = i;
                e.u = u.clone();
                e
            })
            .collect())
    };
    let mut stop = String::from("generation budget");
    let budget_g = pb.spec.max_generations;
    let budget_e = pb.spec.max_evaluations;
    let mut generation_no = 0;
    let what = if pb.spec.objective.len() == 1 {
        format!(
            "{} [{}]",
            pb.spec.objective[0].metric.name(),
            pb.spec.objective[0].metric.unit()
        )
    } else {
        "weighted sum, lower is better".to_string()
    };
    if pb.pareto {
        let mut ga = Nsga2::new(n, pb.spec.population.unwrap_or(40), pb.spec.seed);
        while generation_no < budget_g && simulated < budget_e {
            let us = ga.ask();
            let es = run_gen(generation_no, us, &mut evaluations, &mut simulated, work)?;
            let feasible = es.iter().filter(|e| e.violation <= 0.0).count();
            best_so_far = best_so_far.min(
                es.iter()
                    .filter(|e| e.violation <= 0.0)
                    .map(|e| e.minimised[0])
                    .fold(f64::INFINITY, f64::min),
            );
            ga.tell(
                es.iter()
                    .map(|e| (e.minimised.clone(), e.violation))
                    .collect(),
            );
            (ev.progress)(&format!(
                "{name}: generation {generation_no}: {feasible}/{} feasible, {} on the front, {simulated} simulated",
                es.len(),
                ga.front().len()
            ));
            generations.push(GenerationStat {
                generation: generation_no,
                evaluations: simulated,
                best_so_far,
                feasible,
                size: es.len(),
            });
            generation_no += 1;
        }
        if simulated >= budget_e {
            stop = "evaluation budget".into();
        }
    } else {
        let mut lambda = pb.spec.population;
        let mut restart = 0u64;
        let mut mean = u0.to_vec();
        'restarts: loop {
            let mut es = CmaEs::new(mean.clone(), SIGMA0, lambda, pb.spec.seed + 7919 * restart);
            // Narrower than a grid step, or than 1e-4 of a continuous range, is converged.
            es.tol_x = pb
                .variables
                .iter()
                .map(|v| {
                    v.spec
                        .step
                        .map_or(1e-4, |s| 0.25 * s / (v.spec.upper - v.spec.lower))
                })
                .fold(f64::INFINITY, f64::min);
            es.tol_f = 1e-9;
            loop {
                if generation_no >= budget_g || simulated >= budget_e {
                    stop = if generation_no >= budget_g {
                        "generation budget".into()
                    } else {
                        "evaluation budget".into()
                    };
                    break 'restarts;
                }
                let geno = es.ask();
                let us: Vec<Vec<f64>> = geno
                    .iter()
                    .map(|g| g.iter().map(|x| reflect(*x)).collect())
                    .collect();
                let evs = run_gen(generation_no, us, &mut evaluations, &mut simulated, work)?;
                let fit: Vec<Fitness> = evs
                    .iter()
                    .map(|e| Fitness {
                        violation: e.violation,
                        value: e.minimised[0],
                    })
                    .collect();
                let feasible = evs.iter().filter(|e| e.violation <= 0.0).count();
                best_so_far = best_so_far.min(
                    evs.iter()
                        .filter(|e| e.violation <= 0.0)
                        .map(|e| e.minimised[0])
                        .fold(f64::INFINITY, f64::min),
                );
                let s = es.tell(&fit);
                let shown =
                    if pb.spec.objective.len() == 1 && pb.spec.objective[0].metric.column().1 {
                        -best_so_far
                    } else {
                        best_so_far
                    };
                (ev.progress)(&format!(
                    "{name}: generation {generation_no} (restart {restart}, λ = {}): best so far {shown:.6} ({what}), {feasible}/{} feasible, σ {:.3}, {simulated} simulated",
                    es.lambda,
                    evs.len(),
                    es.sigma
                ));
                generations.push(GenerationStat {
                    generation: generation_no,
                    evaluations: simulated,
                    best_so_far,
                    feasible,
                    size: evs.len(),
                });
                generation_no += 1;
                if s != Stop::Running {
                    if restart as usize >= pb.spec.restarts {
                        stop = format!("{s:?} after {restart} restarts");
                        break 'restarts;
                    }
                    restart += 1;
                    lambda = Some(2 * es.lambda);
                    let mut r = super::rng::Rng::new(pb.spec.seed ^ (0xA5A5 + restart));
                    mean = (0..n).map(|_| r.uniform()).collect();
                    break;
                }
            }
        }
    }
    let feasible: Vec<usize> = (0..evaluations.len())
        .filter(|&i| evaluations[i].violation <= 0.0)
        .collect();
    let best = feasible
        .iter()
        .copied()
        .min_by(|&a, &b| evaluations[a].minimised[0].total_cmp(&evaluations[b].minimised[0]));
    let front = if pb.pareto {
        feasible
            .iter()
            .copied()
            .filter(|&i| {
                !feasible.iter().any(|&j| {
                    let (a, b) = (&evaluations[j].minimised, &evaluations[i].minimised);
                    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(Study {
        name: name.into(),
        design: ev.base.name.clone(),
        evaluations,
        simulated,
        generations,
        best,
        front,
        stop,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// CMA-ES's initial step in normalised units (each variable's range is 1).
pub const SIGMA0: f64 = 0.5;
