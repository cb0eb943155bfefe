//! `caudal truth`, the tank: its mechanics against conservation laws, its pilot and rig against
//! their definitions, each effect against the direction of its physics, and its recordings
//! against what caudal's own tracker recovers from them.

use caudal::truth::body::{NQ, Pose};
use caudal::truth::{Case, generate, simulate, tank};
use std::path::Path;

fn case(text: &str) -> Case {
    Case::parse(text, Path::new("case.toml")).unwrap()
}

const HEAD: &str = "format = \"caudal-truth/1\"\n";

/// A straight swim (10 s and 3 s of coasting) from mid-tank, with `effects` appended.
fn straight(effects: &str) -> Case {
    case(&format!(
        "{HEAD}[pilot]\nirregularity = 0.0\nheading_hold = false\n{effects}\n\
         [[run]]\nname = \"s\"\nswim_s = 10.0\ncoast_s = 3.0\nstart = [0.3, 0.4, 90.0]\n"
    ))
}

fn frames(c: &Case) -> Vec<caudal::truth::measure::TruthFrame> {
    let t = tank(&c.design, &c.effects);
    simulate(&t, &c.design, &c.runs[0], &c.pilot, 30.0, 7).unwrap()
}

#[test]
fn the_same_case_and_seed_give_the_same_bytes() {
    let c = straight("");
    let a = generate(&c, 3).unwrap();
    let b = generate(&c, 3).unwrap();
    assert_eq!(a, b);
    let other = generate(&c, 4).unwrap();
    assert_ne!(a["s/kinematics.csv"], other["s/kinematics.csv"]);
    assert!(a.contains_key("s/run.toml") && a.contains_key("s/markers.csv"));
}

/// Energy and linear impulse of the links and their water, with every dissipation and drive
/// removed: only the chain's inertia, its added mass (Kirchhoff's terms) and the joints'
/// equilibrium springs. Both are conserved by the exact equations; RK4 at 0.25 ms drifts
/// by its truncation error only. The fin plate's added mass has its Kirchhoff terms here
/// (`Link::plate` zero, as it is unless `[tank] kutta_fin`): without them the added mass
/// does not conserve the water's energy.
#[test]
fn the_free_chain_conserves_energy_and_impulse() {
    let c = straight("");
    let mut t = tank(&c.design, &c.effects);
    t.chain.links[3].plate = [0.0; 4];
    let springs = [t.joints[0].k_inf, t.joints[1].k_inf];
    let rate = |x: &[f64; 2 * NQ]| -> [f64; 2 * NQ] {
        let (q, qd): ([f64; NQ], [f64; NQ]) = (
            std::array::from_fn(|i| x[i]),
            std::array::from_fn(|i| x[NQ + i]),
        );
        let pose = Pose::new(&t.chain, &q, &qd);
        let mut f = [0.0; NQ];
        f[4] = -springs[0] * q[4];
        f[5] = -springs[1] * q[5];
        let qdd = t.chain.accelerations(&pose, &f, [0.0; 2]).unwrap();
        std::array::from_fn(|i| if i < NQ { qd[i] } else { qdd[i - NQ] })
    };
    let energy = |x: &[f64; 2 * NQ]| {
        let mut s = t.rest(0.0, 0.0, 0.0);
        s[..2 * NQ].copy_from_slice(x);
        // Rotor spinning with φ1: the tank's kinetic energy includes it.
        t.kinetic_energy(&s) + 0.5 * (springs[0] * x[4] * x[4] + springs[1] * x[5] * x[5])
    };
    let impulse = |x: &[f64; 2 * NQ]| {
        let (q, qd): ([f64; NQ], [f64; NQ]) = (
            std::array::from_fn(|i| x[i]),
            std::array::from_fn(|i| x[NQ + i]),
        );
        let pose = Pose::new(&t.chain, &q, &qd);
        let mut p = [0.0; 2];
        for (k, l) in t.chain.links.iter().enumerate() {
            let g = pose.point(k, l.xi_g);
            let v = pose.to_link(k, pose.velocity(&pose.jacobian(k, g)));
            let w = pose.beta_dot[k];
            let [m11, m22, m26, _] = l.added;
            let lin = [(l.mass + m11) * v[0], (l.mass + m22) * v[1] + m26 * w];
            let i = pose.out_of_link(k, lin);
            p[0] += i[0];
            p[1] += i[1];
        }
        p
    };
    let mut x = [0.0; 2 * NQ];
    x[2] = 0.3;
    x[3] = 0.2;
    x[4] = -0.3;
    x[5] = 0.4;
    x[NQ] = 0.05;
    x[NQ + 1] = -0.02;
    x[NQ + 2] = 0.4;
    x[NQ + 3] = 2.0;
    x[NQ + 4] = -3.0;
    x[NQ + 5] = 1.0;
    let (e0, p0) = (energy(&x), impulse(&x));
    let dt: f64 = std::env::var("DT")
        .map(|v| v.parse().unwrap())
        .unwrap_or(2.5e-4);
    for _ in 0..(2.0 / dt) as usize {
        let add = |a: &[f64; 2 * NQ], k: &[f64; 2 * NQ], h: f64| -> [f64; 2 * NQ] {
            std::array::from_fn(|i| a[i] + h * k[i])
        };
        let k1 = rate(&x);
        let k2 = rate(&add(&x, &k1, 0.5 * dt));
        let k3 = rate(&add(&x, &k2, 0.5 * dt));
        let k4 = rate(&add(&x, &k3, dt));
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    let (e1, p1) = (energy(&x), impulse(&x));
    assert!((e1 / e0 - 1.0).abs() < 1e-6, "energy {e0} -> {e1}");
    let scale = p0[0].hypot(p0[1]);
    assert!(
        (p1[0] - p0[0]).hypot(p1[1] - p0[1]) < 1e-6 * scale,
        "impulse {p0:?} -> {p1:?}"
    );
    // It moved: the joints swung and the body recoiled.
    assert!((x[4] + 0.3).abs() > 0.05 && (x[2] - 0.3).abs() > 1e-3);
}

#[test]
fn it_swims_forward_and_a_positive_bias_turns_it_to_port() {
    let f = frames(&straight(""));
    let (first, last) = (&f[0], f.last().unwrap());
    let ahead = last.pose()[1] - first.pose()[1];
    assert!(ahead > 0.3, "swam {ahead} m along its heading in 13 s");
    assert!((last.pose()[0] - first.pose()[0]).abs() < 0.1 * ahead);
    // The tail plate follows the stick; the compliant fin swings further than the plate.
    let amp = |v: &dyn Fn(&caudal::truth::measure::TruthFrame) -> f64| {
        f[60..300].iter().map(|x| v(x).abs()).fold(0.0f64, f64::max)
    };
    let plate = amp(&|x| x.joints()[0]);
    let fin = amp(&|x| x.tail[2]);
    assert!(
        (plate - 17f64.to_radians()).abs() < 0.1 * 17f64.to_radians(),
        "plate {plate}"
    );
    assert!(fin > plate, "θ_CF {fin} against the plate's {plate}");
    // Coasting: the tail comes to rest and the swimmer slows.
    let speed = |k: usize| (f[k + 15].pose()[1] - f[k - 15].pose()[1]) / 1.0;
    assert!(speed(f.len() - 16) < speed(300));
    let turn = case(&format!(
        "{HEAD}[[run]]\nkind = \"turn\"\nswim_s = 8.0\ncoast_s = 1.0\nbias_deg = 40.0\nturn_at_s = 2.0\nturn_deg = 90.0\nstart = [0.2, 0.4, 90.0]\n"
    ));
    let f = frames(&turn);
    let psi = f.last().unwrap().pose()[2];
    assert!(psi < 90f64.to_radians() - 0.7, "ψ ended at {psi} rad");
}

/// Mean speed along i y over the swim (m/s), the yaw's oscillation (rad) and the mean x (m).
fn metrics(f: &[caudal::truth::measure::TruthFrame]) -> (f64, f64, f64) {
    let (a, b) = (90, 300);
    // Progress along the heading, i y.
    let dist = f[b].pose()[1] - f[a].pose()[1];
    let psi: Vec<f64> = f[a..b].iter().map(|x| x.pose()[2]).collect();
    let mean = psi.iter().sum::<f64>() / psi.len() as f64;
    let yaw = (psi.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / psi.len() as f64).sqrt();
    let x = f[a..].iter().map(|x| x.pose()[0]).sum::<f64>() / (f.len() - a) as f64;
    (dist / ((b - a) as f64 / 30.0), yaw, x)
}

#[test]
fn each_effect_moves_the_swimmer_the_way_its_physics_says() {
    let (u0, yaw0, x0) = metrics(&frames(&straight("")));
    let with = |e: &str| metrics(&frames(&straight(e)));
    let slower = |name: &str, e: &str| {
        let (u, _, _) = with(e);
        assert!(u < 0.97 * u0, "{name}: {u} m/s against {u0} m/s without it");
    };
    slower("skin_friction", "[effects.skin_friction]\nscale = 2.0");
    // Wave drag only where the waves reach the body: they die out with depth over u²/g, at
    // this swim's 2.5 cm/s 0.06 mm, so the body's axis must sit within a fraction of a
    // millimetre of the surface (0.2 mm: 5 % slower; at 2 mm no change).
    let (u, _, _) = with("[effects.wave_drag]\ncw = 10.0\ndepth_m = 0.0002");
    let (deep, _, _) = with("[effects.wave_drag]\ncw = 10.0\ndepth_m = 0.002");
    eprintln!("wave drag: {u0:.5} m/s, {u:.5} at 0.2 mm, {deep:.5} at 2 mm");
    assert!(
        u < 0.99 * u0 && deep > u && (deep - u0).abs() < 1e-4 * u0,
        "{u} {deep} {u0}"
    );
    slower("lift_stall", "[effects.lift_stall]\nstall_deg = 6.0");
    // The circulation lags the angle of attack: the effective angle swings less than the
    // quasi-steady one, and behind it (Wagner; at the tail beat's reduced frequency
    // k = πfc/U > 1 the attenuation is strong).
    let f = frames(&straight("[effects.unsteady_lift]\nscale = 1.0"));
    let rms = |i: usize| {
        let a: Vec<f64> = f[90..300].iter().map(|x| x.fin_alpha[i]).collect();
        (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt()
    };
    assert!(
        rms(1) < 0.8 * rms(0),
        "α_e rms {} against α's {}",
        rms(1),
        rms(0)
    );
    let lag = |shift: usize| -> f64 {
        f[90..300]
            .iter()
            .zip(&f[90 + shift..300 + shift])
            .map(|(a, b)| a.fin_alpha[0] * b.fin_alpha[1])
            .sum()
    };
    assert!(lag(2) > lag(0), "α_e does not lag α");
    // A tether to a dolly line at i x = 0.45 pulls the swimmer across the tank towards it.
    let (_, _, x) = with("[effects.tether]\nstiffness_n_m = 0.5\nslack_m = 0.0\nanchor_x_m = 0.45");
    assert!(x > x0 + 0.02, "tether: mean x {x} against {x0}");
    // A ballast on the fin makes its recoil larger: the head yaws more.
    let (_, yaw, _) = with("[effects.tail_inertia]\nmass_kg = 0.02");
    assert!(yaw > 1.05 * yaw0, "tail_inertia: yaw {yaw} against {yaw0}");
    // Cross-flow lift and the peduncle's drag resist the body's lateral motion: less yaw.
    let (_, yaw, _) = with("[effects.body_sideslip_lift]\ncy = 5.0");
    assert!(
        yaw < 0.99 * yaw0,
        "body_sideslip_lift: yaw {yaw} against {yaw0}"
    );
    // (The peduncle's drag also speeds this swimmer up, 0.029 against 0.025 m/s when this
    // was written: Taylor's (1952) resistive thrust of a segment swept faster than it advances.)
    let (_, yaw, _) = with("[effects.peduncle_drag]\nheight_m = 0.03");
    assert!(yaw < 0.99 * yaw0, "peduncle_drag: yaw {yaw} against {yaw0}");
    // A deeper peduncle sheds lateral momentum at its trailing edge: Lighthill's reactive
    // thrust, ½·m·⟨w²⟩ along the tangent, speeds the swimmer up.
    let (u, _, _) = with("[effects.body_reactive_thrust]\nheight_m = 0.03");
    assert!(
        u > 1.03 * u0,
        "body_reactive_thrust: {u} m/s against {u0} m/s"
    );
}

/// In a uniform current, a swimmer that starts at rest relative to the water follows its
/// still-water path carried along by V·t (Galilean invariance of the water-relative loads and
/// of Kirchhoff's terms in a moving fluid).
#[test]
fn a_uniform_current_carries_the_still_water_swim_along() {
    let still = straight("");
    let moving =
        straight("[effects.ambient_current]\nspeed_m_s = 0.03\ndirection_deg = -60.0\nshear = 0.0");
    let v = [
        0.03 * (-60f64).to_radians().cos(),
        0.03 * (-60f64).to_radians().sin(),
    ];
    let stick = caudal::truth::sim::Stick {
        freq_hz: 0.85,
        amp_rad: 0.3,
        bias_rad: 0.05,
    };
    let run = |c: &Case, v: [f64; 2]| {
        let t = tank(&c.design, &c.effects);
        let mut s = t.rest(0.3, 0.4, 1.2);
        s[NQ] = v[0];
        s[NQ + 1] = v[1];
        let dt = 1.0 / 900.0;
        for _ in 0..2700 {
            let set = caudal::truth::sim::Tank::setpoint(&s, &stick);
            s = t.step(&s, set, &stick, dt).unwrap();
        }
        s
    };
    let (a, b) = (run(&still, [0.0; 2]), run(&moving, v));
    let travelled = (a[0] - 0.3).hypot(a[1] - 0.4);
    assert!(travelled > 0.005, "the still-water swim went {travelled} m");
    for i in 0..2 {
        assert!(
            (b[i] - v[i] * 3.0 - a[i]).abs() < 1e-9,
            "coordinate {i}: {} against {}",
            b[i] - v[i] * 3.0,
            a[i]
        );
    }
    assert!((a[2] - b[2]).abs() < 1e-9 && (a[3] - b[3]).abs() < 1e-9);
}

#[test]
fn the_rig_records_what_the_tracker_recovers() {
    let c = case(&format!(
        "{HEAD}frames = true\n[[run]]\nname = \"r\"\nswim_s = 2.0\ncoast_s = 0.5\nstart = [0.3, 0.4, 90.0]\n"
    ));
    let files = generate(&c, 5).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in &files {
        let p = dir.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    let run = caudal::io::run::Run::load(&dir.path().join("r")).unwrap();
    let pngs = files.keys().filter(|k| k.ends_with(".png")).count();
    let dropped = run
        .kinematics
        .column("x_m")
        .unwrap()
        .iter()
        .filter(|v| v.is_nan())
        .count();
    assert_eq!(
        pngs + dropped,
        run.kinematics.len(),
        "one PNG per recorded frame"
    );
    for from_frames in [false, true] {
        let out = caudal::track::track_run(&dir.path().join("r"), from_frames, &Default::default())
            .unwrap();
        let k = &out.kinematics;
        let rms = |c: &str, offset: f64| {
            let (a, b) = (run.kinematics.column(c).unwrap(), k.column(c).unwrap());
            let d: Vec<f64> = a
                .iter()
                .zip(b)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| x - y - offset)
                .collect();
            (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
        };
        // y is known to the tracker only up to the LEDs' spacing.
        let dy = {
            let (a, b) = (
                run.kinematics.column("y_m").unwrap(),
                k.column("y_m").unwrap(),
            );
            let d = a[0] - b[0];
            (d / 0.1).round() * 0.1
        };
        assert!(
            rms("x_m", 0.0) < 1e-3,
            "x rms {} (frames: {from_frames})",
            rms("x_m", 0.0)
        );
        assert!(rms("y_m", dy) < 1e-3, "y rms {}", rms("y_m", dy));
        assert!(rms("psi_rad", 0.0) < 0.02, "ψ rms {}", rms("psi_rad", 0.0));
        assert!(
            rms("theta_cf_rad", 0.0) < 0.04,
            "θ_CF rms {}",
            rms("theta_cf_rad", 0.0)
        );
    }
}

#[test]
fn the_pilot_is_late_quantised_and_lets_go_on_time() {
    let c = case(&format!(
        "{HEAD}[[run]]\nkind = \"turn\"\nswim_s = 6.0\ncoast_s = 1.0\nbias_deg = 30.0\nturn_at_s = 2.0\nstart = [0.2, 0.4, 90.0]\n"
    ));
    let f = frames(&c);
    for x in &f {
        for (v, q) in x.stick.iter().zip([0.005, 0.0025, 0.0025]) {
            assert!(
                ((v / q).round() * q - v).abs() < 1e-9,
                "{v} is not a multiple of {q}"
            );
        }
    }
    let first_bias = f
        .iter()
        .find(|x| x.stick[2] > 0.1)
        .expect("the pilot turned");
    assert!(
        first_bias.t > 2.0 + 0.05,
        "bias at {} s, before a reaction",
        first_bias.t
    );
    // Coasting from 6 s: the amplitude falls at the stick's rate from then on, to zero.
    let after: Vec<f64> = f
        .iter()
        .filter(|x| x.t >= 6.0)
        .map(|x| x.stick[1])
        .collect();
    assert!(after.windows(2).all(|w| w[1] <= w[0]), "{after:?}");
    assert_eq!(*after.last().unwrap(), 0.0);
}

/// `[tank] tail_stiffness_scale` scales the silicone joints: the servo drives the tail plate as
/// before, and once the joints are stiff enough that their own dynamics and the fin's changed
/// pitch no longer matter, their deflections follow the spring law, M/k, so ten times the
/// stiffness gives a tenth of the deflection. (Measured when written, straight swim, RMS after
/// 2 s: the tail plate 0.208 rad at every scale; the peduncle joint 0.263, 0.0153 and 0.00150
/// rad and the fin root 0.0303, 0.00170 and 0.00017 rad at scales 1, 10 and 100. At 0.3-3
/// the default's joints are near their resonance and the ratios are not the spring law's.)
#[test]
fn a_stiffer_tail_bends_as_the_spring_law_says() {
    let rms = |scale: f64| {
        let c = case(&format!(
            "{HEAD}[pilot]\nirregularity = 0.0\nheading_hold = false\n\
             [tank]\ntail_stiffness_scale = {scale}\n\
             [[run]]\nname = \"s\"\nswim_s = 8.0\ncoast_s = 0.0\nstart = [0.3, 0.4, 90.0]\n"
        ));
        let t = tank(&c.design, &c.effects);
        let f = simulate(&t, &c.design, &c.runs[0], &c.pilot, 30.0, 7).unwrap();
        let after = &f[60..];
        let joint = |i: usize| {
            (after.iter().map(|x| x.joints()[i].powi(2)).sum::<f64>() / after.len() as f64).sqrt()
        };
        [joint(0), joint(1), joint(2)]
    };
    let (soft, stiff) = (rms(10.0), rms(100.0));
    let assumed = rms(1.0);
    assert!(
        (stiff[0] / assumed[0] - 1.0).abs() < 0.02,
        "the servo drives the plate: {assumed:?} against {stiff:?}"
    );
    for i in 1..3 {
        let ratio = soft[i] / stiff[i];
        assert!(
            (ratio / 10.0 - 1.0).abs() < 0.1,
            "joint {i}: {:.5} at 10, {:.5} at 100, ratio {ratio:.2}",
            soft[i],
            stiff[i]
        );
        assert!(
            assumed[i] > 5.0 * soft[i],
            "joint {i}: {assumed:?} against {soft:?}"
        );
    }
}

#[test]
fn bad_cases_are_refused_with_the_key() {
    let bad = |text: &str, key: &str| {
        let e = Case::parse(text, Path::new("case.toml")).expect_err(text);
        let msg = format!("{e:#}");
        assert!(msg.contains("case.toml") && msg.contains(key), "{msg}");
    };
    let run = "[[run]]\nswim_s = 2.0\n";
    bad(&format!("{HEAD}colour = 3\n{run}"), "colour");
    bad("format = \"x\"\n[[run]]\n", "format");
    bad(
        &format!("{HEAD}[effects.magnetism]\nx = 1\n{run}"),
        "magnetism",
    );
    bad(
        &format!("{HEAD}[effects.tether]\ndamping_n_s_m = 1\n{run}"),
        "effects.tether.stiffness_n_m",
    );
    bad(
        &format!("{HEAD}[effects.skin_friction]\nscale = -1\n{run}"),
        "effects.skin_friction.scale",
    );
    bad(&format!("{HEAD}[[run]]\nkind = \"loop\"\n"), "run[0].kind");
    bad(
        &format!("{HEAD}[[run]]\nkind = \"sweep\"\nfreq_hz = 1.0\n"),
        "run[0].freq_hz",
    );
    bad(
        &format!("{HEAD}[[run]]\nswim_s = 1\nbias_deg = 3\n"),
        "run[0].bias_deg",
    );
    bad(&format!("{HEAD}[tank]\nkutta = true\n{run}"), "tank.kutta");
    bad(
        &format!("{HEAD}[tank]\nkutta_fin = 1\n{run}"),
        "tank.kutta_fin",
    );
    assert!(
        case(&format!("{HEAD}[tank]\nkutta_fin = true\n{run}"))
            .effects
            .kutta_fin
    );
    assert!(!case(&format!("{HEAD}{run}")).effects.kutta_fin);
    bad(
        &format!("{HEAD}[tank]\ntail_stiffness_scale = 0\n{run}"),
        "tank.tail_stiffness_scale",
    );
    bad(
        &format!("{HEAD}[tank]\ntail_stiffness_scale = \"stiff\"\n{run}"),
        "tank.tail_stiffness_scale",
    );
    assert_eq!(
        case(&format!("{HEAD}[tank]\ntail_stiffness_scale = 30\n{run}"))
            .effects
            .tail_stiffness_scale,
        Some(30.0)
    );
    assert_eq!(
        case(&format!("{HEAD}{run}")).effects.tail_stiffness_scale,
        None
    );
    bad(HEAD, "run");
    bad(
        &format!("{HEAD}[[run]]\nname = \"a\"\n[[run]]\nname = \"a\"\n"),
        "named \"a\"",
    );
    // A run that reaches the wall is cut half a second before it, as a lab stops recording;
    // one that would keep less than 6 s is refused with the run, the time and the marker.
    let c = case(&format!(
        "{HEAD}[[run]]\nname = \"long\"\nswim_s = 60.0\nstart = [0.3, 1.9, 90.0]\n"
    ));
    let files = generate(&c, 1).unwrap();
    let toml = String::from_utf8(files["long/run.toml"].clone()).unwrap();
    assert!(toml.contains("reached the tank wall"), "{toml}");
    let kin = String::from_utf8(files["long/kinematics.csv"].clone()).unwrap();
    let rows = kin.lines().count() - 1;
    assert!((180..1800).contains(&rows), "{rows} frames");
    let c = case(&format!(
        "{HEAD}[[run]]\nname = \"short\"\nswim_s = 60.0\nstart = [0.3, 2.5, 90.0]\n"
    ));
    let Err(e) = generate(&c, 1) else {
        panic!("a run that leaves the tank at once was written")
    };
    assert!(format!("{e}").contains("short: marker"), "{e}");
}

/// The catalog's tether takes the dolly to trail the swimmer by τ_d·ẏ (a first-order follower
/// in steady tracking); the tank's operator is the whole first-order lag. On a straight swim
/// from rest and its coast, the quasi-steady trail stays within a fifth of the tank's own
/// (RMS), where a dolly taken to be right over the swimmer is wrong by all of it.
#[test]
fn the_dolly_trails_the_swimmer_by_its_lag_times_its_speed() {
    let f = frames(&straight(""));
    let tau = caudal::truth::DOLLY_LAG_S;
    let (mut miss, mut trail) = (0.0, 0.0);
    for w in f.windows(3) {
        let y_dot = (w[2].pose()[1] - w[0].pose()[1]) / (w[2].t - w[0].t);
        let e = w[1].pose()[1] - w[1].dolly_y();
        miss += (e - tau * y_dot).powi(2);
        trail += e * e;
    }
    let ratio = (miss / trail).sqrt();
    eprintln!(
        "dolly trail rms {:.1} mm, quasi-steady miss {:.0} %",
        1e3 * (trail / (f.len() - 2) as f64).sqrt(),
        100.0 * ratio
    );
    assert!(trail > 0.0 && ratio < 0.2, "{ratio}");
}

/// The stated equivalence between the tank's distributed cross-flow lift and the catalog's one
/// force at a centre of pressure (`Loads::sideslip_equivalent`): on the straight body in steady
/// sideslip (β = 0.1, no yaw rate) the tank's side force and yaw moment about O_b, with the
/// effect on less off, are the catalog's at the equivalent C_Yβ and x_cp, to the catalog's
/// U = √(u² + v²) against the tank's |u| (0.5 %).
#[test]
fn the_tanks_sideslip_lift_is_the_catalogs_at_its_equivalent() {
    let mut d = caudal::design::Design::mcmastercarp();
    let s_ref = d.hull().lateral_area_m2();
    let cy = 3.0;
    let on = caudal::truth::loads::TankEffects {
        body_sideslip_lift: Some(cy),
        ..Default::default()
    };
    let (t_on, t_off) = (tank(&d, &on), tank(&d, &Default::default()));
    let (u, v) = (0.1, 0.01);
    let q = [0.3, 0.5, 0.0, 0.0, 0.0, 0.0];
    let qd = [u, v, 0.0, 0.0, 0.0, 0.0];
    let aux = caudal::truth::loads::Aux {
        separation: 1.0,
        ..Default::default()
    };
    let load = |t: &caudal::truth::sim::Tank| {
        t.loads
            .generalised(&t.chain, &Pose::new(&t.chain, &q, &qd), &aux)
            .0
    };
    let (a, b) = (load(&t_on), load(&t_off));
    let (y, n) = (a[1] - b[1], a[2] - b[2]);
    let (c_eq, x_cp) = t_on.loads.sideslip_equivalent(&t_on.chain, cy, s_ref);
    d.effects.body_sideslip_lift = Some(caudal::design::SideslipSpec {
        cy_beta: c_eq,
        x_cp_m: x_cp,
    });
    let cat = d.swimmer().effects().body_sideslip_lift.unwrap().load(u, v);
    eprintln!(
        "equivalent C_Yβ {c_eq:.4} at x_cp {x_cp:.4} m: tank Y {y:.3e} N, N {n:.3e} N m; catalog {cat:?}"
    );
    assert!(y < 0.0 && (cat[0] / y - 1.0).abs() < 0.01, "{y} {cat:?}");
    assert!((cat[1] / n - 1.0).abs() < 0.01, "{n} {cat:?}");
    // The lateral area aft of the widest section is a third of the hull's S_ref.
    assert!((0.2..0.5).contains(&(c_eq / cy)), "{c_eq}");
}

/// The tank's strip-by-strip friction (local Blasius on each strip's distance from the nose,
/// Hoerner's form factor) against the catalog's one flat-plate law on the whole wetted area, on
/// the straight body at this swimmer's speeds, both at scale 3: within 7 % (the tank's 0.95-0.98
/// of the catalog's when this was written), so the catalog's equivalent of a tank scale s is
/// about 0.97·s and a fit that reads 5 for the tank's 3 is a real miss, not a difference of
/// forms.
#[test]
fn the_tanks_skin_friction_is_the_catalogs_on_the_straight_body() {
    let mut d = caudal::design::Design::mcmastercarp();
    let scale = 3.0;
    let on = caudal::truth::loads::TankEffects {
        skin_friction: Some((scale, 5e5)),
        ..Default::default()
    };
    let (t_on, t_off) = (tank(&d, &on), tank(&d, &Default::default()));
    d.effects.skin_friction = Some(caudal::design::SkinFrictionSpec {
        scale,
        transition_re: 5e5,
    });
    let catalog = d.swimmer().effects().skin_friction.unwrap();
    let aux = caudal::truth::loads::Aux {
        separation: 1.0,
        ..Default::default()
    };
    for u in [0.05, 0.075, 0.1] {
        let q = [0.3, 0.5, 0.0, 0.0, 0.0, 0.0];
        let qd = [u, 0.0, 0.0, 0.0, 0.0, 0.0];
        let x = |t: &caudal::truth::sim::Tank| {
            t.loads
                .generalised(&t.chain, &Pose::new(&t.chain, &q, &qd), &aux)
                .0[0]
        };
        let tank_x = x(&t_on) - x(&t_off);
        let ratio = tank_x / catalog.load(u);
        eprintln!(
            "u {u}: tank {tank_x:.3e} N, catalog {:.3e} N, ratio {ratio:.3}",
            catalog.load(u)
        );
        assert!((0.93..1.0).contains(&ratio), "u {u}: ratio {ratio}");
    }
}

/// The coast protocol's two case files are twins: the same seed, pilot and runs (straight
/// swims, then coasts), the second with the tank's skin friction added and nothing else.
#[test]
fn the_coast_case_files_are_twins_but_for_the_friction() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/truth");
    let nominal = Case::load(&root.join("coasts.toml")).unwrap();
    let friction = Case::load(&root.join("coasts-friction.toml")).unwrap();
    assert_eq!(nominal.runs, friction.runs);
    assert_eq!(
        (nominal.seed, nominal.pilot),
        (friction.seed, friction.pilot)
    );
    assert_eq!(nominal.design, friction.design);
    assert_eq!(
        nominal.effects,
        caudal::truth::loads::TankEffects::default()
    );
    let mut only_friction = friction.effects.clone();
    assert_eq!(only_friction.skin_friction, Some((3.0, 5e5)));
    only_friction.skin_friction = None;
    assert_eq!(only_friction, nominal.effects);
    for r in &nominal.runs {
        assert!(r.coast_s >= 10.0 && r.swim_s == 8.0, "{}", r.name);
    }
}

/// The tank's wave drag factor against its definition, Havelock's integral over the Kelvin
/// pattern's directions ∫₀^{π/2} e^{−2ε sec²θ} sec³θ dθ over its large-ε limit √(π/8ε) (here by
/// the midpoint rule in θ itself, 20 000 pieces), and the closed forms at its ends: deep down
/// e^{−2ε}(1 + 1/8ε − …), the transverse waves alone plus the divergent ones' first share,
/// and near the surface 1/√(2πε), from ∫₀^∞ e^{−2εt²}·t dt = 1/4ε.
#[test]
fn the_tanks_wave_drag_sums_the_kelvin_pattern() {
    use caudal::truth::loads::kelvin_wave_factor as w;
    for eps in [0.05f64, 0.3, 1.0, 3.0, 10.0] {
        let n = 20_000;
        let h = std::f64::consts::FRAC_PI_2 / n as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let sec = 1.0 / ((i as f64 + 0.5) * h).cos();
                (-2.0 * eps * sec * sec).exp() * sec.powi(3) * h
            })
            .sum();
        let want = integral / (std::f64::consts::PI / (8.0 * eps)).sqrt();
        assert!(
            (w(eps) / want - 1.0).abs() < 1e-4,
            "ε {eps}: {} against {want}",
            w(eps)
        );
    }
    for eps in [20.0f64, 50.0] {
        let deep = (-2.0 * eps).exp() * (1.0 + 1.0 / (8.0 * eps));
        assert!((w(eps) / deep - 1.0).abs() < 1.0 / (eps * eps), "ε {eps}");
    }
    let near = 1e-4;
    let want = 1.0 / (2.0 * std::f64::consts::PI * near).sqrt();
    assert!(
        (w(near) / want - 1.0).abs() < 0.02,
        "{} against {want}",
        w(near)
    );
    // Always more than the transverse waves alone, less so the deeper.
    let excess = |e: f64| w(e) / (-2.0 * e).exp();
    assert!(excess(0.5) > excess(2.0) && excess(2.0) > excess(8.0) && excess(8.0) > 1.0);
    assert_eq!(w(0.0), 0.0);
}

/// The flume protocol's case file (`designs/truth/flume.toml`) holds the swimmer where the
/// camera sees it and its fin below the free swims' angles: on every run, after the first
/// second, O_b stays within 10 cm of its start and the fin's angle of attack below 50° (free,
/// it is past 50° on most frames: `tests/all/truth_forms.rs`).
#[test]
fn the_flume_holds_the_swimmer_and_its_fin_below_fifty_degrees() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/truth");
    let case = Case::load(&root.join("flume.toml")).unwrap();
    assert_eq!(case.effects.ambient_current, Some([0.12, 0.0, 0.0]));
    let t = caudal::truth::tank(&case.design, &case.effects);
    for (k, run) in case.runs.iter().enumerate() {
        let f = caudal::truth::simulate(
            &t,
            &case.design,
            run,
            &case.pilot,
            30.0,
            case.seed + k as u64,
        )
        .unwrap();
        let (mut far, mut peak) = (0.0f64, 0.0f64);
        for fr in f.iter().skip(30) {
            far = far.max((fr.state[0] - run.start[0]).hypot(fr.state[1] - run.start[1]));
            peak = peak.max(fr.fin_alpha[0].abs().to_degrees());
        }
        eprintln!("{}: O_b within {far:.3} m, peak |α| {peak:.1}°", run.name);
        assert!(far < 0.1 && peak < 50.0, "{}: {far} m, {peak}°", run.name);
    }
}

/// The tank's steady sideslip derivatives against their closed form, the tail held straight:
/// held at rest in a current U (heading into it), the body's side force per sway speed is its
/// fin's, −½ρUS(a + c_d0) (a strip's cross-flow drag ∝ |w|w has no slope at w = 0), and its
/// yaw moment per sway speed is that force at the fin's lever arm plus each link's Kirchhoff
/// couple −U(m22 − m11) (the Munk moment; Newman 1977, §4.13). By default that includes the
/// fin plate's added mass, whose couple counts the fin lift's moment twice; under
/// `[tank] kutta_fin` it does not (`Link::plate`). The plate's couple is most of the
/// default's N_v, which is ten times the model's.
#[test]
fn the_tanks_sideslip_derivatives_are_its_fins_lift_and_its_links_munk_couples() {
    use caudal::truth::loads::{Aux, TankEffects};
    let u = 0.2;
    let derivatives = |kutta_fin: bool| {
        let effects = TankEffects {
            ambient_current: Some([u, std::f64::consts::PI, 0.0]),
            kutta_fin,
            ..Default::default()
        };
        let t = tank(&caudal::design::Design::mcmastercarp(), &effects);
        let q = [0.3, 1.3, 0.0, 0.0, 0.0, 0.0];
        // The mass matrix, column by column from unit forces at rest in still water.
        let rest = Pose::new(&t.chain, &q, &[0.0; NQ]);
        let mut inv = nalgebra::SMatrix::<f64, NQ, NQ>::zeros();
        for c in 0..NQ {
            let mut e = [0.0; NQ];
            e[c] = 1.0;
            let a = t.chain.accelerations(&rest, &e, [0.0, 0.0]).unwrap();
            inv.set_column(c, &nalgebra::SVector::<f64, NQ>::from_row_slice(&a));
        }
        let m = inv.try_inverse().unwrap();
        // The generalised force on y and ψ (about O_b) at sway speed v: M·q̈.
        let force = |v: f64| {
            let pose = Pose::new(&t.chain, &q, &[0.0, v, 0.0, 0.0, 0.0, 0.0]);
            let aux = Aux {
                separation: 1.0,
                ..Default::default()
            };
            let (ext, _) = t.loads.generalised(&t.chain, &pose, &aux);
            let qdd = t
                .chain
                .accelerations(&pose, &ext, t.loads.mean_current())
                .unwrap();
            let g = m * nalgebra::SVector::<f64, NQ>::from_row_slice(&qdd);
            [g[1], g[2]]
        };
        let dv = 1e-5;
        let (p, n) = (force(dv), force(-dv));
        let (y_v, n_v) = ((p[0] - n[0]) / (2.0 * dv), (p[1] - n[1]) / (2.0 * dv));
        let fin = &t.loads.fin;
        let y_fin = -0.5 * t.loads.rho * u * fin.area * (fin.lift_slope + fin.cd0);
        let arm = rest.point(3, fin.xi_hc)[0] - q[0];
        let couples: Vec<f64> = t
            .chain
            .links
            .iter()
            .map(|l| -u * (l.added[1] - l.plate[1] - l.added[0]))
            .collect();
        let n_closed = arm * y_fin + couples.iter().sum::<f64>();
        eprintln!(
            "sideslip at {u} m/s, kutta_fin {kutta_fin}: Y_v {y_v:.4} (fin {y_fin:.4}), N_v \
             {n_v:.5} (closed form {n_closed:.5}: fin lift {:.5}, Munk couples {couples:.5?})",
            arm * y_fin
        );
        assert!((y_v / y_fin - 1.0).abs() < 1e-3, "{y_v} {y_fin}");
        assert!((n_v / n_closed - 1.0).abs() < 1e-3, "{n_v} {n_closed}");
        (n_v, couples[3])
    };
    let (with, fin_core) = derivatives(false);
    let (without, _) = derivatives(true);
    // The plate's couple is most of the default's N_v, and all the difference.
    assert!(fin_core / with > 0.5, "{fin_core} {with}");
    assert!(
        ((with - without) / fin_core - 1.0).abs() < 0.05,
        "{with} {without} {fin_core}"
    );
}

/// The tank's effects and the bench's ranges are named as the catalog names them, in its
/// order (the tank's forms are its own: only the names are shared).
#[test]
fn the_tank_and_the_bench_name_the_catalogs_effects() {
    let catalog: Vec<&str> = caudal::design::catalog::CATALOG
        .iter()
        .map(|e| e.name)
        .collect();
    assert_eq!(caudal::truth::EFFECT_NAMES.to_vec(), catalog);
    let bench: Vec<&str> = caudal::study::gap_bench::RANGES
        .iter()
        .map(|r| r.0)
        .collect();
    assert_eq!(bench, catalog);
}
