//! Run a batch from Rust: 64 variants of the prototype (tail-beat frequency against caudal fin
//! aspect ratio) as one batch on the SIMD CPU runner, each instance with its own design.
//!
//!     cargo run --release --example batch

use caudal::{Backend, BatchConfig, Design, Job, Mode, key, rest_state, summary_of};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ar = key("caudal_fin.aspect_ratio")?;
    let freq = key("tail.freq_hz")?;
    let mut designs = Vec::new();
    for i in 0..8 {
        for j in 0..8 {
            let mut d = Design::mcmastercarp();
            ar.set(&mut d, 3.0 + i as f64)?;
            freq.set(&mut d, 0.5 + 0.25 * j as f64)?;
            d.validate(std::path::Path::new("<example>"))?;
            designs.push(d);
        }
    }
    let jobs: Vec<Job> = designs
        .iter()
        .map(|d| Job::new(d.swimmer(), d.default_inputs(), rest_state()))
        .collect();
    let cfg = BatchConfig {
        mode: Mode::Planar,
        dt_s: 0.002,
        duration_s: 20.0,
    };
    let started = std::time::Instant::now();
    let outcomes = Backend::Cpu.run(&jobs, &cfg, &|_, _| {})?;
    let wall = started.elapsed().as_secs_f64();
    let mut best = (f64::NEG_INFINITY, 0);
    for (k, (job, o)) in jobs.iter().zip(&outcomes).enumerate() {
        let s = summary_of(
            "batch",
            &job.swimmer,
            &job.inputs,
            cfg.mode,
            &o.acc,
            &o.windows,
            cfg.dt_s,
        );
        if s.failure.is_none() && s.steady_surge_speed_m_s > best.0 {
            best = (s.steady_surge_speed_m_s, k);
        }
    }
    let d = &designs[best.1];
    println!(
        "{} instances x {} steps in {wall:.2} s; fastest: AR {} at {} Hz, {:.4} m/s",
        jobs.len(),
        cfg.steps(),
        ar.get(d).unwrap_or(f64::NAN),
        freq.get(d).unwrap_or(f64::NAN),
        best.0
    );
    Ok(())
}
