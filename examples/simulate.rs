//! Simulate one design from Rust: the built-in prototype with a larger caudal fin aspect
//! ratio, set through the design-key registry, swum from rest at the thesis' steady command.
//!
//!     cargo run --release --example simulate [ASPECT_RATIO]

use caudal::{Design, Mode, SimConfig, key, rest_state, simulate, summarize};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ar: f64 = std::env::args().nth(1).map_or(Ok(9.0), |a| a.parse())?;
    let mut design = Design::mcmastercarp();
    key("caudal_fin.aspect_ratio")?.set(&mut design, ar)?;
    design.validate(std::path::Path::new("<example>"))?;

    let swimmer = design.swimmer();
    let cfg = SimConfig {
        duration_s: 30.0,
        dt_s: 0.002,
        frame_rate_hz: 30.0,
        mode: Mode::Planar,
        inputs: design.default_inputs(),
        initial: rest_state(),
    };
    let trajectory = simulate(&swimmer, &cfg);
    let s = summarize(&design, &swimmer, &cfg, &trajectory);
    if let Some(why) = &s.failure {
        return Err(format!("the simulation stopped: {why}").into());
    }
    println!(
        "{} with AR {ar}: {} frames, steady surge {:.4} m/s, efficiency {:.3}",
        design.name,
        trajectory.states.len(),
        s.steady_surge_speed_m_s,
        s.propulsive_efficiency
    );
    Ok(())
}
