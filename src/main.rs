//! The caudal command line: parse the arguments, call the library's function for the command,
//! and turn its error into a message and an exit code.

mod cli;

use clap::{Parser, Subcommand};
use cli as cmd;
use std::io::Write;

/// Design, simulate and identify compliant thunniform swimmers (Wahab 2008).
#[derive(Parser)]
#[command(
    name = "caudal",
    version,
    about,
    after_help = "Exit codes: 0 success; 2 usage or input error; 3 the simulation or replay diverged; \
                  4 the solver failed; 5 an output path is in the way or writing failed."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a design's derived quantities: volume, mass, centres of mass and buoyancy, inertia,
    /// the 6x6 added-mass matrix and each fin's planform and lift slope.
    Inspect(cmd::InspectArgs),
    /// List every numeric design key (the names sweeps, fits and optimisers use): unit,
    /// bounds, default and meaning.
    Keys(cmd::KeysArgs),
    /// Simulate one swimmer from rest and write a swimmer-run/1 run, summary.json and a plot.
    Simulate(cmd::SimulateArgs),
    /// Sweep caudal fin aspect ratio against sweep angle (and any other design axis): every
    /// combination simulated as one batch; writes results.csv, summary.json and heatmaps.
    Sweep(cmd::SweepArgs),
    /// Optimise a design on the batch runner (CMA-ES for one objective, NSGA-II for a Pareto
    /// front), with constraints, the servo's limits and a robust mode over a fit's uncertainty.
    Optimize(cmd::OptimizeArgs),
    /// Instance-steps per second of the batch runner on McMasterCarp variants (planar RK4).
    Bench(cmd::BenchArgs),
    /// Turn a recorded run's marker blobs (or its frames) into kinematics, as thesis chapters
    /// 4-5 do: writes kinematics.csv, derived.csv (u, v, r and their rates), markers.csv,
    /// tracking.png and track.json into a new run directory.
    Track(cmd::TrackArgs),
    /// Simulate a recorded run from its recorded initial state, driven by its recorded fin
    /// motion, tail plate motion or commands; writes the simulated run, an overlay plot of
    /// recorded against simulated x, y, ψ, u, v, r (thesis fig. 5-16) and the NRMSE per channel.
    Replay(cmd::ReplayArgs),
    /// Fit hydrodynamic coefficients to recorded runs: equation error as a bounded least squares
    /// (Clarabel QP), then output error over whole training runs; reports NRMSE per channel on
    /// training and held-out runs and writes the fitted design and fit.json.
    Fit(cmd::FitArgs),
    /// Diagnose the sim-to-real gap of recorded runs in the force domain: from a design without
    /// [calibration], calibrate (parametric fit, frozen discrepancy, null distributions); from a
    /// calibrated one, select catalog effects against the null with stability selection and
    /// report the verdict, gap maps, isolability table and held-out shrinkage.
    Diagnose(cmd::DiagnoseArgs),
    /// Calibrate a design on a lab's effect-free campaign (the parametric fit on every run, the
    /// frozen discrepancy and the nulls a diagnosis needs); with --check, how it carries over
    /// to an effect-free collection it never saw.
    Calibrate(cmd::CalibrateArgs),
    /// How a calibrated design carries over to effect-free runs it was never fitted on: every
    /// force gap-map cell on the calibration's fixed noise floor, beside the band the model's
    /// own runs of the same programme leave.
    Transfer(cmd::TransferArgs),
    /// Check the diagnosis on data whose effect is withheld: truth-generator cases (none, one or
    /// two effects, parameters only, outside the catalog), calibrated on nominal draws,
    /// diagnosed blind, scored.
    GapBench(cmd::GapBenchArgs),
    /// Identify the tail's kinematic response from recorded runs.
    #[command(subcommand)]
    Identify(Identify),
    /// Generate recorded runs (swimmer-run/1, through the whole measurement chain) from a
    /// higher-fidelity tank that is not caudal's model: a multi-link viscoelastic tail, a
    /// servo, a late pilot, and any catalog effect at a chosen magnitude.
    Truth(cmd::TruthArgs),
    /// Join shard directories of one sweep into exactly what an unsharded run writes.
    Merge(cmd::MergeArgs),
}

#[derive(Subcommand)]
enum Identify {
    /// A finite Volterra series from a tail plate variable to a caudal fin variable (thesis
    /// section 5.3), fitted by ridge least squares with the regularisation chosen by GCV;
    /// writes volterra.json (kernels, NRMSE) and volterra.png (measured against estimated).
    Volterra(cmd::VolterraArgs),
}

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match cli.command {
        Command::Inspect(a) => cmd::inspect(a, &mut out),
        Command::Keys(a) => cmd::keys(a, &mut out),
        Command::Simulate(a) => cmd::simulate(a, &mut out),
        Command::Sweep(a) => cmd::sweep(a, &mut out),
        Command::Optimize(a) => cmd::optimize(a, &mut out),
        Command::Bench(a) => cmd::bench(a, &mut out),
        Command::Track(a) => cmd::track(a, &mut out),
        Command::Replay(a) => cmd::replay(a, &mut out),
        Command::Fit(a) => cmd::fit(a, &mut out),
        Command::Identify(Identify::Volterra(a)) => cmd::identify_volterra(a, &mut out),
        Command::Merge(a) => cmd::merge(a, &mut out),
        Command::Truth(a) => cmd::truth(a, &mut out),
        Command::Diagnose(a) => cmd::diagnose(a, &mut out),
        Command::Calibrate(a) => cmd::calibrate(a, &mut out),
        Command::Transfer(a) => cmd::transfer(a, &mut out),
        Command::GapBench(a) => cmd::gap_bench(a, &mut out),
    }
}

fn main() {
    // On a headless machine, Mesa's Vulkan drivers probe for a Wayland display and print
    // "XDG_RUNTIME_DIR is invalid or not set" twice when that variable is unset. caudal never
    // opens a display: an absolute path that does not exist makes the probe fail quietly.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: the first statement of main, before any thread exists.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", "/nonexistent/caudal-has-no-display") };
    }
    // Every command's batches run on rayon's global pool: give its threads room
    // (`engine::WORKER_STACK_BYTES`). It fails only if a pool exists already, and none does.
    let _ = rayon::ThreadPoolBuilder::new()
        .stack_size(caudal::engine::WORKER_STACK_BYTES)
        .build_global();
    if let Err(e) = run() {
        // A closed pipe (e.g. `caudal inspect | head`) is a clean stop.
        if let Some(io) = e.downcast_ref::<std::io::Error>()
            && io.kind() == std::io::ErrorKind::BrokenPipe
        {
            std::process::exit(0);
        }
        let _ = writeln!(std::io::stderr(), "error: {e}");
        // A cause whose text the message above already shows is not repeated.
        let mut shown = e.to_string();
        for cause in e.chain().skip(1) {
            let c = cause.to_string();
            if !shown.contains(&c) {
                let _ = writeln!(std::io::stderr(), "  caused by: {c}");
                shown.push_str(&c);
            }
        }
        std::process::exit(cli::exit::code(&e));
    }
}
