//! The RK4 step of one swimmer, 6-DOF and planar (instance-steps per second on one core), and
//! the CPU batch runners, scalar and SIMD, on 1 and 2 threads.

use caudal::design::Design;
use caudal::engine::simulate::rest_state;
use caudal::model::swimmer::Mode;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

const STEPS: u64 = 1000;

fn step(c: &mut Criterion) {
    let d = Design::mcmastercarp();
    let sw = d.swimmer();
    let inputs = d.default_inputs();
    let mut g = c.benchmark_group("rk4_step");
    g.throughput(Throughput::Elements(STEPS));
    for (name, mode) in [("planar", Mode::Planar), ("6dof", Mode::SixDof)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = rest_state();
                for _ in 0..STEPS {
                    s = sw.step_rk4(black_box(&s), &inputs, mode, 0.002).unwrap();
                }
                s
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step);

/// The CPU batch runners, scalar and SIMD side by side, over 256 instances on 1 and 2
/// threads, planar and 6-DOF.
fn batch(c: &mut Criterion) {
    use caudal::engine::{BatchConfig, Job, cpu, simd};
    let d = Design::mcmastercarp();
    let jobs: Vec<Job> = (0..256)
        .map(|k| {
            let mut dk = d.clone();
            dk.caudal_fin.fin.aspect_ratio = 3.0 + 0.03 * k as f64;
            Job::new(dk.swimmer(), dk.default_inputs(), rest_state())
        })
        .collect();
    for (group, mode) in [
        ("cpu_batch_planar", Mode::Planar),
        ("cpu_batch_6dof", Mode::SixDof),
    ] {
        let cfg = BatchConfig {
            mode,
            dt_s: 0.002,
            duration_s: 1.0,
        };
        let mut g = c.benchmark_group(group);
        g.sample_size(10);
        g.throughput(Throughput::Elements(jobs.len() as u64 * cfg.steps()));
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            g.bench_function(format!("scalar_{threads}_threads"), |b| {
                b.iter(|| pool.install(|| cpu::run(black_box(&jobs), &cfg, &|_| {})))
            });
            let isa = simd::Isa::detect();
            g.bench_function(format!("simd_{}_{threads}_threads", isa.name()), |b| {
                b.iter(|| pool.install(|| simd::run(black_box(&jobs), &cfg, &|_| {})))
            });
            g.bench_function(format!("simd_f32_{}_{threads}_threads", isa.name()), |b| {
                b.iter(|| {
                    pool.install(|| {
                        simd::run_at(isa, simd::Precision::F32, black_box(&jobs), &cfg, &|_| {})
                    })
                })
            });
        }
        g.finish();
    }
}

criterion_group!(batches, batch);
criterion_main!(benches, batches);
