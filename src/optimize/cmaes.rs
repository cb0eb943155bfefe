//! CMA-ES for one objective, after Hansen (2016), *The CMA Evolution Strategy: A Tutorial*
//! (arXiv:1604.00772), with its default parameters (table 1, "(μ/μ_W, λ)-CMA-ES"), on the unit
//! box of normalised variables.
//!
//! - **Bounds**: a candidate is sampled unbounded (the genotype) and evaluated where it
//!   reflects into [0, 1]ⁿ (the phenotype; periodic mirror reflection), so the search
//!   distribution stays Gaussian and every evaluated point is feasible for the bounds.
//! - **Constraints** other than bounds: candidates are ranked feasibility first (Deb 2000): a
//!   feasible candidate beats an infeasible one, two infeasible ones compare by their total
//!   violation, two feasible ones by their objective. No penalty is added to the objective, so
//!   an infeasible candidate is never mistaken for a good one.
//! - **Stopping** (tutorial, appendix B.3): the generation or evaluation budget; `TolX`, σ times
//!   the largest standard deviation of the distribution below `tol_x`; `TolFun`, the range of
//!   the best objective over the last 10 + ⌈30n/λ⌉ generations and of the current generation
//!   below `tol_f`; a condition number of C above 1e14.

use super::rng::Rng;

/// How a candidate did: its total constraint violation (0 when feasible) and its objective (to
/// be minimised; `+∞` for a candidate that failed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitness {
    /// Σ of the constraints' violations, each in its own relative units (0: feasible).
    pub violation: f64,
    /// The objective, minimised.
    pub value: f64,
}

impl Fitness {
    /// Deb's feasibility-first order.
    pub fn order(&self, other: &Self) -> std::cmp::Ordering {
        let fa = self.violation <= 0.0;
        let fb = other.violation <= 0.0;
        match (fa, fb) {
            (true, false) => std::cmp::Ordering::Less,
            (false, true) => std::cmp::Ordering::Greater,
            (false, false) => self.violation.total_cmp(&other.violation),
            (true, true) => self.value.total_cmp(&other.value),
        }
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// Still running.
    Running,
    /// The distribution is narrower than `tol_x`.
    TolX,
    /// The objective no longer changes by more than `tol_f`.
    TolFun,
    /// C became ill-conditioned.
    Condition,
}

/// The reflection of `x` into [0, 1] (periodic mirror).
pub fn reflect(x: f64) -> f64 {
    let y = x.rem_euclid(2.0);
    if y > 1.0 { 2.0 - y } else { y }
}

/// One CMA-ES run.
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    /// Population size λ.
    pub lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    /// The mean (genotype).
    pub mean: Vec<f64>,
    /// The step size.
    pub sigma: f64,
    c: nalgebra::DMatrix<f64>,
    b: nalgebra::DMatrix<f64>,
    d: Vec<f64>,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    /// Generations told.
    pub generation: usize,
    best_history: Vec<f64>,
    /// Stopping tolerances.
    pub tol_x: f64,
    /// On the objective.
    pub tol_f: f64,
    rng: Rng,
    asked: Vec<Vec<f64>>,
}

impl CmaEs {
    /// A run of `lambda` candidates a generation (`None`: the default 4 + ⌊3 ln n⌋) from `mean`
    /// with step `sigma` (both in normalised units), its stream from `seed`.
    pub fn new(mean: Vec<f64>, sigma: f64, lambda: Option<usize>, seed: u64) -> Self {
        let n = mean.len().max(1);
        let lambda = lambda
            .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize)
            .max(4);
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        Self {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n: nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf)),
            mean,
            sigma,
            c: nalgebra::DMatrix::identity(n, n),
            b: nalgebra::DMatrix::identity(n, n),
            d: vec![1.0; n],
            p_sigma: vec![0.0; n],
            p_c: vec![0.0; n],
            generation: 0,
            best_history: Vec::new(),
            tol_x: 1e-6,
            tol_f: 1e-12,
            rng: Rng::new(seed),
            asked: Vec::new(),
        }
    }

    /// The next generation's genotypes (λ of them); evaluate each at [`reflect`] of its
    /// coordinates, then [`CmaEs::tell`].
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        self.asked = (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n).map(|_| self.rng.normal()).collect();
                (0..n)
                    .map(|i| {
                        let y: f64 = (0..n).map(|j| self.b[(i, j)] * self.d[j] * z[j]).sum();
                        self.mean[i] + self.sigma * y
                    })
                    .collect()
            })
            .collect();
        self.asked.clone()
    }

    /// Updates the distribution from the fitness of the last [`CmaEs::ask`]'s candidates, in
    /// order; returns why it should stop, if it should.
    pub fn tell(&mut self, fitness: &[Fitness]) -> Stop {
        assert_eq!(fitness.len(), self.asked.len(), "one fitness per candidate");
        let n = self.n;
        let mut order: Vec<usize> = (0..fitness.len()).collect();
        order.sort_by(|&a, &b| fitness[a].order(&fitness[b]));
        let old = self.mean.clone();
        let ys: Vec<Vec<f64>> = order[..self.mu]
            .iter()
            .map(|&k| {
                (0..n)
                    .map(|i| (self.asked[k][i] - old[i]) / self.sigma)
                    .collect()
            })
            .collect();
        let yw: Vec<f64> = (0..n)
            .map(|i| (0..self.mu).map(|k| self.weights[k] * ys[k][i]).sum())
            .collect();
        for i in 0..n {
            self.mean[i] = old[i] + self.sigma * yw[i];
        }
        // C^{-1/2}·y_w = B·D⁻¹·Bᵀ·y_w.
        let bt_y: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| self.b[(i, j)] * yw[i]).sum::<f64>() / self.d[j])
            .collect();
        let cs = (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        for i in 0..n {
            let v: f64 = (0..n).map(|j| self.b[(i, j)] * bt_y[j]).sum();
            self.p_sigma[i] = (1.0 - self.c_sigma) * self.p_sigma[i] + cs * v;
        }
        let ps_norm = self.p_sigma.iter().map(|x| x * x).sum::<f64>().sqrt();
        self.generation += 1;
        let h_sigma = ps_norm
            / (1.0 - (1.0 - self.c_sigma).powi(2 * self.generation as i32)).sqrt()
            / self.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let cc = (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt();
        for (p, y) in self.p_c.iter_mut().zip(&yw) {
            *p = (1.0 - self.c_c) * *p + if h_sigma { cc * y } else { 0.0 };
        }
        let delta = if h_sigma {
            0.0
        } else {
            self.c_c * (2.0 - self.c_c)
        };
        for i in 0..n {
            for j in 0..n {
                let rank_mu: f64 = (0..self.mu)
                    .map(|k| self.weights[k] * ys[k][i] * ys[k][j])
                    .sum();
                self.c[(i, j)] = (1.0 - self.c_1 - self.c_mu + self.c_1 * delta) * self.c[(i, j)]
                    + self.c_1 * self.p_c[i] * self.p_c[j]
                    + self.c_mu * rank_mu;
            }
        }
        self.sigma *= ((self.c_sigma / self.d_sigma) * (ps_norm / self.chi_n - 1.0))
            .min(1.0)
            .exp();
        // Eigendecomposition, symmetrised.
        let sym = (&self.c + self.c.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(sym.clone());
        self.c = sym;
        self.b = eig.eigenvectors;
        self.d = eig
            .eigenvalues
            .iter()
            .map(|&l| l.max(1e-300).sqrt())
            .collect();
        // Stopping.
        let best = fitness[order[0]];
        self.best_history.push(if best.violation > 0.0 {
            f64::INFINITY
        } else {
            best.value
        });
        let dmax = self.d.iter().cloned().fold(0.0, f64::max);
        let dmin = self.d.iter().cloned().fold(f64::INFINITY, f64::min);
        let sd_max = (0..n).map(|i| self.c[(i, i)].sqrt()).fold(0.0, f64::max);
        if self.sigma * sd_max < self.tol_x {
            return Stop::TolX;
        }
        if (dmax / dmin).powi(2) > 1e14 {
            return Stop::Condition;
        }
        let window = 10 + (30.0 * n as f64 / self.lambda as f64).ceil() as usize;
        if self.best_history.len() >= window {
            let recent = &self.best_history[self.best_history.len() - window..];
            let hi = recent.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let lo = recent.iter().cloned().fold(f64::INFINITY, f64::min);
            let feasible: Vec<f64> = fitness
                .iter()
                .filter(|f| f.violation <= 0.0)
                .map(|f| f.value)
                .collect();
            let gen_range = feasible.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - feasible.iter().cloned().fold(f64::INFINITY, f64::min);
            if hi.is_finite() && hi - lo <= self.tol_f && gen_range <= self.tol_f {
                return Stop::TolFun;
            }
        }
        Stop::Running
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimises `f` on [lo, hi]ⁿ with restarts of doubling population (IPOP, Auger & Hansen
    /// 2005) until `budget` evaluations; returns the best point and value.
    fn minimise(
        f: impl Fn(&[f64]) -> f64,
        n: usize,
        lo: f64,
        hi: f64,
        budget: usize,
        seed: u64,
    ) -> (Vec<f64>, f64) {
        let mut best = (vec![], f64::INFINITY);
        let mut evals = 0;
        let mut lambda = None;
        let mut restart = 0;
        while evals < budget {
            let mut rng = Rng::new(seed + 1000 * restart);
            let start: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
            let mut es = CmaEs::new(start, 0.3, lambda, seed + restart);
            es.tol_x = 1e-12;
            loop {
                let g = es.ask();
                let fit: Vec<Fitness> = g
                    .iter()
                    .map(|x| {
                        let p: Vec<f64> = x.iter().map(|v| lo + (hi - lo) * reflect(*v)).collect();
                        let v = f(&p);
                        if v < best.1 {
                            best = (p, v);
                        }
                        Fitness {
                            violation: 0.0,
                            value: v,
                        }
                    })
                    .collect();
                evals += g.len();
                if es.tell(&fit) != Stop::Running || evals >= budget {
                    break;
                }
            }
            lambda = Some(2 * es.lambda);
            restart += 1;
        }
        best
    }

    /// Rosenbrock in 10 dimensions: the global minimum 0 at (1, …, 1), a curved valley that
    /// needs the covariance to adapt (Hansen's tutorial reaches 1e-10 in about 6000
    /// evaluations with λ = 10).
    #[test]
    fn rosenbrock_10d() {
        let f = |x: &[f64]| {
            x.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum::<f64>()
        };
        let (x, v) = minimise(f, 10, -2.0, 3.0, 20_000, 3);
        assert!(v < 1e-8, "f = {v} at {x:?}");
        assert!(x.iter().all(|xi| (xi - 1.0).abs() < 1e-3), "{x:?}");
    }

    /// Rastrigin in 5 dimensions: 10ⁿ local minima, the global one 0 at the origin; IPOP
    /// restarts with growing populations find it.
    #[test]
    fn rastrigin_5d() {
        let f = |x: &[f64]| {
            10.0 * x.len() as f64
                + x.iter()
                    .map(|xi| xi * xi - 10.0 * (std::f64::consts::TAU * xi).cos())
                    .sum::<f64>()
        };
        let (x, v) = minimise(f, 5, -5.12, 5.12, 60_000, 11);
        assert!(v < 1e-6, "f = {v} at {x:?}");
    }

    /// A constrained sphere: minimise Σx² subject to x₀ ≥ 0.6 on [0, 1]²; the feasibility-first
    /// ranking ends on the constraint (0.6, 0), not at the unconstrained minimum.
    #[test]
    fn feasibility_first_ranking_respects_a_constraint() {
        let mut es = CmaEs::new(vec![0.9, 0.9], 0.2, Some(12), 5);
        es.tol_x = 1e-9;
        let mut best = (vec![], f64::INFINITY);
        for _ in 0..300 {
            let g = es.ask();
            let fit: Vec<Fitness> = g
                .iter()
                .map(|x| {
                    let p: Vec<f64> = x.iter().map(|v| reflect(*v)).collect();
                    let viol = (0.6 - p[0]).max(0.0);
                    let v = p[0] * p[0] + p[1] * p[1];
                    if viol == 0.0 && v < best.1 {
                        best = (p, v);
                    }
                    Fitness {
                        violation: viol,
                        value: v,
                    }
                })
                .collect();
            if es.tell(&fit) != Stop::Running {
                break;
            }
        }
        assert!(
            (best.0[0] - 0.6).abs() < 1e-4 && best.0[1].abs() < 1e-3,
            "{best:?}"
        );
    }

    #[test]
    fn reflection_maps_into_the_box() {
        for (x, y) in [
            (0.3, 0.3),
            (1.2, 0.8),
            (-0.1, 0.1),
            (2.5, 0.5),
            (-1.25, 0.75),
        ] {
            assert!((reflect(x) - y).abs() < 1e-12, "{x} -> {}", reflect(x));
        }
    }
}
