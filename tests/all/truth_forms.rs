//! The catalog's forms set beside the tank's own on the tank's own runs (`caudal::truth`):
//! where a catalog coefficient fitted from the tank cannot match the tank's magnitude, these
//! say whether the form or the fit is what misses. The fixtures are simulated here.

use caudal::study::equivalent::{
    STALL_FLOORS, stall_equivalent, stall_equivalent_lagged, stall_misfit,
};
use caudal::truth::body::NQ;
use caudal::truth::equivalent::{StallFrame, stall_frames};
use caudal::truth::{Case, simulate, tank};
use std::path::Path;

/// A straight swim (10 s and 3 s of coasting) from mid-tank, with `effects` appended.
fn straight(effects: &str) -> Case {
    Case::parse(
        &format!(
            "format = \"caudal-truth/1\"\n[pilot]\nirregularity = 0.0\nheading_hold = false\n\
             {effects}\n[[run]]\nname = \"s\"\nswim_s = 10.0\ncoast_s = 3.0\n\
             start = [0.3, 0.4, 90.0]\n"
        ),
        Path::new("case.toml"),
    )
    .unwrap()
}

/// The fin's speed through still water at each frame (the tank's fin core, link 3).
fn fin_speeds(t: &caudal::truth::sim::Tank, f: &[caudal::truth::measure::TruthFrame]) -> Vec<f64> {
    f.iter()
        .map(|fr| {
            let pose = t.pose(&fr.state);
            let p = pose.point(3, t.loads.fin.xi_hc);
            let v = pose.velocity(&pose.jacobian(3, p));
            v[0].hypot(v[1])
        })
        .collect()
}

/// The catalog's one-exponential Wagner lag (`Unsteady`), driven by the tank's own
/// quasi-steady fin angle and speed frame by frame, against the tank's R.T. Jones states (its
/// own, two-exponential form) on a straight swim at Wagner's own time scale: at its best k the
/// catalog's α_e comes within a tenth of α's RMS and a fifth of the quasi-steady angle's error,
/// at a k near the 5 that fits Jones' function in the frequency domain. (Measured when
/// written: best k 5 at 0.014 rad, α 0.72 rad RMS, the quasi-steady angle off by 0.34; on
/// the gap bench's runs 0.015-0.022 rad at k = 5; the catalog's first form, a lag of the
/// whole angle, came no closer than 0.28 rad there.)
#[test]
fn the_catalogs_lag_follows_the_tanks_wagner_states() {
    let c = straight("[effects.unsteady_lift]\nscale = 1.0");
    let t = tank(&c.design, &c.effects);
    let f = simulate(&t, &c.design, &c.runs[0], &c.pilot, 30.0, 7).unwrap();
    let speed = fin_speeds(&t, &f);
    let (a, ae): (Vec<f64>, Vec<f64>) = f
        .iter()
        .map(|fr| (fr.fin_alpha[0], fr.fin_alpha[1]))
        .unzip();
    let skip = 60;
    let rms = |e: &dyn Fn(usize) -> f64| {
        ((skip..a.len()).map(|i| e(i).powi(2)).sum::<f64>() / (a.len() - skip) as f64).sqrt()
    };
    let error = |k: f64| {
        let mut d = c.design.clone();
        d.effects.unsteady_lift = Some(caudal::design::UnsteadySpec { lag_semichords: k });
        let u = d.swimmer().caudal_fin.unsteady.unwrap();
        let mut x = vec![0.0; a.len()];
        let sub = 20;
        let h = 1.0 / 30.0 / sub as f64;
        for i in 1..a.len() {
            let mut xi = x[i - 1];
            for j in 0..sub {
                let at = |s: f64| {
                    let w = (j as f64 + s) / sub as f64;
                    (
                        a[i - 1] + w * (a[i] - a[i - 1]),
                        speed[i - 1] + w * (speed[i] - speed[i - 1]),
                    )
                };
                let r = |s: f64, x: f64| {
                    let (al, sp) = at(s);
                    u.rate(al, x, sp)
                };
                let k1 = r(0.0, xi);
                let k2 = r(0.5, xi + 0.5 * h * k1);
                let k3 = r(0.5, xi + 0.5 * h * k2);
                let k4 = r(1.0, xi + h * k3);
                xi += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            x[i] = xi;
        }
        rms(&|i| caudal::model::caudal_fin::Unsteady::effective(a[i], x[i]) - ae[i])
    };
    let (best_e, best_k) = (2..=30)
        .map(|i| 0.5 * i as f64)
        .map(|k| (error(k), k))
        .min_by(|p, q| p.0.total_cmp(&q.0))
        .unwrap();
    let (alpha_rms, quasi) = (rms(&|i| a[i]), rms(&|i| a[i] - ae[i]));
    eprintln!(
        "lag: best k {best_k} at {best_e:.4} rad RMS; α {alpha_rms:.3} rad RMS, quasi-steady off by {quasi:.4}"
    );
    assert!(
        best_e < 0.1 * alpha_rms && best_e < 0.2 * quasi,
        "{best_e} {alpha_rms} {quasi}"
    );
    assert!((3.0..=8.0).contains(&best_k), "{best_k}");
}

/// Lighthill's reaction at the peduncle's trailing edge depends on how fast that edge slips
/// sideways through the water, w. The tank's peduncle is a passive link that the water and its
/// springs align with its own path, and the body's recoil there runs against the tail's heave,
/// so its edge barely slips. The catalog's `body_reactive_thrust` counts the body's sway and
/// yaw at the edge in w (Lighthill's h is the displacement from the mean path); without them,
/// as its first forms had it, its w is about the fin's heave rate, and its thrust is many times
/// the tank's. (Measured when written, on this swim: the catalog's w 0.013 m/s RMS against the
/// tank's 0.0062, the tank's mean thrust 0.40 of the catalog's at scale 1; without the recoil
/// 0.106 m/s and 0.012. The remaining gap is the edge's place and slope: the tank's is the
/// peduncle link's own end, the catalog's the straight tail's at the fin.)
#[test]
fn the_trailing_edge_slips_little_once_the_recoil_counts() {
    let h = 0.02;
    let c = straight(&format!("[effects.body_reactive_thrust]\nheight_m = {h}"));
    let t = tank(&c.design, &c.effects);
    let f = simulate(&t, &c.design, &c.runs[0], &c.pilot, 30.0, 7).unwrap();
    let mut d = c.design.clone();
    d.effects.body_reactive_thrust = Some(caudal::design::ReactiveSpec {
        height_m: h,
        scale: 1.0,
    });
    let cat = d.swimmer().effects().body_reactive_thrust.unwrap();
    let lt = cat.tail_length_m;
    let (mut x_tank, mut x_cat, mut x_bare) = (0.0, 0.0, 0.0);
    let (mut w_tank2, mut w_cat2, mut w_bare2) = (0.0, 0.0, 0.0);
    // The swim only (10 s), from 2 s on.
    for i in 60..300 {
        let s = &f[i].state;
        let pose = t.pose(s);
        let (p, force) = t.loads.trailing_edge_reaction(&t.chain, &pose).unwrap();
        let (cs, sn) = (s[2].cos(), s[2].sin());
        x_tank += cs * force[0] + sn * force[1];
        let w = pose.to_link(2, pose.velocity(&pose.jacobian(2, p)))[1];
        let u = cs * s[NQ] + sn * s[NQ + 1];
        let v = -sn * s[NQ] + cs * s[NQ + 1];
        let (hh, hd) = (f[i].tail[3], (f[i + 1].tail[3] - f[i - 1].tail[3]) * 15.0);
        x_cat += cat.load(u, v, s[NQ + 2], hh, hd)[0];
        x_bare += cat.load(u, 0.0, 0.0, hh, hd)[0];
        let w_cat = v + cat.fin_x_m * s[NQ + 2] + hd + u * hh / lt;
        let w_bare = hd + u * hh / lt;
        w_tank2 += w * w;
        w_cat2 += w_cat * w_cat;
        w_bare2 += w_bare * w_bare;
    }
    let rms = |x: f64| (x / 240.0).sqrt();
    let (ratio, bare) = (x_tank / x_cat, x_tank / x_bare);
    eprintln!(
        "slip RMS: tank {:.4}, catalog {:.4}, without the recoil {:.4} m/s; the tank's mean \
         thrust {ratio:.3} of the catalog's, {bare:.3} of the one without the recoil",
        rms(w_tank2),
        rms(w_cat2),
        rms(w_bare2)
    );
    assert!(x_cat > 0.0 && (0.25..=1.0).contains(&ratio), "{ratio}");
    assert!(rms(w_cat2) < 3.0 * rms(w_tank2), "{w_cat2} {w_tank2}");
    assert!(
        bare.abs() < 0.05 && rms(w_bare2) > 5.0 * rms(w_tank2),
        "{bare}"
    );
}

/// The catalog's tail terms (`tail_inertia`, `peduncle_drag`, `body_reactive_thrust`) take
/// the tail's lateral motion as growing linearly from the pivot to the fin's heave. Relative to
/// the body's own rigid motion (v + x·r at each station), the tank's compliant tail moves so
/// too: at each of the catalog's peduncle stations its lateral velocity follows s_i·ḣ of the
/// tracked fin. And set beside the tank's own peduncle drag on the same frames, the catalog's
/// form, each station of the straight tail pushed normal to its axis by the cross-flow normal
/// to it, follows the tank's surge force, side force and yaw moment, and like the tank's gives
/// a mean thrust over the swim; its second form, the whole cross-flow −Σk|w|w along the body's
/// y (w = v + x r + s ḣ), had no surge force, and its first, the increment over the rigid hull
/// −Σk(|w|w − |w⁰|w⁰), runs against the tank. (On these frames: the stations' correlation
/// 0.95-1.00; this form at 0.91, 0.99 and 0.98 in X, Y and N, least-squares C_d 1.83, 1.78 and
/// 1.65 for the tank's 1.9, mean X 6.1e-5 N at 1.9 against the tank's 1.55e-4; the
/// cross-flow-only form at 0.97 and 0.95 in Y and N, C_d 1.60 and 1.45; the increment at −0.99
/// and −0.99, C_d −0.29 and −0.20. The plate end's velocity must include the yaw's r·x, or the
/// body's recoil reads as the plate swinging against the fin.)
#[test]
fn the_catalogs_peduncle_drag_follows_the_tanks() {
    let h = 0.02;
    let c = straight(&format!("[effects.peduncle_drag]\nheight_m = {h}"));
    let (t_on, t_off) = (
        tank(&c.design, &c.effects),
        tank(&c.design, &Default::default()),
    );
    let f = simulate(&t_on, &c.design, &c.runs[0], &c.pilot, 30.0, 7).unwrap();
    let mut d = c.design.clone();
    d.effects.peduncle_drag = Some(caudal::design::PeduncleSpec {
        cd: 1.0,
        height_m: h,
    });
    let cat = d.swimmer().effects().peduncle_drag.unwrap();
    let frames = 60..300;
    let lateral = |s: &[f64], v: [f64; 2]| -s[2].sin() * v[0] + s[2].cos() * v[1];
    let hd = |i: usize| (f[i + 1].tail[3] - f[i - 1].tail[3]) * 15.0;
    // Each station's lateral velocity relative to the rigid body's, on the tank's chain.
    let xp = c.design.tail.plate_x_m;
    for (j, &x) in cat.x.iter().enumerate() {
        let (mut link, mut arc) = (1, xp - x);
        while link < 3 && arc > -t_on.chain.links[link].next_joint_xi {
            arc += t_on.chain.links[link].next_joint_xi;
            link += 1;
        }
        let (mut tc, mut t2, mut c2) = (0.0, 0.0, 0.0);
        for i in frames.clone() {
            let s = &f[i].state;
            let pose = t_on.pose(s);
            let p = pose.point(link, -arc);
            let tail = lateral(s, pose.velocity(&pose.jacobian(link, p)))
                - lateral(s, [s[NQ], s[NQ + 1]])
                - s[NQ + 2] * x;
            let model = cat.s[j] * hd(i);
            tc += tail * model;
            t2 += tail * tail;
            c2 += model * model;
        }
        let r = tc / (t2 * c2).sqrt();
        eprintln!("station {j} at x = {x:.4} m (tank link {link}): correlation {r:.3}");
        assert!(r > 0.9, "station {j}: {r}");
    }
    // The forces: the tank's (with the drag less without, on the same state) against the
    // catalog's form, its second (the whole cross-flow along the body's y, no axial force) and
    // its first (the increment over the rigid hull), at C_d = 1.
    let mut sums = [[0.0; 3]; 7];
    let (mut tank_x, mut cat_x) = (0.0, 0.0);
    for i in frames.clone() {
        let s = &f[i].state;
        let aux = t_on.aux(s);
        let (q1, q0) = (
            t_on.loads.generalised(&t_on.chain, &t_on.pose(s), &aux).0,
            t_off
                .loads
                .generalised(&t_off.chain, &t_off.pose(s), &aux)
                .0,
        );
        let (cs, sn) = (s[2].cos(), s[2].sin());
        let tank = [
            cs * (q1[0] - q0[0]) + sn * (q1[1] - q0[1]),
            lateral(s, [q1[0] - q0[0], q1[1] - q0[1]]),
            q1[2] - q0[2],
        ];
        let u = cs * s[NQ] + sn * s[NQ + 1];
        let (v, r) = (lateral(s, [s[NQ], s[NQ + 1]]), s[NQ + 2]);
        let now = cat.load(u, v, r, f[i].tail[3], hd(i));
        // The earlier forms: no inclination (h = 0 in the form), the increment less a still tail.
        let second = cat.load(u, v, r, 0.0, hd(i));
        let still = cat.load(u, v, r, 0.0, 0.0);
        tank_x += tank[0];
        cat_x += now[0];
        for (k, (t, m)) in [
            (tank[0], now[0]),
            (tank[1], now[1]),
            (tank[2], now[2]),
            (tank[1], second[1]),
            (tank[2], second[2]),
            (tank[1], second[1] - still[1]),
            (tank[2], second[2] - still[2]),
        ]
        .into_iter()
        .enumerate()
        {
            sums[k][0] += t * m;
            sums[k][1] += t * t;
            sums[k][2] += m * m;
        }
    }
    let stat = |k: usize| {
        let [tm, tt, mm] = sums[k];
        (tm / (tt * mm).sqrt(), tm / mm)
    };
    let names = [
        "X",
        "Y",
        "N",
        "second form Y",
        "second form N",
        "first form Y",
        "first form N",
    ];
    for (k, name) in names.iter().enumerate() {
        let (r, cd) = stat(k);
        eprintln!("{name}: correlation {r:.3}, least-squares C_d {cd:.3} (the tank's 1.9)");
    }
    let n = frames.len() as f64;
    eprintln!(
        "mean X: tank {:.3e} N, catalog at 1.9 {:.3e} N",
        tank_x / n,
        1.9 * cat_x / n
    );
    for (k, name) in names.iter().enumerate().take(3) {
        let (r, cd) = stat(k);
        assert!(r > 0.85 && (1.5..=2.2).contains(&cd), "{name}: {r} {cd}");
    }
    // Both push the body forward over the swim: a resistive thrust.
    assert!(tank_x > 0.0 && cat_x > 0.0, "{tank_x} {cat_x}");
    for (k, name) in names.iter().enumerate().skip(5) {
        let (r, cd) = stat(k);
        assert!(r < -0.5 && cd < 0.0, "{name}: {r} {cd}");
    }
}

/// A flume: the swimmer held on a cable at O_b across a uniform current of `speed` (m/s) along
/// the tank's x, heading into it, with `effects` appended (`designs/truth/flume.toml`), one
/// 12 s swim at `freq` Hz and `amp`°.
fn flume(speed: f64, freq: f64, amp: f64, effects: &str) -> Case {
    Case::parse(
        &format!(
            "format = \"caudal-truth/1\"\n[pilot]\nirregularity = 0.0\nheading_hold = false\n\
             [effects.ambient_current]\nspeed_m_s = {speed}\ndirection_deg = 0.0\nshear = 0.0\n\
             [effects.tether]\nstiffness_n_m = 0.3\ndamping_n_s_m = 0.05\nslack_m = 0.0\n\
             anchor_x_m = 0.3\nattach_x_m = 0.0\n{effects}\n[[run]]\nname = \"f\"\n\
             swim_s = 12.0\ncoast_s = 0.0\nfreq_hz = {freq}\namp_deg = {amp}\n\
             start = [0.3, 1.3, 180.0]\n"
        ),
        Path::new("case.toml"),
    )
    .unwrap()
}

/// The catalog's stall set beside the tank's on the tank's own frames. Swimming free, this
/// slow swimmer's fin moves across its path as a paddle: its angle of attack is past 50° on
/// most frames, and nearly all that the tank's stall changes in its loads comes from there,
/// where any stall angle up to 40° has stalled the catalog's fin too, so the free swims do not
/// carry the angle (the paired fits read the bound). Held in a
/// flume's current at slow beats the fin meets the flow below 50° and passes through the
/// stall, and the catalog's form follows the tank's: its separated share, lagging the default
/// 3 semichords as Beddoes' separation point does in the tank, leaves a misfit of under 1 %
/// of the stall's change, at a stall angle within 2.5° of the tank's.
///
/// Measured when written (tank stalled at 20°, free swim of 10 s and a 3 s coast): 67 % of
/// the frames past 50°, 97 % of the stall's squared change there, misfit 0.0001-0.0011 at
/// every angle from 10° to 40°. In the flume at 0.12 m/s and 0.3 Hz, 25°, best angle (floor)
/// and misfit for tank angles 10°, 15°, 20°: 12.0° (0.36) 0.0009, 16.0° (0.36) 0.0026, 19.0°
/// (0.45) 0.0035; lagged only 0.5 semichords, 0.008-0.026 at 13-20°.
/// The catalog's first form (a blend of the whole coefficient to a flat plate at once) left
/// 0.2-0.6 and read 4-12° high.
#[test]
fn the_catalogs_stall_follows_the_tanks_in_a_flume_and_free_swims_do_not_carry_it() {
    let stall = |deg: f64| format!("[effects.lift_stall]\nstall_deg = {deg}");
    let free = stall_frames(&straight(&stall(20.0)), 2.0)
        .unwrap()
        .remove(0);
    let past: Vec<&StallFrame> = free
        .iter()
        .filter(|f| f.alpha > 50f64.to_radians())
        .collect();
    let share_frames = past.len() as f64 / free.len() as f64;
    let change = |f: &StallFrame| f.d_lift.powi(2) + f.d_drag.powi(2);
    let share_change =
        past.iter().map(|f| change(f)).sum::<f64>() / free.iter().map(change).sum::<f64>();
    let angles = [10.0, 20.0, 30.0, 40.0];
    let free = [free];
    let misfit = angles.map(|a| stall_misfit(&free, a, 0.36, 3.0));
    eprintln!(
        "free swim: {share_frames:.3} of the frames past 50°, {share_change:.3} of the stall's \
         change; misfit at {angles:?}: {misfit:.4?}"
    );
    assert!(
        share_frames > 0.6 && share_change > 0.9,
        "{share_frames} {share_change}"
    );
    // Every angle fits the free swim as well as any other: it does not carry the angle.
    assert!(misfit.iter().all(|&m| m < 0.005), "{misfit:?}");
    for deg in [10.0, 15.0, 20.0] {
        let held = stall_frames(&flume(0.12, 0.3, 25.0, &stall(deg)), 2.0).unwrap();
        let peak = held[0]
            .iter()
            .map(|f| f.alpha)
            .fold(0.0, f64::max)
            .to_degrees();
        let (best, floor, m) = stall_equivalent(&held, None);
        let (best0, _, m0) = stall_equivalent_lagged(&held, &STALL_FLOORS, 0.5);
        eprintln!(
            "flume, tank at {deg}°: peak |α| {peak:.1}°; lagged 3: {best}° (floor {floor}) \
             misfit {m:.4}; lagged 0.5: {best0}° misfit {m0:.4}"
        );
        assert!(m < 0.01, "{deg}: {m}");
        assert!((best - deg).abs() <= 2.5, "{deg}: {best}");
        assert!(m0 > 2.0 * m, "{deg}: the lag matters ({m0} {m})");
    }
}

/// The model's angle of attack, read from a recording's tracked fin and body, against the
/// tank's at its fin's hydrodynamic centre on the same straight swim. The tank's fin core
/// swings on its links, so its centre moves along the body as well as across it. The
/// thesis' line (eq. 3.46, a fixed x_T) leaves that surge out, and its α follows the tank's
/// less closely than with `caudal_fin.arc`, which adds it. (Measured when written, frame by
/// frame, the two angles' signs opposite by convention: correlation 0.905 on the line and 0.986
/// on the arc on the `kutta_fin` tank, 0.721 and 0.989 on the default; the model's RMS 0.87 and
/// 0.95 of the tank's 0.374 rad on `kutta_fin`.)
#[test]
fn on_its_arc_the_models_fin_meets_the_flow_as_the_tanks_does() {
    use caudal::design::Design;
    use caudal::ident::replay::{self, Drive};
    use caudal::model::swimmer::Mode;
    for kutta in [true, false] {
        let case = Case::parse(
            &format!(
                "format = \"caudal-truth/1\"\nseed = 3\n[pilot]\nirregularity = 0.0\n\
                 heading_hold = false\n[tank]\nkutta_fin = {kutta}\n[[run]]\nname = \"s\"\n\
                 swim_s = 12.0\ncoast_s = 0.0\nstart = [0.3, 0.4, 90.0]\n"
            ),
            Path::new("case.toml"),
        )
        .unwrap();
        let t = tank(&case.design, &case.effects);
        let frames = simulate(
            &t,
            &case.design,
            &case.runs[0],
            &case.pilot,
            30.0,
            case.seed,
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        for (p, bytes) in caudal::truth::generate(&case, case.seed).unwrap() {
            let p = dir.path().join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        let rec = caudal::ident::fit::recordings(dir.path())
            .unwrap()
            .remove(0)
            .0;
        assert_eq!(rec.len(), frames.len());
        let first = 60.max(rec.start);
        let ks: Vec<usize> = (first..rec.len() - 10).collect();
        let tank_alpha: Vec<f64> = ks.iter().map(|&k| frames[k].fin_alpha[0]).collect();
        let read = |arc: bool| {
            let mut d = Design::mcmastercarp();
            d.caudal_fin.arc = arc;
            let (sw, inputs) =
                replay::prepare_held(&d.swimmer(), &rec, Drive::Fin, replay::FinStations::of(&d))
                    .unwrap();
            let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let model: Vec<f64> = ks
                .iter()
                .map(|&k| {
                    let s = replay::initial_state_at(&rec, &inputs, k);
                    sw.loads(&s, &inputs[k], Mode::Planar, &id).fin.alpha
                })
                .collect();
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let corr = -dot(&model, &tank_alpha)
                / (dot(&model, &model) * dot(&tank_alpha, &tank_alpha)).sqrt();
            let rms_ratio = (dot(&model, &model) / dot(&tank_alpha, &tank_alpha)).sqrt();
            (corr, rms_ratio)
        };
        let (line, arc) = (read(false), read(true));
        eprintln!(
            "kutta_fin {kutta}: (correlation, RMS ratio) on the line {line:?}, on the arc {arc:?}"
        );
        assert!(arc.0 > 0.97, "{arc:?}");
        assert!(line.0 < arc.0 - 0.05, "{line:?} against {arc:?}");
        if kutta {
            assert!((arc.1 - 1.0).abs() < 0.1, "{arc:?}");
        }
    }
}
