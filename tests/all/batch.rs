//! The CPU batch against single-instance simulation, and divergence isolation.

use caudal::design::Design;
use caudal::engine::simulate::{SimConfig, rest_state, simulate, summarize, summary_of};
use caudal::engine::{BatchConfig, Job, cpu};
use caudal::model::swimmer::Mode;

/// The batch gives exactly (bit for bit) what `caudal simulate` gives: final state and
/// every summary metric.
#[test]
fn cpu_batch_equals_simulate() {
    let base = Design::mcmastercarp();
    let mut jobs = Vec::new();
    let mut singles = Vec::new();
    for (k, (f, a, b)) in [(0.85, 18.27, 0.0), (1.2, 12.0, 6.0), (0.6, 25.0, -9.0)]
        .into_iter()
        .enumerate()
    {
        let mut d = base.clone();
        d.caudal_fin.fin.aspect_ratio = 4.0 + 2.0 * k as f64;
        let sw = d.swimmer();
        let mut inputs = d.default_inputs();
        inputs.tail.freq_hz = f;
        inputs.tail.amp_rad = f64::to_radians(a);
        inputs.tail.bias_rad = f64::to_radians(b);
        for mode in [Mode::Planar, Mode::SixDof] {
            let cfg = SimConfig {
                duration_s: 10.0,
                dt_s: 0.002,
                frame_rate_hz: 30.0,
                mode,
                inputs,
                initial: rest_state(),
            };
            let tr = simulate(&sw, &cfg);
            singles.push((d.clone(), cfg.clone(), tr));
            jobs.push((Job::new(sw.clone(), inputs, rest_state()), mode));
        }
    }
    for ((job, mode), (d, cfg, tr)) in jobs.iter().zip(&singles) {
        let bc = BatchConfig {
            mode: *mode,
            dt_s: tr.dt_s,
            duration_s: tr.steps as f64 * tr.dt_s,
        };
        assert_eq!(bc.steps(), tr.steps);
        let out = cpu::run(std::slice::from_ref(job), &bc, &|_| {});
        assert_eq!(out[0].final_state, *tr.states.last().unwrap());
        assert_eq!(out[0].acc, tr.acc);
        let a = summary_of(
            &d.name,
            &job.swimmer,
            &job.inputs,
            *mode,
            &out[0].acc,
            &out[0].windows,
            bc.dt_s,
        );
        let b = summarize(d, &job.swimmer, cfg, tr);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

/// An absurd design diverges, is flagged, and its neighbours' results are unaffected.
#[test]
fn divergence_is_flagged_and_isolated() {
    let good = Design::mcmastercarp();
    let sw = good.swimmer();
    let inputs = good.default_inputs();
    let mut absurd = sw.clone();
    // A fin with an enormous lift slope and no mass to speak of: the step blows up.
    absurd.caudal_fin.lift_slope_per_rad = 1e9;
    absurd.caudal_fin.half_rho_s = 1e6;
    let job = |s: &caudal::model::swimmer::Swimmer| Job::new(s.clone(), inputs, rest_state());
    let cfg = BatchConfig {
        mode: Mode::Planar,
        dt_s: 0.002,
        duration_s: 5.0,
    };
    let alone = cpu::run(&[job(&sw)], &cfg, &|_| {});
    let mixed = cpu::run(&[job(&sw), job(&absurd), job(&sw)], &cfg, &|_| {});
    assert!(
        mixed[1].acc.diverged.is_some(),
        "the absurd instance is flagged"
    );
    assert!(mixed[1].acc.finish(&mixed[1].windows, cfg.dt_s).is_none());
    for k in [0, 2] {
        assert!(mixed[k].acc.diverged.is_none());
        assert_eq!(mixed[k].final_state, alone[0].final_state);
        assert_eq!(mixed[k].acc, alone[0].acc);
    }
}
