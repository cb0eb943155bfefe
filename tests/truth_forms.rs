//! The catalog's forms set beside the tank's own on the tank's own runs (`caudal::truth`):
//! where a catalog coefficient fitted from the tank cannot match the tank's magnitude, these
//! say whether the form or the fit is what misses. The fixtures are simulated here.

use caudal::truth::body::NQ;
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

/// The tank's peduncle is a passive link that the water and its springs align with its own
/// path, so its trailing edge barely slips sideways and Lighthill's reaction there
/// (`Loads::trailing_edge_reaction`) is small beside the catalog's `body_reactive_thrust`
/// evaluated on the tracked fin heave, whose straight tail from the pivot slips by about ḣ:
/// under a fifth of its mean thrust at scale 1, and the slip under a third of ḣ (measured when
/// written: 0.012 of the thrust and a slip of 0.059 of ḣ here; 0.049 of the thrust on the gap
/// bench's runs, slip 6-17 mm/s RMS against 89-96).
/// So a reading of its scale from the tank measures the forms' difference, not the fit.
#[test]
fn the_tanks_passive_peduncle_sheds_little_lateral_momentum() {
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
    let (mut x_tank, mut x_cat, mut slip2, mut hd2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // The swim only (10 s), from 2 s on.
    for i in 60..300 {
        let s = &f[i].state;
        let pose = t.pose(s);
        let (p, force) = t.loads.trailing_edge_reaction(&t.chain, &pose).unwrap();
        let (cs, sn) = (s[2].cos(), s[2].sin());
        x_tank += cs * force[0] + sn * force[1];
        let w = pose.to_link(2, pose.velocity(&pose.jacobian(2, p)))[1];
        let u = cs * s[NQ] + sn * s[NQ + 1];
        let hd = (f[i + 1].tail[3] - f[i - 1].tail[3]) * 15.0;
        x_cat += cat.load(u, f[i].tail[3], hd)[0];
        slip2 += w * w;
        hd2 += hd * hd;
        n += 1.0;
    }
    let (ratio, slip) = (x_tank / x_cat, (slip2 / hd2).sqrt());
    eprintln!(
        "the tank's reaction: {ratio:.3} of the catalog's mean thrust; slip {slip:.3} of ḣ ({n} frames)"
    );
    assert!(x_cat > 0.0 && ratio.abs() < 0.2, "{ratio}");
    assert!(slip < 1.0 / 3.0, "{slip}");
}

/// The catalog's tail terms (`tail_inertia`, `peduncle_drag`, `body_reactive_thrust`) take
/// the tail's lateral motion as growing linearly from the pivot to the fin's heave. The tank's
/// compliant tail does not move so: its servo-driven plate's end swings against the fin's
/// heave rate, and the tank's own peduncle drag, whose force is mostly on the plate, comes out
/// against the catalog's form on the same frames. (Measured when written, gap bench draws 5-7:
/// the plate end's lateral velocity at −0.67 to −0.79 correlation with ḣ, the tank's peduncle
/// side force at −0.85 to −0.99 with the catalog's, a least-squares C_d of −0.27 for the tank's
/// 1.9; on this swim −0.84, −0.99 and −0.29. So a fitted C_d of 0, at its bound, is the
/// form's miss, not the fit's.)
#[test]
fn the_tanks_tail_plate_swings_against_the_fins_heave() {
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
    let (mut plate, mut hd2, mut pv2) = (0.0, 0.0, 0.0);
    let (mut yc, mut yc2, mut yt2) = (0.0, 0.0, 0.0);
    for i in 60..300 {
        let s = &f[i].state;
        let (cs, sn) = (s[2].cos(), s[2].sin());
        let lateral = |v: [f64; 2]| -sn * v[0] + cs * v[1];
        let pose = t_on.pose(s);
        let end = pose.point(1, t_on.chain.links[1].next_joint_xi);
        // The plate end's lateral velocity relative to the body's own at O_b.
        let pv = lateral(pose.velocity(&pose.jacobian(1, end))) - lateral([s[NQ], s[NQ + 1]]);
        let hd = (f[i + 1].tail[3] - f[i - 1].tail[3]) * 15.0;
        plate += pv * hd;
        hd2 += hd * hd;
        pv2 += pv * pv;
        let aux = t_on.aux(s);
        let (q1, q0) = (
            t_on.loads.generalised(&t_on.chain, &pose, &aux).0,
            t_off
                .loads
                .generalised(&t_off.chain, &t_off.pose(s), &aux)
                .0,
        );
        let y_tank = lateral([q1[0] - q0[0], q1[1] - q0[1]]);
        let y_cat = cat.load(lateral([s[NQ], s[NQ + 1]]), s[NQ + 2], hd)[0];
        yc += y_tank * y_cat;
        yt2 += y_tank * y_tank;
        yc2 += y_cat * y_cat;
    }
    let (r_plate, r_force) = (plate / (hd2 * pv2).sqrt(), yc / (yt2 * yc2).sqrt());
    eprintln!(
        "plate end against ḣ: {r_plate:.3}; the tank's peduncle force against the catalog's: {r_force:.3}, C_d {:.3}",
        yc / yc2
    );
    assert!(r_plate < -0.5, "{r_plate}");
    assert!(r_force < -0.5 && yc / yc2 < 0.0, "{r_force}");
}
