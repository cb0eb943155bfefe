//! `caudal optimize`.

use anyhow::Result;
use std::io::Write;
use std::path::PathBuf;

use caudal::engine::{Backend, BackendChoice};
use caudal::io::output::check_dir;
use caudal::optimize::Problem;
use caudal::optimize::run::{Outcome, Study, Work, optimize};

/// Optimise a design on the batch runner: any design or tail-gain keys as variables within
/// bounds, one objective (CMA-ES with IPOP restarts) or several (NSGA-II, a Pareto front),
/// constraints (a Strouhal band, the fin's area, the servo's torque and rate from the design's
/// [servo]) ranked feasibility first, and a robust mode over a fit's coefficient uncertainty.
/// Every generation is one batch. Writes results.csv (every evaluation), summary.json, the best
/// design or the Pareto set, convergence.png, pareto.png and variables.png.
#[derive(Debug, Clone, clap::Args)]
pub struct OptimizeArgs {
    /// Optimisation file (TOML, format caudal-optimize/1; see designs/optimize/fin.toml).
    file: PathBuf,
    /// auto (a real GPU if one opens, else the CPU, saying why), gpu (any adapter, a software
    /// Vulkan driver included) or cpu.
    #[arg(long, default_value_t = BackendChoice::Auto, value_parser = super::backend_choices())]
    backend: BackendChoice,
    /// The CPU runner's lanes for the generations: f64 (the reference's precision) or f32
    /// (twice the lanes a register, checked at the GPU kernel's tolerances). A robust study's
    /// fit was made in f64 either way.
    #[arg(long, default_value = "f64", value_parser = ["f64", "f32"])]
    precision: String,
    /// Output directory. Default: results/<name>/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Finish an interrupted run of the same file: the batches it finished are kept in
    /// .NAME.optimize-work/ beside the output and not simulated again.
    #[arg(long)]
    resume: bool,
}

fn best_line(pb: &Problem, st: &Study) -> String {
    match st.best {
        None => "no feasible candidate found".into(),
        Some(b) => {
            let e = &st.evaluations[b];
            let vars: Vec<String> = pb
                .variables
                .iter()
                .zip(&e.values)
                .map(|(v, x)| format!("{} = {x:.4}", v.spec.key))
                .collect();
            let objs: Vec<String> = pb
                .spec
                .objective
                .iter()
                .enumerate()
                .map(|(j, o)| {
                    let r = e
                        .robust
                        .as_ref()
                        .map_or(String::new(), |r| format!(" (robust {:.5})", r[j]));
                    format!(
                        "{} {:.5} {}{r}",
                        o.metric.name(),
                        e.objectives[j],
                        o.metric.unit()
                    )
                })
                .collect();
            format!("{}; {}", vars.join(", "), objs.join(", "))
        }
    }
}

/// `summary.json`.
fn summary(pb: &Problem, o: &Outcome, backend: &Backend, wall_s: f64) -> serde_json::Value {
    let studies: Vec<serde_json::Value> = o
        .studies
        .iter()
        .map(|st| {
            let ev = |i: usize| {
                let e = &st.evaluations[i];
                serde_json::json!({
                    "values": pb.variables.iter().zip(&e.values).map(|(v, x)| (v.spec.key.clone(), *x)).collect::<std::collections::BTreeMap<_, _>>(),
                    "objectives": pb.spec.objective.iter().zip(&e.objectives).map(|(ob, x)| (ob.metric.name(), *x)).collect::<std::collections::BTreeMap<_, _>>(),
                    "robust": e.robust, "constraints": e.constraints, "generation": e.generation,
                })
            };
            serde_json::json!({
                "name": st.name, "design": st.design, "simulated": st.simulated,
                "generations": st.generations.len(), "stop": st.stop, "wall_s": st.wall_s,
                "feasible": st.evaluations.iter().filter(|e| e.violation <= 0.0).count(),
                "failed": st.evaluations.iter().filter(|e| e.failure.is_some()).count(),
                "best": st.best.map(ev),
                "pareto_front": st.front.iter().map(|&i| ev(i)).collect::<Vec<_>>(),
                "convergence": st.generations,
            })
        })
        .collect();
    serde_json::json!({
        "name": pb.spec.name, "method": if pb.pareto { "nsga2" } else { "cmaes" },
        "objectives": pb.spec.objective.iter().map(|o| o.metric.name()).collect::<Vec<_>>(),
        "variables": pb.variables.iter().map(|v| &v.spec).collect::<Vec<_>>(),
        "constraints": pb.spec.constraints, "servo_constraint": pb.servo,
        "servo": pb.base.servo,
        "seed": pb.spec.seed, "reference": o.reference,
        "robust": pb.robust.as_ref().map(|r| serde_json::json!({
            "fit": r.fit, "samples": r.draws.len(), "statistic": r.statistic, "quantile": r.quantile,
            "keys": r.keys.iter().map(|k| k.name).collect::<Vec<_>>(), "estimate": r.estimate,
        })),
        "robust_comparison": o.robust_comparison.map(|c| serde_json::json!({
            "nominal_optimum": {"nominal": c[0][0], "robust": c[0][1]},
            "robust_optimum": {"nominal": c[1][0], "robust": c[1][1]},
        })),
        "studies": studies, "backend": backend.name(), "adapter": backend.adapter(),
        "resumed_batches": o.resumed_batches, "wall_s": wall_s,
    })
}

/// `caudal optimize`.
pub fn optimize_cmd(args: OptimizeArgs, out: &mut dyn Write) -> Result<()> {
    let started = std::time::Instant::now();
    let pb = Problem::load(&args.file)?;
    let dir = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("results/{}", pb.spec.name)));
    check_dir(&dir)?;
    let (backend, line) = Backend::select_for(args.backend, &pb.base.swimmer().transmission)?;
    let (backend, line) =
        backend.at_precision(args.precision.parse().map_err(anyhow::Error::msg)?, line)?;
    eprintln!("{line}");
    let mut identity = format!(
        "{}\n# base design\n{}\n# compare design\n{}",
        toml::to_string(&pb.spec)?,
        pb.base.to_toml(),
        pb.compare.as_ref().map_or(String::new(), |d| d.to_toml())
    );
    if backend.name() == "cpu-f32" {
        // A study resumed in the other precision would mix the two.
        identity.push_str("\n# f32 lanes\n");
    }
    let mut work = Work::open(&dir, &identity, args.resume)?;
    let o = optimize(&pb, &backend, &mut work, &|l| eprintln!("{l}"))?;
    let wall = started.elapsed().as_secs_f64();
    let sum = summary(&pb, &o, &backend, wall);
    caudal::report::optimize::write(&pb, &o, &dir, &sum)?;
    work.remove()?;
    writeln!(
        out,
        "optimize {} ({}, {} variables, {}) on {} in {:.1} s{}",
        pb.spec.name,
        if pb.pareto { "NSGA-II" } else { "CMA-ES" },
        pb.variables.len(),
        pb.spec
            .objective
            .iter()
            .map(|o| o.metric.name())
            .collect::<Vec<_>>()
            .join(" + "),
        backend.name(),
        wall,
        if o.resumed_batches > 0 {
            format!(" ({} batches resumed)", o.resumed_batches)
        } else {
            String::new()
        }
    )?;
    for st in &o.studies {
        writeln!(
            out,
            "  {:<8} {} simulated in {} generations ({:.1} s, stop: {}); {} feasible",
            st.name,
            st.simulated,
            st.generations.len(),
            st.wall_s,
            st.stop,
            st.evaluations.iter().filter(|e| e.violation <= 0.0).count()
        )?;
        if pb.pareto {
            writeln!(out, "           Pareto front: {} designs", st.front.len())?;
        } else {
            writeln!(out, "           best: {}", best_line(&pb, st))?;
        }
    }
    if let Some(c) = o.robust_comparison {
        let name = pb.spec.objective[0].metric.name();
        writeln!(
            out,
            "  robust against nominal ({name}; nominal coefficients | {} over the fit's samples):",
            pb.robust.as_ref().map_or("", |r| match r.statistic {
                caudal::optimize::Statistic::Mean => "mean",
                caudal::optimize::Statistic::Worst => "worst",
                caudal::optimize::Statistic::Quantile => "quantile",
            })
        )?;
        writeln!(out, "    nominal optimum  {:.5} | {:.5}", c[0][0], c[0][1])?;
        writeln!(out, "    robust optimum   {:.5} | {:.5}", c[1][0], c[1][1])?;
    }
    writeln!(
        out,
        "  wrote {}/{{results.csv, summary.json, best*.toml or pareto*/, convergence.png, variables.png{}}}",
        dir.display(),
        if pb.pareto { ", pareto.png" } else { "" }
    )?;
    Ok(())
}
