//! `caudal truth`: the tank's recordings of a case.

use anyhow::Result;
use caudal::io::output::{check_dir, write_dir_atomically};
use caudal::truth::Case;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

/// Generate recorded runs from a higher-fidelity tank (not caudal's model).
#[derive(Debug, Clone, clap::Args)]
pub struct TruthArgs {
    /// The case file (caudal-truth/1): design, effects, pilot, measurement, runs.
    case: PathBuf,
    /// Output collection directory (one swimmer-run/1 run per [[run]], and truth.json).
    #[arg(long)]
    out: PathBuf,
    /// Seed (overrides the case's); the same case and seed give the same bytes.
    #[arg(long)]
    seed: Option<u64>,
}

/// The labels of a generated collection: what the tank had switched on.
pub fn labels(case: &Case, seed: u64) -> serde_json::Value {
    let e = &case.effects;
    let mut on = serde_json::Map::new();
    let mut put = |name: &str, v: serde_json::Value| {
        on.insert(name.into(), v);
    };
    if let Some((s, tr)) = e.skin_friction {
        put(
            "skin_friction",
            serde_json::json!({"scale": s, "transition_re": tr}),
        );
    }
    if let Some(a) = e.lift_stall {
        put(
            "lift_stall",
            serde_json::json!({"stall_deg": a.to_degrees()}),
        );
    }
    if let Some(s) = e.unsteady_lift {
        put("unsteady_lift", serde_json::json!({"scale": s}));
    }
    if let Some(c) = e.body_sideslip_lift {
        put("body_sideslip_lift", serde_json::json!({"cy": c}));
    }
    if let Some([k, c, slack, ax, at]) = e.tether {
        put(
            "tether",
            serde_json::json!({"stiffness_n_m": k, "damping_n_s_m": c, "slack_m": slack,
                "anchor_x_m": ax, "attach_x_m": at,
                "dolly_lag_s": caudal::truth::DOLLY_LAG_S}),
        );
    }
    if let Some([s, d, sh]) = e.ambient_current {
        put(
            "ambient_current",
            serde_json::json!({"speed_m_s": s, "direction_deg": d.to_degrees(), "shear": sh}),
        );
    }
    if let Some((c, d)) = e.wave_drag {
        put("wave_drag", serde_json::json!({"cw": c, "depth_m": d}));
    }
    if let Some(h) = e.body_reactive_thrust {
        put("body_reactive_thrust", serde_json::json!({"height_m": h}));
    }
    if let Some(m) = e.tail_inertia {
        put("tail_inertia", serde_json::json!({"mass_kg": m}));
    }
    if let Some((cd, h)) = e.peduncle_drag {
        put(
            "peduncle_drag",
            serde_json::json!({"cd": cd, "height_m": h}),
        );
    }
    serde_json::json!({
        "format": "caudal-truth-labels/1",
        "seed": seed,
        "design": case.design.name,
        "effects": on,
        // The tank's own baseline, not an effect (`[tank]` in the case).
        "tank": {
            "kutta_fin": e.kutta_fin,
            "tail_stiffness_scale": e.tail_stiffness_scale.unwrap_or(1.0),
        },
        "runs": case.runs.iter().map(|r| r.name.clone()).collect::<Vec<_>>(),
    })
}

/// `caudal truth`.
pub fn truth(args: TruthArgs, out: &mut dyn Write) -> Result<()> {
    let case = Case::load(&args.case)?;
    check_dir(&args.out)?;
    let seed = args.seed.unwrap_or(case.seed);
    let t0 = std::time::Instant::now();
    let files = caudal::truth::generate(&case, seed)?;
    let mut all: BTreeMap<&str, Vec<u8>> =
        files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    let label = serde_json::to_vec_pretty(&labels(&case, seed))?;
    all.insert("truth.json", label);
    write_dir_atomically(&args.out, &all)?;
    writeln!(
        out,
        "wrote {} run{} ({} files) to {} in {:.1} s (seed {seed})",
        case.runs.len(),
        if case.runs.len() == 1 { "" } else { "s" },
        all.len(),
        args.out.display(),
        t0.elapsed().as_secs_f64()
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_labels_say_whether_the_fin_plate_keeps_its_munk_couple() {
        let head = "format = \"caudal-truth/1\"\n";
        let run = "[[run]]\nname = \"a\"\nswim_s = 2.0\n";
        let tank = |text: &str| {
            let c = Case::parse(text, std::path::Path::new("case.toml")).unwrap();
            labels(&c, 1)["tank"].clone()
        };
        assert_eq!(
            tank(&format!("{head}{run}")),
            serde_json::json!({"kutta_fin": false, "tail_stiffness_scale": 1.0})
        );
        assert_eq!(
            tank(&format!("{head}[tank]\nkutta_fin = true\n{run}"))["kutta_fin"],
            serde_json::json!(true)
        );
        let stiff = tank(&format!("{head}[tank]\ntail_stiffness_scale = 30\n{run}"));
        assert_eq!(stiff["tail_stiffness_scale"], serde_json::json!(30.0));
    }
}
