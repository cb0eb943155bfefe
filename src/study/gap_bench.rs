//! `caudal gap-bench`: the diagnosis checked on data whose effect is withheld. Cases come from
//! the truth generator (`crate::truth`) in the kinds a lab meets ([`KINDS`], in the order of
//! [`PATTERN`]): no effect, one catalog effect, two at once (random magnitudes in stated
//! ranges), the tank's own coefficients changed with no effect (parameters only), and an error
//! outside the catalog (a camera scale fault, or a load no catalog term has); each with a
//! random pilot. A lab's protocol is run on them without the labels (calibrate on nominal
//! collections, then diagnose each case from the calibrated design, training on runs 1-4 and
//! holding out 5-6); the verdicts are scored.

use crate::io::rng::Rng;
use crate::truth::Case;
use crate::truth::loads::TankEffects;
use crate::truth::pilot::{PilotSpec, Plan};

/// An effect's magnitude range in the bench, in the truth case's own parameter (the first of
/// the case file's keys for that effect).
pub const RANGES: [(&str, &str, f64, f64); 10] = [
    ("skin_friction", "scale", 1.0, 4.0),
    ("lift_stall", "stall_deg", 15.0, 6.0),
    ("unsteady_lift", "scale", 0.5, 3.0),
    ("body_sideslip_lift", "cy", 1.0, 6.0),
    ("tether", "stiffness_n_m", 0.05, 0.5),
    ("ambient_current", "speed_m_s", 0.003, 0.015),
    ("wave_drag", "cw", 0.5, 3.0),
    ("body_reactive_thrust", "height_m", 0.01, 0.04),
    ("tail_inertia", "mass_kg", 0.005, 0.03),
    ("peduncle_drag", "height_m", 0.01, 0.04),
];

/// One effect switched on in a case: its name, magnitude fraction in [0, 1] of its range, and
/// the parameter's value.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Label {
    /// The catalog's name.
    pub name: &'static str,
    /// Where in its range (0 the low end, 1 the high end).
    pub magnitude: f64,
    /// The parameter's value.
    pub value: f64,
}

/// Switches `label` on in `e` (the other parameters at their case-file defaults; the tether
/// taut, the current at a random direction and shear from `rng`).
pub fn apply(e: &mut TankEffects, label: &Label, rng: &mut Rng) {
    let v = label.value;
    match label.name {
        "skin_friction" => e.skin_friction = Some((v, 5e5)),
        "lift_stall" => e.lift_stall = Some(v.to_radians()),
        "unsteady_lift" => e.unsteady_lift = Some(v),
        "body_sideslip_lift" => e.body_sideslip_lift = Some(v),
        "tether" => e.tether = Some([v, 0.2 * v.sqrt(), 0.0, 0.2 + 0.2 * rng.uniform(), 0.04]),
        "ambient_current" => {
            e.ambient_current = Some([
                v,
                std::f64::consts::TAU * rng.uniform(),
                0.4 * rng.uniform() - 0.2,
            ])
        }
        "wave_drag" => e.wave_drag = Some((v, 0.02)),
        "body_reactive_thrust" => e.body_reactive_thrust = Some(v),
        "tail_inertia" => e.tail_inertia = Some(v),
        "peduncle_drag" => e.peduncle_drag = Some((1.9, v)),
        other => unreachable!("no bench range for {other}"),
    }
}

/// Effects the bench does not draw: wave drag, which at this swimmer's body-length Froude
/// number (about 0.05) is physically negligible at any depth the body fits in (the catalog's
/// Havelock decay exp(−2gh/u²) is below 1e-20 at 2 cm), so no diagnosis could or should
/// find it.
pub const NOT_DRAWN: [&str; 1] = ["wave_drag"];

/// The case kinds, with the verdict each should get.
pub const KINDS: [(&str, &str); 5] = [
    ("none", "none"),
    ("one", "effects"),
    ("two", "effects"),
    ("parameters", "parametric_only"),
    ("outside", "unexplained"),
];

/// The kinds in the order cases are drawn (repeated): per 20 cases 4 none, 8 one, 4 two, 2
/// parameters only, 2 outside the catalog.
pub const PATTERN: [&str; 10] = [
    "none",
    "one",
    "two",
    "one",
    "parameters",
    "one",
    "outside",
    "one",
    "two",
    "none",
];

/// A fault of the rig's measurement (outside the catalog): lengths in kinematics.csv scaled.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct CameraScale(pub f64);

/// What a case of `kind` withholds: the catalog labels, the tank's effects and baseline, a
/// measurement fault, and its description.
pub fn draw_kind(
    kind: &str,
    rng: &mut Rng,
) -> (Vec<Label>, TankEffects, Option<CameraScale>, String) {
    let mut e = TankEffects::default();
    let side = |rng: &mut Rng| if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    match kind {
        "one" | "two" => {
            let n = if kind == "one" { 1 } else { 2 };
            let labels = draw_n(n, rng);
            for l in &labels {
                apply(&mut e, l, rng);
            }
            let words = labels
                .iter()
                .map(|l| format!("{} {:.3}", l.name, l.value))
                .collect::<Vec<_>>()
                .join(" + ");
            (labels, e, None, words)
        }
        "parameters" => {
            let which = rng.below(3);
            let (lo, hi) = [(0.3, 0.6), (0.12, 0.25), (0.2, 0.35)][which];
            let f = 1.0 + side(rng) * (lo + (hi - lo) * rng.uniform());
            let mut b = [1.0; 3];
            b[which] = f;
            e.baseline_scale = Some(b);
            let name = ["axial drag", "fin lift slope", "lateral added mass"][which];
            (Vec::new(), e, None, format!("the tank's {name} x{f:.2}"))
        }
        "outside" => {
            if rng.uniform() < 0.5 {
                let f = 1.0 + side(rng) * (0.05 + 0.05 * rng.uniform());
                (
                    Vec::new(),
                    e,
                    Some(CameraScale(f)),
                    format!("camera scale fault x{f:.3}"),
                )
            } else {
                let c = side(rng) * (0.02 + 0.04 * rng.uniform());
                e.keel_asymmetry = Some(c);
                (
                    Vec::new(),
                    e,
                    None,
                    format!("bent fore-body (keel asymmetry {c:.3})"),
                )
            }
        }
        _ => (Vec::new(), e, None, "no effect".into()),
    }
}

/// `n` distinct drawable labels, at random magnitudes.
fn draw_n(n: usize, rng: &mut Rng) -> Vec<Label> {
    let mut picked: Vec<usize> = Vec::new();
    while picked.len() < n {
        let k = rng.below(RANGES.len());
        if !picked.contains(&k) && !NOT_DRAWN.contains(&RANGES[k].0) {
            picked.push(k);
        }
    }
    picked.sort_unstable();
    picked
        .into_iter()
        .map(|k| {
            let (name, _, lo, hi) = RANGES[k];
            let m = rng.uniform();
            Label {
                name,
                magnitude: m,
                value: lo + m * (hi - lo),
            }
        })
        .collect()
}

/// The lengths of a kinematics table scaled by a camera fault (positions and tail heaves).
pub fn scale_lengths(k: &mut crate::io::run::Kinematics, f: f64) {
    for (name, col) in k.columns.iter_mut() {
        if matches!(name.as_str(), "x_m" | "y_m" | "h_tp_m" | "h_cf_m") {
            col.iter_mut().for_each(|v| *v *= f);
        }
    }
}

/// A collection of three runs (a straight swim, a turn of random direction, a frequency sweep)
/// with a random pilot, from `rng`.
pub fn case_of(design: &crate::design::Design, effects: TankEffects, rng: &mut Rng) -> Case {
    let (case, _) = three_runs(design, effects, rng);
    case
}

/// The bench's collection of six runs with a random pilot, from `rng`: [`case_of`]'s three,
/// then a straight swim, a turn the other way and a frequency sweep at another frequency and
/// amplitude (the last two held out).
pub fn six_run_case(design: &crate::design::Design, effects: TankEffects, rng: &mut Rng) -> Case {
    let (mut case, (port, y0)) = three_runs(design, effects, rng);
    let freq2 = 0.75 + 0.2 * rng.uniform();
    let amp2 = (15.0 + 5.0 * rng.uniform()).to_radians();
    case.runs.push(crate::truth::case::RunSpec {
        name: "run-04".into(),
        plan: Plan::Straight {
            freq_hz: freq2,
            amp_rad: amp2,
        },
        swim_s: 12.0,
        coast_s: 4.0,
        start: [0.28 + 0.04 * rng.uniform(), y0, 90f64.to_radians()],
    });
    case.runs.push(crate::truth::case::RunSpec {
        name: "run-05".into(),
        plan: Plan::Turn {
            freq_hz: freq2,
            amp_rad: amp2,
            bias_rad: if port { -45f64 } else { 45.0 }.to_radians(),
            at_s: 3.0,
            angle_rad: std::f64::consts::PI,
        },
        swim_s: 20.0,
        coast_s: 4.0,
        start: [if port { 0.48 } else { 0.12 }, y0 + 0.5, 90f64.to_radians()],
    });
    case.runs.push(crate::truth::case::RunSpec {
        name: "run-06".into(),
        plan: Plan::Sweep {
            freq_hz: [0.6, 1.1],
            amp_rad: amp2,
        },
        swim_s: 14.0,
        coast_s: 4.0,
        start: [0.28 + 0.04 * rng.uniform(), y0, 90f64.to_radians()],
    });
    case
}

/// The three runs of [`case_of`], with the turn's side and the swims' start y.
fn three_runs(
    design: &crate::design::Design,
    effects: TankEffects,
    rng: &mut Rng,
) -> (Case, (bool, f64)) {
    let port = rng.uniform() < 0.5;
    let freq = 0.75 + 0.2 * rng.uniform();
    let amp = (15.0 + 5.0 * rng.uniform()).to_radians();
    let y0 = 0.5 + 0.3 * rng.uniform();
    let runs = vec![
        crate::truth::case::RunSpec {
            name: "run-01".into(),
            plan: Plan::Straight {
                freq_hz: freq,
                amp_rad: amp,
            },
            swim_s: 12.0,
            coast_s: 5.0,
            start: [0.28 + 0.04 * rng.uniform(), y0, 90f64.to_radians()],
        },
        crate::truth::case::RunSpec {
            name: "run-02".into(),
            plan: Plan::Turn {
                freq_hz: freq,
                amp_rad: amp,
                bias_rad: if port { 45f64 } else { -45.0 }.to_radians(),
                at_s: 3.0,
                angle_rad: std::f64::consts::PI,
            },
            swim_s: 20.0,
            coast_s: 5.0,
            start: [if port { 0.12 } else { 0.48 }, y0 + 0.5, 90f64.to_radians()],
        },
        crate::truth::case::RunSpec {
            name: "run-03".into(),
            plan: Plan::Sweep {
                freq_hz: [0.55, 1.15],
                amp_rad: amp,
            },
            swim_s: 14.0,
            coast_s: 5.0,
            start: [0.28 + 0.04 * rng.uniform(), y0, 90f64.to_radians()],
        },
    ];
    let case = Case {
        design: design.clone(),
        seed: rng.next_u64() >> 11,
        frames: false,
        measurement: Default::default(),
        pilot: PilotSpec {
            reaction_s: 0.2 + 0.4 * rng.uniform(),
            irregularity: 0.01 + 0.05 * rng.uniform(),
            heading_hold: true,
        },
        effects,
        runs,
    };
    (case, (port, y0))
}

/// The effect's signal in units of the measurement noise: the RMS difference of O_b's path
/// with and without the case's effects, over the held-out run, divided by the position noise.
pub fn signal_over_noise(case: &Case) -> f64 {
    let run = case.runs.last().expect("three runs");
    let sim = |e: &TankEffects| {
        let t = crate::truth::tank(&case.design, e);
        crate::truth::simulate(
            &t,
            &case.design,
            run,
            &case.pilot,
            crate::truth::FPS,
            case.seed,
        )
        .ok()
    };
    let (Some(a), Some(b)) = (sim(&TankEffects::default()), sim(&case.effects)) else {
        return f64::NAN;
    };
    let ss: f64 = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p.pose()[0] - q.pose()[0]).powi(2) + (p.pose()[1] - q.pose()[1]).powi(2))
        .sum();
    (ss / a.len() as f64).sqrt() / case.measurement.position_noise_m
}

/// Scores of a bench.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Scores {
    /// Cases.
    pub cases: usize,
    /// Cases whose predicted set equals the true set.
    pub exact: usize,
    /// Effect-free cases, and those with a predicted effect (false alarms).
    pub effect_free: usize,
    /// False alarms on effect-free cases.
    pub false_alarms: usize,
    /// Per effect: (cases with it, cases where it was predicted).
    pub per_effect: std::collections::BTreeMap<String, (usize, usize)>,
    /// Fault isolation (Frisk, Krysander and Jung 2017, the Fault Diagnosis Toolbox's
    /// isolation-performance matrix on test-cell data): true class -> named class -> count.
    /// A case's true classes are its catalog effects, or its kind where it holds none
    /// (`none`, `parameters`, `outside`); its named classes are the verdict's effects, or the
    /// verdict where it names none (`none`, `parametric_only`, `unexplained`). A case with
    /// two true or two named classes counts in every pair.
    pub isolation: std::collections::BTreeMap<String, std::collections::BTreeMap<String, usize>>,
    /// Per case kind: verdict kind -> cases.
    pub verdicts: std::collections::BTreeMap<String, std::collections::BTreeMap<String, usize>>,
    /// Per case kind: (cases, exact).
    pub per_kind: std::collections::BTreeMap<String, (usize, usize)>,
}

/// A case's true classes for [`Scores::isolation`]: its effects, or its kind where it holds
/// none.
pub fn true_classes(o: &Outcome) -> Vec<String> {
    let mut t = o.truth.clone();
    t.sort();
    if t.is_empty() { vec![o.kind.clone()] } else { t }
}

/// A case's named classes for [`Scores::isolation`]: the verdict's effects, or the verdict
/// where it names none.
pub fn named_classes(o: &Outcome) -> Vec<String> {
    let mut p = o.predicted.clone();
    p.sort();
    if p.is_empty() { vec![o.verdict.clone()] } else { p }
}

/// One scored case: its kind, true effects, the verdict's kind and effects.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The case kind ([`KINDS`]).
    pub kind: String,
    /// The true catalog effects.
    pub truth: Vec<String>,
    /// The verdict's kind.
    pub verdict: String,
    /// The verdict's effects.
    pub predicted: Vec<String>,
}

/// Whether an outcome is exact: the verdict's kind is the one its case kind expects, and its
/// effects are the true set.
pub fn exact(o: &Outcome) -> bool {
    let (mut t, mut p) = (o.truth.clone(), o.predicted.clone());
    t.sort();
    p.sort();
    let expected = KINDS.iter().find(|k| k.0 == o.kind).map_or("", |k| k.1);
    t == p && o.verdict == expected
}

/// Scores outcomes.
pub fn score(results: &[Outcome]) -> Scores {
    use std::collections::BTreeMap;
    let mut s = Scores {
        cases: results.len(),
        exact: 0,
        effect_free: 0,
        false_alarms: 0,
        per_effect: BTreeMap::new(),
        isolation: BTreeMap::new(),
        verdicts: BTreeMap::new(),
        per_kind: BTreeMap::new(),
    };
    for o in results {
        let (mut t, mut p) = (o.truth.clone(), o.predicted.clone());
        t.sort();
        p.sort();
        let hit = exact(o);
        if hit {
            s.exact += 1;
        }
        let k = s.per_kind.entry(o.kind.clone()).or_insert((0, 0));
        k.0 += 1;
        k.1 += usize::from(hit);
        *s.verdicts
            .entry(o.kind.clone())
            .or_default()
            .entry(o.verdict.clone())
            .or_default() += 1;
        if o.kind == "none" {
            s.effect_free += 1;
            if !p.is_empty() {
                s.false_alarms += 1;
            }
        }
        for e in &t {
            let entry = s.per_effect.entry(e.clone()).or_insert((0, 0));
            entry.0 += 1;
            if p.contains(e) {
                entry.1 += 1;
            }
        }
        for a in true_classes(o) {
            for b in named_classes(o) {
                *s.isolation.entry(a.clone()).or_default().entry(b).or_default() += 1;
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_count_exact_sets_and_false_alarms() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let o = |kind: &str, t: &[&str], verdict: &str, p: &[&str]| Outcome {
            kind: kind.into(),
            truth: s(t),
            verdict: verdict.into(),
            predicted: s(p),
        };
        let r = vec![
            o("none", &[], "none", &[]),
            o("none", &[], "effects", &["tether"]),
            o("one", &["tether"], "effects", &["tether"]),
            o(
                "two",
                &["tether", "skin_friction"],
                "effects",
                &["skin_friction"],
            ),
            o("parameters", &[], "none", &[]),
            o("outside", &[], "unexplained", &[]),
            o("one", &["current"], "parametric_only", &[]),
        ];
        let sc = score(&r);
        assert_eq!(
            (sc.cases, sc.exact, sc.effect_free, sc.false_alarms),
            (7, 3, 2, 1)
        );
        assert_eq!(sc.verdicts["parameters"]["none"], 1);
        assert_eq!(sc.per_effect["tether"], (2, 1));
        assert_eq!(sc.isolation["none"]["tether"], 1);
        assert_eq!(sc.isolation["none"]["none"], 1);
        assert_eq!(sc.isolation["tether"]["tether"], 1);
        assert_eq!(sc.isolation["tether"]["skin_friction"], 1);
        assert_eq!(sc.isolation["skin_friction"]["skin_friction"], 1);
        // A parameters-only case read as `none` is its own row, not an effect-free one.
        assert_eq!(sc.isolation["parameters"]["none"], 1);
        assert_eq!(sc.isolation["none"].values().sum::<usize>(), 2);
        // Exact per kind: both effect-free cases counted, one exact; the two-effect case not.
        assert_eq!(sc.per_kind["none"], (2, 1));
        assert_eq!(sc.per_kind["two"], (1, 0));
        assert_eq!(sc.per_kind["parameters"], (1, 0));
        assert_eq!(sc.per_kind["outside"], (1, 1));
        assert_eq!(sc.per_kind["one"], (2, 1));
        // Verdicts that name no effect are their own columns.
        assert_eq!(sc.isolation["outside"]["unexplained"], 1);
        assert_eq!(sc.isolation["current"]["parametric_only"], 1);
    }
}
