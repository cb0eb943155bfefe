//! `caudal optimize` against an exhaustive sweep of the same grid (through the sweep's own
//! code path, not the optimiser's), reproducibility, the Pareto front against the grid's
//! non-dominated set, GPU against CPU, the robust mode, resume after a kill, and bad files.

use caudal::engine::Backend;
use caudal::ident::fit::{FitReport, FreeCoefficient, Uncertainty};
use caudal::optimize::Problem;
use caudal::optimize::run::{Outcome, Work, optimize};
use caudal::sweep::{Column, Sweep};
use std::path::Path;

use crate::common;

const GRID: &str = r#"
format = "caudal-optimize/1"
name = "grid"
design = "builtin:mcmastercarp"
mode = "planar"
duration_s = 10.0
dt_s = 0.002
hold = "span"
seed = 3
max_generations = 40
max_evaluations = 150
restarts = 1

[[variable]]
key = "caudal_fin.aspect_ratio"
lower = 2.0
upper = 12.0
step = 0.5

[[variable]]
key = "tail.freq_hz"
lower = 0.5
upper = 2.5
step = 0.1

[[objective]]
metric = "speed"

[constraints]
strouhal = [0.2, 0.45]
"#;

/// The same grid as a sweep: 21 × 21 instances.
const SWEEP: &str = r#"
format = "caudal-sweep/1"
name = "grid"
design = "builtin:mcmastercarp"
mode = "planar"
duration_s = 10.0
dt_s = 0.002
hold = "span"

[[axis]]
key = "caudal_fin.aspect_ratio"
from = 2.0
to = 12.0
steps = 21

[[axis]]
key = "caudal_fin.sweep_le_deg"
values = [35.0]

[[axis]]
key = "tail.freq_hz"
from = 0.5
to = 2.5
steps = 21
"#;

fn run(text: &str, backend: &Backend) -> (Problem, Outcome) {
    let dir = tempfile::tempdir().unwrap();
    let pb = Problem::parse(text, &dir.path().join("opt.toml")).unwrap();
    let mut work = Work::open(&dir.path().join("out"), "test", false).unwrap();
    let o = optimize(&pb, backend, &mut work, &|_| {}).unwrap();
    (pb, o)
}

/// The grid's rows from the sweep runner: (AR, f, speed, cost of transport, feasible).
fn grid() -> Vec<(f64, f64, f64, f64, bool)> {
    let sw = Sweep::parse(SWEEP, Path::new("grid.toml")).unwrap();
    let all: Vec<usize> = (0..sw.len()).collect();
    caudal::sweep::run_cpu(&sw, &all, &|_| {})
        .unwrap()
        .into_iter()
        .map(|r| {
            let st = r.get(Column::StrouhalConventional).unwrap_or(f64::NAN);
            (
                r.point[0],
                r.point[2],
                r.get(Column::SteadySurgeSpeed).unwrap_or(f64::NAN),
                r.get(Column::CostOfTransport).unwrap_or(f64::NAN),
                (0.2..=0.45).contains(&st) && r.failure.is_none(),
            )
        })
        .collect()
}

/// CMA-ES on the grid finds the exhaustive sweep's best feasible design (the same grid point,
/// so the same speed to rounding) in under a third of the grid's evaluations, and the same
/// seed gives the same run.
#[test]
fn finds_the_grid_best_in_far_fewer_evaluations() {
    let g = grid();
    let best = g
        .iter()
        .filter(|r| r.4)
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .unwrap();
    let (pb, o) = run(GRID, &Backend::Cpu);
    let st = &o.studies[0];
    let e = &st.evaluations[st.best.unwrap()];
    eprintln!(
        "grid best {best:?} ({} points); optimiser {:?} speed {} after {} simulated",
        g.len(),
        e.values,
        e.objectives[0],
        st.simulated
    );
    assert!(
        (e.objectives[0] - best.2).abs() <= 1e-6 * best.2,
        "optimiser {} vs grid {}",
        e.objectives[0],
        best.2
    );
    // Evaluations to the solution: the first generation whose best is the grid's best.
    let to_solution = st
        .generations
        .iter()
        .find(|gs| -gs.best_so_far >= best.2 * (1.0 - 1e-9))
        .map(|gs| gs.evaluations)
        .unwrap();
    eprintln!(
        "evaluations to the grid's best: {to_solution} of {}",
        g.len()
    );
    assert!(to_solution * 3 < g.len(), "{to_solution} simulated");
    // Every simulated point is on the grid and in bounds.
    for ev in &st.evaluations {
        for (v, x) in pb.variables.iter().zip(&ev.values) {
            let k = (x - v.spec.lower) / v.spec.step.unwrap();
            assert!(
                (k - k.round()).abs() < 1e-9 && *x <= v.spec.upper + 1e-12,
                "{x}"
            );
        }
    }
    // Reproducible.
    let (_, o2) = run(GRID, &Backend::Cpu);
    assert_eq!(o2.studies[0].evaluations, st.evaluations);
    let (_, o3) = run(&GRID.replace("seed = 3", "seed = 4"), &Backend::Cpu);
    assert_ne!(o3.studies[0].evaluations, st.evaluations);
}

/// NSGA-II's front for speed against cost of transport covers the grid's non-dominated set:
/// every grid Pareto point has an optimiser front point within 3 % of the objectives' ranges.
#[test]
fn pareto_front_covers_the_grid_non_dominated_set() {
    let g = grid();
    let text = GRID
        .replace("[constraints]\nstrouhal = [0.2, 0.45]\n", "")
        .replace(
            "[[objective]]\nmetric = \"speed\"\n",
            "[[objective]]\nmetric = \"speed\"\n\n[[objective]]\nmetric = \"cost_of_transport\"\n",
        )
        .replace(
            "max_evaluations = 150",
            "max_evaluations = 300\npopulation = 24",
        );
    let (pb, o) = run(&text, &Backend::Cpu);
    assert!(pb.pareto);
    let st = &o.studies[0];
    let grid_front: Vec<(f64, f64)> = g
        .iter()
        .filter(|a| {
            a.2.is_finite()
                && !g.iter().any(|b| {
                    b.2.is_finite() && b.2 >= a.2 && b.3 <= a.3 && (b.2 > a.2 || b.3 < a.3)
                })
        })
        .map(|a| (a.2, a.3))
        .collect();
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
    let (s0, s1) = (
        grid_front.iter().map(|p| p.0).fold(0.0, f64::max)
            - grid_front.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        grid_front.iter().map(|p| p.1).fold(0.0, f64::max)
            - grid_front.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
    );
    let mut worst: f64 = 0.0;
    for p in &grid_front {
        let d = front
            .iter()
            .map(|q| (((p.0 - q.0) / s0).powi(2) + ((p.1 - q.1) / s1).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    eprintln!(
        "grid front {} points, optimiser front {} from {} simulated; worst distance {worst:.4}",
        grid_front.len(),
        front.len(),
        st.simulated
    );
    assert!(worst < 0.03, "worst distance {worst}");
    assert!(st.simulated < g.len(), "{} simulated", st.simulated);
}

/// The same optimisation on the GPU runner (lavapipe in CI) ends at the same grid optimum.
#[test]
fn gpu_and_cpu_find_the_same_optimum() {
    let Some(gpu) = common::gpu_runner("the optimiser on the GPU") else {
        return;
    };
    let text = GRID.replace("max_evaluations = 150", "max_evaluations = 60");
    let (_, c) = run(&text, &Backend::Cpu);
    let (_, g) = run(&text, &Backend::Gpu(Box::new(gpu)));
    let bc = &c.studies[0].evaluations[c.studies[0].best.unwrap()];
    let bg = &g.studies[0].evaluations[g.studies[0].best.unwrap()];
    eprintln!(
        "CPU {:?} {}; GPU {:?} {}",
        bc.values, bc.objectives[0], bg.values, bg.objectives[0]
    );
    assert_eq!(bc.values, bg.values);
    assert!((bc.objectives[0] - bg.objectives[0]).abs() < 1e-3 * bc.objectives[0]);
}

/// The robust mode: each candidate under coefficient sets drawn from a fit's covariance; the
/// worst case is never better than the mean, and the report compares the two optima.
#[test]
fn robust_mode_draws_from_the_fit_and_compares_optima() {
    let dir = tempfile::tempdir().unwrap();
    // A caudal-fit/1 report of two coefficients, their covariance given by std and correlation.
    let coefficient = |value: f64, lower: f64, upper: f64| FreeCoefficient {
        value,
        lower,
        upper,
        ..FreeCoefficient::default()
    };
    let fit = FitReport {
        free_order: vec![
            "drag.axial_scale".into(),
            "caudal_fin.lift_slope_scale".into(),
        ],
        free: [
            ("drag.axial_scale".into(), coefficient(1.5, 0.0, 10.0)),
            (
                "caudal_fin.lift_slope_scale".into(),
                coefficient(0.9, 0.05, 1.44),
            ),
        ]
        .into(),
        uncertainty: Uncertainty {
            std: vec![0.3, 0.1],
            correlation: vec![vec![1.0, 0.5], vec![0.5, 1.0]],
            ..Uncertainty::default()
        },
        ..FitReport::default()
    };
    std::fs::write(dir.path().join("fit.json"), fit.to_json()).unwrap();
    let mut out = Vec::new();
    for stat in ["mean", "worst"] {
        let text = GRID
            .replace("max_evaluations = 150", "max_evaluations = 40")
            .replace("[constraints]\nstrouhal = [0.2, 0.45]\n", "")
            + &format!("\n[robust]\nfit = \"fit.json\"\nsamples = 6\nstatistic = \"{stat}\"\n");
        let pb = Problem::parse(&text, &dir.path().join("opt.toml")).unwrap();
        let r = pb.robust.as_ref().unwrap();
        assert_eq!(r.draws.len(), 6);
        // The draws scatter about the estimate, within the bounds.
        let mean0 = r.draws.iter().map(|d| d[0]).sum::<f64>() / 6.0;
        assert!((mean0 - 1.5).abs() < 0.5, "{:?}", r.draws);
        assert!(r.draws.iter().all(|d| d[1] >= 0.05 && d[1] <= 1.44));
        let mut work = Work::open(&dir.path().join(format!("out-{stat}")), "t", false).unwrap();
        let o = optimize(&pb, &Backend::Cpu, &mut work, &|_| {}).unwrap();
        assert_eq!(o.studies.len(), 2);
        let c = o.robust_comparison.unwrap();
        eprintln!(
            "{stat}: nominal optimum {:?}, robust optimum {:?}",
            c[0], c[1]
        );
        // The comparison re-evaluates the robust study's best: the same numbers.
        let rs = &o.studies[1];
        let b = &rs.evaluations[rs.best.unwrap()];
        assert_eq!(c[1], [b.objectives[0], b.robust.as_ref().unwrap()[0]]);
        // And the nominal study's best under the nominal coefficients.
        let ns = &o.studies[0];
        assert_eq!(c[0][0], ns.evaluations[ns.best.unwrap()].objectives[0]);
        out.push(c);
    }
    // The worst case over the same draws is no better than their mean, for the same design.
    let worst_of_mean_optimum = out[1][0][1];
    let mean_of_mean_optimum = out[0][0][1];
    assert!(
        worst_of_mean_optimum <= mean_of_mean_optimum + 1e-12,
        "{out:?}"
    );
}

/// A robust mode whose fit is not a caudal-fit/1 report (an untagged one, another format, a
/// covariance of the wrong size) is refused, naming the fit file and what it lacks.
#[test]
fn a_fit_that_is_not_a_caudal_fit_report_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = FitReport {
        free_order: vec!["drag.axial_scale".into()],
        free: [(
            "drag.axial_scale".into(),
            FreeCoefficient {
                value: 1.5,
                lower: 0.0,
                upper: 10.0,
                ..FreeCoefficient::default()
            },
        )]
        .into(),
        uncertainty: Uncertainty {
            std: vec![0.3],
            correlation: vec![vec![1.0]],
            ..Uncertainty::default()
        },
        ..FitReport::default()
    };
    let mut untagged: serde_json::Value = serde_json::from_str(&good.to_json()).unwrap();
    untagged.as_object_mut().unwrap().remove("schema");
    let mut wrong_size = good.clone();
    wrong_size.uncertainty.std.push(0.1);
    let cases = [
        (untagged.to_string(), "no `schema` key"),
        (
            good.to_json().replace("caudal-fit/1", "caudal-fit/9"),
            "expected \"caudal-fit/1\"",
        ),
        (wrong_size.to_json(), "one per free coefficient"),
        ("{ not json".to_string(), "not JSON"),
    ];
    let text = GRID.to_string() + "\n[robust]\nfit = \"fit.json\"\n";
    for (body, want) in cases {
        std::fs::write(dir.path().join("fit.json"), &body).unwrap();
        let e = Problem::parse(&text, &dir.path().join("opt.toml"))
            .expect_err("refused")
            .to_string();
        assert!(e.contains("fit.json") && e.contains(want), "{want}: {e}");
    }
    std::fs::write(dir.path().join("fit.json"), good.to_json()).unwrap();
    assert!(Problem::parse(&text, &dir.path().join("opt.toml")).is_ok());
}

/// Bad files are clear errors naming the file and the key.
#[test]
fn bad_files_name_the_key() {
    let p = Path::new("/somewhere/opt.toml");
    let cases = [
        (
            GRID.replace("caudal_fin.aspect_ratio", "caudal_fin.aspect"),
            "variable[0]",
        ),
        (GRID.replace("lower = 2.0", "lower = 13.0"), "lower < upper"),
        (
            GRID.replace("upper = 12.0", "upper = 40.0"),
            "physical range",
        ),
        (
            GRID.replace(
                "strouhal = [0.2, 0.45]",
                "servo = true\nstrouhal = [0.45, 0.2]",
            ),
            "constraints.strouhal",
        ),
        (
            GRID.replace("metric = \"speed\"", "metric = \"fastness\""),
            "fastness",
        ),
        (
            GRID.replace("metric = \"speed\"", "metric = \"turning_radius\""),
            "tail.bias_deg",
        ),
        (
            GRID.replace("format = \"caudal-optimize/1\"", "format = \"x\""),
            "format",
        ),
    ];
    for (text, want) in cases {
        let e = Problem::parse(&text, p).expect_err(want).to_string();
        assert!(e.contains("/somewhere/opt.toml") && e.contains(want), "{e}");
    }
}

/// `caudal optimize FILE --backend cpu [EXTRA...] --out OUT`, to be run.
fn optimize_on_cpu(
    file: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_caudal"));
    c.arg("optimize")
        .arg(file)
        .args(["--backend", "cpu"])
        .args(extra)
        .arg("--out")
        .arg(out);
    c
}

/// Killed half way, `--resume` finishes from the batches the first run finished and writes
/// exactly what an uninterrupted run writes; without `--resume` the leftover work is refused.
#[test]
fn resume_after_a_kill_writes_what_an_uninterrupted_run_writes() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("opt.toml");
    std::fs::write(
        &file,
        GRID.replace("duration_s = 10.0", "duration_s = 40.0")
            .replace("max_evaluations = 150", "max_evaluations = 120"),
    )
    .unwrap();
    let once = dir.path().join("once");
    let st = optimize_on_cpu(&file, &once, &[]).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let twice = dir.path().join("twice");
    let mut child = optimize_on_cpu(&file, &twice, &[])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let err = std::io::BufReader::new(child.stderr.take().unwrap());
    for line in err.lines() {
        if line.unwrap().contains("generation 4 ") {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!twice.exists(), "no half-written output");
    let again = optimize_on_cpu(&file, &twice, &[]).output().unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let resumed = optimize_on_cpu(&file, &twice, &["--resume"])
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(twice.join("summary.json")).unwrap())
            .unwrap();
    assert!(
        sum["resumed_batches"].as_u64().unwrap() >= 4,
        "{}",
        sum["resumed_batches"]
    );
    for f in ["results.csv", "best.toml"] {
        assert_eq!(
            std::fs::read_to_string(once.join(f)).unwrap(),
            std::fs::read_to_string(twice.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(!dir.path().join(".twice.optimize-work").exists());
}

/// The optimiser's work directory is locked as the sweep's is: while one run holds it, another
/// is refused naming the holder; released, a work directory with no finished batch starts
/// afresh without --resume.
#[test]
fn an_optimisations_work_directory_is_held_by_one_run() {
    use caudal::optimize::work::Work;
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("opt");
    let first = Work::open(&out, "identity", false).unwrap();
    let e = match Work::open(&out, "identity", true) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a second open of a held work directory succeeded"),
    };
    assert!(
        e.contains("in use by a running caudal")
            && e.contains(&format!("pid {}", std::process::id())),
        "{e}"
    );
    drop(first);
    let again = Work::open(&out, "another identity", false).unwrap();
    again.remove().unwrap();
    assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0, "no litter");
}

/// A disk that fills during an optimisation: it stops with the output's error naming the batch
/// log and "No space left on device" (exit 5, as a sweep's), and writes no results. A small
/// tmpfs is the disk: mounting one needs root, which CI has (under CI=true a failed mount fails
/// the test; elsewhere it says it did not run).
#[test]
fn a_full_disk_stops_an_optimisation_with_the_outputs_error() {
    let t = tempfile::tempdir().unwrap();
    let disk = t.path().join("disk");
    std::fs::create_dir(&disk).unwrap();
    let Some(_unmount) = common::small_tmpfs(&disk, "12k") else {
        return;
    };
    let file = t.path().join("opt.toml");
    std::fs::write(&file, GRID.replace("duration_s = 10.0", "duration_s = 2.0")).unwrap();
    let out = disk.join("out");
    let o = optimize_on_cpu(&file, &out, &[]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(5), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("batches.jsonl"),
        "{err}"
    );
    assert!(!out.exists(), "results were written");
}
