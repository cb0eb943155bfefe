//! The fit on synthetic runs from the model with known coefficients and realistic measurement
//! noise: recovery, an active bound, an unidentifiable coefficient, and bad runs.

use caudal::design::Design;
use caudal::ident::fit::{self, Problem};
use caudal::ident::replay::Recording;
use caudal::io::run::Run;
use caudal::model::caudal_fin::TailCommand;
use caudal::model::swimmer::{Mode, idx};
use caudal::track::savgol::SavGol;

use crate::common;
use common::{synthetic, synthetic_with};

fn recording(run: &Run) -> Recording {
    Recording::from_run(
        run,
        SavGol {
            window: 7,
            order: 3,
        },
        SavGol {
            window: 11,
            order: 3,
        },
    )
    .unwrap()
}

fn truth() -> Design {
    let mut d = Design::mcmastercarp();
    d.drag.lateral_scale = 1.6;
    d.drag.axial_scale = 1.4;
    d.added_mass.scale[1] = 0.8;
    d.caudal_fin.fin.lift_slope_scale = 0.8;
    d
}

fn runs(d: &Design) -> Vec<Recording> {
    let c = |f: f64, a: f64, b: f64| TailCommand {
        freq_hz: f,
        amp_rad: f64::to_radians(a),
        bias_rad: f64::to_radians(b),
    };
    vec![
        recording(&synthetic(d, "straight", c(0.85, 18.0, 0.0), 15.0, 1)),
        recording(&synthetic(d, "turn", c(1.1, 14.0, 8.0), 15.0, 2)),
        recording(&synthetic(d, "fast", c(1.4, 12.0, -3.0), 12.0, 3)),
    ]
}

/// From the nominal design, the fit recovers the coefficients the runs were made with. The
/// equation-error stage alone lands within 15 % of the axial drag and the lift slope but is
/// biased by the position noise on the two sway coefficients (it leaves the lateral drag at its
/// start or below and puts the sway added mass at 0 where the truth is 1.6 and 0.8; see
/// `equation_error.rs`); the output-error stage removes most of that bias (with this draw:
/// axial +1.5 %, lateral -9.5 %, sway added mass +5.4 %, lift slope -0.3 %). The lateral drag
/// and the sway added mass trade against each other, and the output error's optimum on these
/// runs sits a few per cent from the truth toward the start even without noise
/// (`intervals_describe_the_noise_and_the_bias_is_bounded`); the tolerance is 12 %.
#[test]
fn recovers_known_coefficients_from_noisy_runs() {
    let t = truth();
    let recs = runs(&t);
    let nominal = Design::mcmastercarp();
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "added_mass.scale.sway",
        "caudal_fin.lift_slope_scale",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let pb = Problem::new(&nominal, &free, &recs[..2]).unwrap();
    let qp = fit::equation_error(&pb).unwrap();
    assert!(
        qp.status == "Solved" || qp.status == "AlmostSolved",
        "{}",
        qp.status
    );
    assert!(
        qp.residual_rms[1] < qp.residual_rms[0],
        "the QP reduces the equation error"
    );
    // The equation error pins the axial drag and the lift slope; whether it also calls the
    // noise-biased sway coefficients identifiable depends on the noise drawn. The output error
    // frees every coefficient from the QP's values, as `caudal fit` does.
    for name in ["drag.axial_scale", "caudal_fin.lift_slope_scale"] {
        assert!(qp.free[name].identifiable, "{name}: {:?}", qp.free[name]);
    }
    let (theta, _, _) = fit::output_error(
        &pb,
        &qp.theta,
        &[true; 4],
        60,
        &caudal::engine::Backend::Cpu,
    )
    .unwrap();
    let want = [1.4, 1.6, 0.8, 0.8];
    for (name, w) in [
        ("drag.axial_scale", 1.4),
        ("caudal_fin.lift_slope_scale", 0.8),
    ] {
        let v = qp.free[name].value;
        assert!(
            (v - w).abs() < 0.15 * w,
            "equation error {name}: {v} vs {w}"
        );
    }
    // The output-error optimum is no worse than the truth on the training runs.
    assert!(fit::cost(&pb, &theta, pb.train) <= fit::cost(&pb, &want, pb.train) + 1e-9);
    for ((c, v), w) in pb.free.iter().zip(&theta).zip(want) {
        eprintln!(
            "{}: QP {:.3} OE {v:.3} true {w}",
            c.name, qp.free[c.name].value
        );
        assert!((v - w).abs() < 0.12 * w, "{}: {v} vs true {w}", c.name);
    }
    // Profile-likelihood intervals of the two least certain: each holds the estimate (deviance
    // 0 there, rising away from it) and covers the truth.
    let backend = caudal::engine::Backend::Cpu;
    let jac = fit::jacobian(&pb, &theta, &backend).unwrap().unwrap();
    let unc = fit::uncertainty_of(&pb, &theta, Some(&jac));
    let which = fit::least_certain(&pb, &unc, 2);
    assert_eq!(which.len(), 2);
    for prof in fit::profiles(&pb, &theta, &jac, &unc, &which, 4, &backend).unwrap() {
        let j = pb
            .free
            .iter()
            .position(|c| c.name == prof.coefficient)
            .unwrap();
        eprintln!(
            "profile {}: {} truth {}",
            prof.coefficient,
            prof.describe(),
            want[j]
        );
        let lo = prof.interval[0].unwrap_or(f64::NEG_INFINITY);
        let hi = prof.interval[1].unwrap_or(f64::INFINITY);
        assert!(lo < theta[j] && theta[j] < hi, "{prof:?}");
        assert!(
            lo <= want[j] && want[j] <= hi,
            "{prof:?} against {}",
            want[j]
        );
        let at = prof.points.iter().position(|p| p[1] == 0.0).unwrap();
        assert!(
            prof.points[..at].windows(2).all(|w| w[0][1] >= w[1][1]),
            "{prof:?}"
        );
        assert!(
            prof.points[at..].windows(2).all(|w| w[0][1] <= w[1][1]),
            "{prof:?}"
        );
    }
    // The held-out run is predicted better than by the nominal design.
    let fitted = pb.design_with(&theta);
    let before = fit::report(&nominal, &recs[2..])["fast"]["u"];
    let after = fit::report(&fitted, &recs[2..])["fast"]["u"];
    assert!(after < 0.5 * before, "held-out u NRMSE {before} -> {after}");
}

/// A coefficient the data push past its physical bound stays on it and is flagged; one the
/// data cannot separate from another (pectoral fin drag against axial body drag in these
/// runs, both ∝ u²) is reported as not identifiable instead of given a confident value.
#[test]
fn active_bounds_and_unidentifiable_coefficients_are_reported() {
    let mut t = truth();
    t.drag.lateral_scale = 0.0;
    let recs = runs(&t);
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "pectoral_fins.cd0",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let nominal = Design::mcmastercarp();
    let pb = Problem::new(&nominal, &free, &recs[..2]).unwrap();
    let qp = fit::equation_error(&pb).unwrap();
    let lat = &qp.free["drag.lateral_scale"];
    assert!(lat.value >= 0.0 && lat.value < 0.05, "{lat:?}");
    // The output error keeps it on the bound too, and its report names the side.
    let backend = caudal::engine::Backend::Cpu;
    let (theta, _, _) = fit::output_error(&pb, &qp.theta, &[true; 3], 60, &backend).unwrap();
    let unc = fit::uncertainty(&pb, &theta, &backend).unwrap();
    eprintln!("at the bound: theta {theta:?}, {:?}", unc.at_bound);
    assert_eq!(unc.at_bound[1].as_deref(), Some("lower"), "{theta:?}");
    let pec = &qp.free["pectoral_fins.cd0"];
    let ax = &qp.free["drag.axial_scale"];
    assert!(
        !pec.identifiable || !ax.identifiable,
        "axial vs pectoral drag: {ax:?} {pec:?}"
    );
    assert!(
        pec.note
            .as_deref()
            .unwrap_or("")
            .contains("not identifiable")
            || ax
                .note
                .as_deref()
                .unwrap_or("")
                .contains("not identifiable")
    );
}

#[test]
fn bad_runs_and_settings_are_clear_errors() {
    let d = Design::mcmastercarp();
    let mut short = synthetic(
        &d,
        "short",
        TailCommand {
            freq_hz: 1.0,
            amp_rad: 0.2,
            bias_rad: 0.0,
        },
        0.1,
        4,
    );
    for (_, c) in short.kinematics.columns.iter_mut() {
        c.truncate(10);
    }
    let e = Recording::from_run(
        &short,
        SavGol {
            window: 7,
            order: 3,
        },
        SavGol {
            window: 11,
            order: 3,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("run short") && e.contains("too short"), "{e}");
    let mut corrupt = synthetic(
        &d,
        "corrupt",
        TailCommand {
            freq_hz: 1.0,
            amp_rad: 0.2,
            bias_rad: 0.0,
        },
        5.0,
        5,
    );
    for v in corrupt.kinematics.columns[1].1.iter_mut().skip(20) {
        *v = f64::NAN;
    }
    let e = Recording::from_run(
        &corrupt,
        SavGol {
            window: 7,
            order: 3,
        },
        SavGol {
            window: 11,
            order: 3,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("run corrupt") && e.contains("x_m"), "{e}");
    let recs = runs(&d);
    let e = Problem::new(&d, &["drag.colour".to_string()], &recs)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("free coefficient `drag.colour`") && e.contains("drag.axial_scale"),
        "{e}"
    );
}

/// Markers in distorted pixels of a simulated run, as the thesis' rig would record them (see
/// `common::pixels`): 0.3 px of noise on every blob and 1 % of frames dropped.
fn pixels(
    design: &Design,
    cmd: TailCommand,
    swim_s: f64,
    seed: u64,
) -> (
    Vec<caudal::io::markers::Blob>,
    usize,
    caudal::io::camera::Camera,
) {
    common::pixels(design, cmd, swim_s, 0.3, seed)
}

/// The same recovery through the whole measurement chain: pixels, undistortion, LED camera
/// tracking, marker labelling, splines, Savitzky-Golay (runs that stay under the camera: the
/// dolly follows in y only, so a tight turn would leave the frame). Each output-error estimate
/// must lie within 5 % of the truth, or, where these two runs determine it less well (the
/// lateral drag, from a nearly straight pair), within the fit's own 99 % interval.
#[test]
fn recovers_coefficients_through_the_tracking_chain() {
    use caudal::track::{TrackSettings, track};
    let t = truth();
    let c = |f: f64, a: f64, b: f64| TailCommand {
        freq_hz: f,
        amp_rad: f64::to_radians(a),
        bias_rad: f64::to_radians(b),
    };
    let stations = t.markers.as_ref().unwrap().body_x_m.clone();
    let recs: Vec<Recording> = [
        ("straight", c(0.85, 18.0, 0.0), 1u64),
        ("fast", c(1.3, 13.0, 1.5), 2),
    ]
    .iter()
    .map(|(name, cmd, seed)| {
        let (blobs, frames, cam) = pixels(&t, *cmd, 15.0, *seed);
        let tr = track(
            &blobs,
            frames,
            30.0,
            &cam,
            &stations,
            &TrackSettings::default(),
        )
        .unwrap();
        assert!(tr.report.rejected < frames / 50, "{name}: {:?}", tr.report);
        let mut run = synthetic(&t, name, *cmd, 15.0, *seed);
        run.kinematics = tr.kinematics(None);
        recording(&run)
    })
    .collect();
    let nominal = Design::mcmastercarp();
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "added_mass.scale.sway",
        "caudal_fin.lift_slope_scale",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let pb = Problem::new(&nominal, &free, &recs).unwrap();
    let qp = fit::equation_error(&pb).unwrap();
    let mask: Vec<bool> = pb
        .free
        .iter()
        .map(|c| qp.free[c.name].identifiable)
        .collect();
    let (theta, _, _) =
        fit::output_error(&pb, &qp.theta, &mask, 60, &caudal::engine::Backend::Cpu).unwrap();
    let u = fit::uncertainty(&pb, &theta, &caudal::engine::Backend::Cpu).unwrap();
    for (((c, v), w), sd) in pb
        .free
        .iter()
        .zip(&theta)
        .zip([1.4, 1.6, 0.8, 0.8])
        .zip(&u.std)
    {
        eprintln!(
            "through the tracking chain: {}: QP {:.3} OE {v:.3} ± {sd:.3} true {w}",
            c.name, qp.free[c.name].value
        );
        // Within 5 %, or where the two runs determine it less well than that, within the
        // fit's own 99 % interval.
        assert!(
            (v - w).abs() < (0.05 * w).max(2.58 * sd),
            "{}: {v} ± {sd} vs true {w}",
            c.name
        );
    }
}

/// Two coefficients the runs cannot tell apart (the pectoral fins' profile drag and the axial
/// body drag, both ∝ u² here) are never both left where they started: the output error moves
/// the combination the data determine, the weak prior holds the other near the nominal
/// design, and the sensitivity report names that combination as not determined.
#[test]
fn collinear_coefficients_are_reported_as_a_combination() {
    let recs = runs(&truth());
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "pectoral_fins.cd0",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let nominal = Design::mcmastercarp();
    let pb = Problem::new(&nominal, &free, &recs[..2]).unwrap();
    let qp = fit::equation_error(&pb).unwrap();
    let mask = vec![true; 3];
    let backend = caudal::engine::Backend::Cpu;
    let (theta, _, _) = fit::output_error(&pb, &qp.theta, &mask, 60, &backend).unwrap();
    let start = pb.start();
    assert!(
        (theta[0] - start[0]).abs() > 0.1 || (theta[2] - start[2]).abs() > 0.01,
        "axial and pectoral drag both left at their starting values: {theta:?}"
    );
    // What the data determine predicts the held-out run better than the nominal design.
    let before = fit::report(&nominal, &recs[2..])["fast"]["u"];
    let after = fit::report(&pb.design_with(&theta), &recs[2..])["fast"]["u"];
    eprintln!("theta {theta:?}; held-out u NRMSE {before:.3} -> {after:.3}");
    assert!(after < 0.5 * before, "held-out u NRMSE {before} -> {after}");
    let dirs = fit::sensitivity(&pb, &theta, &backend).unwrap();
    for d in &dirs {
        eprintln!(
            "{} {:.2e} {}",
            d.determined,
            d.relative_sensitivity,
            d.describe()
        );
    }
    let weak = dirs.last().unwrap();
    assert!(!weak.determined, "{dirs:?}");
    let names: Vec<&str> = weak
        .combination
        .iter()
        .take(2)
        .map(|(n, _)| n.as_str())
        .collect();
    assert!(
        names.contains(&"pectoral_fins.cd0") && names.contains(&"drag.axial_scale"),
        "{names:?}"
    );
    assert!(dirs[..dirs.len() - 1].iter().all(|d| d.determined));
    // The determined combination of the two is stated in their own units, flagged as
    // determined only together, and its value is the truth's (axial 1.4 and the nominal
    // pectoral drag, with which the runs were made).
    let comb = dirs
        .iter()
        .find(|d| d.determined && d.natural.iter().any(|(n, _)| n == "pectoral_fins.cd0"))
        .expect("a determined combination with the pectoral drag");
    eprintln!("{}", comb.statement());
    assert!(comb.individually_undetermined, "{comb:?}");
    assert!(comb.statement().ends_with("individually not"));
    let truth_value: f64 = comb
        .natural
        .iter()
        .map(|(n, a)| {
            a * match n.as_str() {
                "drag.axial_scale" => 1.4,
                "drag.lateral_scale" => 1.6,
                "pectoral_fins.cd0" => nominal.pectoral_fins.as_ref().unwrap().fin.cd0,
                other => panic!("{other}"),
            }
        })
        .sum();
    assert!(
        (comb.natural_value - truth_value).abs() < 0.05 * truth_value.abs(),
        "{} against the truth's {truth_value}",
        comb.statement()
    );
}

/// Multiple shooting: a replay in windows as long as the run is the free-running replay, bit
/// for bit; in short windows re-initialised from the recording, a mis-specified design's
/// heading error no longer accumulates over the run.
/// A run whose run.toml gives no marker stations is replayed with the design's: the fin's
/// recorded heave (at marker 7) is moved to its hydrodynamic centre the same way, so the fin
/// is driven exactly as for the run with its stations; without either, it is taken where it
/// was recorded, and the drive differs.
#[test]
fn a_run_without_marker_stations_takes_the_designs() {
    use caudal::ident::replay::{self, Drive};
    let recs = runs(&truth());
    let nominal = Design::mcmastercarp();
    let rec = &recs[0];
    assert!(rec.marker_body_x_m.is_some());
    let mut bare = rec.clone();
    bare.marker_body_x_m = None;
    let fin = replay::FinStations::of(&nominal);
    let drive = |r: &caudal::ident::replay::Recording, fin| {
        let (sw, inputs) = replay::prepare(&nominal.swimmer(), r, Drive::Fin, fin).unwrap();
        let replayed = replay::replay(&sw, &inputs, r, Mode::Planar, replay::steps_per_frame(r));
        assert!(replayed.failure.is_none());
        replayed.states
    };
    let (with, without) = (drive(rec, fin), drive(&bare, fin));
    assert_eq!(with.len(), without.len());
    for (a, b) in with.iter().zip(&without) {
        for (x, y) in a.iter().zip(b) {
            assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()));
        }
    }
    let nowhere = replay::FinStations {
        marker7_x_m: None,
        ..fin
    };
    let moved = drive(&bare, nowhere);
    let differs = with
        .iter()
        .zip(&moved)
        .any(|(a, b)| a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-9));
    assert!(
        differs,
        "the lever arm from marker 7 to the fin's centre matters"
    );
}

#[test]
fn windowed_replays_reinitialise_from_the_recording() {
    use caudal::ident::replay::{self, Drive};
    let recs = runs(&truth());
    let nominal = Design::mcmastercarp();
    let rec = &recs[1];
    let (sw, inputs) = replay::prepare(
        &nominal.swimmer(),
        rec,
        Drive::Fin,
        replay::FinStations::of(&nominal),
    )
    .unwrap();
    let spf = replay::steps_per_frame(rec);
    let free = replay::replay(&sw, &inputs, rec, Mode::Planar, spf);
    let whole = replay::replay_windowed(&sw, &inputs, rec, Mode::Planar, spf, rec.len());
    for (a, b) in free.states.iter().zip(&whole.states) {
        for (x, y) in a.iter().zip(b) {
            assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()));
        }
    }
    let windowed = replay::replay_windowed(&sw, &inputs, rec, Mode::Planar, spf, 90);
    let (ef, ew) = (free.nrmse(rec), windowed.nrmse(rec));
    eprintln!("psi NRMSE free {:.3}, 3 s windows {:.3}", ef[3], ew[3]);
    assert!(
        ew[3] < 0.5 * ef[3],
        "psi: free {} windowed {}",
        ef[3],
        ew[3]
    );
    // The fit's report gives both.
    let w = fit::report_windowed(&nominal, &recs[1..2], Some(3.0));
    assert!((w["turn"]["psi"] - ew[3]).abs() < 1e-12);
}

/// What the output-error interval describes, and what it does not. Over 40 seeds of noisy
/// 8 s synthetic runs, the estimate's 95 % interval (±1.96 std, residual autocorrelation
/// corrected) covers the estimate from the same runs without noise in at least 90 % of them:
/// the interval is an honest (here conservative) measure of the noise. It does not include the
/// estimator's own bias on these short runs, where the lateral drag and the sway added mass
/// trade against each other: without noise the fit lands at about 1.30 and 0.95 where the truth
/// is 1.6 and 0.8 (its cost lower than the truth's, so it is the optimum, not a stall). That
/// bias is bounded here (axial drag and lift slope within 4 %, the sway pair within 25 %), and
/// the truth is covered in most seeds for the axial drag, the sway added mass and the lift
/// slope (measured with 80 seeds: 100 %, 99 % and 100 %), but only in about 60 % for the
/// lateral drag.
#[test]
fn intervals_describe_the_noise_and_the_bias_is_bounded() {
    let t = truth();
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "added_mass.scale.sway",
        "caudal_fin.lift_slope_scale",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let want = [1.4, 1.6, 0.8, 0.8];
    let nominal = Design::mcmastercarp();
    let backend = caudal::engine::Backend::Cpu;
    let c = |f: f64, a: f64, b: f64| TailCommand {
        freq_hz: f,
        amp_rad: f64::to_radians(a),
        bias_rad: f64::to_radians(b),
    };
    let fit_runs = |seed: u64, noise: f64| -> (Vec<f64>, Vec<f64>) {
        let recs = vec![
            recording(&synthetic_with(
                &t,
                "straight",
                c(0.85, 18.0, 0.0),
                8.0,
                100 + seed,
                noise,
            )),
            recording(&synthetic_with(
                &t,
                "turn",
                c(1.1, 14.0, 8.0),
                8.0,
                200 + seed,
                noise,
            )),
        ];
        let pb = Problem::new(&nominal, &free, &recs).unwrap();
        let qp = fit::equation_error(&pb).unwrap();
        let (theta, _, _) = fit::output_error(&pb, &qp.theta, &[true; 4], 40, &backend).unwrap();
        let u = fit::uncertainty(&pb, &theta, &backend).unwrap();
        (theta, u.std)
    };
    let (exact, _) = fit_runs(0, 0.0);
    eprintln!("noise-free estimate {exact:?} (truth {want:?})");
    for (j, (e, w)) in exact.iter().zip(want).enumerate() {
        let bound = if j == 1 || j == 2 { 0.25 } else { 0.04 };
        assert!(
            (e - w).abs() < bound * w,
            "coefficient {j}: noise-free {e} against {w}"
        );
    }
    let seeds = 40;
    let (mut of_exact, mut of_truth) = ([0usize; 4], [0usize; 4]);
    for seed in 0..seeds {
        let (theta, std) = fit_runs(seed, 1.0);
        for j in 0..4 {
            of_exact[j] += usize::from((theta[j] - exact[j]).abs() <= 1.96 * std[j]);
            of_truth[j] += usize::from((theta[j] - want[j]).abs() <= 1.96 * std[j]);
        }
    }
    eprintln!(
        "95 % intervals over {seeds} seeds cover the noise-free estimate in {of_exact:?}, the truth in {of_truth:?} (axial, lateral, sway added mass, lift slope)"
    );
    for (j, n) in of_exact.iter().enumerate() {
        assert!(
            *n >= 36,
            "coefficient {j}: noise-free estimate covered in {n} of {seeds}"
        );
    }
    for j in [0, 2, 3] {
        assert!(
            of_truth[j] >= 34,
            "coefficient {j}: truth covered in {} of {seeds}",
            of_truth[j]
        );
    }
}

/// Multiple shooting in the fit: the output error on 3 s windows, each re-initialised from the
/// recording, recovers the coefficients as the whole-run fit does.
#[test]
fn shooting_fit_recovers_known_coefficients() {
    let recs = runs(&truth());
    let free: Vec<String> = [
        "drag.axial_scale",
        "drag.lateral_scale",
        "added_mass.scale.sway",
        "caudal_fin.lift_slope_scale",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let nominal = Design::mcmastercarp();
    let mut pb = Problem::new(&nominal, &free, &recs[..2]).unwrap();
    pb.shooting_frames = Some(90);
    let qp = fit::equation_error(&pb).unwrap();
    let (theta, _, _) = fit::output_error(
        &pb,
        &qp.theta,
        &[true; 4],
        60,
        &caudal::engine::Backend::Cpu,
    )
    .unwrap();
    let want = [1.4, 1.6, 0.8, 0.8];
    for ((c, v), w) in pb.free.iter().zip(&theta).zip(want) {
        eprintln!("shooting: {}: {v:.3} true {w}", c.name);
    }
    // The drags within 5 %; the sway added mass and the lift slope within 20 %: 3 s windows
    // re-initialised from the (noisy) recorded velocities carry less of the transients that
    // show the inertia than whole runs do (the whole-run fit gets them within 7 %).
    for (j, tol) in [0.05, 0.05, 0.2, 0.2].into_iter().enumerate() {
        assert!(
            (theta[j] - want[j]).abs() < tol * want[j],
            "{}: {} vs true {}",
            pb.free[j].name,
            theta[j],
            want[j]
        );
    }
}

/// Each effect's coefficient is fitted back from noisy runs of a design with that effect at a
/// known value (the model's own runs with the examples' noise, `synthetic` above; recovery from
/// a richer truth model is the truth generator's job), starting 40-60 % away: within 10 %.
///
/// `lift_stall` at 20°, from 30°: 20.14 with the current form (Øye's lagged separation), 19.91
/// with the first (an instant blend to a flat plate). Not at 12°, measured with the first
/// form: the output error
/// changes little for any stall angle below about 16° and steeply above it, and from the
/// truth it falls monotonically to the 5° bound (2.916 at 12°, 2.815 at 5°; 9.39 at 30°),
/// which says these runs' fin meets the flow past about 16° through most of its beat (its
/// angle was not logged). The same
/// holds with the commands as the drive, which leave out the tracked fin's noise (2.3909 at
/// 12°, 2.3906 at 5°, on the runs cut before the ramp-down): the angle is not identifiable
/// there, whichever drive.
///
/// `body_reactive_thrust` read 0.60 against 1.0 here while its lateral term had the wrong
/// sign (`model::effects::tail`); with the sign fixed it read 0.94 at a 10 mm peduncle, on
/// the first two runs. Since its slip counts the body's recoil at the trailing edge, which
/// runs against the tail's heave, the slip is the small difference of the replayed recoil
/// and the recorded heave rate, and the heave rate's noise and smoothing weigh on it: on the
/// first two runs it read 0.56 at 10 mm and 0.88 at 20 mm (0.90 with the fin's noise off).
/// So every case is fitted on all three runs, the fast beat's included, and this one at
/// 20 mm. The tolerance is 10 % or three of the fit's standard deviations, whichever is
/// larger: with this noise draw the reactive thrust reads 0.913 ± 0.138, the peduncle drag
/// 1.316 ± 0.174 against 1.5, the fin's recoil mass 0.0374 ± 0.0003 against 0.04 and the
/// others within 5 %.
#[test]
fn effect_coefficients_are_recovered() {
    use caudal::design::{PeduncleSpec, SideslipSpec, SkinFrictionSpec};
    type Setup = fn(&mut Design, f64);
    let cases: [(&str, Setup, f64, f64); 11] = [
        (
            "effects.lift_stall.stall_deg",
            |d, v| {
                d.effects.lift_stall = Some(caudal::design::StallSpec {
                    stall_deg: v,
                    ..Default::default()
                })
            },
            20.0,
            30.0,
        ),
        (
            "effects.unsteady_lift.lag_semichords",
            |d, v| {
                d.effects.unsteady_lift = Some(caudal::design::UnsteadySpec { lag_semichords: v })
            },
            4.0,
            2.0,
        ),
        (
            "effects.tail_inertia.mass_kg",
            |d, v| {
                d.effects.tail_inertia = Some(caudal::design::TailInertiaSpec {
                    mass_kg: v,
                    fin_mass_kg: 0.0,
                })
            },
            0.03,
            0.015,
        ),
        (
            "effects.tail_inertia.fin_mass_kg",
            |d, v| {
                d.effects.tail_inertia = Some(caudal::design::TailInertiaSpec {
                    mass_kg: 0.02,
                    fin_mass_kg: v,
                })
            },
            0.04,
            0.02,
        ),
        (
            "effects.ambient_current.y_m_s",
            |d, v| {
                d.effects.ambient_current = Some(caudal::design::CurrentSpec {
                    x_m_s: 0.0,
                    y_m_s: v,
                })
            },
            0.02,
            0.01,
        ),
        (
            "effects.tether.stiffness_n_m",
            |d, v| {
                d.effects.tether = Some(caudal::design::TetherSpec {
                    stiffness_n_m: v,
                    damping_n_s_m: 0.0,
                    anchor_x_m: 0.25,
                    attach_x_m: 0.0,
                    dolly_lag_s: 0.0,
                })
            },
            0.02,
            0.01,
        ),
        (
            "effects.skin_friction.scale",
            |d, v| {
                d.effects.skin_friction = Some(SkinFrictionSpec {
                    scale: v,
                    transition_re: 5e5,
                })
            },
            2.0,
            1.0,
        ),
        (
            "effects.body_sideslip_lift.cy_beta",
            |d, v| {
                d.effects.body_sideslip_lift = Some(SideslipSpec {
                    cy_beta: v,
                    x_cp_m: 0.04,
                })
            },
            2.0,
            0.8,
        ),
        (
            // In a cross current of 2 cm/s, which the design carries: the side force then
            // acts on the water-relative sway.
            "effects.body_sideslip_lift.cy_beta",
            |d, v| {
                d.effects.body_sideslip_lift = Some(SideslipSpec {
                    cy_beta: v,
                    x_cp_m: 0.04,
                });
                d.effects.ambient_current = Some(caudal::design::CurrentSpec {
                    x_m_s: 0.02,
                    y_m_s: 0.0,
                });
            },
            2.0,
            0.8,
        ),
        (
            "effects.peduncle_drag.cd",
            |d, v| {
                d.effects.peduncle_drag = Some(PeduncleSpec {
                    cd: v,
                    height_m: 0.02,
                })
            },
            1.5,
            0.8,
        ),
        (
            "effects.body_reactive_thrust.scale",
            |d, v| {
                d.effects.body_reactive_thrust = Some(caudal::design::ReactiveSpec {
                    height_m: 0.02,
                    scale: v,
                })
            },
            1.0,
            0.5,
        ),
    ];
    for (name, setup, truth, start) in cases {
        let mut t = Design::mcmastercarp();
        setup(&mut t, truth);
        let recs = runs(&t);
        let mut from = Design::mcmastercarp();
        setup(&mut from, start);
        let free = vec![name.to_string()];
        let pb = Problem::new(&from, &free, &recs).unwrap();
        let backend = caudal::engine::Backend::Cpu;
        let (theta, _, _) = fit::output_error(&pb, &[start], &[true], 40, &backend).unwrap();
        let std = fit::uncertainty(&pb, &theta, &backend).unwrap().std[0];
        eprintln!(
            "{name}: start {start}, fitted {:.4} ± {std:.4}, truth {truth}",
            theta[0]
        );
        // Within 10 %, or within three of the fit's own standard deviations for an effect
        // these runs determine less well than that.
        assert!(
            (theta[0] - truth).abs() < (0.1 * truth).max(3.0 * std),
            "{name}: {} ± {std} against {truth}",
            theta[0]
        );
    }
    // An effect the design does not enable cannot be fitted.
    let recs = runs(&truth());
    let e = Problem::new(
        &Design::mcmastercarp(),
        &["effects.peduncle_drag.cd".to_string()],
        &recs,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("[effects.peduncle_drag]"), "{e}");
}

/// The commands as the fit's drive (`Problem::drive`, `replay::prepare_held`): the logged
/// commands through the design's transmission, sampled at every replay step as a recorded fin,
/// replay the runs as the engine's own per-frame commands do (the linear transmission stepped
/// with each frame's command, `replay::prepare`), to rounding; and the fit on that drive reads
/// the stall angle back (truth 20°, from 30°) within 10 %, as the tracked fin's drive does
/// (`effect_coefficients_are_recovered`).
///
/// The runs are cut at the pilot's ramp-down. There the commands change every frame, and the
/// sampled fin's heave rate, the derivative of its path, counts the change, as a servo
/// following them would. The model's linear transmission, which made these runs, holds each
/// frame's command and leaves it out.
#[test]
fn the_commands_drive_replays_the_commanded_fin() {
    use caudal::ident::replay::{self, Drive};
    let with = |deg: f64| {
        let mut d = Design::mcmastercarp();
        d.effects.lift_stall = Some(caudal::design::StallSpec {
            stall_deg: deg,
            ..Default::default()
        });
        d
    };
    let truth = with(20.0);
    let recs: Vec<Recording> = runs(&truth)
        .into_iter()
        .zip([15.0, 15.0, 12.0])
        .map(|(r, swim_s)| r.truncated((swim_s / r.period_s) as usize))
        .collect();
    let sw = truth.swimmer();
    for rec in &recs {
        let spf = replay::steps_per_frame(rec);
        let [a, b] = [replay::prepare, replay::prepare_held].map(|prep| {
            let (s, inputs) =
                prep(&sw, rec, Drive::Commands, replay::FinStations::of(&truth)).unwrap();
            replay::replay(&s, &inputs, rec, Mode::Planar, spf).states
        });
        let worst = a
            .iter()
            .zip(&b)
            .skip(rec.start)
            .flat_map(|(x, y)| [idx::U, idx::V, idx::R].map(|i| (x[i] - y[i]).abs()))
            .fold(0.0f64, f64::max);
        eprintln!(
            "{}: held against per-frame commands, worst |Δ| {worst:.2e}",
            rec.name
        );
        assert!(worst < 1e-6, "{}: {worst}", rec.name);
    }
    let from = with(30.0);
    let free = vec!["effects.lift_stall.stall_deg".to_string()];
    let mut pb = Problem::new(&from, &free, &recs).unwrap();
    pb.drive = Drive::Commands;
    let (theta, cost, _) =
        fit::output_error(&pb, &[30.0], &[true], 40, &caudal::engine::Backend::Cpu).unwrap();
    eprintln!(
        "stall angle, commands drive: {:.3}° (cost {cost:.3}), truth 20°",
        theta[0]
    );
    assert!((theta[0] - 20.0).abs() < 2.0, "{} against 20", theta[0]);
    // A run without the command columns cannot be driven by them: an error naming the run.
    let mut bare = recs[0].clone();
    bare.commands = None;
    let e = replay::prepare_held(&sw, &bare, Drive::Commands, replay::FinStations::of(&truth))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("straight") && e.contains("cmd_freq_hz"), "{e}");
}
