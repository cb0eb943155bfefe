//! Fit a collection from Rust: runs recorded in caudal's independent tank model (the nominal
//! case, `designs/truth/nominal.toml`), written as a swimmer-run/1 collection, then the default
//! coefficients fitted to its first runs and checked on the last.
//!
//!     cargo run --release --example fit [COLLECTION]
//!
//! With a COLLECTION (a folder of swimmer-run/1 runs) it fits that instead.

use caudal::{Backend, Design, Drive, FitRequest, TankCase, fit_collection, tank_runs};
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scratch;
    let collection: PathBuf = match std::env::args().nth(1) {
        Some(p) => PathBuf::from(p),
        None => {
            let case_file =
                Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/truth/nominal.toml");
            let case = TankCase::load(&case_file)?;
            scratch =
                std::env::temp_dir().join(format!("caudal-example-fit-{}", std::process::id()));
            for (name, bytes) in tank_runs(&case, 1)? {
                let path = scratch.join(name);
                std::fs::create_dir_all(path.parent().expect("a run file is in a run folder"))?;
                std::fs::write(path, bytes)?;
            }
            scratch.clone()
        }
    };
    let design = Design::mcmastercarp();
    let request = FitRequest {
        collection: &collection,
        design: &design,
        train: &[],
        test: &[],
        free: &[],
        max_iter: 60,
        backend: &Backend::Cpu,
        window_s: 3.0,
        shooting: false,
        reference: None,
        reference_design: None,
        from_s: None,
        channels: [true; 3],
        drive: Drive::Fin,
    };
    let fit = fit_collection(&request)?;
    println!(
        "fitted on {:?}, held out {:?} ({:.1} s)",
        fit.report.train_runs, fit.report.heldout_runs, fit.report.wall_s
    );
    for (c, v) in fit.free.iter().zip(&fit.theta) {
        println!("  {:28} {v:8.4}  in [{}, {}]", c.name, c.lower, c.upper);
    }
    for (stage, nrmse) in &fit.heldout {
        let channels: Vec<String> = nrmse.iter().map(|(k, v)| format!("{k} {v:.3}")).collect();
        println!("  held-out NRMSE {stage:13} {}", channels.join("  "));
    }
    if collection.starts_with(std::env::temp_dir()) {
        std::fs::remove_dir_all(&collection)?;
    }
    Ok(())
}
