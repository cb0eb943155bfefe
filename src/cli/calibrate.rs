//! `caudal calibrate` and `caudal transfer`: a base model calibrated on a lab's effect-free
//! campaign, and how it carries over to effect-free runs it was never fitted on
//! (`ident::diagnose::transfer`).

use super::diagnose::FitSettings;
use super::*;
use caudal::ident::diagnose::pipeline::{calibration_of, discrepancy_of};
use caudal::ident::diagnose::structure;
use caudal::ident::diagnose::transfer::{self, Transfer};
use caudal::ident::fit::recordings;
use caudal::ident::replay::Recording;
use caudal::io::run::Run;

/// Calibrate a design on a collection of effect-free runs: the parametric fit on every run,
/// then the frozen discrepancy and the null distributions a diagnosis needs. With `--check`, the
/// transfer check on a second effect-free collection the calibration never sees.
#[derive(Debug, Clone, clap::Args)]
pub struct CalibrateArgs {
    /// The effect-free campaign (a folder of swimmer-run/1 runs).
    collection: PathBuf,
    /// The starting design. Default: the built-in McMasterCarp.
    #[arg(long)]
    design: Option<PathBuf>,
    /// An effect-free collection to check the calibration's transfer on (never fitted).
    #[arg(long)]
    check: Option<PathBuf>,
    /// The check's splits: each value the test runs of one split (comma-separated names), the
    /// parametric shift fitted on the others. Default: every third run held out in turn.
    #[arg(long)]
    split: Vec<String>,
    /// Decide first which base options the campaign needs beyond the design as given, each
    /// structure fitted on some runs and scored on the others (forward selection with the
    /// one-standard-error rule; `ident::diagnose::structure`), then calibrate the selected one.
    #[arg(long)]
    select: bool,
    /// The selection's folds: each value the runs held out together (comma-separated names).
    /// Default: the campaign's two halves (its two draws, recorded in order), or each run alone
    /// below four runs.
    #[arg(long, requires = "select")]
    fold: Vec<String>,
    /// The options the selection may add (comma-separated). Default: all of tail_inertia,
    /// peduncle_drag, caudal_fin.arc, caudal_fin.chain, caudal_fin.large_angle.
    #[arg(long, requires = "select", value_delimiter = ',')]
    options: Vec<String>,
    #[command(flatten)]
    fits: FitSettings,
    /// Seed of the noise propagation, the null resamples and the reference's noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (calibrated.toml, discrepancy.json, calibration.json; with --check
    /// transfer.json, transfer.csv and windows.csv; with --select selection.json).
    #[arg(long)]
    out: PathBuf,
}

/// Check how a calibrated design carries over to an effect-free collection it was never fitted
/// on: every force gap-map cell of the held-out runs, in noise floors² a row on the
/// calibration's fixed floor, in newtons and as a share of the row's load, beside the band the
/// calibrated model's own runs of the same programme leave.
#[derive(Debug, Clone, clap::Args)]
pub struct TransferArgs {
    /// The effect-free collection (never fitted).
    collection: PathBuf,
    /// A calibrated design (calibrated.toml of `caudal calibrate` or `caudal diagnose`).
    #[arg(long)]
    design: PathBuf,
    /// The splits: each value the test runs of one split (comma-separated names). Default:
    /// every third run held out in turn.
    #[arg(long)]
    split: Vec<String>,
    /// Seed of the noise propagation and the reference's noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (transfer.json, transfer.csv).
    #[arg(long)]
    out: PathBuf,
}

/// `caudal calibrate`.
pub fn calibrate(args: CalibrateArgs, out: &mut dyn Write) -> Result<()> {
    caudal::io::run::collection(&args.collection)?;
    if let Some(c) = &args.check {
        caudal::io::run::collection(c)?;
    }
    check_dir(&args.out)?;
    let mut design = load_design(&args.design)?;
    for o in &args.options {
        if !structure::OPTIONS.contains(&o.as_str()) {
            bail!(
                "--options {o}: not a base option (expected one of {})",
                structure::OPTIONS.join(", ")
            );
        }
    }
    let t0 = std::time::Instant::now();
    let progress = |s: &str| eprintln!("[{:6.1} s] {s}", t0.elapsed().as_secs_f64());
    let check = match &args.check {
        Some(c) => {
            let runs = recordings(c)?;
            let splits = splits_of(&runs, &args.split, c, "--split")?;
            Some((runs, splits))
        }
        None => None,
    };
    let runs = recordings(&args.collection)?;
    // The backend of every structure the selection may fit (the chain's replays are the CPU's).
    let widest = if args.select
        && (args.options.is_empty() || args.options.iter().any(|o| o == "caudal_fin.chain"))
    {
        structure::with_option(&design, "caudal_fin.chain").map_err(|e| anyhow::anyhow!(e))?
    } else {
        design.clone()
    };
    let (backend, line) = caudal::engine::Backend::select_for_replays(args.fits.backend, &widest)?;
    eprintln!("parametric fit: {line}");
    let fits = caudal::ident::diagnose::pipeline::Fits {
        backend: &backend,
        max_iter: args.fits.max_iter,
        drive: args.fits.drive,
        parametric: true,
    };
    let mut files: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let mut selection = None;
    if args.select {
        let folds = if args.fold.is_empty() {
            structure::default_folds(runs.len())
        } else {
            splits_of(&runs, &args.fold, &args.collection, "--fold")?
        };
        let options: Vec<&str> = if args.options.is_empty() {
            structure::OPTIONS.to_vec()
        } else {
            args.options.iter().map(|s| s.as_str()).collect()
        };
        let sel = structure::select(
            &design, &runs, &folds, &options, &fits, args.seed, &progress,
        )?;
        print_selection(&sel, out)?;
        design = structure::apply(&design, &sel).map_err(|e| anyhow::anyhow!(e))?;
        files.insert(
            "selection.json".into(),
            (serde_json::to_string_pretty(&sel)? + "\n").into_bytes(),
        );
        selection = Some(sel);
    }
    let (mut cal, delta, report) = calibration_of(
        &design,
        &runs,
        &runs,
        &vec![0; runs.len()],
        &fits,
        args.seed,
        &progress,
    )?;
    cal.name = format!("{}-calibrated", design.name.trim_end_matches("-calibrated"));
    files.insert(
        "calibrated.toml".into(),
        format!(
            "# Calibrated by caudal calibrate on {} ({} runs)\n{}",
            args.collection.display(),
            runs.len(),
            cal.to_toml()
        )
        .into_bytes(),
    );
    files.insert(
        "discrepancy.json".into(),
        (serde_json::to_string_pretty(&delta)? + "\n").into_bytes(),
    );
    let coefficients: BTreeMap<&str, f64> = delta
        .parametric
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let at_bound: Vec<&str> = delta
        .parametric
        .iter()
        .filter(|(k, v)| {
            caudal::ident::fit::KNOWN
                .iter()
                .any(|c| c.name == k.as_str() && c.bound_side(*v).is_some())
        })
        .map(|(k, _)| k.as_str())
        .collect();
    writeln!(
        out,
        "calibrated {} on {} runs of {}: residual {:.2} noise floors² a row before δ, {:.2} after (held-out blocks {:.2} -> {:.2})",
        design.name,
        runs.len(),
        args.collection.display(),
        report.energy_before_after[0],
        report.energy_before_after[1],
        report.energy_heldout[0],
        report.energy_heldout[1]
    )?;
    for (k, v) in &coefficients {
        writeln!(
            out,
            "  {k:<36} {v:>12.5}{}",
            if at_bound.contains(k) {
                "   at its bound: the fit traded this term for one the model lacks"
            } else {
                ""
            }
        )?;
    }
    let mut summary = serde_json::json!({
        "collection": args.collection.display().to_string(),
        "runs": runs.iter().map(|r| r.0.name.clone()).collect::<Vec<_>>(),
        "report": report,
        "coefficients": coefficients,
        "at_bound": at_bound,
    });
    if let Some(sel) = &selection {
        summary["selected"] = serde_json::json!(sel.selected);
        summary["held_out"] = serde_json::json!({
            "start": sel.start.held_out,
            "selected": sel.selected_score.held_out,
        });
    }
    if let Some((check_runs, splits)) = &check {
        progress(&format!(
            "transfer check on {} ({} splits, {} reference draws)",
            args.check
                .as_ref()
                .map_or(String::new(), |c| c.display().to_string()),
            splits.len(),
            transfer::REPLICATES
        ));
        let t = transfer::transfer(&cal, &delta, check_runs, splits, args.seed)
            .map_err(|e| anyhow::anyhow!(e))?;
        print_transfer(&t, out)?;
        summary["transfer"] = serde_json::json!({
            "collection": args.check.as_ref().map(|c| c.display().to_string()),
            "splits": t.splits.iter().map(|s| serde_json::json!({
                "test": s.test, "mean": s.mean, "reference_mean": s.reference_mean,
                "mean_ratio": s.mean_ratio, "outside": s.outside, "absolute": s.absolute,
            })).collect::<Vec<_>>(),
        });
        transfer_files(&t, &mut files)?;
    }
    files.insert(
        "calibration.json".into(),
        (serde_json::to_string_pretty(&summary)? + "\n").into_bytes(),
    );
    let wrote = write_named(&args.out, &files)?;
    writeln!(
        out,
        "  wrote {wrote} in {:.1} s",
        t0.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// The selection's steps for the terminal, then its verdict in one sentence.
fn print_selection(sel: &structure::Selection, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "structure selection (folds held out in turn: {}; noise floors² a row on held-out runs, fixed floor)",
        sel.folds
            .iter()
            .map(|f| f.join(","))
            .collect::<Vec<_>>()
            .join(" | ")
    )?;
    writeln!(out, "  as given{:>30.2}", sel.start.held_out)?;
    for (k, st) in sel.steps.iter().enumerate() {
        for c in &st.tried {
            let bound = if c.at_bound.is_empty() {
                String::new()
            } else {
                format!(
                    "   at a bound: {}",
                    c.at_bound
                        .iter()
                        .map(|(n, s)| format!("{n} ({s})"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            // A structure whose fits or replays run away leaves a residual many orders above
            // any other: say so rather than print the number as a score.
            let score = if c.held_out.is_finite() && c.held_out < 1e6 {
                format!("{:>8.2}", c.held_out)
            } else {
                format!("  ran away ({:.1e})", c.held_out)
            };
            writeln!(
                out,
                "  step {} + {:<28} {score}{bound}",
                k + 1,
                c.options.last().map_or("", |s| s.as_str()),
            )?;
        }
        writeln!(
            out,
            "  step {}: best {} gains {:.2} (its score's standard error {:.2}): {}",
            k + 1,
            st.best,
            st.gain,
            st.gain_se,
            if st.kept {
                "kept"
            } else {
                "not kept (within one standard error)"
            }
        )?;
    }
    if sel.selected.is_empty() {
        writeln!(
            out,
            "the effect-free runs need no base option beyond the design as given: it leaves {:.2} noise floors² a row on runs it was not fitted to",
            sel.start.held_out
        )?;
    } else {
        writeln!(
            out,
            "the effect-free runs need {}: the design as given leaves {:.2} noise floors² a row on runs it was not fitted to, the selected one {:.2}",
            sel.selected.join(" and "),
            sel.start.held_out,
            sel.selected_score.held_out
        )?;
    }
    Ok(())
}

/// `caudal transfer`.
pub fn transfer_cmd(args: TransferArgs, out: &mut dyn Write) -> Result<()> {
    caudal::io::run::collection(&args.collection)?;
    check_dir(&args.out)?;
    let design = caudal::design::load(&args.design)?;
    let delta = discrepancy_of(&design)?;
    let t0 = std::time::Instant::now();
    let runs = recordings(&args.collection)?;
    let splits = splits_of(&runs, &args.split, &args.collection, "--split")?;
    let t = transfer::transfer(&design, &delta, &runs, &splits, args.seed)
        .map_err(|e| anyhow::anyhow!(e))?;
    print_transfer(&t, out)?;
    let mut files = BTreeMap::new();
    transfer_files(&t, &mut files)?;
    let wrote = write_named(&args.out, &files)?;
    writeln!(
        out,
        "  wrote {wrote} in {:.1} s",
        t0.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// The splits `--split` names (test runs of each, by name), or the default ones.
fn splits_of(
    runs: &[(Recording, Run)],
    given: &[String],
    c: &Path,
    flag: &str,
) -> Result<Vec<Vec<usize>>> {
    if given.is_empty() {
        let s = transfer::default_splits(runs.len());
        if s.is_empty() {
            bail!(
                "{}: a transfer check needs at least two runs (one to score, one to fit the parametric shift on)",
                c.display()
            );
        }
        return Ok(s);
    }
    given
        .iter()
        .map(|g| {
            let idx: Vec<usize> = g
                .split(',')
                .map(|n| {
                    let n = n.trim();
                    runs.iter().position(|(r, _)| r.name == n).with_context(|| {
                        format!(
                            "{flag} {g}: run `{n}` is not in {} (its runs: {})",
                            c.display(),
                            runs.iter()
                                .map(|r| r.0.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                })
                .collect::<Result<_>>()?;
            if idx.len() >= runs.len() {
                bail!("{flag} {g}: every run is held out; leave some to fit on");
            }
            Ok(idx)
        })
        .collect()
}

fn transfer_files(t: &Transfer, files: &mut BTreeMap<String, Vec<u8>>) -> Result<()> {
    files.insert(
        "transfer.json".into(),
        (serde_json::to_string_pretty(t)? + "\n").into_bytes(),
    );
    let mut csv = String::from(
        "test,channel,support_s,phase,rows,measured,with_delta,rms,share_of_load,reference_median,reference_lo,reference_hi,inside\n",
    );
    for s in &t.splits {
        for c in &s.cells {
            csv.push_str(&format!(
                "{},{},{},{},{},{:.4},{:.4},{:.5},{:.4},{:.4},{:.4},{:.4},{}\n",
                s.test.join(" "),
                c.channel,
                c.support_s,
                c.phase,
                c.rows,
                c.measured,
                c.with_delta,
                c.rms,
                c.share_of_load,
                c.reference[0],
                c.reference[1],
                c.reference[2],
                c.inside
            ));
        }
    }
    files.insert("transfer.csv".into(), csv.into_bytes());
    let mut w = format!(
        "split,run,centre_s,support_s,phase,channel,z,{},residual,acceleration,velocity_product\n",
        caudal::ident::diagnose::attribution::FEATURES.join(",")
    );
    for r in &t.windows {
        w.push_str(&format!(
            "{},{},{:.4},{},{},{},{:.4},{:.5},{:.5},{:.5},{:.5},{:.6e},{:.6e},{:.6e}\n",
            r.split,
            r.run,
            r.centre_s,
            r.support_s,
            r.phase,
            r.channel,
            r.z,
            r.features[0],
            r.features[1],
            r.features[2],
            r.features[3],
            r.residual,
            r.terms[0],
            r.terms[1]
        ));
    }
    files.insert("windows.csv".into(), w.into_bytes());
    Ok(())
}

/// The transfer table for the terminal: per split, every cell.
fn print_transfer(t: &Transfer, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "transfer of {} (noise floors² a row on the calibration's fixed floor; reference: the model's own runs, {} noise draws, simultaneous 95 % band)",
        t.design, t.replicates
    )?;
    if t.diverged[0] > 0 {
        writeln!(
            out,
            "  caution: {} of {} model-made runs diverged (their draws left out)",
            t.diverged[0], t.diverged[1]
        )?;
    }
    for s in &t.splits {
        writeln!(
            out,
            "split: test {} | mean {:.2} against the reference's {:.2}: {:.2}x (less δ {:.2}); {} of {} cells outside the band; {}",
            s.test.join(", "),
            s.mean,
            s.reference_mean,
            s.mean_ratio,
            s.mean_with_delta,
            s.outside[0],
            s.outside[1],
            if s.absolute[0].is_finite() {
                format!(
                    "cells of {}+ rows: worst {:.2}, mean {:.2}",
                    transfer::MIN_ROWS,
                    s.absolute[0],
                    s.absolute[1]
                )
            } else {
                format!("no cell of {}+ rows", transfer::MIN_ROWS)
            }
        )?;
        writeln!(
            out,
            "  row support phase            rows  measured  reference [band]      RMS       load   less δ"
        )?;
        for c in &s.cells {
            writeln!(
                out,
                "  {:<3} {:>5.1} {:<16} {:>5} {:>9.2}  {:>5.2} [{:.2}, {:.2}] {:>9.2e} {:>6.1}%  {:>6.2}{}",
                c.channel,
                c.support_s,
                c.phase,
                c.rows,
                c.measured,
                c.reference[0],
                c.reference[1],
                c.reference[2],
                c.rms,
                100.0 * c.share_of_load,
                c.with_delta,
                if c.inside { "" } else { "  outside" }
            )?;
        }
    }
    if !t.attribution.is_empty() {
        writeln!(
            out,
            "where the residual lies (every split's test rows; noise floors² a row by quartile of the window's state, low to high; ρ: Spearman, state against energy)"
        )?;
        for a in &t.attribution {
            let q: Vec<String> = a
                .bins
                .iter()
                .map(|b| format!("{:>7.2}", b.energy))
                .collect();
            writeln!(
                out,
                "  {:<3} {:>4.1} s {:<15} ρ {:>5.2} | {} | {:.3} to {:.3}",
                a.channel,
                a.support_s,
                a.feature,
                a.rho,
                q.join(" "),
                a.bins.first().map_or(f64::NAN, |b| b.lo),
                a.bins.last().map_or(f64::NAN, |b| b.hi),
            )?;
        }
    }
    if !t.follows.is_empty() {
        writeln!(
            out,
            "what the residual follows (every split's test rows; the signed residual against the row's acceleration and velocity product: the coefficient through the origin, as if the model's inertia on the term exceeded the runs' by it or its loads fell short in proportion, r its correlation, and the share of the row's residual energy it removes)"
        )?;
        for f in &t.follows {
            writeln!(
                out,
                "  {:<3} {:>4.1} s {:<6} {:>+10.4} {:<7} r {:>5.2}  removes {:>5.1} %",
                f.channel,
                f.support_s,
                f.term,
                f.coefficient,
                f.unit,
                f.correlation,
                100.0 * f.share,
            )?;
        }
    }
    Ok(())
}
