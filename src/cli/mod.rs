//! The command line: one file per command (`caudal fit` in `fit.rs`, `caudal identify
//! volterra` in `volterra.rs`, `caudal gap-bench` in `gap_bench.rs`), each with the command's
//! arguments (clap `Args`, so `main.rs` only dispatches) and the function that runs the
//! library, writes the output directory and prints the text summary a person reads; helpers
//! several commands share are here.

mod bench;
mod calibrate;
mod diagnose;
pub mod exit;
mod fit;
mod gap_bench;
mod inspect;
mod keys;
mod merge;
mod optimize;
mod replay;
mod simulate;
mod sweep;
mod track;
mod truth;
mod volterra;

pub use bench::{BenchArgs, bench};
pub use calibrate::{CalibrateArgs, TransferArgs, calibrate, transfer_cmd as transfer};
pub use diagnose::{DiagnoseArgs, diagnose};
pub use fit::{FitArgs, fit};
pub use gap_bench::{BelowAccuracy, GapBenchArgs, gap_bench};
pub use inspect::{InspectArgs, inspect};
pub use keys::{KeysArgs, keys};
pub use merge::{MergeArgs, merge};
pub use optimize::{OptimizeArgs, optimize_cmd as optimize};
pub use replay::{ReplayArgs, replay};
pub use simulate::{SimulateArgs, simulate};
pub use sweep::{SweepArgs, sweep};
pub use track::{TrackArgs, track};
pub use truth::{TruthArgs, truth};
pub use volterra::{VolterraArgs, identify_volterra};

use anyhow::{Context, Result, bail};
use caudal::design::Design;
use caudal::engine::Backend;
use caudal::engine::record::to_run;
use caudal::engine::simulate::{rest_state, simulate as run_simulation, summarize};
use caudal::io::output::{check_dir, check_file, write_dir_atomically, write_files_atomically};
use caudal::model::swimmer::Mode;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `files` as the directory `dir` ([`write_dir_atomically`]: through a temporary
/// sibling, refused where something caudal did not write is in the way) and returns the
/// listing a command prints, `dir/{a, b, ...}`.
fn write_named(dir: &Path, files: &BTreeMap<String, Vec<u8>>) -> Result<String> {
    let refs: BTreeMap<&str, Vec<u8>> =
        files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    write_dir_atomically(dir, &refs)?;
    Ok(format!(
        "{}/{{{}}}",
        dir.display(),
        files.keys().cloned().collect::<Vec<_>>().join(", ")
    ))
}

/// `--backend`'s values, each with its help line.
fn backend_choices() -> impl clap::builder::TypedValueParser<Value = caudal::engine::BackendChoice>
{
    use caudal::engine::BackendChoice as B;
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(B::ALL.map(|b| {
        PossibleValue::new(b.name()).help(match b {
            B::Auto => "a GPU adapter that is a real device, else the CPU",
            B::Gpu => "a GPU adapter, or an error",
            B::Cpu => "the f64 rayon runner at SIMD width",
            B::CpuScalar => "the scalar f64 rayon runner, the reference",
        })
    }))
    .map(|s| s.parse::<B>().expect("a listed name parses"))
}

/// `--drive`'s values, each with its help line.
fn drive_choices() -> impl clap::builder::TypedValueParser<Value = caudal::ident::replay::Drive> {
    use caudal::ident::replay::Drive as D;
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(D::ALL.map(|d| {
        PossibleValue::new(d.name()).help(match d {
            D::Fin => "the recorded caudal fin pitch and heave",
            D::TailPlate => "the recorded tail plate angle through the identified transmission",
            D::Commands => "the recorded pilot commands through the design's transmission",
        })
    }))
    .map(|s| s.parse::<D>().expect("a listed name parses"))
}

fn column_name(short: &str, allowed: &[&str]) -> Result<String> {
    let full = match short {
        "theta_tp" | "theta_tp_rad" => "theta_tp_rad",
        "h_tp" | "h_tp_m" => "h_tp_m",
        "theta_cf" | "theta_cf_rad" => "theta_cf_rad",
        "h_cf" | "h_cf_m" => "h_cf_m",
        _ => "",
    };
    if !allowed.contains(&full) {
        bail!("`{short}`: expected one of {}", allowed.join(", "));
    }
    Ok(full.to_string())
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s}: expected I/N, e.g. 0/4"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .with_context(|| format!("--shard {s}: I is not a whole number"))?,
        n.trim()
            .parse()
            .with_context(|| format!("--shard {s}: N is not a whole number"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {s}: expected 0 <= I < N");
    }
    Ok((i, n))
}

fn load_design(path: &Option<PathBuf>) -> Result<Design> {
    Ok(match path {
        Some(p) => caudal::design::load(p)?,
        None => Design::mcmastercarp(),
    })
}

/// The one parser of every floating-point argument: a finite number within `[lo, hi]`, or a
/// usage error naming the flag, the value and the range (so NaN, infinities and absurd
/// magnitudes never reach the library).
#[derive(Debug, Clone, Copy)]
pub struct Finite {
    lo: f64,
    hi: f64,
}

/// A finite number in `[lo, hi]`.
pub const fn finite(lo: f64, hi: f64) -> Finite {
    Finite { lo, hi }
}

impl clap::builder::TypedValueParser for Finite {
    type Value = f64;

    fn parse_ref(
        &self,
        _cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> std::result::Result<f64, clap::Error> {
        let flag = arg.map_or("value".to_string(), |a| format!("--{}", a.get_id()));
        let flag = flag.replace('_', "-");
        let text = value.to_string_lossy();
        let v: f64 = text.trim().parse().unwrap_or(f64::NAN);
        if v.is_finite() && v >= self.lo && v <= self.hi {
            Ok(v)
        } else {
            Err(clap::Error::raw(
                clap::error::ErrorKind::ValueValidation,
                format!(
                    "{flag} {text}: expected a finite number in [{}, {}]\n",
                    self.lo, self.hi
                ),
            ))
        }
    }
}

fn print_inspection(d: &Design, out: &mut dyn Write) -> Result<()> {
    let i = d.inspect();
    writeln!(out, "design {}", i.name)?;
    writeln!(
        out,
        "  volume            {:.4e} m³  (displaces {:.4} kg)",
        i.volume_m3, i.displaced_mass_kg
    )?;
    writeln!(out, "  mass              {:.4} kg", i.mass_kg)?;
    let v3 = |v: [f64; 3]| format!("({:+.5}, {:+.5}, {:+.5}) m", v[0], v[1], v[2]);
    writeln!(out, "  centre of mass    {}", v3(i.centre_of_mass_m))?;
    writeln!(out, "  centre of buoy.   {}", v3(i.centre_of_buoyancy_m))?;
    writeln!(out, "  wetted area       {:.4e} m²", i.wetted_area_m2)?;
    writeln!(out, "  inertia about O_b [kg·m²]")?;
    for r in i.inertia_kg_m2 {
        writeln!(out, "    {:>11.4e} {:>11.4e} {:>11.4e}", r[0], r[1], r[2])?;
    }
    writeln!(
        out,
        "  equivalent spheroid a = {:.4} m, b = {:.4} m; Lamb k1 = {:.4}, k2 = {:.4}, k' = {:.4}",
        i.equivalent_spheroid_m[0],
        i.equivalent_spheroid_m[1],
        i.lamb_k1_k2_kprime[0],
        i.lamb_k1_k2_kprime[1],
        i.lamb_k1_k2_kprime[2]
    )?;
    writeln!(out, "  added mass (u v w p q r; kg, kg·m, kg·m²)")?;
    for r in i.added_mass {
        writeln!(
            out,
            "    {}",
            r.iter()
                .map(|x| format!("{x:>11.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
    }
    writeln!(out, "  tail length       {:.4} m", i.tail_length_m)?;
    for (name, f) in [
        ("caudal fin", Some(&i.caudal_fin)),
        ("pectoral fins", i.pectoral_fins.as_ref()),
    ] {
        let Some(f) = f else { continue };
        writeln!(
            out,
            "  {name}: S = {:.4e} m², b = {:.4} m, AR = {:.3}, taper = {:.3}, t/c = {:.2}",
            f.area_m2, f.span_m, f.aspect_ratio, f.taper, f.thickness
        )?;
        writeln!(
            out,
            "    c_r = {:.4} m, c_t = {:.4} m, MAC = {:.4} m at {:.4} m from the root",
            f.root_chord_m, f.tip_chord_m, f.mac_m, f.mac_span_station_m
        )?;
        writeln!(
            out,
            "    sweep LE {:.2}°, half chord {:.2}°, lift slope {:.4} /rad",
            f.sweep_le_deg, f.sweep_half_chord_deg, f.lift_slope_per_rad
        )?;
    }
    writeln!(
        out,
        "  caudal fin lift   {}",
        match &d.caudal_fin.large_angle {
            None => "a·α (thesis eq. 3.52)".to_string(),
            Some(l) => format!(
                "large-angle: (a/2)·sin 2α and a normal force K_v·sin α·|sin α|, K_v = {}",
                l.k_v
            ),
        }
    )?;
    let effects = d.effects.enabled();
    writeln!(
        out,
        "  effects           {}",
        if effects.is_empty() {
            "none (the thesis model)".to_string()
        } else {
            effects.join(", ")
        }
    )?;
    if let Some(s) = &d.servo {
        writeln!(
            out,
            "  tail servo        {:.3} N·m, {:.3} rad/s{}",
            s.torque_limit_n_m,
            s.rate_limit_rad_s,
            s.model
                .as_ref()
                .map_or(String::new(), |m| format!(" ({m})"))
        )?;
    }
    Ok(())
}

fn print_sweep(s: &caudal::sweep::SweepSummary, dir: &Path, out: &mut dyn Write) -> Result<()> {
    writeln!(
        out,
        "sweep {} over {} ({}): {} instances x {} steps on {} in {:.2} s = {:.3e} instance-steps/s; {} diverged",
        s.name,
        s.design,
        s.mode,
        s.instances,
        s.steps_per_instance,
        s.backend,
        s.wall_s,
        s.instance_steps_per_s,
        s.diverged
    )?;
    for (metric, b) in &s.best {
        let at: Vec<String> = b.point.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        writeln!(
            out,
            "  best {metric:<26} {:>10.4}  at {}",
            b.value,
            at.join(", ")
        )?;
    }
    // What was written, as its manifest lists it (the trajectories' runs counted, not listed).
    let listed = caudal::io::output::manifest(dir).unwrap_or_default();
    let order = |n: &String| match n.as_str() {
        "results.csv" => 0,
        "summary.json" => 1,
        "shard.json" => 2,
        _ if n.starts_with("heatmap_speed") || n.starts_with("line_speed") => 3,
        _ => 4,
    };
    let mut files: Vec<&String> = listed.iter().filter(|n| !n.starts_with("runs/")).collect();
    files.sort_by_key(|n| order(n));
    let runs = listed
        .iter()
        .filter(|n| n.starts_with("runs/") && n.ends_with("/run.toml"))
        .count();
    writeln!(
        out,
        "  wrote {}/{{{}}}{}",
        dir.display(),
        files
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        if runs > 0 {
            format!(" and {runs} trajectories under runs/")
        } else {
            String::new()
        }
    )?;
    Ok(())
}

fn print_summary(
    s: &caudal::engine::simulate::Summary,
    dir: &Path,
    wall: f64,
    out: &mut dyn Write,
) -> Result<()> {
    writeln!(
        out,
        "{} ({}): {:.3} Hz, tail plate {:.2}° ± bias {:.2}°, fin heave H = {:.4} m",
        s.design, s.mode, s.freq_hz, s.amp_deg, s.bias_deg, s.heave_amplitude_m
    )?;
    writeln!(
        out,
        "  steady surge speed   {:.4} m/s = {:.3} BL/s  (mean over the last {:.2} s{})",
        s.steady_surge_speed_m_s,
        s.steady_surge_speed_bl_s,
        s.window_s,
        if s.steady { "" } else { "; NOT yet steady" }
    )?;
    writeln!(
        out,
        "  Strouhal            H·ω/u = {:.3} (thesis eq. 3.47); 2fH/U = {:.3} (conventional)",
        s.strouhal_thesis, s.strouhal_conventional
    )?;
    writeln!(out, "  Reynolds (length)   {:.0}", s.reynolds_length)?;
    if let Some(r) = s.turning_radius_m {
        writeln!(
            out,
            "  turning radius      {:.3} m (mean yaw rate {:.2}°/s)",
            r,
            s.mean_yaw_rate_rad_s.to_degrees()
        )?;
    }
    if let Some(t) = s.time_to_90pct_s {
        writeln!(out, "  90 % of steady at   {t:.2} s")?;
    }
    writeln!(
        out,
        "  fin power           {:.3e} W (thrust power {:.3e} W): efficiency {:.3}, cost of transport {:.4} J/(kg·m)",
        s.fin_power_w, s.thrust_power_w, s.propulsive_efficiency, s.cost_of_transport_j_kg_m
    )?;
    writeln!(
        out,
        "  max angle of attack {:.1}°",
        s.max_angle_of_attack_deg
    )?;
    writeln!(
        out,
        "  tail servo          peak torque {:.2e} N·m, peak rate {:.2} rad/s (the fin's load about the tail plate; the commanded θ_TP)",
        s.servo_torque_n_m, s.servo_rate_rad_s
    )?;
    if let Some(f) = &s.failure {
        writeln!(out, "  STOPPED EARLY {f}")?;
    }
    writeln!(
        out,
        "  wrote {}/{{run.toml, kinematics.csv, summary.json, trajectory.png}} ({:.2} s)",
        dir.display(),
        wall
    )?;
    Ok(())
}
