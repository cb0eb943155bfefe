//! `caudal fit` on a collection: the split into training and held-out runs, the cut from a
//! time on, the paired runs' residuals, both stages, and everything the command reports.

use super::*;

/// What `caudal fit` asks for.
pub struct FitRequest<'a> {
    /// A collection of runs (or one run).
    pub collection: &'a std::path::Path,
    /// The starting design.
    pub design: &'a Design,
    /// Runs to fit on; empty: all but the held-out ones.
    pub train: &'a [String],
    /// Runs to hold out; empty: the last run.
    pub test: &'a [String],
    /// Coefficients to fit; empty: [`DEFAULT_FREE`].
    pub free: &'a [String],
    /// Output-error iterations per start (0 skips the stage).
    pub max_iter: usize,
    /// Where the output-error batches run.
    pub backend: &'a Backend,
    /// The validation windows (s) of the multiple-shooting report beside the free-running one.
    pub window_s: f64,
    /// Fit the output error on those windows (multiple shooting) instead of whole runs.
    pub shooting: bool,
    /// Paired runs: a collection of the same runs without the change under study; the
    /// starting design's residual on each is subtracted from its twin (`ident::fit::subtract_reference`).
    pub reference: Option<&'a std::path::Path>,
    /// The design whose residual on the twins is subtracted; default: the starting design.
    /// It must be the model of the unchanged swimmer: where the change's coefficient cannot
    /// start at "off" (a stall angle, a lag), the calibrated design without the effect.
    pub reference_design: Option<&'a Design>,
    /// Fit (and hold out) each run only from this time on (s from its first frame), its twin
    /// in `reference` cut alike: a coast without the swim before it.
    pub from_s: Option<f64>,
    /// The channels u, v, r the fit compares (`Problem::channels`).
    pub channels: [bool; 3],
    /// What drives the replayed fin (`Problem::drive`).
    pub drive: Drive,
}

/// Every run must take the drive (its command columns, the design's identified transmission):
/// the stages skip a run they cannot replay, so this names the first that cannot, before any
/// stage runs.
pub fn check_drive<'r>(
    design: &Design,
    recs: impl IntoIterator<Item = &'r Recording>,
    drive: Drive,
) -> Result<(), FitError> {
    let sw = design.swimmer();
    for r in recs {
        replay::prepare_held(&sw, r, drive, replay::FinStations::of(design))?;
    }
    Ok(())
}

/// Each run from `t0` on ([`Recording::since`]); a run with fewer than 10 frames left is
/// an error that names it.
pub fn cut_from(recs: Vec<Recording>, t0: f64, what: &str) -> Result<Vec<Recording>, FitError> {
    recs.into_iter()
        .map(|r| {
            let end = r.t.last().copied().unwrap_or(0.0);
            match r.since(t0) {
                Some(c) if c.len() >= 10 => Ok(c),
                _ => Err(FitError::Settings(format!(
                    "--from-s {t0}: {what} run `{}` ends at {end:.2} s, leaving fewer than 10 frames",
                    r.name
                ))),
            }
        })
        .collect()
}

/// Everything `caudal fit` prints and writes.
pub struct FitOutcome {
    /// The free coefficients with their bounds.
    pub free: Vec<Coefficient>,
    /// The equation-error stage.
    pub qp: QpResult,
    /// The output-error estimate, in `free`'s order.
    pub theta: Vec<f64>,
    /// Its cost and the iterations taken.
    pub output_error: (f64, usize),
    /// The fitted design (named `<design>-fitted`).
    pub fitted: Design,
    /// Held-out NRMSE per channel, averaged over the held-out runs, per stage (nominal, qp,
    /// output_error).
    pub heldout: Vec<(&'static str, BTreeMap<String, f64>)>,
    /// The same in windows of [`FitRequest::window_s`] re-initialised from the recording.
    pub heldout_windowed: Vec<(&'static str, BTreeMap<String, f64>)>,
    /// The `caudal-fit/1` report (`<stem>.fit.json`): run names, wall time, the directions,
    /// uncertainty and profiles among the rest.
    pub report: FitReport,
    /// The first held-out recording with its nominal and fitted replays, if a run was held
    /// out.
    pub overlay: Option<(Recording, Vec<(String, replay::Replayed)>)>,
}

/// Levenberg-Marquardt iterations for each profile point's refit (they start from the
/// conditional means, close to their optimum).
pub const PROFILE_ITERATIONS: usize = 4;

fn mean_nrmse(m: &BTreeMap<String, BTreeMap<String, f64>>) -> BTreeMap<String, f64> {
    replay::CHANNELS
        .iter()
        .map(|c| {
            (
                c.to_string(),
                m.values().map(|r| r[*c]).sum::<f64>() / m.len().max(1) as f64,
            )
        })
        .collect()
}

/// Every run of a collection (or the one run a run directory holds), prepared for fitting,
/// each named by its directory.
pub fn recordings(
    collection: &std::path::Path,
) -> Result<Vec<(Recording, crate::io::run::Run)>, FitError> {
    let bad = |m: String| FitError::Settings(m);
    let mut recs = Vec::new();
    let dirs = crate::io::run::collection(collection).map_err(|e| bad(e.to_string()))?;
    for dir in dirs {
        let run = crate::io::run::Run::load(&dir).map_err(|e| bad(e.to_string()))?;
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or(run.meta.name.clone());
        let mut rec = Recording::standard(&run)?;
        rec.name = name;
        recs.push((rec, run));
    }
    Ok(recs)
}

/// A collection's runs split as `caudal fit` and `caudal diagnose` split them: held out the
/// `test` runs (default: the last run), trained on the `train` runs (default: all the others),
/// each recording with the run it was prepared from. `what` names the caller in the error
/// for a collection of one run.
#[allow(clippy::type_complexity, reason = "the two halves of the split")]
pub fn split_collection(
    collection: &std::path::Path,
    train: &[String],
    test: &[String],
    what: &str,
) -> Result<
    (
        Vec<(Recording, crate::io::run::Run)>,
        Vec<(Recording, crate::io::run::Run)>,
    ),
    FitError,
> {
    let bad = |m: String| FitError::Settings(m);
    let recs = recordings(collection)?;
    for n in train.iter().chain(test) {
        if !recs.iter().any(|(r, _)| &r.name == n) {
            return Err(bad(format!("run `{n}` is not in {}", collection.display())));
        }
    }
    let test_names: Vec<String> = if test.is_empty() {
        if recs.len() < 2 {
            return Err(bad(format!(
                "{}: {what} needs at least two runs (one held out); give --test to choose",
                collection.display()
            )));
        }
        vec![recs[recs.len() - 1].0.name.clone()]
    } else {
        test.to_vec()
    };
    let (held, rest): (Vec<_>, Vec<_>) = recs
        .into_iter()
        .partition(|(r, _)| test_names.contains(&r.name));
    let fit = rest
        .into_iter()
        .filter(|(r, _)| train.is_empty() || train.contains(&r.name))
        .collect();
    Ok((fit, held))
}

/// Runs the whole fit of a collection: recordings, the split, both stages, the reports.
pub fn fit_collection(req: &FitRequest) -> Result<FitOutcome, FitError> {
    let started = std::time::Instant::now();
    if !req.channels.iter().any(|&c| c) {
        return Err(FitError::Settings(
            "--channels: expected at least one of u, v, r".into(),
        ));
    }
    let (fit_recs, held) = split_collection(req.collection, req.train, req.test, "a fit")?;
    let mut fit_recs: Vec<Recording> = fit_recs.into_iter().map(|(r, _)| r).collect();
    let mut held: Vec<Recording> = held.into_iter().map(|(r, _)| r).collect();
    if fit_recs.is_empty() {
        return Err(FitError::Settings(format!(
            "{}: no run is left to fit on (every run is held out)",
            req.collection.display()
        )));
    }
    if let Some(t0) = req.from_s {
        fit_recs = cut_from(fit_recs, t0, "training")?;
        held = cut_from(held, t0, "held-out")?;
    }
    check_drive(req.design, fit_recs.iter().chain(&held), req.drive)?;
    let window_frames =
        |recs: &[Recording]| ((req.window_s / recs[0].period_s).round() as usize).max(2);
    if let Some(dir) = req.reference {
        let mut reference: Vec<Recording> = recordings(dir)?.into_iter().map(|(r, _)| r).collect();
        if let Some(t0) = req.from_s {
            reference = cut_from(reference, t0, "reference")?;
        }
        let w = req.shooting.then(|| window_frames(&fit_recs));
        let rd = req.reference_design.unwrap_or(req.design);
        fit_recs = subtract_reference_driven(rd, &reference, &fit_recs, w, req.drive)?;
        held = subtract_reference_driven(rd, &reference, &held, w, req.drive)?;
    }
    let free: Vec<String> = if req.free.is_empty() {
        DEFAULT_FREE.iter().map(|s| s.to_string()).collect()
    } else {
        req.free.to_vec()
    };
    let d = req.design;
    let mut pb = Problem::new(d, &free, &fit_recs)?;
    pb.channels = req.channels;
    pb.drive = req.drive;
    if req.shooting {
        pb.shooting_frames = Some(window_frames(&fit_recs));
    }
    let qp = equation_error(&pb)?;
    // Every coefficient is free in the output error: what the data cannot tell apart is held
    // near the nominal design by the weak prior, never frozen as a group.
    let mask = vec![true; pb.free.len()];
    let (theta, oe_cost, iters) = if req.max_iter > 0 {
        output_error(&pb, &qp.theta, &mask, req.max_iter, req.backend)?
    } else {
        (qp.theta.clone(), f64::NAN, 0)
    };
    // One Jacobian at the estimate serves the directions and the uncertainty.
    let jac = jacobian(&pb, &theta, req.backend)?;
    let unc = uncertainty_of(&pb, &theta, jac.as_ref());
    let directions = jac
        .as_ref()
        .map_or_else(Vec::new, |j| directions(&pb, &theta, j, &unc));
    // Profile-likelihood intervals of the two least certain coefficients.
    let profiles = match (&jac, req.max_iter > 0) {
        (Some(j), true) => profiles(
            &pb,
            &theta,
            j,
            &unc,
            &least_certain(&pb, &unc, 2),
            PROFILE_ITERATIONS,
            req.backend,
        )?,
        _ => Vec::new(),
    };
    let designs = [
        ("nominal", d.clone()),
        ("qp", pb.design_with(&qp.theta)),
        ("output_error", pb.design_with(&theta)),
    ];
    let mut train_r = BTreeMap::new();
    let mut held_r = BTreeMap::new();
    let mut held_w = BTreeMap::new();
    for (name, dd) in &designs {
        train_r.insert(
            name.to_string(),
            report_driven(dd, &fit_recs, None, req.drive),
        );
        held_r.insert(name.to_string(), report_driven(dd, &held, None, req.drive));
        held_w.insert(
            name.to_string(),
            report_driven(dd, &held, Some(req.window_s), req.drive),
        );
    }
    let free_report: BTreeMap<String, FreeCoefficient> = pb
        .free
        .iter()
        .zip(&theta)
        .map(|(c, v)| {
            let e = &qp.free[c.name];
            let entry = FreeCoefficient {
                at_bound: e.at_bound,
                identifiable: e.identifiable,
                lower: c.lower,
                note: e.note.clone(),
                qp_value: e.value,
                std: e.std,
                upper: c.upper,
                value: *v,
                vif: e.vif,
            };
            (c.name.to_string(), entry)
        })
        .collect();
    // The held-out overlay's replays (recorded, nominal and fitted), for the report.
    let overlay = held.first().map(|h| {
        let sims: Vec<(String, replay::Replayed)> = designs
            .iter()
            .filter(|(n, _)| *n != "qp")
            .filter_map(|(n, dd)| {
                let (s, inp) =
                    replay::prepare_held(&dd.swimmer(), h, req.drive, replay::FinStations::of(dd))
                        .ok()?;
                Some((
                    n.to_string(),
                    replay::replay(&s, &inp, h, Mode::Planar, steps_per_frame(h)),
                ))
            })
            .collect();
        (h.clone(), sims)
    });
    let wall_s = started.elapsed().as_secs_f64();
    let train_names: Vec<String> = fit_recs.iter().map(|r| r.name.clone()).collect();
    let held_names: Vec<String> = held.iter().map(|r| r.name.clone()).collect();
    let fitted_channels: Vec<&str> = ["u", "v", "r"]
        .into_iter()
        .zip(req.channels)
        .filter_map(|(c, on)| on.then_some(c))
        .collect();
    // Per stage in the order of `designs` (the report's maps list them by name).
    let heldout: Vec<_> = designs
        .iter()
        .map(|(n, _)| (*n, mean_nrmse(&held_r[*n])))
        .collect();
    let heldout_windowed: Vec<_> = designs
        .iter()
        .map(|(n, _)| (*n, mean_nrmse(&held_w[*n])))
        .collect();
    let means = |m: &BTreeMap<String, BTreeMap<String, BTreeMap<String, f64>>>| -> StageNrmse {
        m.iter().map(|(k, v)| (k.clone(), mean_nrmse(v))).collect()
    };
    let (heldout_means, heldout_windowed_means, train_means) =
        (means(&held_r), means(&held_w), means(&train_r));
    let report = FitReport {
        channels: fitted_channels.iter().map(|c| c.to_string()).collect(),
        design: d.name.clone(),
        directions,
        drive: req.drive.name().to_string(),
        equation_residual_rms: EquationResidual {
            nominal: qp.residual_rms[0],
            qp: qp.residual_rms[1],
        },
        equations: qp.equations,
        free: free_report,
        free_order: pb.free.iter().map(|c| c.name.to_string()).collect(),
        from_s: req.from_s,
        heldout: heldout_means,
        heldout_runs: held_names,
        heldout_windowed: heldout_windowed_means,
        output_error: OutputErrorStage {
            adapter: req.backend.adapter(),
            backend: req.backend.name().to_string(),
            cost: oe_cost,
            iterations: iters,
        },
        per_run: PerRun {
            heldout: held_r,
            heldout_windowed: held_w,
            train: train_r,
        },
        profiles,
        reference: req.reference.map(|p| p.display().to_string()),
        reference_design: req
            .reference
            .map(|_| req.reference_design.unwrap_or(req.design).name.clone()),
        shooting: req.shooting,
        solver_status: qp.status.clone(),
        train: train_means,
        train_runs: train_names,
        uncertainty: unc,
        wall_s,
        window_s: req.window_s,
        ..FitReport::default()
    };
    let mut fitted = designs[2].1.clone();
    fitted.name = format!("{}-fitted", d.name);
    Ok(FitOutcome {
        heldout,
        heldout_windowed,
        free: pb.free.clone(),
        qp,
        theta,
        output_error: (oe_cost, iters),
        fitted,
        report,
        overlay,
    })
}
