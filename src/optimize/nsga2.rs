//! NSGA-II for several objectives (Deb, Pratap, Agarwal & Meyarivan 2002, IEEE TEC 6(2)) on
//! the unit box of normalised variables: fast non-dominated sorting, crowding distance,
//! binary tournaments, simulated binary crossover (η_c = 15, probability 0.9) and polynomial
//! mutation (η_m = 20, probability 1/n), with the paper's constrained domination (§VI): a
//! feasible solution dominates an infeasible one, two infeasible ones compare by their total
//! violation, two feasible ones by Pareto dominance. Objectives are minimised.

use super::rng::Rng;

/// One evaluated member.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// Normalised variables in [0, 1]ⁿ.
    pub x: Vec<f64>,
    /// Objectives, minimised (`+∞` for a failed evaluation).
    pub f: Vec<f64>,
    /// Total constraint violation (0: feasible).
    pub violation: f64,
}

/// Whether `a` constrained-dominates `b`.
pub fn dominates(a: &Member, b: &Member) -> bool {
    match (a.violation <= 0.0, b.violation <= 0.0) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => {
            a.f.iter().zip(&b.f).all(|(x, y)| x <= y) && a.f.iter().zip(&b.f).any(|(x, y)| x < y)
        }
    }
}

/// The fronts of `pop` (indices), best first.
pub fn fronts(pop: &[Member]) -> Vec<Vec<usize>> {
    let n = pop.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominating: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && dominates(&pop[i], &pop[j]) {
                dominating[i].push(j);
            } else if i != j && dominates(&pop[j], &pop[i]) {
                dominated_by[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominating[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        out.push(current);
        current = next;
    }
    out
}

/// Crowding distances of the members `front` of `pop`, in its order.
pub fn crowding(pop: &[Member], front: &[usize]) -> Vec<f64> {
    let m = front.len();
    let mut d = vec![0.0; m];
    if m <= 2 {
        return vec![f64::INFINITY; m];
    }
    let k = pop[front[0]].f.len();
    for obj in 0..k {
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| pop[front[a]].f[obj].total_cmp(&pop[front[b]].f[obj]));
        let lo = pop[front[order[0]]].f[obj];
        let hi = pop[front[order[m - 1]]].f[obj];
        d[order[0]] = f64::INFINITY;
        d[order[m - 1]] = f64::INFINITY;
        let span = hi - lo;
        if !(span.is_finite() && span > 0.0) {
            continue;
        }
        for w in 1..m - 1 {
            d[order[w]] +=
                (pop[front[order[w + 1]]].f[obj] - pop[front[order[w - 1]]].f[obj]) / span;
        }
    }
    d
}

/// One NSGA-II run.
#[derive(Debug, Clone)]
pub struct Nsga2 {
    n: usize,
    /// Population size (even).
    pub size: usize,
    /// The current parent population (empty before the first generation is told).
    pub population: Vec<Member>,
    rank: Vec<usize>,
    crowd: Vec<f64>,
    rng: Rng,
    asked: Vec<Vec<f64>>,
    /// Generations told.
    pub generation: usize,
}

impl Nsga2 {
    /// A run over `n` variables with `size` members (rounded up to even), from `seed`.
    pub fn new(n: usize, size: usize, seed: u64) -> Self {
        Self {
            n,
            size: size.max(4).div_ceil(2) * 2,
            population: Vec::new(),
            rank: Vec::new(),
            crowd: Vec::new(),
            rng: Rng::new(seed),
            asked: Vec::new(),
            generation: 0,
        }
    }

    /// The next candidates: first a Latin hypercube over the box, then offspring.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let (n, size) = (self.n, self.size);
        self.asked = if self.population.is_empty() {
            let mut cols: Vec<Vec<f64>> = (0..n)
                .map(|_| {
                    let mut c: Vec<f64> = (0..size)
                        .map(|i| (i as f64 + self.rng.uniform()) / size as f64)
                        .collect();
                    for i in (1..size).rev() {
                        c.swap(i, self.rng.below(i + 1));
                    }
                    c
                })
                .collect();
            (0..size)
                .map(|i| cols.iter_mut().map(|c| c[i]).collect())
                .collect()
        } else {
            let mut out = Vec::with_capacity(size);
            while out.len() < size {
                let a = self.tournament();
                let b = self.tournament();
                let (c1, c2) =
                    self.sbx(&self.population[a].x.clone(), &self.population[b].x.clone());
                out.push(self.mutate(c1));
                out.push(self.mutate(c2));
            }
            out
        };
        self.asked.clone()
    }

    /// Takes the evaluated candidates of the last [`Nsga2::ask`] (objectives and violations in
    /// order) and selects the next parents from parents and offspring together.
    pub fn tell(&mut self, evaluated: Vec<(Vec<f64>, f64)>) {
        assert_eq!(
            evaluated.len(),
            self.asked.len(),
            "one evaluation per candidate"
        );
        let mut all = std::mem::take(&mut self.population);
        for (x, (f, v)) in self.asked.drain(..).zip(evaluated) {
            all.push(Member { x, f, violation: v });
        }
        let fr = fronts(&all);
        let mut next = Vec::with_capacity(self.size);
        let mut rank = Vec::new();
        let mut crowd = Vec::new();
        for (r, front) in fr.iter().enumerate() {
            let d = crowding(&all, front);
            let mut idx: Vec<usize> = (0..front.len()).collect();
            if next.len() + front.len() > self.size {
                idx.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
                idx.truncate(self.size - next.len());
            }
            for i in idx {
                next.push(all[front[i]].clone());
                rank.push(r);
                crowd.push(d[i]);
            }
            if next.len() >= self.size {
                break;
            }
        }
        self.population = next;
        self.rank = rank;
        self.crowd = crowd;
        self.generation += 1;
    }

    fn tournament(&mut self) -> usize {
        let a = self.rng.below(self.population.len());
        let b = self.rng.below(self.population.len());
        match self.rank[a].cmp(&self.rank[b]) {
            std::cmp::Ordering::Less => a,
            std::cmp::Ordering::Greater => b,
            std::cmp::Ordering::Equal if self.crowd[a] >= self.crowd[b] => a,
            _ => b,
        }
    }

    /// Simulated binary crossover, bounded form (Deb & Agrawal 1995; Deb 2001, §4.2).
    fn sbx(&mut self, p1: &[f64], p2: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let eta = 15.0;
        let mut c1 = p1.to_vec();
        let mut c2 = p2.to_vec();
        if self.rng.uniform() > 0.9 {
            return (c1, c2);
        }
        for i in 0..self.n {
            if self.rng.uniform() > 0.5 || (p1[i] - p2[i]).abs() < 1e-14 {
                continue;
            }
            let (y1, y2) = if p1[i] < p2[i] {
                (p1[i], p2[i])
            } else {
                (p2[i], p1[i])
            };
            let u = self.rng.uniform();
            let child = |beta_bound: f64| {
                let alpha = 2.0 - beta_bound.powf(-(eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
                }
            };
            let b1 = 1.0 + 2.0 * y1 / (y2 - y1);
            let b2 = 1.0 + 2.0 * (1.0 - y2) / (y2 - y1);
            let a = (0.5 * ((y1 + y2) - child(b1) * (y2 - y1))).clamp(0.0, 1.0);
            let b = (0.5 * ((y1 + y2) + child(b2) * (y2 - y1))).clamp(0.0, 1.0);
            if self.rng.uniform() < 0.5 {
                c1[i] = a;
                c2[i] = b;
            } else {
                c1[i] = b;
                c2[i] = a;
            }
        }
        (c1, c2)
    }

    /// Polynomial mutation, bounded form (Deb 2001, §4.3).
    fn mutate(&mut self, mut x: Vec<f64>) -> Vec<f64> {
        let eta = 20.0;
        let p = 1.0 / self.n as f64;
        for xi in x.iter_mut() {
            if self.rng.uniform() >= p {
                continue;
            }
            let u = self.rng.uniform();
            let delta = if u < 0.5 {
                let b = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - *xi).powf(eta + 1.0);
                b.powf(1.0 / (eta + 1.0)) - 1.0
            } else {
                let b = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * xi.powf(eta + 1.0);
                1.0 - b.powf(1.0 / (eta + 1.0))
            };
            *xi = (*xi + delta).clamp(0.0, 1.0);
        }
        x
    }

    /// The current non-dominated feasible members.
    pub fn front(&self) -> Vec<&Member> {
        self.population
            .iter()
            .zip(&self.rank)
            .filter(|(m, r)| **r == 0 && m.violation <= 0.0)
            .map(|(m, _)| m)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(f: impl Fn(&[f64]) -> Vec<f64>, n: usize, gens: usize) -> Nsga2 {
        let mut ga = Nsga2::new(n, 100, 42);
        for _ in 0..gens {
            let xs = ga.ask();
            let ev = xs.iter().map(|x| (f(x), 0.0)).collect();
            ga.tell(ev);
        }
        ga
    }

    /// The inverted generational distance of `front` to a true front sampled at 500 points.
    fn igd(front: &[&Member], truth: impl Fn(f64) -> f64) -> f64 {
        (0..500)
            .map(|i| {
                let f1 = i as f64 / 499.0;
                let f2 = truth(f1);
                front
                    .iter()
                    .map(|m| ((m.f[0] - f1).powi(2) + (m.f[1] - f2).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / 500.0
    }

    fn zdt_g(x: &[f64]) -> f64 {
        1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
    }

    /// ZDT1 (Zitzler, Deb & Thiele 2000), n = 10: convex front f₂ = 1 − √f₁. The published
    /// NSGA-II reaches a spread-out front at IGD of a few 1e-3 in 25,000 evaluations.
    #[test]
    fn zdt1_front() {
        let ga = run(
            |x| {
                let g = zdt_g(x);
                vec![x[0], g * (1.0 - (x[0] / g).sqrt())]
            },
            10,
            200,
        );
        let front = ga.front();
        let d = igd(&front, |f1| 1.0 - f1.sqrt());
        assert!(d < 0.01, "IGD {d}");
        assert!(front.len() > 80, "{} members on the front", front.len());
    }

    /// ZDT2: the non-convex front f₂ = 1 − f₁², where weighted sums fail.
    #[test]
    fn zdt2_front() {
        let ga = run(
            |x| {
                let g = zdt_g(x);
                vec![x[0], g * (1.0 - (x[0] / g).powi(2))]
            },
            10,
            200,
        );
        let d = igd(&ga.front(), |f1| 1.0 - f1 * f1);
        assert!(d < 0.01, "IGD {d}");
    }

    /// Constrained domination: Deb's CONSTR problem, min (x₁, (1 + x₂)/x₁) with
    /// x₂ + 9x₁ ≥ 6 and −x₂ + 9x₁ ≥ 1, x₁ ∈ [0.1, 1], x₂ ∈ [0, 5]; every final member is
    /// feasible and the front's two ends match the published ones (f₁ from about 0.39 to 1).
    #[test]
    fn constr_problem() {
        let mut ga = Nsga2::new(2, 100, 7);
        for _ in 0..150 {
            let xs = ga.ask();
            let ev = xs
                .iter()
                .map(|x| {
                    let x1 = 0.1 + 0.9 * x[0];
                    let x2 = 5.0 * x[1];
                    let v = (6.0 - x2 - 9.0 * x1).max(0.0) + (1.0 + x2 - 9.0 * x1).max(0.0);
                    (vec![x1, (1.0 + x2) / x1], v)
                })
                .collect();
            ga.tell(ev);
        }
        assert!(ga.population.iter().all(|m| m.violation <= 0.0));
        let lo = ga
            .front()
            .iter()
            .map(|m| m.f[0])
            .fold(f64::INFINITY, f64::min);
        let hi = ga.front().iter().map(|m| m.f[0]).fold(0.0, f64::max);
        assert!(
            (lo - 0.39).abs() < 0.02 && hi > 0.98,
            "f1 from {lo} to {hi}"
        );
    }
}
