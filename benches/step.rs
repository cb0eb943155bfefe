//! The RK4 step of one swimmer, 6-DOF and planar: instance-steps per second on one core.

use caudal::design::Design;
use caudal::model::swimmer::Mode;
use caudal::simulate::rest_state;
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
criterion_main!(benches);
