//! `caudal diagnose`: the gap map against Parseval and the noise floor against pure noise, the
//! weak-form residual against the model's own runs, and whole diagnoses of runs made by
//! caudal's own model, where the catalog's form is the truth: from a calibration on
//! effect-free runs an added effect is found, and effect-free runs raise no alarm.

use crate::common;

use caudal::design::{Design, TetherSpec};
use caudal::ident::diagnose::gap::{self, BANDS, Energies, PHASES};
use caudal::ident::replay::{Recording, Replayed};
use caudal::model::caudal_fin::TailCommand;
use caudal::model::swimmer::{STATE_LEN, idx};

fn straight() -> TailCommand {
    TailCommand {
        freq_hz: 0.85,
        amp_rad: 18.27f64.to_radians(),
        bias_rad: 0.0,
    }
}

/// A replay that is the recording itself, less `residual(channel, t)` on each channel.
fn replay_less(rec: &Recording, residual: impl Fn(usize, f64) -> f64) -> Replayed {
    let states = (0..rec.len())
        .map(|k| {
            let mut s = [0.0; STATE_LEN];
            let t = rec.t[k];
            s[idx::U] = rec.vel[0][k] - residual(0, t);
            s[idx::V] = rec.vel[1][k] - residual(1, t);
            s[idx::R] = rec.vel[2][k] - residual(2, t);
            s[idx::PSI] = rec.pose[2][k] - residual(3, t);
            s[idx::X] = rec.pose[0][k] - residual(4, t);
            s[idx::Y] = rec.pose[1][k] - residual(5, t);
            s
        })
        .collect();
    Replayed {
        states,
        failure: None,
    }
}

fn channel_total(e: &Energies, c: usize) -> f64 {
    (0..PHASES.len())
        .flat_map(|p| (0..BANDS.len()).map(move |b| (p, b)))
        .map(|(p, b)| e.0[Energies::at(c, p, b)])
        .sum()
}

#[test]
fn the_gap_map_puts_a_known_residual_in_its_band_and_phase() {
    let d = Design::mcmastercarp();
    let run = common::synthetic(&d, "r", straight(), 12.0, 3);
    let rec = Recording::standard(&run).unwrap();
    let f0 = gap::tail_beat_hz(&rec);
    assert!((f0 - 0.85).abs() < 1e-9, "tail beat {f0}");
    let ph = gap::phases(&rec);
    // Start-up first, then steady swimming, then coasting once the amplitude ramps out.
    assert_eq!(ph[rec.start], 0);
    let at = |t: f64| ph[(t * 30.0) as usize];
    assert_eq!(at(8.0), 1);
    assert_eq!(at(15.0), 3);
    // A residual in v at the tail-beat frequency and a slow one in u.
    let e = gap::energies(
        &rec,
        &replay_less(&rec, |c, t| match c {
            0 => 0.01,
            1 => 0.02 * (std::f64::consts::TAU * f0 * t).sin(),
            _ => 0.0,
        }),
    );
    let v_beat: f64 = (0..PHASES.len()).map(|p| e.0[Energies::at(1, p, 1)]).sum();
    assert!(
        v_beat > 0.8 * channel_total(&e, 1),
        "v energy at the tail beat {v_beat} of {}",
        channel_total(&e, 1)
    );
    let u_slow: f64 = (0..PHASES.len()).map(|p| e.0[Energies::at(0, p, 0)]).sum();
    assert!((u_slow / channel_total(&e, 0) - 1.0).abs() < 1e-9);
    // Parseval: the cells sum to Σ residual² over the frames the map covers.
    let n: usize = (rec.start..rec.len()).count();
    assert!(
        (channel_total(&e, 0) / (n as f64 * 1e-4) - 1.0).abs() < 0.02,
        "{}",
        channel_total(&e, 0)
    );
    assert!(channel_total(&e, 2) == 0.0);
}

#[test]
fn measurement_noise_alone_sits_at_the_noise_floor() {
    // The noise-free swim against its noisy recording: the residual is the noise, filtered as
    // the recording filters it.
    let d = Design::mcmastercarp();
    let cmd = straight();
    let clean = caudal::io::run::Run {
        meta: common::synthetic(&d, "c", cmd, 12.0, 4).meta,
        kinematics: common::kinematics(&d, cmd, 12.0, 0.0, 4),
    };
    let noisy = common::synthetic(&d, "n", cmd, 12.0, 5);
    let (rc, rn) = (
        Recording::standard(&clean).unwrap(),
        Recording::standard(&noisy).unwrap(),
    );
    let truth = Replayed {
        states: (0..rc.len())
            .map(|k| {
                let mut s = [0.0; STATE_LEN];
                s[idx::U] = rc.vel[0][k];
                s[idx::V] = rc.vel[1][k];
                s[idx::R] = rc.vel[2][k];
                s[idx::PSI] = rc.pose[2][k];
                s[idx::X] = rc.pose[0][k];
                s[idx::Y] = rc.pose[1][k];
                s
            })
            .collect(),
        failure: None,
    };
    let col = |c: &str| noisy.kinematics.column(c).unwrap().to_vec();
    let sigma = [
        gap::raw_noise(&col("x_m"), rn.period_s),
        gap::raw_noise(&col("y_m"), rn.period_s),
        gap::raw_noise(&col("psi_rad"), rn.period_s),
    ];
    // The fixtures' noise: 0.36 mm on x, y and 8 mrad on ψ.
    assert!((sigma[0] / 3.6e-4 - 1.0).abs() < 0.15, "σ_x {}", sigma[0]);
    assert!((sigma[2] / 8e-3 - 1.0).abs() < 0.15, "σ_ψ {}", sigma[2]);
    let e = gap::energies(&rn, &truth);
    let floor = gap::noise_floor(&rn, sigma);
    for (c, name) in ["u", "v", "r", "psi", "x", "y"].iter().enumerate() {
        let ratio = channel_total(&e, c) / channel_total(&floor, c);
        assert!(
            (0.6..1.6).contains(&ratio),
            "{name}: residual {ratio}x its noise floor"
        );
    }
}

/// A collection of three runs of `design` made by the model (two straight at two
/// frequencies, a turn), noisy as the fixtures are; `seed` picks the noise.
fn collection(design: &Design, dir: &std::path::Path, seed: u64) {
    for (k, (f, bias)) in [(0.85, 0.0), (1.1, 6.0), (0.95, -3.0)].iter().enumerate() {
        let cmd = TailCommand {
            freq_hz: *f,
            amp_rad: 18.27f64.to_radians(),
            bias_rad: f64::to_radians(*bias),
        };
        let name = format!("run-{:02}", k + 1);
        common::synthetic(design, &name, cmd, 12.0, seed + k as u64)
            .save(&dir.join(&name), &[])
            .unwrap();
    }
}

type Runs = Vec<(Recording, caudal::io::run::Run)>;

fn runs(dir: &std::path::Path) -> (Runs, Runs, Vec<[f64; 3]>) {
    caudal::ident::diagnose::pipeline::load_split(dir, &[], &[]).unwrap()
}

fn fits(drive: caudal::ident::replay::Drive) -> caudal::ident::diagnose::pipeline::Fits<'static> {
    caudal::ident::diagnose::pipeline::Fits {
        backend: &caudal::engine::Backend::Cpu,
        max_iter: 30,
        drive,
        parametric: true,
    }
}

/// The weak form integrates the equations of motion by parts: along runs the model itself
/// made, its residual is the tracking noise's (about one noise floor² a row), and along runs of
/// another swimmer it is far above it.
#[test]
fn the_weak_residual_of_the_models_own_runs_sits_at_its_noise_floor() {
    use caudal::ident::diagnose::force::Prepared;
    let truth = common::other_swimmer();
    let dir = tempfile::tempdir().unwrap();
    collection(&truth, dir.path(), 40);
    let (tr, ho, _) = runs(dir.path());
    let all: Runs = tr.into_iter().chain(ho).collect();
    let energy = |d: &Design| {
        let p = Prepared::new(d, &all, 3);
        let r = caudal::ident::weak::residual(d, &p.recs, &p.layout);
        let v: Vec<f64> = r
            .iter()
            .zip(&p.sigma)
            .map(|(a, s)| (a / s).powi(2))
            .filter(|v| v.is_finite())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let own = energy(&truth);
    let other = energy(&Design::mcmastercarp());
    eprintln!("energy a row: own model {own:.2}, another {other:.2}");
    assert!((0.5..3.0).contains(&own), "{own}");
    assert!(other > 2.0 * own, "{other} against {own}");
}

#[test]
fn a_tether_is_found_from_a_calibration_and_effect_free_runs_raise_no_alarm() {
    use caudal::ident::diagnose::force::{Options, diagnose};
    let truth = common::other_swimmer();
    let start = Design::mcmastercarp();
    let cal_dir = tempfile::tempdir().unwrap();
    collection(&truth, cal_dir.path(), 40);
    let (tr, ho, _) = runs(cal_dir.path());
    let all: Runs = tr.iter().chain(&ho).cloned().collect();
    let (cal, delta, report) = caudal::ident::diagnose::pipeline::calibration_of(
        &start,
        &tr,
        &all,
        &vec![0; all.len()],
        &fits(caudal::ident::replay::Drive::Fin),
        1,
        &|_| {},
    )
    .unwrap();
    assert!(report.energy_before_after[1] <= report.energy_before_after[0]);
    // Effect-free runs of the same swimmer, other noise: no alarm.
    let dir = tempfile::tempdir().unwrap();
    collection(&truth, dir.path(), 60);
    let (tr, ho, noise) = runs(dir.path());
    let d = diagnose(&cal, &delta, &tr, &ho, &noise, Options::default()).unwrap();
    assert_ne!(
        d.verdict.kind, "effects",
        "false alarm: {:?} ({})",
        d.verdict.effects, d.verdict.words
    );
    // Runs like the calibration's: nothing makes the verdict less certain. Its null left each
    // of its runs out in turn (one collection).
    assert_eq!(
        delta.null_folds,
        caudal::ident::diagnose::select::NullFolds::Runs
    );
    assert!(d.verdict.cautions.is_empty(), "{:?}", d.verdict.cautions);
    let mut tethered = truth.clone();
    tethered.effects.tether = Some(TetherSpec {
        stiffness_n_m: 0.3,
        damping_n_s_m: 0.02,
        anchor_x_m: 0.45,
        attach_x_m: 0.04,
        dolly_lag_s: 0.0,
    });
    let dir = tempfile::tempdir().unwrap();
    collection(&tethered, dir.path(), 60);
    let (tr, ho, noise) = runs(dir.path());
    let d = diagnose(&cal, &delta, &tr, &ho, &noise, Options::default()).unwrap();
    assert_eq!(d.verdict.kind, "effects", "{}", d.verdict.words);
    assert_eq!(d.verdict.effects, vec!["tether".to_string()]);
    let g = d.groups.iter().find(|g| g.name == "tether").unwrap();
    assert!(g.inclusion_frequency >= 0.7 && g.statistic > g.null_p99);
    // The tether pulls the swimmer off the calibration's line: most windows leave the
    // frozen discrepancy's envelope, where δ (held at its edge) no longer fits, and the
    // coefficients come out biased (stiffness 0.17 N/m against 0.3 when this was written).
    // Without δ, on these runs of the calibrated model's own form, the same columns and fit
    // recover the tether and remove the held-out force residual.
    assert!(d.outside_envelope[0] > 0);
    // ... and the verdict says so.
    assert!(
        d.verdict
            .cautions
            .iter()
            .any(|c| c.contains("outside the calibration's envelope")),
        "{:?} ({:?} windows outside)",
        d.verdict.cautions,
        d.outside_envelope
    );
    let nd = diagnose(
        &cal,
        &delta,
        &tr,
        &ho,
        &noise,
        Options {
            no_delta: true,
            ..Options::default()
        },
    )
    .unwrap();
    assert_eq!(nd.verdict.effects, vec!["tether".to_string()]);
    let coef = |name: &str| {
        nd.coefficients
            .iter()
            .find(|c| c.name == name)
            .unwrap()
            .value
    };
    let k = coef("effects.tether.stiffness_n_m");
    assert!((k / 0.3 - 1.0).abs() < 0.1, "stiffness {k}");
    let c = coef("effects.tether.damping_n_s_m");
    assert!((c / 0.02 - 1.0).abs() < 0.3, "damping {c}");
    let f = &nd.shrinkage.force;
    let (before, after): (f64, f64) = (f.iter().map(|x| x[0]).sum(), f.iter().map(|x| x[1]).sum());
    assert!(after < 0.3 * before, "{f:?}");
    assert!(d.calibrated.effects.tether.is_some());
}

#[test]
fn each_candidate_knows_whether_a_design_enables_it() {
    for e in &caudal::design::catalog::CATALOG {
        let mut d = Design::mcmastercarp();
        assert!(
            !e.is_on(&d.effects),
            "{} enabled in the built-in design",
            e.name
        );
        (e.start)(&mut d, 0.3);
        assert!(e.is_on(&d.effects), "{} not enabled after start", e.name);
        let free = caudal::ident::diagnose::base_free(&d);
        assert!(
            e.calibrated.iter().all(|k| free.iter().any(|f| f == k)),
            "{}'s keys are not fitted once it is on",
            e.name
        );
    }
}

/// `--drive` reaches the calibration's parametric fit: driven by the logged commands it is
/// `caudal fit --drive commands`'s estimate on the same split (the same stages from the same
/// start), and not the tracked fin's.
#[test]
fn the_calibration_fits_with_the_drive_it_is_given() {
    use caudal::ident::replay::Drive;
    let dir = tempfile::tempdir().unwrap();
    let data = common::collection(dir.path());
    let start = Design::mcmastercarp();
    let (tr, ho, _) = runs(&data);
    let all: Runs = tr.iter().chain(&ho).cloned().collect();
    let free = caudal::ident::diagnose::base_free(&start);
    let of = |drive: Drive| {
        let f = caudal::ident::diagnose::pipeline::Fits {
            backend: &caudal::engine::Backend::Cpu,
            max_iter: 6,
            drive,
            parametric: true,
        };
        let (d, _, _) = caudal::ident::diagnose::pipeline::calibration_of(
            &start,
            &tr,
            &all,
            &vec![0; all.len()],
            &f,
            1,
            &|_| {},
        )
        .unwrap();
        free.iter()
            .map(|k| caudal::design::keys::key(k).unwrap().get(&d).unwrap())
            .collect::<Vec<f64>>()
    };
    let fitted = |drive: Drive| {
        caudal::ident::fit::fit_collection(&caudal::ident::fit::FitRequest {
            collection: &data,
            design: &start,
            train: &[],
            test: &[],
            free: &[],
            max_iter: 6,
            backend: &caudal::engine::Backend::Cpu,
            window_s: 3.0,
            shooting: false,
            reference: None,
            reference_design: None,
            from_s: None,
            channels: [true; 3],
            drive,
        })
        .unwrap()
        .theta
    };
    let diagnosed = of(Drive::Commands);
    let (commands, fin) = (fitted(Drive::Commands), fitted(Drive::Fin));
    for (a, b) in diagnosed.iter().zip(&commands) {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{diagnosed:?} {commands:?}"
        );
    }
    assert!(
        diagnosed
            .iter()
            .zip(&fin)
            .any(|(a, b)| (a - b).abs() > 1e-4),
        "{diagnosed:?} {fin:?}"
    );
}

/// The catalog's one description holds everywhere: `caudal fit`'s bounds on each effect key
/// are the registry's as the design narrows them, each candidate group's bounds on a key are
/// its plausible range inside them, and whatever coefficients a group is fitted to (its bounds'
/// corners, and far outside them), the design it writes validates and loads back from TOML.
#[test]
fn every_effects_bounds_agree_and_every_calibrated_design_loads() {
    use caudal::design::catalog::{CATALOG, bounds_in};
    use caudal::design::keys::key;
    use caudal::ident::diagnose::groups::effect_groups;
    use caudal::ident::diagnose::select::Prepared;
    let base = Design::mcmastercarp();
    for e in &CATALOG {
        let mut on = base.clone();
        (e.start)(&mut on, 0.3);
        for k in e.fittable {
            let c = caudal::ident::fit::KNOWN
                .iter()
                .find(|c| c.name == *k)
                .unwrap_or_else(|| panic!("{k} not fittable"));
            let reg = key(k).unwrap();
            assert_eq!([c.lower, c.upper], reg.bounds, "{k}: fit and registry");
            let p = caudal::ident::fit::Problem::new(&on, &[k.to_string()], &[]);
            assert!(p.is_err(), "no runs is an error");
            let [lo, hi] = bounds_in(&on, reg);
            assert!(reg.bounds[0] <= lo && hi <= reg.bounds[1], "{k}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    for (k, name) in ["run-01", "run-02"].iter().enumerate() {
        common::synthetic(&base, name, straight(), 3.0, 7 + k as u64)
            .save(&dir.path().join(name), &[])
            .unwrap();
    }
    let (tr, ho, _) = runs(dir.path());
    let all: Runs = tr.into_iter().chain(ho).collect();
    let p = Prepared::new(&base, &all, 1);
    let y = caudal::ident::weak::residual(&base, &p.recs, &p.layout);
    let groups = effect_groups(&base, &p.recs, &p.layout, &y, 0.2);
    let names: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
    let want: Vec<&str> = CATALOG.iter().map(|e| e.name).collect();
    assert_eq!(
        names, want,
        "a group for every effect, in the catalog's order"
    );
    for g in &groups {
        let e = caudal::design::catalog::effect(&g.name).unwrap();
        for (j, c) in g.coefficients.iter().enumerate() {
            if let Some([lo, hi]) = e.plausible_of(c) {
                assert_eq!([g.lower[j], g.upper[j]], [lo, hi], "{c}");
                assert!(key(c).unwrap().admits(lo) || key(c).unwrap().open_low);
            }
        }
        assert!(
            g.shapes
                .iter()
                .all(|s| s.cols.len() == g.coefficients.len())
        );
        let n = g.coefficients.len();
        for s in 0..g.shapes.len() {
            for corner in 0..(1usize << n) + 2 {
                let beta: Vec<f64> = (0..n)
                    .map(|j| match corner {
                        c if c == 1 << n => -1e6,
                        c if c == (1 << n) + 1 => 1e6,
                        c if c & (1 << j) != 0 => g.upper[j],
                        _ => g.lower[j],
                    })
                    .collect();
                let d = g.applied(s, &beta, &base, 0.2);
                assert!(e.is_on(&d.effects), "{}", g.name);
                let text = d.to_toml();
                caudal::design::Design::parse(&text, std::path::Path::new("calibrated.toml"))
                    .unwrap_or_else(|err| panic!("{} at shape {s}, β {beta:?}: {err}", g.name));
            }
        }
    }
}

/// The transfer check's known answer: a calibration on runs the model made carries over to
/// fresh runs of the same model near the reference's level (the mean near the model's own
/// runs'), another swimmer's physics far above it, and the noise floor it measures on is a
/// fixed yardstick, known to about 10 % a cell (two Monte Carlo seeds agree).
#[test]
fn a_calibration_on_the_models_own_runs_transfers_at_the_reference() {
    use caudal::ident::diagnose::force::Prepared;
    use caudal::ident::diagnose::transfer::{default_splits, transfer};
    let truth = common::other_swimmer();
    let cal_dir = tempfile::tempdir().unwrap();
    collection(&truth, cal_dir.path(), 40);
    let (tr, ho, _) = runs(cal_dir.path());
    let all: Runs = tr.iter().chain(&ho).cloned().collect();
    let (cal, delta, _) = caudal::ident::diagnose::pipeline::calibration_of(
        &truth,
        &all,
        &all,
        &vec![0; all.len()],
        &fits(caudal::ident::replay::Drive::Fin),
        1,
        &|_| {},
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    collection(&truth, dir.path(), 70);
    let (tr, ho, _) = runs(dir.path());
    let check: Runs = tr.into_iter().chain(ho).collect();
    let t = transfer(&cal, &delta, &check, &default_splits(check.len()), 5).unwrap();
    assert_eq!(t.diverged[0], 0);
    // Physics the runs do not have (the tail's recoil and the peduncle's drag, moderate), on the
    // same runs, analysed the same way.
    let mut wrong = cal.clone();
    for e in ["tail_inertia", "peduncle_drag"] {
        (caudal::design::catalog::effect(e).unwrap().moderate)(&mut wrong);
    }
    let other = transfer(&wrong, &delta, &check, &default_splits(check.len()), 5).unwrap();
    for (s, o) in t.splits.iter().zip(&other.splits) {
        eprintln!(
            "test {:?}: mean {:.2} against the reference's {:.2}, {:?} cells outside; a wrong structure {:.2}",
            s.test, s.mean, s.reference_mean, s.outside, o.mean
        );
        // Near what the model's own runs leave (measured: 1.1-1.8x on these fixtures, the
        // reference reading low in the 1.5 s surge rows), and far from a wrong structure.
        assert!(
            (0.5..2.0).contains(&s.mean_ratio),
            "mean {:.2} against the reference's {:.2}",
            s.mean,
            s.reference_mean
        );
        assert!(
            o.mean > 2.0 * s.mean && o.mean_ratio > 2.5,
            "{} against {}",
            o.mean,
            s.mean
        );
        assert!(3 * o.outside[0] > o.outside[1], "{:?}", o.outside);
    }
    // The floor: a fixed yardstick, known to about 10 % in every cell of 20 rows or more (two
    // independent estimates then differ by about √2 · 10 %).
    let floor = caudal::ident::weak::floor_design(&cal, &delta.floor);
    let (a, b) = (
        Prepared::with_floor(&floor, &check, 11),
        Prepared::with_floor(&floor, &check, 12),
    );
    let mut cells: std::collections::BTreeMap<(usize, usize, usize), [f64; 3]> = Default::default();
    for (w, win) in a.layout.windows.iter().enumerate() {
        for c in 0..3 {
            let e = cells.entry((c, win.support, win.phase)).or_default();
            e[0] += a.sigma[3 * w + c].powi(2);
            e[1] += b.sigma[3 * w + c].powi(2);
            e[2] += 1.0;
        }
    }
    for ((c, s, p), [x, y, n]) in cells {
        if n >= 20.0 {
            assert!(
                (x / y - 1.0).abs() < 0.1 * 2f64.sqrt(),
                "floor of cell {c} {s} {p}: {x:.3e} and {y:.3e} from two seeds"
            );
        }
    }
}

/// The structure selection's known answer: on runs a thesis-structure swimmer made, neither the
/// tail's recoil nor the peduncle's drag earns its place on held-out runs; on runs a swimmer
/// with both made, it keeps what they need (measured: the recoil, 7.5 -> 2.1 floors² a row,
/// after which the moderate peduncle drag gains nothing the refitted coefficients had not
/// taken) and nothing else.
#[test]
fn a_structure_selection_adds_nothing_to_the_models_own_runs_and_finds_a_missing_recoil() {
    use caudal::ident::diagnose::structure::{default_folds, select};
    let options = ["tail_inertia", "peduncle_drag"];
    let made_by = |truth: &Design| -> Runs {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        collection(truth, a.path(), 40);
        collection(truth, b.path(), 70);
        let (tr, ho, _) = runs(a.path());
        let (tr2, ho2, _) = runs(b.path());
        tr.into_iter().chain(ho).chain(tr2).chain(ho2).collect()
    };
    let fits = fits(caudal::ident::replay::Drive::Fin);
    let thesis = common::other_swimmer();
    let own = made_by(&thesis);
    let sel = select(
        &thesis,
        &own,
        &default_folds(own.len()),
        &options,
        &fits,
        1,
        &|_| {},
    )
    .unwrap();
    eprintln!(
        "thesis runs: as given {:.2}, tried {:?}",
        sel.start.held_out,
        sel.steps[0]
            .tried
            .iter()
            .map(|c| (c.options.clone(), c.held_out))
            .collect::<Vec<_>>()
    );
    assert!(sel.selected.is_empty(), "selected {:?}", sel.selected);
    assert!(sel.start.held_out < 3.0, "{}", sel.start.held_out);

    let mut recoil = thesis.clone();
    for e in options {
        (caudal::design::catalog::effect(e).unwrap().moderate)(&mut recoil);
    }
    let theirs = made_by(&recoil);
    let sel = select(
        &thesis,
        &theirs,
        &default_folds(theirs.len()),
        &options,
        &fits,
        1,
        &|_| {},
    )
    .unwrap();
    eprintln!(
        "recoiling runs: as given {:.2}, selected {:?} at {:.2}; steps {:?}",
        sel.start.held_out,
        sel.selected,
        sel.selected_score.held_out,
        sel.steps
            .iter()
            .map(|s| (s.best.clone(), s.gain, s.gain_se))
            .collect::<Vec<_>>()
    );
    assert!(!sel.selected.is_empty());
    assert!(sel.selected.iter().all(|s| options.contains(&s.as_str())));
    assert!(
        sel.selected_score.held_out < 0.5 * sel.start.held_out,
        "{} against {}",
        sel.selected_score.held_out,
        sel.start.held_out
    );
}
