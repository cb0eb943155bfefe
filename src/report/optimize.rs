//! The outputs of `caudal optimize`: `results.csv` (every evaluation of every study),
//! `summary.json`, the best design (`best.toml`, and `best-robust.toml`, `best-compare.toml`
//! where those studies ran) or the Pareto set (`pareto/NN.toml`, at most [`PARETO_FILES`]
//! members evenly spaced along the first objective), and the plots: convergence
//! per generation, the Pareto front, and the evaluated points over the two most important
//! variables.

use crate::design::Design;
use crate::io::output::write_dir_atomically;
use crate::optimize::Problem;
use crate::optimize::run::{Evaluation, Outcome, Study};
use crate::report::{ReportError, plot};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// Pareto members written as design files.
pub const PARETO_FILES: usize = 21;

/// `results.csv`: one row per simulated candidate of every study.
pub fn results_csv(pb: &Problem, o: &Outcome) -> String {
    let mut s = String::from("study,generation,candidate");
    for v in &pb.variables {
        let _ = write!(s, ",{}", v.spec.key);
    }
    for ob in &pb.spec.objective {
        let _ = write!(s, ",{}", ob.metric.name());
    }
    if pb.robust.is_some() {
        for ob in &pb.spec.objective {
            let _ = write!(s, ",robust_{}", ob.metric.name());
        }
    }
    s += ",strouhal_conventional,fin_area_m2,servo_torque_n_m,servo_rate_rad_s,violation,feasible,failure\n";
    for st in &o.studies {
        for e in &st.evaluations {
            let _ = write!(s, "{},{},{}", st.name, e.generation, e.candidate);
            for v in &e.values {
                let _ = write!(s, ",{v}");
            }
            for v in &e.objectives {
                let _ = write!(s, ",{}", num(*v));
            }
            if pb.robust.is_some() {
                for j in 0..pb.spec.objective.len() {
                    let v = e.robust.as_ref().map_or(f64::NAN, |r| r[j]);
                    let _ = write!(s, ",{}", num(v));
                }
            }
            let c = &e.constraints;
            let _ = writeln!(
                s,
                ",{},{},{},{},{},{},{}",
                num(c.strouhal),
                num(c.fin_area_m2),
                num(c.servo_torque_n_m),
                num(c.servo_rate_rad_s),
                if e.violation.is_finite() {
                    format!("{}", e.violation)
                } else {
                    "inf".into()
                },
                e.violation <= 0.0,
                e.failure.as_deref().unwrap_or("").replace(',', ";")
            );
        }
    }
    s
}

/// The design of an evaluation, named.
fn design_of(pb: &Problem, base: &Design, e: &Evaluation, name: String) -> Option<Design> {
    let mut d = pb.design_at(base, &e.u).ok()?;
    d.name = name;
    Some(d)
}

/// The two variables that matter most: largest |Spearman rank correlation| with the first
/// objective over a study's feasible evaluations.
pub fn important_variables(pb: &Problem, st: &Study) -> Vec<usize> {
    let feas: Vec<&Evaluation> = st
        .evaluations
        .iter()
        .filter(|e| e.violation <= 0.0 && e.objectives[0].is_finite())
        .collect();
    let ranks = |v: Vec<f64>| -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        for (k, &i) in idx.iter().enumerate() {
            r[i] = k as f64;
        }
        r
    };
    let corr = |a: &[f64], b: &[f64]| {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        (cov / (va * vb).sqrt()).abs()
    };
    let obj = ranks(feas.iter().map(|e| e.objectives[0]).collect());
    let mut score: Vec<(usize, f64)> = (0..pb.variables.len())
        .map(|j| {
            let c = corr(&ranks(feas.iter().map(|e| e.values[j]).collect()), &obj);
            (j, if c.is_finite() { c } else { 0.0 })
        })
        .collect();
    score.sort_by(|a, b| b.1.total_cmp(&a.1));
    score.into_iter().take(2).map(|s| s.0).collect()
}

fn label(pb: &Problem, j: usize) -> String {
    let o = pb.spec.objective[j].metric;
    format!("{} [{}]", o.name(), o.unit())
}

/// Writes the output directory `dir`.
pub fn write(
    pb: &Problem,
    o: &Outcome,
    dir: &Path,
    summary: &serde_json::Value,
) -> Result<(), ReportError> {
    let mut files: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    files.insert("results.csv".into(), results_csv(pb, o).into_bytes());
    files.insert(
        "summary.json".into(),
        (serde_json::to_string_pretty(summary).expect("serialises") + "\n").into_bytes(),
    );
    for st in &o.studies {
        let base = if st.name == "compare" {
            pb.compare.as_ref().expect("a compare study has its design")
        } else {
            &pb.base
        };
        let suffix = if st.name == "nominal" {
            String::new()
        } else {
            format!("-{}", st.name)
        };
        if let Some(b) = st.best
            && let Some(d) = design_of(
                pb,
                base,
                &st.evaluations[b],
                format!("{}-optimised{suffix}", base.name),
            )
        {
            files.insert(
                format!("best{suffix}.toml"),
                format!(
                    "# Optimised by caudal optimize ({}), study {}\n{}",
                    pb.spec.name,
                    st.name,
                    d.to_toml()
                )
                .into_bytes(),
            );
        }
        // The Pareto set as design files: at most PARETO_FILES members, evenly spaced along
        // the first objective (summary.json lists every member).
        let mut front = st.front.clone();
        front.sort_by(|&a, &b| {
            st.evaluations[a].objectives[0].total_cmp(&st.evaluations[b].objectives[0])
        });
        let chosen: Vec<usize> = if front.len() <= PARETO_FILES {
            front
        } else {
            (0..PARETO_FILES)
                .map(|k| front[k * (front.len() - 1) / (PARETO_FILES - 1)])
                .collect()
        };
        for (k, &i) in chosen.iter().enumerate() {
            if let Some(d) = design_of(
                pb,
                base,
                &st.evaluations[i],
                format!("{}-pareto{suffix}-{k:02}", base.name),
            ) {
                files.insert(
                    format!("pareto{suffix}/{k:02}.toml"),
                    format!(
                        "# Pareto member {k} of caudal optimize ({}), study {}: {}\n{}",
                        pb.spec.name,
                        st.name,
                        pb.spec
                            .objective
                            .iter()
                            .zip(&st.evaluations[i].objectives)
                            .map(|(ob, v)| format!(
                                "{} = {v:.6} {}",
                                ob.metric.name(),
                                ob.metric.unit()
                            ))
                            .collect::<Vec<_>>()
                            .join(", "),
                        d.to_toml()
                    )
                    .into_bytes(),
                );
            }
        }
    }
    // Convergence: the best feasible value so far against simulated candidates, per study.
    let sign = if pb.spec.objective[0].metric.column().1 {
        -1.0
    } else {
        1.0
    };
    let conv = plot::Panel {
        title: if pb.pareto {
            format!(
                "best {} on the front so far",
                pb.spec.objective[0].metric.name()
            )
        } else if pb.spec.objective.len() > 1 {
            "weighted objective (relative to the base design; lower is better)".into()
        } else {
            format!("best feasible {}", pb.spec.objective[0].metric.name())
        },
        x_label: "candidates simulated".into(),
        y_label: if pb.spec.objective.len() > 1 && !pb.pareto {
            "weighted sum".into()
        } else {
            label(pb, 0)
        },
        series: o
            .studies
            .iter()
            .map(|st| {
                let s = if pb.spec.objective.len() > 1 && !pb.pareto {
                    1.0
                } else {
                    sign
                };
                (
                    st.name.clone(),
                    st.generations
                        .iter()
                        .map(|g| (g.evaluations as f64, s * g.best_so_far))
                        .collect(),
                )
            })
            .collect(),
    };
    files.insert(
        "convergence.png".into(),
        plot::panels_png(
            &format!("caudal optimize {}: convergence", pb.spec.name),
            &[conv],
            1,
        )?,
    );
    if pb.pareto && pb.spec.objective.len() >= 2 {
        let st = &o.studies[0];
        let pts = |f: &dyn Fn(&Evaluation) -> bool| -> Vec<(f64, f64)> {
            st.evaluations
                .iter()
                .filter(|e| f(e))
                .map(|e| (e.objectives[0], e.objectives[1]))
                .collect()
        };
        let front: Vec<(f64, f64)> = st
            .front
            .iter()
            .map(|&i| {
                (
                    st.evaluations[i].objectives[0],
                    st.evaluations[i].objectives[1],
                )
            })
            .collect();
        let groups = vec![
            (
                "infeasible".to_string(),
                None,
                3,
                pts(&|e| e.violation > 0.0),
            ),
            (
                "feasible".to_string(),
                Some(0),
                3,
                pts(&|e| e.violation <= 0.0),
            ),
            (format!("Pareto front ({})", front.len()), Some(3), 5, front),
        ];
        files.insert(
            "pareto.png".into(),
            plot::scatter_png(
                &format!(
                    "caudal optimize {}: every evaluation and the Pareto front",
                    pb.spec.name
                ),
                &label(pb, 0),
                &label(pb, 1),
                &groups,
                true,
            )?,
        );
    }
    // The evaluated points over the two most important variables, binned by objective.
    let st = &o.studies[0];
    let imp = important_variables(pb, st);
    if let Some(&a) = imp.first() {
        let b = imp.get(1).copied();
        let feas: Vec<&Evaluation> = st
            .evaluations
            .iter()
            .filter(|e| e.violation <= 0.0 && e.objectives[0].is_finite())
            .collect();
        let mut vals: Vec<f64> = feas.iter().map(|e| e.objectives[0]).collect();
        vals.sort_by(f64::total_cmp);
        let q = |f: f64| {
            vals.get(((vals.len() as f64 - 1.0) * f) as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        let cuts = [q(0.25), q(0.5), q(0.75)];
        let y = |e: &Evaluation| b.map_or(e.objectives[0], |b| e.values[b]);
        let mut groups: Vec<plot::ScatterGroup> = vec![(
            "infeasible".into(),
            None,
            3,
            st.evaluations
                .iter()
                .filter(|e| e.violation > 0.0)
                .map(|e| (e.values[a], y(e)))
                .collect(),
        )];
        let name = pb.spec.objective[0].metric.name();
        for (k, (lo, hi)) in [
            (f64::NEG_INFINITY, cuts[0]),
            (cuts[0], cuts[1]),
            (cuts[1], cuts[2]),
            (cuts[2], f64::INFINITY),
        ]
        .into_iter()
        .enumerate()
        {
            groups.push((
                format!("{name} quartile {}", k + 1),
                Some([0, 2, 1, 3][k]),
                4,
                feas.iter()
                    .filter(|e| e.objectives[0] > lo && e.objectives[0] <= hi)
                    .map(|e| (e.values[a], y(e)))
                    .collect(),
            ));
        }
        if let Some(bi) = st.best {
            let e = &st.evaluations[bi];
            groups.push(("best".into(), Some(4), 8, vec![(e.values[a], y(e))]));
        }
        let va = &pb.variables[a];
        let ylabel = b.map_or(label(pb, 0), |b| {
            format!(
                "{} [{}]",
                pb.variables[b].spec.key, pb.variables[b].key.unit
            )
        });
        files.insert(
            "variables.png".into(),
            plot::scatter_png(
                &format!(
                    "caudal optimize {}: evaluated points (quartile 4 = largest {name})",
                    pb.spec.name
                ),
                &format!("{} [{}]", va.spec.key, va.key.unit),
                &ylabel,
                &groups,
                false,
            )?,
        );
    }
    let refs: BTreeMap<&str, Vec<u8>> =
        files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    write_dir_atomically(dir, &refs)?;
    Ok(())
}
