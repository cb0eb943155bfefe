//! The SIMD CPU batch (the generic step in vector lanes) against the scalar reference (the
//! same generic step in f64): the tolerances of the GPU agreement (`tests/all/gpu_agreement.rs`)
//! on 1,000 random designs, planar and 6-DOF, with and without every effect, in f64 lanes and
//! in the sweeps' f32 lanes (whose rounding is the GPU kernel's); every
//! instruction set this CPU has; divergence flagged at the same step with the neighbours
//! untouched; packs that cannot form falling back to the scalar path; and the counting type's
//! operation counts against the step's known structure.

use caudal::design::Design;
use caudal::engine::simd::{self, Isa, Precision};
use caudal::engine::simulate::rest_state;
use caudal::engine::{BatchConfig, Job, cpu};
use caudal::model::num::{Gather, Lanes, Real};
use caudal::model::swimmer::{Inputs, Mode, STATE_LEN, Swimmer};

use crate::common;

use common::agreement::{assert_agree, random_jobs};

fn agree(mode: Mode, seed: u64, effects: bool, duration_s: f64) {
    let jobs = random_jobs(1000, seed, effects);
    let cfg = BatchConfig {
        mode,
        dt_s: 0.004,
        duration_s,
    };
    let t = std::time::Instant::now();
    let v = simd::run(&jobs, &cfg, &|_| {});
    let tv = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let c = cpu::run(&jobs, &cfg, &|_| {});
    let tc = t.elapsed().as_secs_f64();
    eprintln!(
        "{mode:?} (effects {effects}): SIMD ({}) {tv:.2} s, scalar {tc:.2} s",
        Isa::detect().name()
    );
    assert_agree(&jobs, &c, &v, mode, cfg.dt_s, "SIMD against scalar");
    let t = std::time::Instant::now();
    let f = simd::run_at(Isa::detect(), Precision::F32, &jobs, &cfg, &|_| {});
    eprintln!(
        "{mode:?} (effects {effects}): f32 lanes ({} of {}) {:.2} s",
        Isa::detect().lanes_of(Precision::F32),
        Isa::detect().name(),
        t.elapsed().as_secs_f64()
    );
    assert_agree(
        &jobs,
        &c,
        &f,
        mode,
        cfg.dt_s,
        "f32 lanes against scalar f64",
    );
}

#[test]
fn simd_agrees_with_scalar_planar() {
    agree(Mode::Planar, 0x5eed_0001, false, 30.0);
}

#[test]
fn simd_agrees_with_scalar_six_dof() {
    agree(Mode::SixDof, 0x5eed_0002, false, 30.0);
}

#[test]
fn simd_agrees_with_scalar_with_every_effect_on() {
    agree(Mode::Planar, 0x5eed_0003, true, 10.0);
    agree(Mode::SixDof, 0x5eed_0004, true, 10.0);
}

/// Every instruction set this CPU has gives the same answers: the baseline, and AVX2 and
/// AVX-512 where present (the same lines, compiled three times).
#[test]
fn every_instruction_set_agrees() {
    let jobs = random_jobs(40, 0x15a, true);
    let cfg = BatchConfig {
        mode: Mode::SixDof,
        dt_s: 0.004,
        duration_s: 5.0,
    };
    let c = cpu::run(&jobs, &cfg, &|_| {});
    let best = Isa::detect();
    for isa in [Isa::Baseline, Isa::Avx2, Isa::Avx512] {
        if isa.lanes() > best.lanes() || (isa == Isa::Avx2 && best == Isa::Baseline) {
            eprintln!("{} not on this CPU", isa.name());
            continue;
        }
        let v = simd::run_with(isa, &jobs, &cfg, &|_| {});
        assert_agree(&jobs, &c, &v, cfg.mode, cfg.dt_s, isa.name());
        let f = simd::run_at(isa, Precision::F32, &jobs, &cfg, &|_| {});
        assert_agree(
            &jobs,
            &c,
            &f,
            cfg.mode,
            cfg.dt_s,
            &format!("{} f32", isa.name()),
        );
    }
}

/// An absurd instance in a pack is flagged at the step the scalar loop flags it, and its
/// neighbours' results are bit for bit those they get in a pack of their own.
#[test]
fn a_diverging_lane_is_flagged_and_its_neighbours_go_on() {
    let mut jobs = random_jobs(8, 7, false);
    let mut absurd = jobs[2].clone();
    absurd.swimmer.caudal_fin.lift_slope_per_rad = 1e9;
    absurd.swimmer.caudal_fin.half_rho_s = 1e6;
    jobs[2] = absurd;
    let cfg = BatchConfig {
        mode: Mode::Planar,
        dt_s: 0.004,
        duration_s: 5.0,
    };
    let mixed = simd::run(&jobs, &cfg, &|_| {});
    let scalar = cpu::run(&jobs[2..3], &cfg, &|_| {});
    let (k, why) = mixed[2]
        .acc
        .diverged
        .expect("the absurd instance is flagged");
    assert_eq!(
        scalar[0].acc.diverged,
        Some((k, why)),
        "at the scalar loop's step"
    );
    assert_eq!(mixed[2].final_state, scalar[0].final_state);
    for i in [0, 1, 3, 7] {
        let alone = simd::run(&jobs[i..i + 1], &cfg, &|_| {});
        assert!(mixed[i].acc.diverged.is_none());
        assert_eq!(mixed[i].final_state, alone[0].final_state);
        assert_eq!(mixed[i].acc, alone[0].acc);
    }
}

/// Jobs that cannot share a pack (one has pectoral fins, the next not) run on the scalar path:
/// exactly the scalar runner's results.
#[test]
fn mixed_structures_fall_back_to_the_scalar_path() {
    let mut jobs = random_jobs(6, 11, false);
    let mut d = Design::mcmastercarp();
    d.pectoral_fins = None;
    jobs[1] = Job::new(d.swimmer(), d.default_inputs(), rest_state());
    let sw: Vec<&Swimmer> = jobs[..4].iter().map(|j| &j.swimmer).collect();
    assert!(
        <Swimmer as Gather>::gather::<Lanes<4>>(&sw).is_none(),
        "the structures differ"
    );
    let cfg = BatchConfig {
        mode: Mode::SixDof,
        dt_s: 0.004,
        duration_s: 3.0,
    };
    let v = simd::run_with(Isa::Baseline, &jobs, &cfg, &|_| {});
    let c = cpu::run(&jobs, &cfg, &|_| {});
    for k in 0..4 {
        assert_eq!(
            v[k], c[k],
            "job {k}: a pack that cannot form is the scalar path"
        );
    }
}

/// One derivative in lanes equals the scalar derivative of each lane, function by function of
/// the step (to a few ulp: the lanes' sin, atan2, exp and ln are polynomials).
#[test]
fn the_derivative_in_lanes_is_each_lanes_derivative() {
    let jobs = random_jobs(4, 23, true);
    let sw: Swimmer<Lanes<4>> =
        Swimmer::gather(&jobs.iter().map(|j| &j.swimmer).collect::<Vec<_>>()).unwrap();
    let inp: Inputs<Lanes<4>> =
        Inputs::gather(&jobs.iter().map(|j| &j.inputs).collect::<Vec<_>>()).unwrap();
    let mut rng = common::Rng::new(5);
    for _ in 0..200 {
        let states: Vec<[f64; STATE_LEN]> = (0..4)
            .map(|_| {
                let mut s = [0.0; STATE_LEN];
                for x in &mut s {
                    *x = rng.range(-0.3, 0.3);
                }
                s[caudal::model::swimmer::idx::PHASE] = rng.range(0.0, 50.0);
                s
            })
            .collect();
        let s: [Lanes<4>; STATE_LEN] = std::array::from_fn(|k| Lanes::from_lanes(|i| states[i][k]));
        for mode in [Mode::Planar, Mode::SixDof] {
            let (d, loads, _) = sw.derivative_lanes(&s, &inp, mode);
            for (i, (job, st)) in jobs.iter().zip(&states).enumerate() {
                let (ds, ls) = job
                    .swimmer
                    .derivative_and_loads(st, &job.inputs, mode)
                    .unwrap();
                for k in 0..STATE_LEN {
                    let (a, b) = (d[k].lane(i), ds[k]);
                    assert!(
                        (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                        "{mode:?} lane {i} state {k}: {a} vs {b}"
                    );
                }
                let l = loads.lane(i);
                for k in 0..6 {
                    assert!((l.total[k] - ls.total[k]).abs() <= 1e-12 * ls.total[k].abs().max(1.0));
                }
            }
        }
    }
}

/// The counting type counts what the step's structure says: per derivative evaluation of
/// the prototype (with pectoral fins), planar: the tail phase and the heading (2 sin_cos), the
/// caudal fin's flow angle (1 atan2; the pectoral fins meet the flow level, their atan2 is
/// skipped), the three fins' speeds (3 sqrt); 6-DOF: the tail phase and the attitude's three
/// angles, shared by the rotation and the Euler rates (4 sin_cos), the pectoral fins' flow
/// angles too (3 atan2). Four evaluations a step, the two midpoint stages sharing the tail
/// phase's sin_cos (one fewer a step), and once a step the pectoral fins' pitch (2 sin_cos:
/// their sin α comes from the angle-sum identity, not a sine per evaluation).
#[test]
fn the_counting_type_counts_the_steps_structure() {
    let d = Design::mcmastercarp();
    assert!(d.pectoral_fins.is_some());
    let sw = d.swimmer();
    let inp = d.default_inputs();
    let p = caudal::engine::roofline::step_counts(&sw, &inp, Mode::Planar, 0.002);
    assert_eq!((p.sin_cos, p.atan2, p.sqrt, p.exp, p.ln), (9, 4, 12, 0, 0));
    let s = caudal::engine::roofline::step_counts(&sw, &inp, Mode::SixDof, 0.002);
    assert_eq!((s.sin_cos, s.atan2, s.sqrt), (17, 12, 12));
    assert!(s.arithmetic() > p.arithmetic());
    // Deterministic: the same step counts the same.
    assert_eq!(
        p,
        caudal::engine::roofline::step_counts(&sw, &inp, Mode::Planar, 0.002)
    );
}
