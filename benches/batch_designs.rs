//! The batch `caudal.batch` runs from Python, run from Rust: a grid of caudal fin aspect ratio
//! against leading-edge sweep (the built-in design with the two keys set), swum from rest as
//! one batch on the CPU runner (`sweep::run_designs`), timed around that call as the Python
//! benchmark times `caudal.batch`. Prints instance-steps per second for each repeat.
//!
//!     cargo bench --bench batch_designs -- [N_AR N_SWEEP DURATION_S REPEATS]
//!
//! `benches/python/batch_overhead.py` runs it interleaved with the Python batch.

use caudal::engine::{Backend, BatchConfig};
use caudal::{Design, Mode, key};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let arg = |i: usize, default: f64| args.get(i).map_or(Ok(default), |a| a.parse::<f64>());
    let (n_ar, n_sweep) = (arg(0, 40.0)? as usize, arg(1, 25.0)? as usize);
    let (duration_s, repeats) = (arg(2, 20.0)?, arg(3, 1.0)? as usize);
    let (ar, sweep) = (
        key("caudal_fin.aspect_ratio")?,
        key("caudal_fin.sweep_le_deg")?,
    );
    let mut designs = Vec::new();
    for i in 0..n_ar {
        for j in 0..n_sweep {
            let mut d = Design::mcmastercarp();
            ar.set(&mut d, 2.0 + 10.0 * i as f64 / (n_ar - 1).max(1) as f64)?;
            sweep.set(&mut d, 60.0 * j as f64 / (n_sweep - 1).max(1) as f64)?;
            d.validate(std::path::Path::new("<bench>"))?;
            designs.push(d);
        }
    }
    let cfg = BatchConfig {
        mode: Mode::Planar,
        dt_s: 0.002,
        duration_s,
    };
    let points: Vec<(usize, Vec<f64>)> = (0..designs.len()).map(|i| (i, Vec::new())).collect();
    for _ in 0..repeats {
        let t0 = std::time::Instant::now();
        let rows = caudal::sweep::run_designs(
            "bench",
            &designs,
            points.clone(),
            &cfg,
            &Backend::Cpu,
            &|_, _| {},
        )?;
        let wall = t0.elapsed().as_secs_f64();
        assert_eq!(rows.len(), designs.len());
        println!(
            "{} instances x {} steps: {:.4e} instance-steps/s",
            designs.len(),
            cfg.steps(),
            (designs.len() as u64 * cfg.steps()) as f64 / wall
        );
    }
    Ok(())
}
