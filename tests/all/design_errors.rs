//! Every validation error path of the design file names the file, the key, the value and
//! what is allowed.

use caudal::design::{Design, MCMASTERCARP_TOML};
use std::path::Path;

/// Writes `text` to a temporary design file and loads it; returns the error message.
fn error_of(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let e = caudal::design::load(&path)
        .expect_err("the design should be refused")
        .to_string();
    assert!(e.contains("bad.toml"), "error does not name the file: {e}");
    e
}

fn replaced(from: &str, to: &str) -> String {
    assert!(
        MCMASTERCARP_TOML.contains(from),
        "fixture text `{from}` not found"
    );
    MCMASTERCARP_TOML.replacen(from, to, 1)
}

fn expect(text: &str, parts: &[&str]) {
    let e = error_of(text);
    for p in parts {
        assert!(e.contains(p), "error `{e}` lacks `{p}`");
    }
}

#[test]
fn the_embedded_design_is_valid() {
    let d = Design::parse(
        MCMASTERCARP_TOML,
        Path::new("designs/swimmer/mcmastercarp.toml"),
    )
    .unwrap();
    // Table 4.1 derived values (REFERENCES.md): AR 7.2 at span 0.353 BL, root chord ≈ 0.08 BL.
    let i = d.inspect();
    assert!((i.caudal_fin.root_chord_m / 0.265 - 0.0791).abs() < 5e-4);
    assert!((i.caudal_fin.mac_m / 0.265 - 0.0552).abs() < 5e-4);
    assert!((i.caudal_fin.sweep_half_chord_deg - 27.9).abs() < 0.05);
    assert!((i.caudal_fin.lift_slope_per_rad - 4.354).abs() < 1e-3);
    assert!((i.pectoral_fins.unwrap().lift_slope_per_rad - 3.956).abs() < 1e-3);
    // The written form reads back as the same design.
    let again = Design::parse(&d.to_toml(), Path::new("again.toml")).unwrap();
    assert_eq!(d, again);
}

#[test]
fn missing_file() {
    let e = caudal::design::load(Path::new("no/such/design.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no/such/design.toml") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn syntax_error_names_the_line() {
    expect(&replaced("[drag]", "[drag"), &["line"]);
}

#[test]
fn unknown_key() {
    expect(
        &replaced("[drag]\n", "[drag]\ncolour = 3\n"),
        &["unknown field `colour`"],
    );
}

#[test]
fn missing_key() {
    expect(
        &replaced("mass_kg = 0.325\n", ""),
        &["missing field `mass_kg`"],
    );
}

#[test]
fn wrong_type() {
    expect(
        &replaced("aspect_ratio = 7.2", "aspect_ratio = \"big\""),
        &["invalid type"],
    );
}

#[test]
fn wrong_format_version() {
    expect(
        &replaced("caudal-design/1", "caudal-design/9"),
        &["`format`", "caudal-design/1"],
    );
}

#[test]
fn out_of_range_values() {
    let cases = [
        (
            "density_kg_m3 = 998.2",
            "density_kg_m3 = 9.0",
            "fluid.density_kg_m3",
        ),
        (
            "kinematic_viscosity_m2_s = 1.004e-6",
            "kinematic_viscosity_m2_s = -1.0",
            "fluid.kinematic_viscosity_m2_s",
        ),
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2 = 99.0",
            "fluid.gravity_m_s2",
        ),
        ("length_m = 0.265", "length_m = -0.265", "body.length_m"),
        ("nose_x_m = 0.100", "nose_x_m = 0.5", "body.nose_x_m"),
        (
            "max_width_m = 0.051675",
            "max_width_m = 0.0",
            "body.max_width_m",
        ),
        (
            "max_height_m = 0.07155",
            "max_height_m = 1.0",
            "body.max_height_m",
        ),
        ("slices = 400", "slices = 4", "body.slices"),
        ("mass_kg = 0.325", "mass_kg = -1.0", "mass.mass_kg"),
        (
            "mass_kg = 0.0812",
            "mass_kg = -0.0812",
            "mass.points[0].mass_kg",
        ),
        (
            "position_m = [0.0, 0.0, 0.008]",
            "position_m = [0.0, 0.0, 8.0]",
            "mass.points[0].position_m[2]",
        ),
        (
            "scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
            "scale = [1.0, -1.0, 1.0, 1.0, 1.0, 1.0]",
            "added_mass.scale[1]",
        ),
        (
            "lateral_scale = 1.0",
            "lateral_scale = -2.0",
            "drag.lateral_scale",
        ),
        (
            "axial_scale = 1.0",
            "axial_scale = 1000.0",
            "drag.axial_scale",
        ),
        (
            "plate_x_m = -0.060155",
            "plate_x_m = 0.05",
            "tail.plate_x_m",
        ),
        (
            "pitch_heave_ratio = 2.2",
            "pitch_heave_ratio = -1.0",
            "tail.pitch_heave_ratio",
        ),
        (
            "pitch_phase_deg = 90.0",
            "pitch_phase_deg = 400.0",
            "tail.pitch_phase_deg",
        ),
        (
            "pitch_bias_gain = 1.0",
            "pitch_bias_gain = 9.0",
            "tail.pitch_bias_gain",
        ),
        ("freq_hz = 0.85", "freq_hz = -0.85", "tail.freq_hz"),
        ("amp_deg = 18.27", "amp_deg = 95.0", "tail.amp_deg"),
        ("bias_deg = 0.0", "bias_deg = nan", "tail.bias_deg"),
        (
            "aspect_ratio = 7.2",
            "aspect_ratio = 0.1",
            "caudal_fin.aspect_ratio",
        ),
        ("taper = 0.24", "taper = 1.5", "caudal_fin.taper"),
        (
            "sweep_le_deg = 35.0",
            "sweep_le_deg = 85.0",
            "caudal_fin.sweep_le_deg",
        ),
        (
            "oswald = 0.8               # inferred: middle",
            "oswald = 0.0 # middle",
            "caudal_fin.oswald",
        ),
        ("span_m = 0.093545", "span_m = -0.09", "caudal_fin.span_m"),
        ("hc_x_m = -0.14575", "hc_x_m = -0.03", "caudal_fin.hc_x_m"),
        (
            "lift_slope_scale = 1.0",
            "lift_slope_scale = 3.0",
            "caudal_fin.lift_slope_scale",
        ),
        (
            "section_lift_slope_per_rad = 6.283185307179586",
            "section_lift_slope_per_rad = 9.0",
            "caudal_fin.section_lift_slope_per_rad",
        ),
        (
            "cd0 = 0.0                  # skin",
            "cd0 = -0.1 # skin",
            "caudal_fin.cd0",
        ),
        (
            "hc_m = [0.0424, 0.02915]",
            "hc_m = [0.0424, -0.02915]",
            "pectoral_fins.hc_m[1]",
        ),
        ("plate_cd = 1.2", "plate_cd = 5.0", "pectoral_fins.plate_cd"),
        (
            "collective_deg = 0.0",
            "collective_deg = 60.0",
            "pectoral_fins.collective_deg",
        ),
        (
            "differential_deg = 0.0",
            "differential_deg = -60.0",
            "pectoral_fins.differential_deg",
        ),
        (
            "station_radius_frac = [0.0, 0.48",
            "station_radius_frac = [-0.1, 0.48",
            "body.station_radius_frac[0]",
        ),
    ];
    for (from, to, key) in cases {
        let e = error_of(&replaced(from, to));
        assert!(
            e.contains(&format!("`{key}`")),
            "`{to}`: error `{e}` does not name `{key}`"
        );
        assert!(
            e.contains("expected"),
            "`{to}`: error `{e}` does not say what is allowed"
        );
    }
}

#[test]
fn bad_naca_section() {
    expect(
        &replaced("naca = \"0030\"", "naca = \"2412\""),
        &["caudal_fin.naca", "00tt"],
    );
}

#[test]
fn unknown_transmission() {
    expect(
        &replaced("transmission = \"linear\"", "transmission = \"gears\""),
        &[
            "line ",
            "transmission = \"gears\"",
            "expected `linear` or `volterra`",
        ],
    );
}

#[test]
fn span_and_area_together_contradict() {
    expect(
        &replaced("span_m = 0.093545", "span_m = 0.093545\narea_m2 = 0.0012"),
        &["span_m", "area_m2", "AR = b²/S"],
    );
}

#[test]
fn fin_needs_span_or_area() {
    expect(
        &replaced("span_m = 0.093545", ""),
        &["caudal_fin", "span_m or area_m2"],
    );
}

#[test]
fn area_instead_of_span_is_equivalent() {
    let text = replaced("span_m = 0.093545", "area_m2 = 0.0012153704201388889");
    let d = Design::parse(&text, Path::new("area.toml")).unwrap();
    assert!((d.inspect().caudal_fin.span_m - 0.093545).abs() < 1e-9);
}

#[test]
fn station_profile_errors() {
    expect(
        &replaced(
            "station_x_frac      = [0.0, 0.05,",
            "station_x_frac      = [0.0, 0.5,",
        ),
        &["body.station_x_frac", "strictly increasing"],
    );
    expect(
        &replaced(
            "station_x_frac      = [0.0, 0.05,",
            "station_x_frac      = [0.05,",
        ),
        &["same length"],
    );
    expect(
        &replaced("0.90, 0.62", "0.80, 0.62").replace("1.00, 0.80, 0.62", "0.95, 0.80, 0.62"),
        &["maximum must be 1"],
    );
    expect(
        &replaced(
            "station_radius_frac = [0.0, 0.48, 0.80, 1.00, 0.90, 0.62, 0.32, 0.15, 0.08, 0.04]\n",
            "",
        ),
        &["needs station_x_frac and station_radius_frac"],
    );
    expect(
        &replaced("profile = \"stations\"", "profile = \"ellipsoid\""),
        &["takes no station_x_frac"],
    );
    expect(
        &replaced("profile = \"stations\"", "profile = \"blob\""),
        &["unknown variant `blob`"],
    );
}

#[test]
fn point_masses_heavier_than_the_body() {
    expect(
        &replaced("mass_kg = 0.0812", "mass_kg = 0.5"),
        &["point masses weigh", "mass_kg"],
    );
}

#[test]
fn marker_errors() {
    expect(
        &replaced("body_x_m = [0.095, 0.040,", "body_x_m = [0.040,"),
        &["markers.body_x_m", "8 values"],
    );
    expect(
        &replaced(
            "body_x_m = [0.095, 0.040, 0.000",
            "body_x_m = [0.095, 0.040, 0.010",
        ),
        &["markers.body_x_m", "marker 3 at 0"],
    );
}

/// The prototype's file with every effect of the catalog enabled, and the fin's large-angle law.
fn with_every_effect() -> String {
    include_str!("../../designs/swimmer/mcmastercarp.toml").to_string()
        + "\n[effects.skin_friction]\nscale = 1.2\ntransition_re = 4e5\n\
           \n[effects.body_sideslip_lift]\ncy_beta = 0.4\nx_cp_m = 0.03\n\
           \n[effects.peduncle_drag]\ncd = 1.1\nheight_m = 0.02\n\
           \n[effects.lift_stall]\nstall_deg = 18.0\nfloor = 0.3\n\
           \n[effects.tether]\nstiffness_n_m = 0.5\ndamping_n_s_m = 0.1\nanchor_x_m = 0.3\nattach_x_m = 0.02\n\
           \n[effects.wave_drag]\ncw = 0.2\ndepth_m = 0.05\n\
           \n[effects.ambient_current]\nx_m_s = 0.02\ny_m_s = -0.01\n\
           \n[effects.tail_inertia]\nmass_kg = 0.02\nfin_mass_kg = 0.04\n\
           \n[effects.body_reactive_thrust]\nheight_m = 0.015\nscale = 1.1\n\
           \n[effects.unsteady_lift]\nlag_semichords = 2.5\n\
           \n[caudal_fin.large_angle]\nk_v = 1.4\n"
}

/// An effect's bad coefficient, the fin's large-angle law's and an unknown effect or key are
/// named, with the file.
#[test]
fn effect_errors_name_the_key() {
    expect(
        &with_every_effect().replace("floor = 0.3", "floor = 0.95"),
        &["effects.lift_stall.floor"],
    );
    expect(
        &with_every_effect().replace("k_v = 1.4", "k_v = -0.5"),
        &["caudal_fin.large_angle.k_v"],
    );
    // The fin's recoil mass may be 0 (the rod alone), not negative nor above the body's.
    expect(
        &with_every_effect().replace("fin_mass_kg = 0.04", "fin_mass_kg = -0.01"),
        &["effects.tail_inertia.fin_mass_kg"],
    );
    expect(
        &with_every_effect().replace("fin_mass_kg = 0.04", "fin_mass_kg = 50.0"),
        &["effects.tail_inertia.fin_mass_kg"],
    );
    let rod = with_every_effect().replace("fin_mass_kg = 0.04\n", "");
    let d = Design::parse(&rod, Path::new("t.toml")).unwrap();
    assert_eq!(d.effects.tail_inertia.unwrap().fin_mass_kg, 0.0);
    expect(
        &with_every_effect().replace("k_v = 1.4", "kv = 1.4"),
        &["kv", "k_v"],
    );
    expect(
        &(MCMASTERCARP_TOML.to_string() + "\n[effects.wave_drgg]\nx = 1.0\n"),
        &["wave_drgg"],
    );
    // A key the stall's first form had is refused with what took its place.
    expect(
        &with_every_effect().replace("floor = 0.3", "cd90 = 1.2"),
        &["cd90", "was removed", "floor", "lag_semichords", "k_v"],
    );
    // Written back, the effects survive.
    let d = Design::parse(&with_every_effect(), Path::new("t.toml")).unwrap();
    let again = Design::parse(&d.to_toml(), Path::new("t.toml")).unwrap();
    assert_eq!(again.effects, d.effects);
    assert_eq!(again.caudal_fin.large_angle, d.caudal_fin.large_angle);
    // Every section is on, named in the catalog's order.
    assert_eq!(
        d.effects.enabled(),
        caudal::design::catalog::CATALOG
            .iter()
            .map(|e| e.name)
            .collect::<Vec<_>>()
    );
}

/// `[caudal_fin] arc` takes a boolean, names itself when it is not one, and survives being
/// written back; left out, the fin heaves on the thesis' line.
#[test]
fn the_fins_arc_is_a_boolean() {
    let on = MCMASTERCARP_TOML.replace("hc_x_m = -0.14575", "arc = true\nhc_x_m = -0.14575");
    let d = Design::parse(&on, Path::new("t.toml")).unwrap();
    assert!(d.caudal_fin.arc);
    let again = Design::parse(&d.to_toml(), Path::new("t.toml")).unwrap();
    assert!(again.caudal_fin.arc);
    assert_eq!(
        d.swimmer().caudal_fin.arc.map(|a| a.radius_m),
        Some(d.tail.plate_x_m - d.caudal_fin.hc_x_m)
    );
    let off = Design::parse(MCMASTERCARP_TOML, Path::new("t.toml")).unwrap();
    assert!(!off.caudal_fin.arc && off.swimmer().caudal_fin.arc.is_none());
    assert!(!off.to_toml().contains("arc"));
    expect(
        &MCMASTERCARP_TOML.replace("hc_x_m = -0.14575", "arc = 1\nhc_x_m = -0.14575"),
        &["arc"],
    );
}

/// Every key of the design-key registry reads and writes the value the design file gives, and
/// a value just past its upper bound is refused by validation, naming the key (an array element
/// by its place in the file, `added_mass.scale[1]`).
#[test]
fn every_registry_key_round_trips_and_is_validated_at_its_bound() {
    // The prototype with every effect of the catalog enabled, so that their keys exist.
    let d = Design::parse(&with_every_effect(), Path::new("t.toml")).unwrap();
    let mut tested = 0;
    for k in caudal::design::keys::KEYS.iter() {
        let Some(v) = k.get(&d) else {
            // Only the alternative to a given value may be absent (area_m2 when span_m is given).
            assert!(
                k.name.ends_with("area_m2"),
                "{}: absent in the prototype",
                k.name
            );
            continue;
        };
        assert!(k.admits(v), "{} = {v} outside its own bounds", k.name);
        let mut e = d.clone();
        k.set(&mut e, v + 1e-9).unwrap();
        assert_eq!(k.get(&e), Some(v + 1e-9), "{}", k.name);
        if k.dependent {
            continue;
        }
        let [lo, hi] = k.bounds;
        let above = hi + 0.01 * (hi - lo).abs().max(1e-9);
        assert!(!k.admits(above));
        let mut e = d.clone();
        k.set(&mut e, above).unwrap();
        let msg = e.validate(Path::new("t.toml")).unwrap_err().to_string();
        let file_key = match k.name.rsplit_once('.') {
            Some((table, axis)) if table == "added_mass.scale" => {
                let i = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
                    .iter()
                    .position(|a| *a == axis)
                    .unwrap();
                format!("{table}[{i}]")
            }
            _ => k.name.to_string(),
        };
        assert!(msg.contains(&file_key), "{}: {msg}", k.name);
        tested += 1;
    }
    assert!(tested > 30, "only {tested} keys tested");
    // A near miss is suggested.
    let e = caudal::design::keys::key("caudal_fin.aspect_ration").unwrap_err();
    assert!(
        e.to_string()
            .contains("did you mean `caudal_fin.aspect_ratio`"),
        "{e}"
    );
}

/// A mistyped key is named with its line and the nearest real key, in a fin table (where the
/// planform is flattened) and in any other table.
#[test]
fn a_typo_key_is_named_with_a_suggestion() {
    expect(
        &replaced("aspect_ratio = 7.2", "aspect_ratoi = 7.2"),
        &[
            "unknown key `caudal_fin.aspect_ratoi`",
            "did you mean `aspect_ratio`?",
            "line ",
        ],
    );
    expect(
        &replaced("slices = 400", "slicess = 400"),
        &["unknown field `slicess`", "did you mean `slices`?"],
    );
}

/// Every effect turned on by an empty section takes its documented defaults; those that follow
/// from the body match their closed forms on an ellipsoidal hull (f(ξ) = √(1 − (2ξ − 1)²)).
#[test]
fn empty_effect_sections_take_their_defaults() {
    let sections = [
        "skin_friction",
        "body_sideslip_lift",
        "peduncle_drag",
        "lift_stall",
        "tether",
        "wave_drag",
        "ambient_current",
        "tail_inertia",
        "body_reactive_thrust",
        "unsteady_lift",
    ];
    let mut text = MCMASTERCARP_TOML.replace("profile = \"stations\"", "profile = \"ellipsoid\"");
    for line in ["station_x_frac", "station_radius_frac"] {
        let start = text.find(line).unwrap();
        let end = start + text[start..].find('\n').unwrap() + 1;
        text.replace_range(start..end, "");
    }
    for s in sections {
        text.push_str(&format!("\n[effects.{s}]\n"));
    }
    let d = Design::parse(&text, Path::new("every.toml")).unwrap();
    let mut on = d.effects.enabled();
    on.sort_unstable();
    let mut want = sections.to_vec();
    want.sort_unstable();
    assert_eq!(on, want);
    let e = &d.effects;
    let (l, nose, w, h) = (
        d.body.length_m,
        d.body.nose_x_m,
        d.body.max_width_m,
        d.body.max_height_m,
    );
    let t = e.tether.as_ref().unwrap();
    assert_eq!(
        (t.stiffness_n_m, t.damping_n_s_m, t.anchor_x_m),
        (0.0, 0.0, 0.0)
    );
    let side = e.body_sideslip_lift.as_ref().unwrap();
    assert_eq!(side.cy_beta, 0.5);
    assert!((side.x_cp_m - (nose - l / 4.0)).abs() < 1e-12);
    let wave = e.wave_drag.as_ref().unwrap();
    assert_eq!((wave.cw, wave.depth_m), (0.3, h));
    // ξ of a body-frame x, and the closed-form integrals of f and f² in ξ.
    let xi = |x: f64| (nose - x) / l;
    let int_f = |a: f64, b: f64| {
        let g = |xi: f64| {
            let s = 2.0 * xi - 1.0;
            0.25 * (s * (1.0 - s * s).sqrt() + s.asin())
        };
        g(b) - g(a)
    };
    let int_f2 = |a: f64, b: f64| {
        let g = |xi: f64| {
            let s = 2.0 * xi - 1.0;
            0.5 * (s - s * s * s / 3.0)
        };
        g(b) - g(a)
    };
    let (a, b) = (xi(d.tail.plate_x_m), xi(d.caudal_fin.hc_x_m));
    let ped = e.peduncle_drag.as_ref().unwrap();
    let want = h * int_f(a, b) / (b - a);
    assert!(
        (ped.height_m / want - 1.0).abs() < 0.01,
        "{} {want}",
        ped.height_m
    );
    let react = e.body_reactive_thrust.as_ref().unwrap();
    let s = 2.0 * b - 1.0;
    let want = h * (1.0 - s * s).sqrt();
    assert!(
        (react.height_m / want - 1.0).abs() < 0.02,
        "{} {want}",
        react.height_m
    );
    let pi = std::f64::consts::PI;
    let volume = pi * l * w * h / 6.0;
    let rho = d.fluid.density_kg_m3;
    let want =
        (d.mass.mass_kg / volume * pi * w * h / 4.0 + rho * pi * h * h / 4.0) * l * int_f2(a, b);
    let tail = e.tail_inertia.as_ref().unwrap();
    assert!(
        (tail.mass_kg / want - 1.0).abs() < 0.01,
        "{} {want}",
        tail.mass_kg
    );
    // `nan` is refused, not taken for a left-out key.
    let nan = text.replace(
        "[effects.wave_drag]\n",
        "[effects.wave_drag]\ndepth_m = nan\n",
    );
    let e = Design::parse(&nan, Path::new("every.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("effects.wave_drag.depth_m") && e.contains("every.toml"),
        "{e}"
    );
    // The defaults are written out, so the design reads back the same.
    assert_eq!(
        Design::parse(&d.to_toml(), Path::new("again.toml")).unwrap(),
        d
    );
}

/// A design file with `base` states only what differs: it loads as the base with its own
/// values set (the same design as the full file edited in place), through a chain of bases,
/// and a bad base is named.
#[test]
fn a_design_with_a_base_states_only_what_differs() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // The same change made to the whole file, by text: the reference.
    let full = replaced("aspect_ratio = 7.2", "aspect_ratio = 9.0");
    let full = full.replacen("freq_hz = 0.85", "freq_hz = 1.2", 1);
    assert_ne!(full, MCMASTERCARP_TOML, "the fixture's text changed");
    let want = caudal::design::load(&write("full.toml", &full)).unwrap();

    let partial = write(
        "fin.toml",
        "base = \"builtin:mcmastercarp\"\n[caudal_fin]\naspect_ratio = 9.0\n[tail]\nfreq_hz = 1.2\n",
    );
    assert_eq!(caudal::design::load(&partial).unwrap(), want);
    // A base by path, relative to the file, itself based on the built-in.
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let on_path = write(
        "sub/faster.toml",
        "base = \"../fin.toml\"\n[tail]\nfreq_hz = 1.2\n",
    );
    assert_eq!(caudal::design::load(&on_path).unwrap(), want);
    // An empty effect section turns the effect on with its defaults.
    let friction = write(
        "friction.toml",
        "base = \"builtin:mcmastercarp\"\n[effects.skin_friction]\n",
    );
    let d = caudal::design::load(&friction).unwrap();
    let sf = d
        .effects
        .skin_friction
        .expect("the section enables the effect");
    assert_eq!((sf.scale, sf.transition_re), (1.0, 5e5));

    for (text, parts) in [
        ("base = \"builtin:tuna\"\n", &["`base`", "builtin:tuna"][..]),
        ("base = 3\n", &["`base`", "expected a string"][..]),
        ("base = \"loop.toml\"\n", &["`base`", "nest more than"][..]),
        (
            "base = \"builtin:mcmastercarp\"\n[caudal_fin]\ntaper = 2.0\n",
            &["caudal_fin.taper", "[0, 1]"][..],
        ),
        (
            "base = \"builtin:mcmastercarp\"\n[caudal_fin]\ntapper = 0.3\n",
            &["tapper", "did you mean", "merged in"][..],
        ),
    ] {
        let p = write("loop.toml", text);
        let e = caudal::design::load(&p).expect_err(text).to_string();
        assert!(e.contains("loop.toml"), "{e}");
        for part in parts {
            assert!(e.contains(part), "`{e}` lacks `{part}`");
        }
    }
    // A place in the merged text is no place in any file: none is given.
    let p = write(
        "typo.toml",
        "base = \"builtin:mcmastercarp\"\n[caudal_fin]\ntapper = 0.3\n",
    );
    let e = caudal::design::load(&p).unwrap_err().to_string();
    assert!(!e.contains("line "), "{e}");
    let p = write(
        "typed.toml",
        "base = \"builtin:mcmastercarp\"\n[tail]\nfreq_hz = \"fast\"\n",
    );
    let e = caudal::design::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("typed.toml") && e.contains("freq_hz") && !e.contains(" | "),
        "{e}"
    );
    let missing = write("orphan.toml", "base = \"nowhere.toml\"\n");
    let e = caudal::design::load(&missing).unwrap_err().to_string();
    assert!(e.contains("nowhere.toml"), "{e}");
}
