//! The GPU kernel (f32) against the CPU reference (f64) for 400 randomised designs and tail
//! gains over 30 s of simulated time, planar and 6-DOF.
//!
//! Runs on whatever adapter wgpu finds; CI installs Mesa's lavapipe so the WGSL runs on the
//! CPU there. Under `CI=true` a missing adapter fails the test; elsewhere it says loudly that
//! it could not run.
//!
//! ## Tolerance
//!
//! f32 rounds each operation to ε = 6e-8 relative. The lowered constants carry that error
//! once, which moves a steady state by O(ε) relative. The swimmer is damped (velocity time
//! constants τ of 1-5 s), so per-step rounding in the velocities does not grow without bound:
//! it saturates near ε·√(τ/dt)·|v| ≈ 6e-8·35 ≈ 2e-6 relative. Positions and heading integrate
//! those errors: over T = 30 s, δx ≲ T·δu + L·δψ with L the distance swum (≈ 3 m). The tail
//! phase is computed from the step index (`shaders/step.wgsl`), good to about ε·(cycles swum)
//! ≈ 2e-6 cycles, so the oscillating parts of u, v, r stay in phase. Allowing a factor of
//! about 100 over these estimates for the worst of 400 random designs (and for the
//! transcendental functions, whose f32 accuracy WGSL leaves to the implementation): mean
//! speeds agree to 1e-3 relative, powers to 2e-3, efficiency to 2e-3 (plus 1e-5, for the
//! designs whose fin power is near zero), final velocities to 2e-3 of the steady speed (plus
//! 1e-5), heading, roll and pitch to 2e-3 rad and positions to 2e-3 m plus 1e-3 relative.
//! Measured on lavapipe: the worst instance uses at most half of any of these (the test
//! prints the ratios).

use caudal::design::Design;
use caudal::engine::gpu::GpuRunner;
use caudal::engine::{BatchConfig, cpu};
use caudal::model::swimmer::Mode;

use crate::common;

use common::agreement::{assert_agree, random_jobs};

fn runner() -> Option<GpuRunner> {
    common::gpu_runner("GPU agreement")
}

fn agree(mode: Mode, seed: u64, effects: bool) {
    let Some(gpu) = runner() else { return };
    let jobs = random_jobs(400, seed, effects);
    assert!(jobs.iter().all(|j| j.swimmer.effects().any() == effects));
    let cfg = BatchConfig {
        mode,
        dt_s: 0.004,
        duration_s: 30.0,
    };
    let t = std::time::Instant::now();
    let g = gpu.run(&jobs, &cfg).unwrap();
    let tg = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let c = cpu::run(&jobs, &cfg, &|_| {});
    let tc = t.elapsed().as_secs_f64();
    eprintln!(
        "{mode:?}: GPU {tg:.2} s, CPU {tc:.2} s for {} instance-steps",
        jobs.len() as u64 * cfg.steps()
    );
    assert_agree(&jobs, &c, &g, mode, cfg.dt_s, "GPU against CPU");
}

#[test]
fn gpu_agrees_with_cpu_planar() {
    agree(Mode::Planar, 0x5eed_0001, false);
}

/// The same with every effect of the catalog on, at random coefficients.
#[test]
fn gpu_agrees_with_cpu_with_every_effect_on() {
    agree(Mode::Planar, 0x5eed_0003, true);
    agree(Mode::SixDof, 0x5eed_0004, true);
}

#[test]
fn gpu_agrees_with_cpu_six_dof() {
    agree(Mode::SixDof, 0x5eed_0002, false);
}

/// A batch with every effect off runs the lean kernel (the catalog's branches compiled out,
/// the base state alone integrated); one with any effect on runs the full one. On instances
/// whose effects are off the two give the same results: 200 effects-off designs alone, then
/// beside one design with every effect on, planar and 6-DOF.
#[test]
fn the_lean_kernel_gives_the_full_kernels_results() {
    use caudal::engine::gpu::wgsl::Kernel;
    let Some(gpu) = runner() else { return };
    let plain = random_jobs(200, 0x1ea1, false);
    let mut mixed = plain.clone();
    mixed.extend(random_jobs(1, 0x1ea2, true));
    let lower = |jobs: &[caudal::engine::Job]| -> Vec<caudal::engine::gpu::layout::Params> {
        jobs.iter()
            .map(|j| {
                let w = caudal::engine::metrics::Windows::new(1000, 0.004, j.inputs.tail.freq_hz);
                caudal::engine::gpu::layout::Params::lower(&j.swimmer, &j.inputs, &w, 0.0, 0.004)
            })
            .collect()
    };
    assert_eq!(GpuRunner::kernel_for(&lower(&plain)), Kernel::Lean);
    assert_eq!(GpuRunner::kernel_for(&lower(&mixed)), Kernel::Full);
    for mode in [Mode::Planar, Mode::SixDof] {
        let cfg = BatchConfig {
            mode,
            dt_s: 0.004,
            duration_s: 10.0,
        };
        let lean = gpu.run(&plain, &cfg).unwrap();
        let full = gpu.run(&mixed, &cfg).unwrap();
        let mut worst = 0.0f64;
        for (k, (a, b)) in lean.iter().zip(&full).enumerate() {
            assert_eq!(a.acc.diverged, b.acc.diverged, "{mode:?} instance {k}");
            for (x, y) in a.final_state.iter().zip(&b.final_state) {
                let d = (x - y).abs() / (1e-3 + x.abs());
                worst = worst.max(d);
                assert!(d < 1e-5, "{mode:?} instance {k}: {x} against {y}");
            }
        }
        eprintln!("{mode:?}: lean against full kernel, worst relative difference {worst:.1e}");
    }
}

/// On the GPU too, an absurd instance is flagged and its neighbours' results are exactly
/// those they get alone.
#[test]
fn gpu_flags_divergence_without_touching_neighbours() {
    let Some(gpu) = runner() else { return };
    let mut jobs = random_jobs(3, 7, false);
    let mut absurd = jobs[1].clone();
    absurd.swimmer.caudal_fin.lift_slope_per_rad = 1e9;
    absurd.swimmer.caudal_fin.half_rho_s = 1e6;
    jobs[1] = absurd;
    let cfg = BatchConfig {
        mode: Mode::Planar,
        dt_s: 0.004,
        duration_s: 5.0,
    };
    let mixed = gpu.run(&jobs, &cfg).unwrap();
    assert!(
        mixed[1].acc.diverged.is_some(),
        "the absurd instance is flagged"
    );
    assert!(
        cpu::run(&jobs[1..2], &cfg, &|_| {})[0]
            .acc
            .diverged
            .is_some(),
        "and the CPU agrees"
    );
    for k in [0, 2] {
        let alone = gpu.run(&jobs[k..k + 1], &cfg).unwrap();
        assert!(mixed[k].acc.diverged.is_none());
        assert_eq!(mixed[k].final_state, alone[0].final_state);
        assert_eq!(mixed[k].acc, alone[0].acc);
    }
}

/// The fit's output-error batches (replays driven by recorded fin motion, tracking error
/// accumulated on the device) agree with the CPU: the cost of each candidate within 1e-3
/// relative (open-loop replays of 24-28 s; the f32 error estimate above, with the fin drive
/// interpolated in f32, allows that with a wide margin).
#[test]
fn gpu_replay_batches_agree_with_cpu() {
    let Some(gpu) = runner() else { return };
    let gpu = caudal::engine::Backend::Gpu(Box::new(gpu));
    let own = tempfile::tempdir().unwrap();
    let dir = common::collection(own.path());
    replay_batches_agree(&gpu, &dir);
    same_fit(&gpu, &dir);
    if let Some(d) = common::shared("open-nominal") {
        replay_batches_agree(&gpu, &d);
    }
}

fn replay_batches_agree(gpu: &caudal::engine::Backend, dir: &std::path::Path) {
    use caudal::ident::fit::{Problem, bulk_cost};
    use caudal::ident::replay::Recording;
    use caudal::track::savgol::SavGol;
    let recs: Vec<Recording> = caudal::io::run::collection(dir)
        .unwrap()
        .iter()
        .take(2)
        .map(|d| {
            Recording::from_run(
                &caudal::io::run::Run::load(d).unwrap(),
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
        })
        .collect();
    let d = Design::mcmastercarp();
    let free: Vec<String> = ["drag.lateral_scale", "caudal_fin.lift_slope_scale"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let pb = Problem::new(&d, &free, &recs).unwrap();
    let cands: Vec<Vec<f64>> = vec![
        vec![1.0, 1.0],
        vec![2.0, 0.5],
        vec![3.0, 0.2],
        vec![0.5, 0.9],
    ];
    let cpu = bulk_cost(&pb, &cands, &caudal::engine::Backend::Cpu).unwrap();
    let g = bulk_cost(&pb, &cands, gpu).unwrap();
    // The residual vectors the Levenberg-Marquardt steps are built from agree frame by frame.
    let rc =
        caudal::ident::fit::bulk_residuals(&pb, &cands, &caudal::engine::Backend::Cpu).unwrap();
    let rg = caudal::ident::fit::bulk_residuals(&pb, &cands, gpu).unwrap();
    for ((cc, vc), (cg, vg)) in rc.iter().zip(&rg) {
        assert_eq!(vc.len(), vg.len());
        assert!((cc - cg).abs() < 1e-3 * cc, "cost CPU {cc} GPU {cg}");
        let scale = vc.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = vc
            .iter()
            .zip(vg)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("residuals: worst difference {worst:.3e} of largest {scale:.3e}");
        assert!(
            worst < 2e-3 * scale,
            "residuals differ by {worst} (largest {scale})"
        );
        // Their squares sum to the cost.
        let sum: f64 = vc.iter().map(|x| x * x).sum();
        assert!((sum - cc).abs() < 1e-9 * cc, "{sum} vs {cc}");
    }
    for (a, b) in cpu.iter().zip(&g) {
        eprintln!("cost CPU {a:.6} GPU {b:.6}");
        assert!(
            a.is_finite() && (a - b).abs() < 1e-3 * a,
            "CPU {a} vs GPU {b}"
        );
    }
}

/// The same fit on either backend: a few Levenberg-Marquardt iterations of the output error,
/// every batch on the GPU or on the CPU, end at the same cost (1e-5 relative) and the same
/// coefficients within 2e-3 of each one's scale (a tenth of its range; measured 7e-4 on the
/// lateral drag, whose valley is flat, at costs equal to 6 digits).
fn same_fit(gpu: &caudal::engine::Backend, dir: &std::path::Path) {
    use caudal::ident::fit::{Problem, output_error};
    use caudal::ident::replay::Recording;
    let recs: Vec<Recording> = caudal::io::run::collection(dir)
        .unwrap()
        .iter()
        .take(2)
        .map(|d| Recording::standard(&caudal::io::run::Run::load(d).unwrap()).unwrap())
        .collect();
    let d = Design::mcmastercarp();
    let free: Vec<String> = ["drag.axial_scale", "drag.lateral_scale"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let pb = Problem::new(&d, &free, &recs).unwrap();
    let start = [1.0, 1.0];
    let (tc, cc, _) =
        output_error(&pb, &start, &[true; 2], 4, &caudal::engine::Backend::Cpu).unwrap();
    let (tg, cg, _) = output_error(&pb, &start, &[true; 2], 4, gpu).unwrap();
    eprintln!("fit CPU {tc:?} ({cc:.6}), GPU {tg:?} ({cg:.6})");
    assert!(
        (tc[0] - start[0]).abs() + (tc[1] - start[1]).abs() > 1e-3,
        "the fit moved"
    );
    assert!((cc - cg).abs() < 1e-5 * cc, "cost CPU {cc} GPU {cg}");
    for ((a, b), c) in tc.iter().zip(&tg).zip(&pb.free) {
        let scale = (0.1 * (c.upper - c.lower)).min(1.0);
        assert!(
            (a - b).abs() < 2e-3 * scale,
            "{}: CPU {a} vs GPU {b}",
            c.name
        );
    }
}
