//! Effect coefficients fitted from the truth generator's tank, whose baseline is not caudal's
//! model (a four-link compliant tail, strip loads, a servo, a late pilot, the whole
//! measurement chain): the lab's protocol of calibrating on nominal runs, then fitting an
//! effect from paired runs (`caudal fit --reference --shooting`), against the tank's known
//! values. The fixtures are generated here (`caudal::truth`), nothing is read from
//! `../shared`.

use caudal::design::{CurrentSpec, Design, TailInertiaSpec};
use caudal::ident::fit::{self, DEFAULT_FREE, Problem};
use caudal::ident::replay::Recording;
use caudal::io::rng::Rng;
use caudal::truth::Case;
use caudal::truth::loads::TankEffects;
use std::path::Path;

/// Shooting windows of 3 s at the rig's 30 frames per second, `caudal fit`'s default.
const WINDOW: usize = 90;

/// The gap bench's three runs (a straight swim, a U-turn, a frequency sweep) with `effects`,
/// always from the same draw, so that every collection here is a twin of the nominal one.
fn case(effects: TankEffects) -> Case {
    let mut rng = Rng::new(5);
    caudal::report::gapbench::case_of(&Design::mcmastercarp(), effects, &mut rng)
}

fn recordings(case: &Case, dir: &Path) -> Vec<Recording> {
    for (p, bytes) in caudal::truth::generate(case, case.seed).unwrap() {
        let p = dir.join(p);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    fit::recordings(dir)
        .unwrap()
        .into_iter()
        .map(|(r, _)| r)
        .collect()
}

/// Equation error, then the output error from its estimate (whole runs or windows): the
/// estimate and its cost.
fn fit(d: &Design, free: &[String], recs: &[Recording], window: Option<usize>) -> (Vec<f64>, f64) {
    let mut pb = Problem::new(d, free, recs).unwrap();
    pb.shooting_frames = window;
    let qp = fit::equation_error(&pb).unwrap();
    let (theta, cost, _) = fit::output_error(
        &pb,
        &qp.theta,
        &vec![true; free.len()],
        30,
        &caudal::engine::Backend::Cpu,
    )
    .unwrap();
    (theta, cost)
}

/// The default free set, and with it the tail's recoil mass (from 20 g).
fn calibration_set(with_tail: bool) -> (Design, Vec<String>) {
    let mut d = Design::mcmastercarp();
    let mut free: Vec<String> = DEFAULT_FREE.iter().map(|s| s.to_string()).collect();
    if with_tail {
        d.effects.tail_inertia = Some(TailInertiaSpec { mass_kg: 0.02 });
        free.push("effects.tail_inertia.mass_kg".into());
    }
    (d, free)
}

/// The tank's tail is four links whose lateral accelerations recoil on the body; the model's
/// rigid body has no such term unless `tail_inertia` is on. Calibrated without it, the fit
/// stands the recoil in with unphysical coefficients (measured: axial drag x24, yaw added
/// mass 0); calibrated with the tail's mass free, every coefficient stays within a factor
/// of two of its built-in value and the output error falls by a third or more (measured over
/// three draws of the runs: to 0.46-0.62 of the rigid tail's).
#[test]
fn the_tank_calibrates_to_physical_coefficients_once_the_tail_recoils() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = recordings(&case(TankEffects::default()), dir.path());
    let (d0, f0) = calibration_set(false);
    let (rigid, rigid_cost) = fit(&d0, &f0, &nominal, None);
    let (d1, f1) = calibration_set(true);
    let (tail, tail_cost) = fit(&d1, &f1, &nominal, None);
    eprintln!("rigid tail: {rigid:.3?}, cost {rigid_cost:.3}");
    eprintln!("recoiling tail: {tail:.3?}, cost {tail_cost:.3}");
    for (name, v) in f1.iter().zip(&tail).take(DEFAULT_FREE.len()) {
        assert!((0.5..=2.0).contains(v), "{name} = {v}");
    }
    assert!(
        tail_cost < 0.7 * rigid_cost,
        "{tail_cost} against {rigid_cost}"
    );
    // The recoil is real, not the fit's escape: the tail's mass is well inside its bounds.
    assert!((0.02..0.5).contains(&tail[5]), "tail mass {}", tail[5]);
}

/// From that calibration, a cross current fitted from its runs paired with the nominal ones,
/// on 3 s windows: within 10 % of the tank's. Measured over five draws of the runs: paired
/// 9.9-11.2 mm/s against the tank's 10 (this draw 9.9), unpaired 5.7-11.3: without the
/// nominal twin, the baseline's residual is partly fitted into the current.
///
/// Not the tether, with or without the catalog's lagging dolly (`effects.tether.dolly_lag_s`;
/// the tank's operator lags 0.6 s), the rig's geometry and damping given. Measured paired: a
/// strong cable (0.2 N/m, 4 cm ahead of O_b, its dolly line through the start) comes back at
/// 0.14-0.18 N/m over five draws with no lag, and at 0.37 on this draw with the tank's lag.
/// The tank's operator follows O_b, not the attachment, so its cable always pulls back by
/// k·x_a and reels the swimmer backwards 0.4 m, a state its nominal twin never visited, where
/// the catalog's trailing dolly (τ_d·ẏ, ẏ < 0) pulls the wrong way. A weak one (0.02 N/m at
/// O_b, 10 cm across the tank) comes back at 0.0136 with the lag and 0.0117 without (0.0145 on
/// 6 s windows): the fit's cost changes by a fifth between no cable and the true one, too
/// little to pin it.
#[test]
fn paired_runs_recover_a_cross_current_from_the_tank() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = recordings(&case(TankEffects::default()), &dir.path().join("nominal"));
    let (d, free) = calibration_set(true);
    let (theta, _) = fit(&d, &free, &nominal, Some(WINDOW));
    let calibrated = Problem::new(&d, &free, &nominal)
        .unwrap()
        .design_with(&theta);
    type Setup = fn(&mut TankEffects, &mut Design, f64);
    let cases: [(&str, Setup, f64, f64); 1] = [(
        "effects.ambient_current.x_m_s",
        |t, d, v| {
            // Uniform (no shear), across the swimming direction.
            t.ambient_current = Some([v, 0.0, 0.0]);
            d.effects.ambient_current = Some(CurrentSpec {
                x_m_s: v,
                y_m_s: 0.0,
            });
        },
        0.01,
        0.005,
    )];
    for (key, setup, truth, start) in cases {
        let mut effects = TankEffects::default();
        setup(&mut effects, &mut Design::mcmastercarp(), truth);
        let recs = recordings(&case(effects), &dir.path().join(key));
        let mut from = calibrated.clone();
        setup(&mut TankEffects::default(), &mut from, start);
        let free = vec![key.to_string()];
        let (unpaired, _) = fit(&from, &free, &recs, Some(WINDOW));
        let twins = fit::subtract_reference(&calibrated, &nominal, &recs, Some(WINDOW)).unwrap();
        let (paired, _) = fit(&from, &free, &twins, Some(WINDOW));
        eprintln!(
            "{key}: tank {truth}, paired {:.4}, unpaired {:.4}",
            paired[0], unpaired[0]
        );
        assert!(
            (paired[0] - truth).abs() < 0.1 * truth,
            "{key}: {} against {truth}",
            paired[0]
        );
    }
}

/// A run longer than its twin is cut to the twin's length, each frame less the twin's
/// residual; a run without a twin in the reference is refused with its name.
#[test]
fn a_longer_run_is_cut_and_a_run_without_its_twin_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let recs = recordings(&case(TankEffects::default()), dir.path());
    let short: Vec<Recording> = recs.iter().map(|r| r.truncated(200)).collect();
    let cut =
        fit::subtract_reference(&Design::mcmastercarp(), &short, &recs, Some(WINDOW)).unwrap();
    for (c, r) in cut.iter().zip(&recs) {
        assert_eq!(c.len(), 200);
        assert!(c.vel.iter().flatten().all(|v| v.is_finite()), "{}", c.name);
        assert_eq!(c.pose, r.truncated(200).pose);
    }
    let err = fit::subtract_reference(&Design::mcmastercarp(), &recs[..1], &recs[1..], None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&recs[1].name) && err.contains("reference"),
        "{err}"
    );
}
