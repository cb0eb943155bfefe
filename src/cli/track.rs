//! `caudal track`: a recorded run's markers (or frames) turned into kinematics.

use super::*;
use caudal::io::run::run_files;

/// Turn a recorded run's marker blobs (or its frames) into kinematics, as thesis chapters
/// 4-5 do: writes kinematics.csv, derived.csv (u, v, r and their rates), markers.csv,
/// tracking.png and track.json into a new run directory.
#[derive(Debug, Clone, clap::Args)]
pub struct TrackArgs {
    /// The run directory (run.toml, camera.toml, markers.csv or frames/).
    run: PathBuf,
    /// Find the blobs in frames/ (Otsu, connected components) instead of reading markers.csv.
    #[arg(long)]
    from_frames: bool,
    /// The camera's i y at the first frame (m); the LEDs give it only to a multiple of
    /// their spacing. Default: the first frame's camera position is put in [0, spacing).
    #[arg(long, allow_negative_numbers = true, value_parser = finite(-1e3, 1e3))]
    camera_y0_m: Option<f64>,
    /// Output directory. Default: results/track-<run name>/.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `caudal track`.
pub fn track(args: TrackArgs, out: &mut dyn Write) -> Result<()> {
    let TrackArgs {
        run,
        from_frames,
        camera_y0_m,
        out: out_dir,
    } = args;
    if let Some(d) = &out_dir {
        check_dir(d)?;
    }
    let settings = caudal::track::TrackSettings {
        camera_y0_m,
        ..Default::default()
    };
    let o = caudal::track::track_run(&run, from_frames, &settings)?;
    let dir = out_dir.unwrap_or_else(|| PathBuf::from(format!("results/track-{}", o.meta.name)));
    let png = caudal::report::figures::tracking_png(&o)?;
    let report = serde_json::json!({
        "run": run.display().to_string(),
        "blobs_from": if o.from_frames { "frames" } else { "markers.csv" },
        "report": o.tracked.report,
        "rms_against_recorded": o.against_recorded.as_ref().map(|v| v.iter().cloned().collect::<BTreeMap<String, f64>>()),
    });
    let rig = Some((&o.camera, o.blobs.as_slice()));
    let mut files: BTreeMap<&str, Vec<u8>> =
        run_files(&o.meta, &o.kinematics, rig).into_iter().collect();
    files.insert("derived.csv", o.derived.kinematics.to_csv().into_bytes());
    files.insert("tracking.png", png);
    files.insert(
        "track.json",
        (serde_json::to_string_pretty(&report)? + "\n").into_bytes(),
    );
    write_dir_atomically(&dir, &files)?;
    let r = &o.tracked.report;
    writeln!(
        out,
        "tracked {} ({} blobs from {}): {} frames, {} dropped, {} rejected (ambiguous labelling), {} partial, {} without a tank LED",
        o.meta.name,
        o.blobs.len(),
        if o.from_frames {
            "frames/"
        } else {
            "markers.csv"
        },
        r.frames,
        r.dropped,
        r.rejected,
        r.partial,
        r.no_led
    )?;
    writeln!(
        out,
        "  scale check: marker 2-3 distance / known = {:.4} (5-95 %: {:.4}-{:.4})",
        r.scale_ratio_2_3, r.scale_ratio_2_3_p5_p95[0], r.scale_ratio_2_3_p5_p95[1]
    )?;
    writeln!(
        out,
        "  camera i y at the first frame {:.4} m ({})",
        r.camera_y0_m,
        if r.camera_y0_given {
            "from --camera-y0-m"
        } else {
            "assumed in [0, LED spacing): pass --camera-y0-m for the absolute position"
        }
    )?;
    if let Some(e) = &o.against_recorded {
        writeln!(
            out,
            "  rms difference from the run's own kinematics.csv (frames measured in full):"
        )?;
        for (name, v) in e {
            writeln!(out, "    {name:<13} {v:.3e}")?;
        }
    }
    writeln!(
        out,
        "  wrote {}/{{run.toml, camera.toml, markers.csv, kinematics.csv, derived.csv, tracking.png, track.json}}",
        dir.display()
    )?;
    Ok(())
}
