//! Effect coefficients fitted from the truth generator's tank, whose baseline is not caudal's
//! model (a four-link compliant tail, strip loads, a servo, a late pilot, the whole
//! measurement chain): the lab's protocol of calibrating on nominal runs, then fitting an
//! effect from paired runs (`caudal fit --reference --shooting`), against the tank's known
//! values. The fixtures are generated here (`caudal::truth`), nothing is read from
//! `../shared`.

use caudal::design::{
    CurrentSpec, Design, LargeAngleSpec, PointMassSpec, SideslipSpec, SkinFrictionSpec, StallSpec,
    TailInertiaSpec, TetherSpec, WaveDragSpec,
};
use caudal::ident::fit::{self, DEFAULT_FREE, Problem};
use caudal::ident::replay::Recording;
use caudal::io::rng::Rng;
use caudal::truth::Case;
use caudal::truth::loads::TankEffects;
use std::path::Path;
use std::sync::OnceLock;

/// Shooting windows of 3 s at the rig's 30 frames per second, `caudal fit`'s default.
const WINDOW: usize = 90;

/// The gap bench's three runs (a straight swim, a U-turn, a frequency sweep) with `effects`,
/// always from the same draw, so that every collection here is a twin of the nominal one.
fn case(effects: TankEffects) -> Case {
    let mut rng = Rng::new(5);
    caudal::study::gap_bench::case_of(&Design::mcmastercarp(), effects, &mut rng)
}

/// The runs of several draws with `effects`, each run named by its draw.
fn pooled(effects: &TankEffects, draws: &[u64], dir: &Path) -> Vec<Recording> {
    let mut out = Vec::new();
    for &s in draws {
        let mut rng = Rng::new(s);
        let c =
            caudal::study::gap_bench::case_of(&Design::mcmastercarp(), effects.clone(), &mut rng);
        for mut r in recordings(&c, &dir.join(format!("draw-{s}"))) {
            r.name = format!("draw-{s}-{}", r.name);
            out.push(r);
        }
    }
    out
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
        d.effects.tail_inertia = Some(TailInertiaSpec {
            mass_kg: 0.02,
            fin_mass_kg: 0.0,
        });
        free.push("effects.tail_inertia.mass_kg".into());
    }
    (d, free)
}

/// The lab's base calibration of an effect's protocol: the default free set and the tail's
/// mass, the hull aft of the tail plate left to the tail, fitted on `nominal` in 3 s windows.
fn calibrated_base(nominal: &[Recording]) -> Design {
    base_fit(nominal).0
}

/// The base calibration's design and output-error cost.
fn base_fit(nominal: &[Recording]) -> (Design, f64) {
    let (mut d, free) = calibration_set(true);
    d.drag.aft_scale = 0.0;
    let (theta, cost) = fit(&d, &free, nominal, Some(WINDOW));
    let design = Problem::new(&d, &free, nominal)
        .unwrap()
        .design_with(&theta);
    (design, cost)
}

/// The nominal free swims of draws 5-7 and their base calibration, which most protocols here
/// start from: made once for all of them (the draws and the fit are deterministic, so each
/// test sees what it would make itself).
struct Nominal {
    runs: Vec<Recording>,
    base: Design,
    base_cost: f64,
}

/// The base calibration with the fin's large-angle law (k_v 1.2) on the same free swims: its
/// estimate, cost and design, made once.
fn large_angle_base() -> &'static (Vec<f64>, f64, Design) {
    static LARGE: OnceLock<(Vec<f64>, f64, Design)> = OnceLock::new();
    LARGE.get_or_init(|| {
        let runs = &nominal_free_swims().runs;
        let (mut d, free) = calibration_set(true);
        d.drag.aft_scale = 0.0;
        d.caudal_fin.large_angle = Some(LargeAngleSpec { k_v: 1.2 });
        let (theta, cost) = fit(&d, &free, runs, Some(WINDOW));
        let design = Problem::new(&d, &free, runs).unwrap().design_with(&theta);
        (theta, cost, design)
    })
}

fn nominal_free_swims() -> &'static Nominal {
    static NOMINAL: OnceLock<Nominal> = OnceLock::new();
    NOMINAL.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let runs = pooled(&TankEffects::default(), &[5, 6, 7], dir.path());
        let (base, base_cost) = base_fit(&runs);
        Nominal {
            runs,
            base,
            base_cost,
        }
    })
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

/// The tank's tail (links 1-3, mass and lateral added mass, the fin's 0.091 kg of it) recoils
/// like a catalog rod of 0.22 kg by its side force (0.26 kg by its yaw moment), where the
/// calibration reads 0.065-0.09 kg. Held at 0.22 kg, the calibration fits worse and leaves the
/// physical range (cost 5.73 against 5.16, axial drag 0.48, lift slope 1.33, sway and yaw added
/// mass 3.7 and 4.3), so the model's rigid body with a quasi-steady fin does not answer the
/// tail's accelerations as the tank's chain does. One of this fit's output-error step QPs
/// stalls (Clarabel: "insufficient progress"): a damping whose step does not solve is left out
/// of the trials, and the fit completes.
#[test]
fn the_tails_physical_mass_fits_the_tank_worse_and_a_stalled_step_does_not_end_the_fit() {
    let Nominal {
        runs: nominal,
        base_cost: free_cost,
        ..
    } = nominal_free_swims();
    let (mut d, mut free) = calibration_set(true);
    d.drag.aft_scale = 0.0;
    free.pop();
    d.effects.tail_inertia = Some(TailInertiaSpec {
        mass_kg: 0.22,
        fin_mass_kg: 0.0,
    });
    let (theta, held_cost) = fit(&d, &free, nominal, Some(WINDOW));
    eprintln!(
        "tail mass free: cost {free_cost:.3}; held at 0.22 kg: {theta:.3?}, cost {held_cost:.3}"
    );
    assert!(
        held_cost.is_finite() && held_cost > *free_cost,
        "{held_cost} {free_cost}"
    );
}

/// The catalog's `drag.lateral_scale` that matches the tank's fore-body: the tank's sway drag
/// area over the catalog's for the hull ahead of the tail plate (`drag.aft_scale` 0).
fn tank_lateral_scale() -> f64 {
    let mut d = Design::mcmastercarp();
    d.drag.aft_scale = 0.0;
    let t = caudal::truth::tank(&d, &TankEffects::default());
    let half_rho = 0.5 * d.fluid.density_kg_m3;
    let catalog: f64 = d.swimmer().body_drag.k_lateral.iter().sum::<f64>() / half_rho;
    t.loads.fore_body_sway_area(&t.chain) / catalog
}

/// The thesis' hull is one rigid body to its tail end, so the slices aft of the tail plate
/// damp sway and yaw with the body's v + r·x, the farthest slices most. On the tank's robot
/// (as on the thesis' prototype) those slices are the peduncle the plate swings. With them
/// left to the tail (`drag.aft_scale = 0`) the calibration's lateral drag comes back at the
/// tank's own fore-body value, and the cost is lower. With the rigid hull the fit can only
/// thin all of the hull's drag to stand in for the over-damped yaw.
///
/// Measured over eight draws at aft 0: lateral drag 0.83-0.92 of the catalog's (the tank's
/// equivalent is 0.93), the other four within 15 % of 1. With the rigid hull, on four of them:
/// 0.28-0.39, and on the three compared the cost 3-7 % higher.
#[test]
fn leaving_the_hull_aft_of_the_tail_plate_to_the_tail_calibrates_the_lateral_drag() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = recordings(&case(TankEffects::default()), dir.path());
    let (d, free) = calibration_set(true);
    let (rigid, rigid_cost) = fit(&d, &free, &nominal, Some(WINDOW));
    let mut d0 = d.clone();
    d0.drag.aft_scale = 0.0;
    let (tail, tail_cost) = fit(&d0, &free, &nominal, Some(WINDOW));
    let target = tank_lateral_scale();
    eprintln!("tank's lateral drag equivalent {target:.3}");
    eprintln!("rigid hull: {rigid:.3?}, cost {rigid_cost:.3}");
    eprintln!("aft hull to the tail: {tail:.3?}, cost {tail_cost:.3}");
    assert!((0.85..1.0).contains(&target), "{target}");
    let lateral = free.iter().position(|k| k == "drag.lateral_scale").unwrap();
    assert!(
        (tail[lateral] / target - 1.0).abs() < 0.15,
        "lateral drag {} against the tank's {target}",
        tail[lateral]
    );
    assert!(
        rigid[lateral] < 0.5,
        "rigid hull: lateral {}",
        rigid[lateral]
    );
    for (name, v) in free.iter().zip(&tail).take(DEFAULT_FREE.len()) {
        assert!((0.85..=1.15).contains(v), "{name} = {v}");
    }
    assert!(tail_cost < rigid_cost, "{tail_cost} against {rigid_cost}");
}

/// The tank's fin meets the flow at tens of degrees as it starts and turns, where the thesis'
/// C_L = a·α overstates its lift. With the fin's large-angle law (`[caudal_fin.large_angle]`,
/// its K_v at the default 1.2), the calibration (the default free set, the tail's mass, the aft
/// hull left to the tail, pooled draws) fits the tank better, and its drags and lift slope
/// land nearer the tank's own values: the axial drag and lift slope within 2 % of the
/// catalog's, the lateral drag within 5 % of the tank's equivalent. Not its sway added mass,
/// which falls further from the tank's (below).
///
/// Measured on four pooled sets of three draws (this one first): cost 3.90, 5.74, 4.20, 5.11
/// against 5.16, 7.67, 6.47, 7.17 with the linear law (25-35 % lower); axial drag 0.99-1.01
/// (0.87-0.95 with the linear law), lateral 0.90-0.94 against the tank's 0.93 (0.87-0.91),
/// lift slope 1.005-1.007 (0.989-0.996); the tail's mass falls to 0.063-0.065 kg
/// (0.087-0.098). The sway added mass falls to 0.71-0.77 (1.01-1.08), where the tank's
/// fore-body strips carry 0.417 kg against the catalog's whole-hull 0.416 kg: the linear law
/// had it right. The cost falls further with K_v (3.79 at 1.6, the tank's normal force
/// coefficient, 3.66 at 2.5, the sway added mass then 0.80 and 0.85). Fitted with the others,
/// K_v stays at its start (1.21, 2.005, 2.80 from 1.2, 2.0, 2.8), likely held by the output
/// error's weak prior, which is scaled to the most sensitive combination. Fitted alone
/// from the calibrated design it goes to 2.70. From the calibrated design the current is
/// still recovered from paired runs, the tether is not.
#[test]
fn the_fins_large_angle_law_calibrates_the_tank_closer() {
    let (_, free) = calibration_set(true);
    let linear_cost = nominal_free_swims().base_cost;
    let (large, large_cost, _) = large_angle_base();
    let large_cost = *large_cost;
    eprintln!("linear lift: cost {linear_cost:.3}");
    eprintln!("large-angle lift: {large:.3?}, cost {large_cost:.3}");
    assert!(
        large_cost < 0.85 * linear_cost,
        "{large_cost} against {linear_cost}"
    );
    let at = |k: &str| large[free.iter().position(|f| f == k).unwrap()];
    let target = tank_lateral_scale();
    assert!((at("drag.axial_scale") - 1.0).abs() < 0.02, "{large:?}");
    assert!(
        (at("caudal_fin.lift_slope_scale") - 1.0).abs() < 0.02,
        "{large:?}"
    );
    assert!(
        (at("drag.lateral_scale") / target - 1.0).abs() < 0.05,
        "lateral {} against the tank's {target}",
        at("drag.lateral_scale")
    );
}

/// The tank's fin plate carries its added mass (0.091 kg, ρπ/4·b·S) in the chain's mass matrix,
/// and its recoil normal to the chord moves the body about five times as hard as the fin's
/// lift does. The model's fin has no
/// added mass unless `tail_inertia.fin_mass_kg` gives it one. On the tank without the plate's
/// Munk couple (`[tank] kutta_fin`), with the model's fin on its arc and the large-angle law,
/// the calibration (the default free set, the tail's mass, the aft hull left to the tail,
/// draws 5-7) with the fin's recoil mass free as well fits the tank far closer, and every
/// default coefficient stays within 20 % of its built-in value, the tail's own recoil mass
/// giving way to the fin's.
///
/// Measured when written: cost 2.80 without the fin's mass (tail mass 0.050 kg, sway added
/// mass 0.83), 0.73 with it, from 0.02 kg and from the plate's 0.091 kg alike (fin 0.037 kg,
/// tail 0.017 kg; axial 1.06, lateral 1.18, lift slope 1.00, sway 0.94, yaw 1.06). The fin's
/// mass reads 0.40 of the plate's: the model's reaction acts at the fin's centre on its heave
/// alone (`model::effects::tail`). The lateral drag reads 1.26 of the tank's equivalent 0.93;
/// on draw 5 alone with the linear law, 1.17 at a cost of 0.36, and with the hull rigid aft of
/// the plate 0.73 at 0.29: with the fin's recoil in, the rigid aft hull no longer over-damps
/// the yaw, and the tank's lateral drag lies between the two (compare
/// `leaving_the_hull_aft_of_the_tail_plate_to_the_tail_calibrates_the_lateral_drag`).
/// On the default tank, whose fin plate also carries its Munk couple, the same term makes the
/// calibration worse (3.90 to 5.99 at a fixed 0.045 kg).
#[test]
fn on_the_kutta_tank_the_fins_own_recoil_calibrates_it_closer() {
    let dir = tempfile::tempdir().unwrap();
    let kutta = TankEffects {
        kutta_fin: true,
        ..Default::default()
    };
    let nominal = pooled(&kutta, &[5, 6, 7], dir.path());
    let (mut d, mut free) = calibration_set(true);
    d.drag.aft_scale = 0.0;
    d.caudal_fin.arc = true;
    d.caudal_fin.large_angle = Some(LargeAngleSpec { k_v: 1.2 });
    let (rod, rod_cost) = fit(&d, &free, &nominal, Some(WINDOW));
    d.effects.tail_inertia.as_mut().unwrap().fin_mass_kg = 0.02;
    free.push("effects.tail_inertia.fin_mass_kg".into());
    let (fin, fin_cost) = fit(&d, &free, &nominal, Some(WINDOW));
    eprintln!("the tail's recoil alone: {rod:.3?}, cost {rod_cost:.3}");
    eprintln!("with the fin's: {fin:.3?}, cost {fin_cost:.3}");
    assert!(fin_cost < 0.5 * rod_cost, "{fin_cost} against {rod_cost}");
    for (name, v) in free.iter().zip(&fin).take(DEFAULT_FREE.len()) {
        assert!((0.8..=1.2).contains(v), "{name} = {v}");
    }
    let (tail, fin_mass) = (fin[DEFAULT_FREE.len()], fin[DEFAULT_FREE.len() + 1]);
    // Positive, and not above the plate's whole added mass (with the fin's own ~0.005 kg).
    assert!((0.005..0.1).contains(&fin_mass), "fin {fin_mass} kg");
    assert!(tail < rod[DEFAULT_FREE.len()], "tail {tail} kg");
}

/// The lab's protocol for an effect: calibrate the base (the default free set, the tail's mass,
/// the hull aft of the tail plate left to the tail) on nominal runs, then fit the effect's
/// coefficient from its runs paired with the nominal ones, on 3 s windows. Three draws of the
/// bench's runs are pooled (nine runs), as a lab would record more than one of each.
///
/// Measured on four pooled sets of three draws (this set first):
/// - a cross current of 10 mm/s: 9.7, 9.7, 9.6, 10.0 mm/s; unpaired 8.2-10.3 (on single draws
///   with the rigid hull, 9.9-11.2 paired, 5.7-11.3 unpaired);
/// - a weak tether (0.02 N/m at O_b, 10 cm across the tank, its damping, dolly line and the
///   operator's 0.6 s lag given): 0.0185, 0.0201, 0.0188, 0.0228 N/m; single draws 0.0168-0.0215
///   (seven of eight within 10 %). With the rigid hull the calibration's lateral drag of
///   0.35 read it at 0.0136, and holding that drag at 1 read 0.0174-0.0291.
///
/// Not the sideslip: 0.48-0.77 of its equivalent 0.98 (`Loads::sideslip_equivalent`) on the
/// same sets. Not the strong tether: a cable of 0.2 N/m 4 cm ahead of O_b reels the swimmer
/// 0.4 m backwards (the tank's operator follows O_b, the catalog's dolly the attachment), a
/// state its nominal twin never visited.
#[test]
fn paired_runs_recover_a_cross_current_and_a_tether_from_the_tank() {
    let dir = tempfile::tempdir().unwrap();
    let draws = [5, 6, 7];
    let Nominal {
        runs: nominal,
        base: calibrated,
        ..
    } = nominal_free_swims();
    type Setup = fn(&mut TankEffects, &mut Design, f64);
    let cases: [(&str, Setup, f64, f64); 2] = [
        (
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
        ),
        (
            "effects.tether.stiffness_n_m",
            |t, d, k| {
                // Stiffness, damping, slack, the dolly's line, the attachment.
                t.tether = Some([k, 0.01, 0.0, 0.2, 0.0]);
                d.effects.tether = Some(TetherSpec {
                    stiffness_n_m: k,
                    damping_n_s_m: 0.01,
                    anchor_x_m: 0.2,
                    attach_x_m: 0.0,
                    dolly_lag_s: caudal::truth::DOLLY_LAG_S,
                });
            },
            0.02,
            0.01,
        ),
    ];
    for (key, setup, truth, start) in cases {
        let mut effects = TankEffects::default();
        setup(&mut effects, &mut Design::mcmastercarp(), truth);
        let recs = pooled(&effects, &draws, &dir.path().join(key));
        let mut from = calibrated.clone();
        setup(&mut TankEffects::default(), &mut from, start);
        let free = vec![key.to_string()];
        let (unpaired, _) = fit(&from, &free, &recs, Some(WINDOW));
        let twins = fit::subtract_reference(calibrated, nominal, &recs, Some(WINDOW)).unwrap();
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

/// The lab's drag experiment: three straight swims of 8 s from rest, each then coasting for
/// 10 s, at a frequency and amplitude drawn near the bench's; `draws` of them, each run named
/// by its draw.
fn coasts(effects: &TankEffects, draws: &[u64], dir: &Path) -> Vec<Recording> {
    let mut out = Vec::new();
    for &s in draws {
        let mut rng = Rng::new(s);
        let mut c =
            caudal::study::gap_bench::case_of(&Design::mcmastercarp(), effects.clone(), &mut rng);
        c.runs = (0..3)
            .map(|i| caudal::truth::case::RunSpec {
                name: format!("coast-{i}"),
                plan: caudal::truth::pilot::Plan::Straight {
                    freq_hz: 0.8 + 0.3 * rng.uniform(),
                    amp_rad: (16.0 + 6.0 * rng.uniform()).to_radians(),
                },
                swim_s: COAST_FROM_S,
                coast_s: 10.0,
                start: [0.28 + 0.04 * rng.uniform(), 0.3, 90f64.to_radians()],
            })
            .collect();
        for mut r in recordings(&c, &dir.join(format!("draw-{s}"))) {
            r.name = format!("draw-{s}-{}", r.name);
            out.push(r);
        }
    }
    out
}

/// One coefficient fitted on u alone (`caudal fit --channels u`): equation error, then output
/// error from its estimate.
fn fit_on_u(d: &Design, key: &str, recs: &[Recording]) -> f64 {
    let free = vec![key.to_string()];
    let mut pb = Problem::new(d, &free, recs).unwrap();
    pb.channels = [true, false, false];
    let qp = fit::equation_error(&pb).unwrap();
    let (theta, _, _) =
        fit::output_error(&pb, &qp.theta, &[true], 30, &caudal::engine::Backend::Cpu).unwrap();
    theta[0]
}

/// When the coast experiment's pilot stops the tail (s).
const COAST_FROM_S: f64 = 8.0;

/// The catalog's skin-friction scale that matches the tank's strip-by-strip friction of scale
/// `scale` on the straight body at `speeds` (least squares over them): the tank's local
/// Blasius per strip, clamped below Re_x = 10³ near the nose, gives less than the catalog's
/// flat plate the slower the body goes (0.89 of it at 2 cm/s, 0.95 at 5 cm/s).
fn skin_friction_equivalent(scale: f64, speeds: &[f64]) -> f64 {
    use caudal::truth::body::Pose;
    let mut d = Design::mcmastercarp();
    let on = TankEffects {
        skin_friction: Some((scale, 5e5)),
        ..Default::default()
    };
    let (t_on, t_off) = (
        caudal::truth::tank(&d, &on),
        caudal::truth::tank(&d, &TankEffects::default()),
    );
    d.effects.skin_friction = Some(SkinFrictionSpec {
        scale: 1.0,
        transition_re: 5e5,
    });
    let catalog = d.swimmer().effects().skin_friction.unwrap();
    let aux = caudal::truth::loads::Aux {
        separation: 1.0,
        ..Default::default()
    };
    let surge = |t: &caudal::truth::sim::Tank, u: f64| {
        let q = [0.3, 0.5, 0.0, 0.0, 0.0, 0.0];
        let qd = [u, 0.0, 0.0, 0.0, 0.0, 0.0];
        t.loads
            .generalised(&t.chain, &Pose::new(&t.chain, &q, &qd), &aux)
            .0[0]
    };
    let (mut num, mut den) = (0.0, 0.0);
    for &u in speeds {
        let c = catalog.load(u);
        num += (surge(&t_on, u) - surge(&t_off, u)) * c;
        den += c * c;
    }
    num / den
}

/// Skin friction and a head current read from coasts (`caudal fit --from-s 8 --channels u`):
/// calibrate the base on the nominal swims (the default free set, the tail's mass, the aft
/// hull left to the tail), then the axial drag on the nominal coasts alone, on u, then the
/// effect's coefficient from the coasts with it, paired with the nominal ones, on u. In a
/// coast the fin's thrust is gone, so the deceleration reads the drag without the thrust
/// model's error.
///
/// Measured on eight pooled sets of three draws (this set first), against the tank's scale 3
/// whose catalog equivalent at the coasts' speeds is 2.84-2.86: 2.82, 3.04, 2.80, 2.79, 2.72,
/// 2.82, 2.70, 2.83, all within 8 %; unpaired 2.63-2.94. On three of the sets:
/// - without the coasts' own axial drag (the swims' calibration, 0.93, against the coasts'
///   1.05-1.13): paired 2.37-2.63, unpaired 2.85-3.18;
/// - from the bench's 5 s coasts after its turn and sweep: 2.90-3.23;
/// - with v and r in the cost: 2.79, 3.02, 2.68 (on u: 2.82, 3.04, 2.72), its cost 5.6-10.8
///   against 0.3-1.1, the coast's sway and yaw errors mostly noise;
/// - cut 1.5 s after the pilot stops: set 17-19 reads 2.42 (3.04 from the stop).
///
/// Without the base calibration (its tail mass at the start's 0.02 kg) the coasts' axial drag
/// reads 2.4 and the friction 5.6: the tail's ring-down recoils on the body in the coast too.
///
/// Then a head current of 10 mm/s from the same coasts, paired, on u: −10.7, −9.4, −11.2,
/// −9.5, −8.5, −10.3, −10.9, −9.2 mm/s on the eight sets (six within 10 %, all within 15 %);
/// unpaired within 0.8 mm/s of the paired. Without the coasts' own axial drag, paired −11.9,
/// −10.6, −10.2 on sets 5-7, 8-10, 17-19. From the bench's swims it reads the wrong sign: the
/// tank's quasi-steady fin starts faster in the inflow, which the model's does
/// not, and in a coast there is no fin to start.
///
/// The eight sets were measured from a start of 1 and −5 mm/s, the twins' residual from the
/// calibrated design; here, as `caudal fit --reference` does, the effect starts at 0 and the
/// residual is the starting design's, which reads the same on this set (2.821, −10.69 mm/s).
/// The tank's fore-body pressure drag is 1.18 times the catalog's axial drag.
#[test]
fn coasts_recover_the_skin_friction_and_a_head_current_from_the_tank() {
    let dir = tempfile::tempdir().unwrap();
    let draws = [5, 6, 7];
    let nominal = coasts(&TankEffects::default(), &draws, &dir.path().join("nominal"));
    let base = calibrated_base(&nominal);
    let cut = |r: Vec<Recording>| fit::cut_from(r, COAST_FROM_S, "coast").unwrap();
    let nominal_coasts = cut(nominal);
    let mut calibrated = base.clone();
    calibrated.drag.axial_scale = fit_on_u(&base, "drag.axial_scale", &nominal_coasts);
    // As `caudal fit --reference` does: the starting design's residual on the twins, the
    // effect on at 0, so that it is the calibrated model's.
    let paired = |from: &Design, key: &str, effect_coasts: &[Recording]| {
        let twins = fit::subtract_reference(from, &nominal_coasts, effect_coasts, None).unwrap();
        fit_on_u(from, key, &twins)
    };
    let truth = 3.0;
    let effects = TankEffects {
        skin_friction: Some((truth, 5e5)),
        ..Default::default()
    };
    let friction_coasts = cut(coasts(&effects, &draws, &dir.path().join("friction")));
    let mut from = calibrated.clone();
    from.effects.skin_friction = Some(SkinFrictionSpec {
        scale: 0.0,
        transition_re: 5e5,
    });
    let fitted = paired(&from, "effects.skin_friction.scale", &friction_coasts);
    let speeds: Vec<f64> = friction_coasts
        .iter()
        .flat_map(|r| r.vel[0][r.start..].to_vec())
        .collect();
    let target = skin_friction_equivalent(truth, &speeds);
    eprintln!(
        "coasts' axial drag {:.3}; skin friction {fitted:.3} against the equivalent {target:.3}",
        calibrated.drag.axial_scale
    );
    assert!((0.9 * truth..truth).contains(&target), "{target}");
    assert!(
        (fitted / target - 1.0).abs() < 0.1,
        "skin friction {fitted} against {target}"
    );
    // A head current of 10 mm/s (against the swims, along i y), from 0.
    let head = -0.01;
    let effects = TankEffects {
        ambient_current: Some([-head, -std::f64::consts::FRAC_PI_2, 0.0]),
        ..Default::default()
    };
    let current_coasts = cut(coasts(&effects, &draws, &dir.path().join("current")));
    let mut from = calibrated.clone();
    from.effects.ambient_current = Some(CurrentSpec {
        x_m_s: 0.0,
        y_m_s: 0.0,
    });
    let fitted = paired(&from, "effects.ambient_current.y_m_s", &current_coasts);
    eprintln!("head current {fitted:.5} m/s against {head}");
    assert!(
        (fitted - head).abs() < 0.1 * head.abs(),
        "head current {fitted} against {head}"
    );
}

/// The catalog's wave drag coefficient that matches the tank's C_w = 1 at `depth` over the
/// recorded surge speeds of `recs` (least squares on the force): the tank sums Havelock's
/// integral over the Kelvin pattern (`truth::loads::kelvin_wave_factor`), the catalog keeps its
/// transverse waves' exp(−2gh/u²), both on ½ρA·u².
fn wave_drag_equivalent(depth: f64, recs: &[Recording]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for r in recs {
        for &u in r.vel[0][r.start..].iter().filter(|u| **u > 1e-3) {
            let eps = 9.81 * depth / (u * u);
            let catalog = (-2.0 * eps).exp() * u * u;
            num += caudal::truth::loads::kelvin_wave_factor(eps) * u * u * catalog;
            den += catalog * catalog;
        }
    }
    num / den
}

/// Wave drag read from coasts skimming the surface (the tank's C_w = 1 with the body's axis
/// 0.2 mm under it, the depth known to the design), paired on u as the skin friction above,
/// from 1 s after the pilot stops: for about that long the tank's tail rings down, still
/// making thrust (the surge often rises after the stop) and making the surge oscillate, and
/// the wave drag, growing as u^3.6 there, reads high on that oscillation. Six draws are pooled
/// (18 coasts): the wave drag is a small part of the drag at these speeds, and the waves die out
/// as the coast slows, so three draws scatter too much.
///
/// Measured when written: the fin's heave rang down to a fifth of its swimming amplitude
/// 0.73-1.13 s after the stop (draws 5-7). Pooled over draws 5-10, 11-16 and 17-22, cut 0.75,
/// 1, 1.25 and 1.5 s after the stop: +3.1, −1.0, +2.6, −5.3 %; +1.6, +0.8, 0.0, −0.1 %;
/// −11.8, −0.5, +2.3, −8.8 % against the equivalents (1.15-1.19). Three draws pooled, cut at
/// 1 s: +1.4, −3.8, −6.0, +7.0, +8.4 % on draws 5-7 to 17-19, but at 1.25 s set 17-19 reads
/// +16 % and at 1.5 s set 11-13 −15 %. From the stop (three draws): 4-17 % high.
#[test]
fn coasts_recover_the_wave_drag_once_the_tail_has_rung_down() {
    let dir = tempfile::tempdir().unwrap();
    let draws = [5, 6, 7, 8, 9, 10];
    let depth = 0.0002;
    let nominal = coasts(&TankEffects::default(), &draws, &dir.path().join("nominal"));
    let base = calibrated_base(&nominal);
    let from_s = COAST_FROM_S + 1.0;
    // At the cut every fin has rung down to under a third of its swimming amplitude.
    for r in &nominal {
        let k = |t: f64| r.t.iter().position(|&x| x >= t).unwrap();
        let peak = |a: usize, b: usize| r.tail[3][a..b].iter().fold(0.0f64, |m, h| m.max(h.abs()));
        let (swim, after) = (
            peak(k(COAST_FROM_S - 2.0), k(COAST_FROM_S)),
            peak(k(from_s), k(from_s + 0.3)),
        );
        assert!(after < swim / 3.0, "{}: {after} against {swim}", r.name);
    }
    let cut = |r: Vec<Recording>| fit::cut_from(r, from_s, "coast").unwrap();
    let nominal_coasts = cut(nominal);
    let mut from = base.clone();
    from.drag.axial_scale = fit_on_u(&base, "drag.axial_scale", &nominal_coasts);
    from.effects.wave_drag = Some(WaveDragSpec {
        cw: 0.0,
        depth_m: depth,
    });
    let effects = TankEffects {
        wave_drag: Some((1.0, depth)),
        ..Default::default()
    };
    let wave_coasts = cut(coasts(&effects, &draws, &dir.path().join("wave")));
    let twins = fit::subtract_reference(&from, &nominal_coasts, &wave_coasts, None).unwrap();
    let fitted = fit_on_u(&from, "effects.wave_drag.cw", &twins);
    let target = wave_drag_equivalent(depth, &wave_coasts);
    eprintln!(
        "coasts' axial drag {:.3}; wave drag {fitted:.3} against the equivalent {target:.3}",
        from.drag.axial_scale
    );
    assert!((1.05..1.3).contains(&target), "{target}");
    assert!(
        (fitted / target - 1.0).abs() < 0.1,
        "wave drag {fitted} against {target}"
    );
}

/// `design` in a flume case's current and on its cable, as the lab that set them up knows them.
fn in_the_flume(design: &Design, case: &Case) -> Design {
    let mut d = design.clone();
    let [speed, dir, shear] = case.effects.ambient_current.unwrap();
    assert_eq!(shear, 0.0);
    d.effects.ambient_current = Some(CurrentSpec {
        x_m_s: speed * dir.cos(),
        y_m_s: speed * dir.sin(),
    });
    let [k, c, slack, anchor_x, attach_x] = case.effects.tether.unwrap();
    assert_eq!(slack, 0.0);
    d.effects.tether = Some(TetherSpec {
        stiffness_n_m: k,
        damping_n_s_m: c,
        anchor_x_m: anchor_x,
        attach_x_m: attach_x,
        dolly_lag_s: caudal::truth::DOLLY_LAG_S,
    });
    d
}

/// The body's cross-flow lift read in a flume (`designs/truth/flume-yawed.toml`): held on a
/// cable in a current of 0.12 m/s, the tail biased by ±6° and ±10°, the body turns slowly
/// across the current and swims in a sustained sideslip, which free swims only pass through in
/// their turns. Calibrated as the other protocols (nominal free swims, draws 5-7), the current
/// and cable then added to the design, C_Yβ is fitted paired at the equivalent x_cp from 0.5
/// against the tank's strip coefficient 3, whose equivalent is 0.98
/// (`Loads::sideslip_equivalent`), from 0, so that the twins' residual is the calibrated
/// model's (README: start the change's coefficients at 0).
///
/// Measured when written, on the case's four runs at seeds 11-16: paired 1.013, 1.010, 1.034,
/// 1.004, 0.988, 0.995 (unpaired 0.06-0.17: the base's own flume error swamps it); with the
/// large-angle law in the calibration, 0.996, 0.983, 1.041, 1.023, 0.992, 0.981. From free
/// swims it read 0.48-0.77 of the equivalent (0.76-1.01 with the large-angle law). At biases of
/// ±15° and ±25° the swimmer swings round across the tank instead (paired 0.83 and 0.91 on
/// seeds 11 and 12). The start matters through the twins' residual: from 0.5, with the
/// residual of the design at 0.5, seed 11 reads 1.294; from 0.5 with the residual of the
/// design without the effect, 1.013.
#[test]
fn a_flume_recovers_the_sideslip_lift() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/truth");
    let nominal_case = Case::load(&root.join("flume-yawed.toml")).unwrap();
    let cy = 3.0;
    let mut yawed_case = nominal_case.clone();
    yawed_case.effects.body_sideslip_lift = Some(cy);
    let base = in_the_flume(&nominal_free_swims().base, &nominal_case);
    let nominal = recordings(&nominal_case, &dir.path().join("nominal"));
    let yawed = recordings(&yawed_case, &dir.path().join("yawed"));
    let t = caudal::truth::tank(&nominal_case.design, &yawed_case.effects);
    let (target, x_cp) = t.loads.sideslip_equivalent(
        &t.chain,
        cy,
        Design::mcmastercarp().hull().lateral_area_m2(),
    );
    let mut from = base.clone();
    from.effects.body_sideslip_lift = Some(SideslipSpec {
        cy_beta: 0.0,
        x_cp_m: x_cp,
    });
    // As `caudal fit --reference` does: the starting design's residual on the twins, the
    // effect on at 0, so that it is the calibrated model's.
    let twins = fit::subtract_reference(&from, &nominal, &yawed, Some(WINDOW)).unwrap();
    let free = vec!["effects.body_sideslip_lift.cy_beta".to_string()];
    let (paired, _) = fit(&from, &free, &twins, Some(WINDOW));
    eprintln!(
        "sideslip in the flume: C_Yβ {:.3} against the equivalent {target:.3} at x_cp {x_cp:.4} m",
        paired[0]
    );
    assert!(
        (paired[0] / target - 1.0).abs() < 0.1,
        "{} against {target}",
        paired[0]
    );
}

/// The stall angle read in a slow flume (`designs/truth/flume-stall.toml`: a current of
/// 0.2 m/s, a cable of 1 N/m at O_b, beats of 0.3-0.5 Hz at 26-32°, so that the fin's angle of
/// attack passes slowly through 10-40°). Calibrated on the nominal free swims with the
/// large-angle law (draws 5-7), the current and cable then added to the design, the stall
/// angle is fitted paired from 25° (floor and lag at their defaults) against the catalog's
/// equivalent on the tank's own frames at the fit's floor (`study::equivalent`), for tank
/// angles of 10°, 15° and 20°. The readings follow the tank's angle in order, but compressed,
/// not within 10 % over the range, so the stall is not yet recovered.
///
/// Measured at the case's seed 11 and at 12 and 13: 13.55°, 15.63°, 17.83°;
/// 13.72°, 15.66°, 17.78°; 12.93°, 15.19°, 18.08°, against equivalents at the floor 0.25 of
/// 13.5°, 18.0°, 21.5°; 12.5°, 17.0°, 20.5°; 14.0°, 17.0°, 22.0° (at the best floor, 0.36:
/// 11.5-12°, 15.5-16°, 20-20.5°). With the floor free too the pairs scatter from seed to seed
/// (12.6°, 15.7°, 17.8° at seed 11; 22.1° for the tank's 10° at seed 12, 27.5° for its 20° at
/// seed 13), the floor reading 0.17-0.28 against 0.36. Why they are compressed is not found: a
/// replay reset to the recorded heading every frame compresses them too, and the reading
/// moves with the weight on yaw against sway. In a faster flume
/// (0.12 m/s, 0.8-1.2 Hz) the angles read 18.5°, 20.2°, 22.0°.
#[test]
fn a_slow_flume_reads_the_stall_angle_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/truth");
    let nominal_case = Case::load(&root.join("flume-stall.toml")).unwrap();
    let base = in_the_flume(&large_angle_base().2, &nominal_case);
    let nominal = recordings(&nominal_case, &dir.path().join("nominal"));
    let mut from = base.clone();
    from.effects.lift_stall = Some(StallSpec {
        stall_deg: 25.0,
        ..Default::default()
    });
    let key = vec!["effects.lift_stall.stall_deg".to_string()];
    let mut read = Vec::new();
    for deg in [10.0f64, 15.0, 20.0] {
        let mut case = nominal_case.clone();
        case.effects.lift_stall = Some(deg.to_radians());
        let stalled = recordings(&case, &dir.path().join(format!("stall-{deg}")));
        let twins = fit::subtract_reference(&base, &nominal, &stalled, Some(WINDOW)).unwrap();
        let (paired, _) = fit(&from, &key, &twins, Some(WINDOW));
        let frames = caudal::truth::equivalent::stall_frames(&case, 2.0).unwrap();
        let (target, ..) = caudal::study::equivalent::stall_equivalent(
            &frames,
            Some(caudal::model::caudal_fin::DEFAULT_STALL_FLOOR),
        );
        eprintln!(
            "stall in the slow flume, tank at {deg}°: {:.2}° against the equivalent {target}°",
            paired[0]
        );
        assert!(
            (paired[0] - target).abs() < 4.0,
            "{} against {target}",
            paired[0]
        );
        read.push(paired[0]);
    }
    assert!(read.windows(2).all(|w| w[1] > w[0] + 1.0), "{read:?}");
}

/// A ballast taped to the fin, which the lab weighs and places: the design carries it as a
/// point mass (`[[mass.points]]`, the total mass up by as much), and the tail's recoil mass
/// is fitted from the runs with it, paired with the nominal ones. The catalog's recoil is a
/// uniform rod along the tail, Y = −m_t·ḧ/2, N = −m_t·ḧ·(x_p/2 − L_t/3); a point mass m at
/// x_b, which moves sideways by σ·h (σ = (x_p − x_b)/L_t), recoils by Y = −m·σ·ḧ,
/// N = −m·σ·ḧ·x_b. So the rod that gives its side force is 2mσ heavier, and the rod that gives
/// its yaw moment m·σ·x_b/(x_p/2 − L_t/3) heavier; at the fin (x_b behind the rod's
/// 2L_t/3) they differ, and no one rod mass is the point's equivalent.
///
/// Measured on four pooled sets of three draws (this set first), 20 g at the fin: +0.0394,
/// +0.0386, +0.0385, +0.0398 kg (unpaired +0.036-0.038), against +0.042 by the side force and
/// +0.053 by the yaw moment: within 8 % of the first, 25-28 % below the second. Without the
/// point mass in the design, +0.009 (unpaired +0.008): the ballast's own inertia, which the
/// body then lacks, cancels most of its recoil.
#[test]
fn a_weighed_ballast_on_the_fin_reads_as_the_tails_recoil_mass() {
    let dir = tempfile::tempdir().unwrap();
    let draws = [5, 6, 7];
    let Nominal {
        runs: nominal,
        base: calibrated,
        ..
    } = nominal_free_swims();
    let tail_mass = |d: &Design| d.effects.tail_inertia.as_ref().unwrap().mass_kg;
    let m = 0.02;
    let ballasted = TankEffects {
        tail_inertia: Some(m),
        ..Default::default()
    };
    let recs = pooled(&ballasted, &draws, &dir.path().join("ballast"));
    // Where the tank puts it: on the fin's core, a quarter chord ahead of its hydrodynamic
    // centre.
    let mac = Design::planform(&calibrated.caudal_fin.fin).mac_m();
    let x_b = calibrated.caudal_fin.hc_x_m - 0.25 * mac;
    let (x_p, l_t) = (calibrated.tail.plate_x_m, calibrated.tail_length_m());
    let sigma = (x_p - x_b) / l_t;
    let by_side_force = 2.0 * m * sigma;
    let by_yaw_moment = m * sigma * x_b / (0.5 * x_p - l_t / 3.0);
    let mut from = calibrated.clone();
    from.mass.mass_kg += m;
    from.mass.points.push(PointMassSpec {
        name: "ballast".into(),
        mass_kg: m,
        position_m: [x_b, 0.0, 0.0],
    });
    let twins = fit::subtract_reference(calibrated, nominal, &recs, Some(WINDOW)).unwrap();
    let key = vec!["effects.tail_inertia.mass_kg".to_string()];
    let (paired, _) = fit(&from, &key, &twins, Some(WINDOW));
    let rise = paired[0] - tail_mass(calibrated);
    eprintln!(
        "tail mass {:.4} + {rise:.4} kg; a rod's equivalent by the side force {by_side_force:.4}, by the yaw moment {by_yaw_moment:.4}",
        tail_mass(calibrated)
    );
    assert!(
        by_yaw_moment > 1.2 * by_side_force,
        "{by_side_force} {by_yaw_moment}"
    );
    assert!(
        (rise / by_side_force - 1.0).abs() < 0.1,
        "the tail mass rose by {rise} against {by_side_force}"
    );
    assert!(rise < by_yaw_moment, "{rise} against {by_yaw_moment}");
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
    // From a time on: the frames from there, their times rebased, nothing else changed.
    let r = &recs[0];
    let later = r.since(5.0).unwrap();
    let k = r.len() - later.len();
    assert!(r.t[k] >= 5.0 - 1e-9 && r.t[k - 1] < 5.0, "{}", r.t[k]);
    assert_eq!(later.t[0], 0.0);
    assert_eq!(later.pose[0], r.pose[0][k..]);
    assert_eq!(later.vel[2], r.vel[2][k..]);
    assert_eq!(later.start, 0);
    assert!(r.since(r.t[r.len() - 1] + 1.0).is_none());
    let err = fit::subtract_reference(&Design::mcmastercarp(), &recs[..1], &recs[1..], None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&recs[1].name) && err.contains("reference"),
        "{err}"
    );
}
