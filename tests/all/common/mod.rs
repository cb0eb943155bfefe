//! Fixtures the tests make for themselves, so `cargo test` needs nothing beside the checkout:
//! runs simulated by the model (through the engine's stepping loop) with the measurement noise
//! `caudal track` reaches on the example frames, the same runs as a rig records them (marker
//! blobs in distorted pixels through the thesis camera model, tank LEDs, a following camera,
//! PNG frames), and collections of them. Where `../shared/data` exists, tests use its example
//! runs as well, never instead.

#![allow(
    dead_code,
    reason = "helpers for the test modules; not every helper is used by every build"
)]

pub mod agreement;

use caudal::design::Design;
use caudal::engine::stepper::{Frames, PerFrame, advance};
use caudal::io::camera::Camera;
use caudal::io::markers::Blob;
use caudal::io::run::{Kinematics, Run, RunFluid, RunMeta};
use caudal::model::caudal_fin::{FinMotion, TailCommand};
use caudal::model::swimmer::{Inputs, Mode, STATE_LEN, State, idx};
use std::path::{Path, PathBuf};

/// The library's generator (xoshiro256** seeded by SplitMix64): the tests draw from the same
/// stream type the truth generator and the optimiser do.
pub use caudal::io::rng::Rng;

/// The example runs' directory `../shared/data/<rel>`, if this checkout has it beside it.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(rel);
    p.exists().then_some(p)
}

/// A small tmpfs of `size` (mount's `size=` option) mounted on the empty directory `dir`, for
/// the full-disk tests, unmounted when the guard drops. Mounting needs root, which CI has: under
/// `CI=true` a failed mount fails the test; elsewhere it says the test did not run (None).
pub fn small_tmpfs(dir: &Path, size: &str) -> Option<Unmount> {
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        assert_ne!(
            std::env::var("CI").as_deref(),
            Ok("true"),
            "CI: could not mount a tmpfs for the full-disk test (it needs root)"
        );
        eprintln!("not run: mounting a small tmpfs needs root (CI runs this test)");
        return None;
    }
    Some(Unmount(dir.to_path_buf()))
}

/// Unmounts its directory when dropped.
pub struct Unmount(PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

/// The GPU runner for the tests of `what`: under `CI=true` a missing adapter fails the test
/// (CI installs lavapipe); elsewhere the test says loudly that it did not run.
pub fn gpu_runner(what: &str) -> Option<caudal::engine::gpu::GpuRunner> {
    match caudal::engine::gpu::GpuRunner::new() {
        Ok(r) => {
            eprintln!("{what} on {}", r.adapter_name());
            Some(r)
        }
        Err(e) if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("CI=true and no GPU adapter: {e} (CI installs mesa-vulkan-drivers for lavapipe)")
        }
        Err(e) => {
            eprintln!("\n*** {what} NOT RUN: {e} ***\n");
            None
        }
    }
}

/// The thesis rig's camera (`tests/fixtures/camera.toml`).
pub fn camera() -> Camera {
    Camera::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/camera.toml")).unwrap()
}

/// A planar swim of `design` at 30 fps: tail command `cmd` for `swim_s`, ramped down over 1 s
/// (a servo cannot snap the tail to the centre) and coasting to `swim_s + 5` s, from (0.3, 0.3)
/// heading along i y. The states, fin motions and inputs at every frame.
pub fn swim(
    design: &Design,
    cmd: TailCommand,
    swim_s: f64,
) -> (Vec<f64>, Vec<State>, Vec<FinMotion>, Vec<Inputs>) {
    let sw = design.swimmer();
    let fps = 30.0;
    let per = 20u64;
    let frames = ((swim_s + 5.0) * fps) as usize;
    let t: Vec<f64> = (0..frames).map(|k| k as f64 / fps).collect();
    let inputs: Vec<Inputs> = t
        .iter()
        .map(|&t| {
            let ramp = (1.0 - (t - swim_s).max(0.0)).max(0.0);
            Inputs {
                tail: TailCommand {
                    amp_rad: cmd.amp_rad * ramp,
                    bias_rad: cmd.bias_rad * ramp,
                    ..cmd
                },
                ..Inputs::default()
            }
        })
        .collect();
    let mut s = [0.0; STATE_LEN];
    s[idx::X] = 0.3;
    s[idx::Y] = 0.3;
    s[idx::PSI] = std::f64::consts::FRAC_PI_2;
    let mut obs = Frames::new(s, per, frames);
    let r = advance(
        &sw,
        &PerFrame {
            inputs: &inputs,
            steps_per_frame: per,
        },
        Mode::Planar,
        1.0 / fps / per as f64,
        s,
        (frames as u64 - 1) * per,
        &mut obs,
    );
    assert!(
        r.failure.is_none(),
        "fixture swim diverged: {:?}",
        r.failure
    );
    let motions = obs
        .states
        .iter()
        .zip(&inputs)
        .map(|(s, i)| sw.transmission.motion(&i.tail, s[idx::PHASE]))
        .collect();
    (t, obs.states, motions, inputs)
}

fn meta(design: &Design, name: &str, notes: &str) -> RunMeta {
    RunMeta {
        name: name.into(),
        design: Some(design.name.clone()),
        frame_rate_hz: 30.0,
        fluid: RunFluid {
            density_kg_m3: 998.2,
            kinematic_viscosity_m2_s: 1.004e-6,
        },
        tank: None,
        marker_body_x_m: design.markers.as_ref().map(|m| m.body_x_m.clone()),
        notes: Some(notes.into()),
        extra: toml::Table::new(),
    }
}

const COLUMNS: [&str; 11] = [
    "t_s",
    "x_m",
    "y_m",
    "psi_rad",
    "theta_tp_rad",
    "h_tp_m",
    "theta_cf_rad",
    "h_cf_m",
    "cmd_freq_hz",
    "cmd_amp_rad",
    "cmd_bias_rad",
];

/// The swim's kinematics, with Gaussian noise at `noise` times the example runs' measurement
/// noise (0.36 mm on x, y, h; 8 mrad on ψ; 17 mrad on θ_CF; 13 mrad on θ_TP, as their README
/// states) and, with noise, 1 % of frames dropped.
pub fn kinematics(
    design: &Design,
    cmd: TailCommand,
    swim_s: f64,
    noise: f64,
    seed: u64,
) -> Kinematics {
    let (t, states, motions, inputs) = swim(design, cmd, swim_s);
    let d7 = design.markers.as_ref().unwrap().body_x_m[6] - design.caudal_fin.hc_x_m;
    let mut rng = Rng::new(seed);
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); COLUMNS.len()];
    for k in 0..t.len() {
        let (s, m, i) = (&states[k], &motions[k], &inputs[k]);
        let drop = noise > 0.0 && rng.uniform() < 0.01 && k > 5;
        let mut noisy = |v: f64, sd: f64| {
            if drop {
                f64::NAN
            } else {
                v + noise * sd * rng.normal()
            }
        };
        let row = [
            t[k],
            noisy(s[idx::X], 3.6e-4),
            noisy(s[idx::Y], 3.6e-4),
            noisy(s[idx::PSI], 8e-3),
            noisy(m.theta_tp, 1.3e-2),
            noisy(0.0, 3.6e-4),
            noisy(m.theta, 1.7e-2),
            noisy(m.h + d7 * m.theta.sin(), 3.6e-4),
            i.tail.freq_hz,
            i.tail.amp_rad,
            i.tail.bias_rad,
        ];
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    Kinematics {
        columns: COLUMNS.iter().map(|n| n.to_string()).zip(cols).collect(),
    }
}

/// A noisy simulated run (see [`kinematics`]).
pub fn synthetic(design: &Design, name: &str, cmd: TailCommand, swim_s: f64, seed: u64) -> Run {
    synthetic_with(design, name, cmd, swim_s, seed, 1.0)
}

/// [`synthetic`] at `noise` times the measurement noise (0: exact samples, none dropped).
pub fn synthetic_with(
    design: &Design,
    name: &str,
    cmd: TailCommand,
    swim_s: f64,
    seed: u64,
    noise: f64,
) -> Run {
    Run {
        meta: meta(design, name, "simulated by the tests' fixtures"),
        kinematics: kinematics(design, cmd, swim_s, noise, seed),
    }
}

/// A design unlike the nominal one, for fixtures that stand in for a real swimmer.
pub fn other_swimmer() -> Design {
    let mut d = Design::mcmastercarp();
    d.name = "fixture-swimmer".into();
    d.drag.lateral_scale = 1.6;
    d.drag.axial_scale = 1.4;
    d.added_mass.scale[1] = 0.8;
    d.caudal_fin.fin.lift_slope_scale = 0.8;
    d
}

/// A collection of three noisy runs of [`other_swimmer`] in `dir` (`run-01` straight, `run-02`
/// and `run-03` turning to port at two biases and frequencies, so a run held out lies inside
/// the others' envelope; each swims 12 s and coasts 5 s).
pub fn collection(dir: &Path) -> PathBuf {
    let d = other_swimmer();
    for (k, bias) in [0.0f64, 8.0, 4.0].into_iter().enumerate() {
        let cmd = TailCommand {
            freq_hz: 0.85 + 0.1 * k as f64,
            amp_rad: 18.27f64.to_radians(),
            bias_rad: bias.to_radians(),
        };
        let name = format!("run-{:02}", k + 1);
        synthetic(&d, &name, cmd, 12.0, 100 + k as u64)
            .save(&dir.join(&name), &[])
            .unwrap();
    }
    dir.to_path_buf()
}

/// Markers in distorted pixels of the swim, as the thesis' rig records them: the body markers
/// at their stations (1-5 on the rigid fore-body and the tail plate's pivot, 6 behind the tail
/// plate along its angle, 7 and 8 on the fin's rigid core), photographed by the rig's camera
/// (`truth::measure::photograph`: the tank LEDs, the thesis' lens model) following the
/// swimmer, `px_noise` px of noise on every blob and 1 % of frames dropped. The blobs and the
/// number of frames.
pub fn pixels(
    design: &Design,
    cmd: TailCommand,
    swim_s: f64,
    px_noise: f64,
    seed: u64,
) -> (Vec<Blob>, usize, Camera) {
    let cam = camera();
    let (t, states, motions, _) = swim(design, cmd, swim_s);
    let bx = design.markers.as_ref().unwrap().body_x_m.clone();
    let d7 = bx[6] - design.caudal_fin.hc_x_m;
    let mut rng = Rng::new(seed);
    let mut pixel_rng = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut blobs = Vec::new();
    for k in 0..t.len() {
        let (s, m) = (&states[k], &motions[k]);
        let (st, ct) = m.theta.sin_cos();
        let (stp, ctp) = m.theta_tp.sin_cos();
        let d6 = bx[4] - bx[5];
        let p7 = (bx[6], m.h + d7 * st);
        let body = [
            (bx[0], 0.0),
            (bx[1], 0.0),
            (bx[2], 0.0),
            (bx[3], 0.0),
            (bx[4], 0.0),
            (bx[4] - d6 * ctp, -d6 * stp),
            p7,
            (p7.0 - (bx[6] - bx[7]) * ct, p7.1 - (bx[6] - bx[7]) * st),
        ];
        // The operator's hand on the dolly: a slow sway behind the swimmer.
        let cam_y = s[idx::Y] - 0.04 + 0.003 * (0.7 * t[k]).sin();
        let (sp, cp) = s[idx::PSI].sin_cos();
        let pts: Vec<[f64; 2]> = body
            .iter()
            .map(|(x, y)| [s[idx::X] + cp * x - sp * y, s[idx::Y] + sp * x + cp * y])
            .collect();
        if !(rng.uniform() < 0.01 && k > 5) {
            caudal::truth::measure::photograph(
                &pts,
                &cam,
                cam_y,
                (k, t[k]),
                px_noise,
                &mut pixel_rng,
                &mut blobs,
            );
        }
    }
    (blobs, t.len(), cam)
}

/// A recorded run as the rig writes it, in `dir`: `run.toml` (with the marker stations),
/// `camera.toml`, `markers.csv` (0.3 px of blob noise), `kinematics.csv` (the truth) and, with
/// `frames`, `frames/NNNNNN.png` with each blob drawn as the rig's camera sees it
/// (`truth::measure::frame_png`).
pub fn rig_run(dir: &Path, name: &str, cmd: TailCommand, swim_s: f64, seed: u64, frames: bool) {
    let d = Design::mcmastercarp();
    std::fs::create_dir_all(dir).unwrap();
    let (blobs, n, cam) = pixels(&d, cmd, swim_s, 0.3, seed);
    let mut m = meta(
        &d,
        name,
        "the rig's recording of a simulated swim (tests' fixtures)",
    );
    m.tank = None;
    std::fs::write(dir.join("run.toml"), m.to_toml()).unwrap();
    std::fs::write(dir.join("camera.toml"), cam.to_toml()).unwrap();
    std::fs::write(dir.join("markers.csv"), caudal::io::markers::to_csv(&blobs)).unwrap();
    std::fs::write(
        dir.join("kinematics.csv"),
        kinematics(&d, cmd, swim_s, 0.0, seed).to_csv(),
    )
    .unwrap();
    if frames {
        std::fs::create_dir_all(dir.join("frames")).unwrap();
        let recorded: std::collections::BTreeSet<usize> = blobs.iter().map(|b| b.frame).collect();
        let mut frame_rng = caudal::io::rng::Rng::new(seed ^ 0xf4a3);
        for k in 0..n {
            if !recorded.contains(&k) {
                continue; // a dropped frame has no PNG
            }
            let here: Vec<Blob> = blobs.iter().filter(|b| b.frame == k).copied().collect();
            let png = caudal::truth::measure::frame_png(&here, cam.image_size_px, &mut frame_rng);
            std::fs::write(dir.join("frames").join(format!("{k:06}.png")), png).unwrap();
        }
    }
}

/// Rig recordings made once per test binary: `with-frames` (a straight swim from rest, 1 s and
/// a coast, with PNG frames) and `turn` (turning gently to port, markers only).
pub fn rig_fixtures() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let straight = TailCommand {
            freq_hz: 0.85,
            amp_rad: 18.27f64.to_radians(),
            bias_rad: 0.0,
        };
        rig_run(
            &t.path().join("with-frames"),
            "with-frames",
            straight,
            1.0,
            7,
            true,
        );
        // A gentle turn: the camera dolly follows i y only, so a tight one leaves the frame.
        let turn = TailCommand {
            bias_rad: 4f64.to_radians(),
            ..straight
        };
        rig_run(&t.path().join("turn"), "turn", turn, 4.0, 8, false);
        t
    })
    .path()
}

/// Enables every effect of the catalog on `d` at random coefficients from `r`, and the fin's
/// large-angle law. With `whole_runs`, the ranges suit 30 s runs compared by relative metrics:
/// the tether only damps (a spring holds the swimmer near its anchor, and a mean speed near zero has no
/// relative error to compare; the function probe tests the spring), the current stays under
/// a tenth of the swimmers' speed (the thrust power is F_x times the ground speed, so against
/// a strong current the efficiency approaches zero), and the tail and peduncle are smaller.
pub fn set_every_effect(d: &mut caudal::design::Design, r: &mut Rng, whole_runs: bool) {
    use caudal::design::*;
    let pick = |r: &mut Rng, probe: (f64, f64), run: (f64, f64)| {
        let (lo, hi) = if whole_runs { run } else { probe };
        r.range(lo, hi)
    };
    d.effects.skin_friction = Some(SkinFrictionSpec {
        scale: r.range(0.5, 3.0),
        transition_re: r.range(1e4, 1e5),
    });
    d.effects.body_sideslip_lift = Some(SideslipSpec {
        cy_beta: r.range(0.1, 2.0),
        x_cp_m: r.range(-0.05, 0.08),
    });
    d.effects.peduncle_drag = Some(PeduncleSpec {
        cd: r.range(0.5, 2.0),
        height_m: r.range(0.005, 0.03),
    });
    d.effects.lift_stall = Some(StallSpec {
        stall_deg: r.range(6.0, 25.0),
        floor: r.range(0.1, 0.6),
        lag_semichords: r.range(1.0, 6.0),
    });
    d.effects.tether = Some(TetherSpec {
        stiffness_n_m: pick(r, (0.0, 2.0), (0.0, 0.0)),
        damping_n_s_m: pick(r, (0.0, 1.0), (0.0, 0.05)),
        anchor_x_m: r.range(-0.5, 0.5),
        attach_x_m: r.range(-0.05, 0.08),
        dolly_lag_s: r.range(0.0, 1.5),
    });
    d.effects.wave_drag = Some(WaveDragSpec {
        cw: r.range(0.05, 0.5),
        depth_m: r.range(0.01, 0.1),
    });
    d.effects.ambient_current = Some(CurrentSpec {
        x_m_s: pick(r, (-0.05, 0.05), (-0.01, 0.01)),
        y_m_s: pick(r, (-0.05, 0.05), (-0.01, 0.01)),
    });
    d.effects.tail_inertia = Some(TailInertiaSpec {
        mass_kg: pick(r, (0.005, 0.05), (0.002, 0.02)),
        fin_mass_kg: 0.0,
    });
    d.effects.body_reactive_thrust = Some(ReactiveSpec {
        height_m: pick(r, (0.005, 0.03), (0.005, 0.015)),
        scale: pick(r, (0.5, 2.0), (0.5, 1.5)),
    });
    d.effects.unsteady_lift = Some(UnsteadySpec {
        lag_semichords: r.range(0.5, 6.0),
    });
    d.caudal_fin.large_angle = Some(LargeAngleSpec {
        k_v: r.range(0.0, 3.0),
    });
    d.caudal_fin.arc = true;
    // Drawn last, so that the other coefficients are the ones drawn before the fin's mass
    // was a coefficient.
    if let Some(t) = d.effects.tail_inertia.as_mut() {
        t.fin_mass_kg = pick(r, (0.0, 0.1), (0.0, 0.015));
    }
}
