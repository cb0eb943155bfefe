//! `caudal truth`: a higher-fidelity stand-in for the tank, the swimmer, the pilot and the
//! camera, to test caudal's identification and diagnosis against data whose physics is known
//! and deliberately **not** caudal's model.
//!
//! - [`body`]: the swimmer as a four-link planar chain with per-link added mass (Kirchhoff).
//! - [`loads`]: strip-by-strip fluid loads and the effects, each in a richer form than the
//!   catalog's.
//! - [`sim`]: the servo, the viscoelastic joints, the controller and RK4.
//! - [`pilot`]: a late, irregular pilot with quantised stick values.
//! - [`measure`]: markers, camera, noise, dropped frames, PNG frames.
//! - [`case`]: the case file.
//!
//! The same case and seed give the same bytes (one portable random stream per run).

pub mod body;
pub mod case;
pub mod equivalent;
pub mod loads;
pub mod measure;
pub mod pilot;
pub mod sim;

pub use case::{Case, CaseError, EFFECT_NAMES};

use crate::design::Design;
use crate::io::camera::Camera;
use crate::io::rng::Rng;
use crate::io::run::{Kinematics, RunFluid, RunMeta, Tank as TankSize, run_files};
use body::{Chain, TAIL_SPLIT};
use loads::{Fin, Loads, TankEffects, helmbold_lift_slope};
use measure::TruthFrame;
use pilot::Pilot;
use sim::{Joint, Servo, Tank};
use std::collections::BTreeMap;

/// The tank's extent: i x across, i y along (m), as the thesis' tank (section 4.1).
pub const TANK_SIZE_M: [f64; 2] = [0.6, 2.6];

/// Integration steps per frame.
pub const STEPS_PER_FRAME: usize = 30;

/// Density of the fin's silicone (kg/m³), an assumption: platinum-cure silicones are
/// 1070-1150.
const FIN_DENSITY: f64 = 1100.0;

/// The servo rotor's inertia through its gears (kg m²), an assumption of the order a
/// large-gear-ratio hobby servo has.
const ROTOR_INERTIA: f64 = 2.0e-4;

/// The peduncle joint's stiffness (N m/rad), assumed.
pub const PEDUNCLE_STIFFNESS: f64 = 0.006;

/// The fin root's stiffness (N m/rad), assumed.
pub const FIN_STIFFNESS: f64 = 0.03;

/// The dolly operator's lag behind the swimmer along the tank (s): ẏ_d = (y − y_d)/τ_d.
pub const DOLLY_LAG_S: f64 = 0.6;

/// Second moment of a link's rigid and added mass about link coordinate `xi` (kg m²).
fn second_moment(l: &body::Link, xi: f64) -> f64 {
    let d = l.xi_g - xi;
    let [_, m22, m26, m66] = l.added;
    l.inertia + l.mass * d * d + m66 + 2.0 * m26 * d + m22 * d * d
}

impl body::Link {
    /// Adds a point mass `m` at link coordinate `xi`.
    fn add_point_mass(&mut self, m: f64, xi: f64) {
        let total = self.mass + m;
        let g = (self.mass * self.xi_g + m * xi) / total;
        self.inertia += self.mass * (self.xi_g - g).powi(2) + m * (xi - g).powi(2);
        // The added mass is about the centre of mass: move it to the new one.
        let d = self.xi_g - g;
        let moved = |[m11, m22, m26, m66]: [f64; 4]| {
            [m11, m22, m26 + m22 * d, m66 + 2.0 * m26 * d + m22 * d * d]
        };
        self.added = moved(self.added);
        self.plate = moved(self.plate);
        self.mass = total;
        self.xi_g = g;
    }

    /// Adds lateral added mass `ma` at link coordinate `xi`.
    fn add_lateral_added(&mut self, ma: f64, xi: f64) {
        let d = xi - self.xi_g;
        self.added[1] += ma;
        self.added[2] += ma * d;
        self.added[3] += ma * d * d;
    }
}

/// The tank swimmer built to `design`, with `effects`.
pub fn tank(design: &Design, effects: &TankEffects) -> Tank {
    let hull = design.hull();
    let rho = design.fluid.density_kg_m3;
    let pivot = design.tail.plate_x_m;
    let f = &design.caudal_fin;
    let plan = Design::planform(&f.fin);
    let mac = plan.mac_m();
    let naca = crate::model::lifting_surface::Naca4::parse(&f.fin.naca)
        .map(|n| n.area_per_chord_sq())
        .unwrap_or(0.0);
    let fin_mass = FIN_DENSITY * naca * mac * plan.area_m2;
    let fin_added = 0.25 * rho * std::f64::consts::PI * plan.span_m * plan.area_m2;
    let fin_x = f.hc_x_m - 0.25 * mac;
    let points: Vec<(f64, f64)> = design
        .mass
        .points
        .iter()
        .map(|p| (p.position_m[0], p.mass_kg))
        .collect();
    let mut chain: Chain = body::chain(
        &hull,
        pivot,
        design.mass.mass_kg,
        &points,
        rho,
        (fin_x, fin_mass, fin_added),
        ROTOR_INERTIA,
    );
    let tail_len = pivot - (hull.nose_x_m - hull.length_m);
    let joint_x = [
        pivot,
        pivot - TAIL_SPLIT[0] * tail_len,
        pivot - (TAIL_SPLIT[0] + TAIL_SPLIT[1]) * tail_len,
    ];
    if !effects.kutta_fin {
        // The plate's Munk couple on top of the fin's lift (`Link::plate`).
        chain.links[3].plate = [0.0; 4];
    }
    if let Some([_, _, added]) = effects.baseline_scale {
        for l in chain.links.iter_mut() {
            l.added[1] *= added;
            l.added[2] *= added;
            l.added[3] *= added;
        }
    }
    if let Some(m) = effects.tail_inertia {
        chain.links[3].add_point_mass(m, fin_x - joint_x[2]);
    }
    if let Some(h) = effects.body_reactive_thrust {
        for k in 1..3 {
            let strips = chain.links[k].strips.clone();
            for s in strips {
                let ma = rho * std::f64::consts::PI * 0.25 * h * h * s.ds;
                chain.links[k].add_lateral_added(ma, s.xi);
            }
        }
    }
    // The servo's loop: 5 Hz bandwidth, damping ratio 0.7 on the tail's inertia about the
    // pivot (links, their added mass and the rotor).
    let j_tail = {
        let l = &chain.links;
        second_moment(&l[1], 0.0)
            + second_moment(&l[2], pivot - joint_x[1])
            + second_moment(&l[3], pivot - joint_x[2])
            + ROTOR_INERTIA
    };
    let ws = std::f64::consts::TAU * 5.0;
    let (stall, rate) = design
        .servo
        .as_ref()
        .map(|s| (s.torque_limit_n_m, s.rate_limit_rad_s))
        .unwrap_or((2.35, 6.98));
    let servo = Servo {
        kp: j_tail * ws * ws,
        kd: 2.0 * 0.7 * ws * j_tail,
        stall_torque: stall,
        no_load_rate: rate,
        deadband: 0.2f64.to_radians(),
        refresh_s: 0.02,
    };
    // The silicone joints (assumed: the thesis gives no stiffness): the peduncle 0.006 and
    // the fin's root 0.03 N m/rad, soft enough that the fin's own fluid loads pitch it (its
    // tracked angle swings about twice the tail plate's, as the thesis' fig. 5-10 shows), a
    // Maxwell arm half as stiff relaxing in 50 ms, and 8 % of critical Kelvin damping.
    let j2 = second_moment(&chain.links[2], 0.0)
        + second_moment(&chain.links[3], joint_x[1] - joint_x[2]);
    let j3 = second_moment(&chain.links[3], 0.0);
    let stiffness = effects.tail_stiffness_scale.unwrap_or(1.0);
    let joint = |j: f64, k: f64| Joint {
        k_inf: k,
        k1: 0.5 * k,
        relax_s: 0.05,
        c: 2.0 * 0.08 * (k * j).sqrt(),
    };
    let d_max = 2.0 * hull.max_ry_m.max(hull.max_rz_m);
    let widest = hull
        .sections
        .iter()
        .max_by(|a, b| a.area_m2().total_cmp(&b.area_m2()))
        .map(|s| s.x)
        .unwrap_or(0.0);
    let loads = Loads {
        rho,
        nu: design.fluid.kinematic_viscosity_m2_s,
        cd_axial: 0.35 * effects.baseline_scale.map_or(1.0, |b| b[0]),
        frontal_area: hull.frontal_area_m2(),
        length: hull.length_m,
        form_factor: 1.0
            + 1.5 * (d_max / hull.length_m).powf(1.5)
            + 7.0 * (d_max / hull.length_m).powi(3),
        sideslip_from_xi: widest,
        fin: Fin {
            area: plan.area_m2,
            aspect: plan.aspect_ratio,
            oswald: f.fin.oswald,
            lift_slope: helmbold_lift_slope(
                f.fin.section_lift_slope_per_rad,
                plan.aspect_ratio,
                plan.sweep_half_chord_rad(),
            ) * effects.baseline_scale.map_or(1.0, |b| b[1]),
            cd0: 0.02,
            xi_hc: f.hc_x_m - joint_x[2],
            mac,
        },
        effects: effects.clone(),
    };
    Tank {
        chain,
        loads,
        servo,
        joints: [
            joint(j2, stiffness * PEDUNCLE_STIFFNESS),
            joint(j3, stiffness * FIN_STIFFNESS),
        ],
        dolly_lag_s: DOLLY_LAG_S,
    }
}

/// Where marker `x` (undeformed body x) sits: its link and link coordinate.
fn marker_station(tank: &Tank, pivot: f64, x: f64) -> (usize, f64) {
    if x >= pivot {
        return (0, x);
    }
    let mut s = pivot - x;
    for k in 1..3 {
        let len = -tank.chain.links[k].next_joint_xi;
        if s <= len {
            return (k, -s);
        }
        s -= len;
    }
    (3, -s)
}

/// The shortest run a recording cut at the wall keeps (s).
pub const MIN_RECORDED_S: f64 = 6.0;

/// Cuts a run where the swimmer reaches the tank's wall, half a second before any marker
/// leaves it, as a lab stops a recording; an error if less than [`MIN_RECORDED_S`] remain.
/// The frames kept, and the time of the cut if there was one.
pub fn cut_at_wall(
    run: &str,
    mut frames: Vec<TruthFrame>,
) -> Result<(Vec<TruthFrame>, Option<f64>), TruthError> {
    let Err(e) = check_in_tank(run, &frames) else {
        return Ok((frames, None));
    };
    let keep = frames.iter().take_while(|f| f.t < e.t - 0.5).count();
    if (keep as f64) / FPS < MIN_RECORDED_S {
        return Err(TruthError {
            why: format!("{} (only {:.1} s before it)", e.why, keep as f64 / FPS),
            ..e
        });
    }
    frames.truncate(keep);
    let t = frames.last().map_or(0.0, |f| f.t);
    Ok((frames, Some(t)))
}

/// Checks that every marker of every frame of run `run` stays in the tank.
pub fn check_in_tank(run: &str, frames: &[TruthFrame]) -> Result<(), TruthError> {
    for f in frames {
        for (i, p) in f.markers.iter().enumerate() {
            if !(0.0..=TANK_SIZE_M[0]).contains(&p[0]) || !(0.0..=TANK_SIZE_M[1]).contains(&p[1]) {
                return Err(TruthError {
                    run: run.into(),
                    t: f.t,
                    why: format!(
                        "marker {} left the {} m x {} m tank at ({:.3}, {:.3}) m: shorten the run or start it elsewhere",
                        i + 1,
                        TANK_SIZE_M[0],
                        TANK_SIZE_M[1],
                        p[0],
                        p[1]
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Why a truth run stopped.
#[derive(Debug, thiserror::Error)]
#[error("{run}: {why} at t = {t:.2} s")]
pub struct TruthError {
    /// The run.
    pub run: String,
    /// When.
    pub t: f64,
    /// Why.
    pub why: String,
}

/// Simulates one run of a case: the truth at every frame.
pub fn simulate(
    tank: &Tank,
    design: &Design,
    spec: &case::RunSpec,
    pilot: &pilot::PilotSpec,
    fps: f64,
    seed: u64,
) -> Result<Vec<TruthFrame>, TruthError> {
    let pivot = design.tail.plate_x_m;
    let stations: Vec<(usize, f64)> = design
        .markers
        .as_ref()
        .map(|m| {
            m.body_x_m
                .iter()
                .map(|&x| marker_station(tank, pivot, x))
                .collect()
        })
        .unwrap_or_default();
    let mut pilot = Pilot::new(spec.plan.clone(), *pilot, spec.swim_s, spec.start[2], seed);
    let mut s = tank.rest(spec.start[0], spec.start[1], spec.start[2]);
    let n = ((spec.swim_s + spec.coast_s) * fps).round() as usize + 1;
    let dt = 1.0 / fps / STEPS_PER_FRAME as f64;
    let mut frames = Vec::with_capacity(n);
    let mut set = 0.0;
    let mut next_refresh = 0.0;
    let fail = |t: f64, why: String| TruthError {
        run: spec.name.clone(),
        t,
        why,
    };
    for k in 0..n {
        let t = k as f64 / fps;
        let stick = pilot.stick(t, s[2], 1.0 / fps);
        let pose = tank.pose(&s);
        let (tp, cf) = Tank::tail_angles(&s);
        let markers: Vec<[f64; 2]> = stations.iter().map(|&(l, xi)| pose.point(l, xi)).collect();
        // The tail angles as swimmer-run/1 defines them: a perfect tracker's spline through
        // the true markers in the body frame (`crate::track::tail_angles`).
        let body: Vec<(f64, f64)> = markers
            .iter()
            .map(|p| {
                let b = pose.to_link(0, [p[0] - s[0], p[1] - s[1]]);
                (b[0], b[1])
            })
            .collect();
        let (theta_tp, h_tp, theta_cf, h_cf) =
            crate::track::tail_angles(&body).unwrap_or((tp, 0.0, cf, 0.0));
        frames.push(TruthFrame {
            t,
            tail: [theta_tp, h_tp, theta_cf, h_cf],
            fin_alpha: tank
                .rate(&s, set, &stick)
                .map_or([f64::NAN; 2], |(_, f)| [f.alpha, f.alpha_e]),
            markers,
            stick: [stick.freq_hz, stick.amp_rad, stick.bias_rad],
            state: s,
        });
        if k + 1 == n {
            break;
        }
        for j in 0..STEPS_PER_FRAME {
            let ts = t + j as f64 * dt;
            if ts + 1e-12 >= next_refresh {
                set = Tank::setpoint(&s, &stick);
                next_refresh += tank.servo.refresh_s;
            }
            s = tank
                .step(&s, set, &stick, dt)
                .ok_or_else(|| fail(ts, "the tank swimmer's state went non-finite".into()))?;
        }
    }
    Ok(frames)
}

fn meta(design: &Design, name: &str, notes: String) -> RunMeta {
    RunMeta {
        name: name.into(),
        design: Some(design.name.clone()),
        frame_rate_hz: 30.0,
        fluid: RunFluid {
            density_kg_m3: design.fluid.density_kg_m3,
            kinematic_viscosity_m2_s: design.fluid.kinematic_viscosity_m2_s,
        },
        tank: Some(TankSize {
            width_m: TANK_SIZE_M[0],
            length_m: TANK_SIZE_M[1],
        }),
        marker_body_x_m: design.markers.as_ref().map(|m| m.body_x_m.clone()),
        notes: Some(notes),
        extra: toml::Table::new(),
    }
}

/// Frame rate of the rig (Hz).
pub const FPS: f64 = 30.0;

/// The seed of run `k` of a collection generated with `seed`: each run draws its pilot's
/// irregularity and its measurement noise from its own.
pub fn run_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9).wrapping_add(k as u64 + 1)
}

/// A collection could not be generated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenerateError {
    /// The rig's camera file.
    #[error(transparent)]
    Camera(#[from] crate::io::run::RunError),
    /// A run stopped (the swimmer left the tank, or the simulation diverged).
    #[error(transparent)]
    Run(#[from] TruthError),
}

/// The collection's files (paths relative to its directory), for `case` with `seed`.
pub fn generate(case: &Case, seed: u64) -> Result<BTreeMap<String, Vec<u8>>, GenerateError> {
    let cam = Camera::parse(
        measure::THESIS_CAMERA,
        std::path::Path::new("<thesis camera>"),
    )?;
    let tank = tank(&case.design, &case.effects);
    let mut files = BTreeMap::new();
    let results: Vec<_> = {
        use rayon::prelude::*;
        case.runs
            .par_iter()
            .enumerate()
            .map(|(k, r)| {
                let run_seed = run_seed(seed, k);
                simulate(&tank, &case.design, r, &case.pilot, FPS, run_seed)
                    .and_then(|f| cut_at_wall(&r.name, f).map(|(f, cut)| (k, f, run_seed, cut)))
            })
            .collect()
    };
    for res in results {
        let (k, frames, run_seed, cut) = res?;
        let r = &case.runs[k];
        let mut rng = Rng::new(run_seed ^ 0x00AB_CDEF);
        let m = measure::measure(&frames, &case.measurement, &cam, &mut rng);
        let kind = match r.plan {
            pilot::Plan::Straight { .. } => "straight swim",
            pilot::Plan::Turn { bias_rad, .. } if bias_rad > 0.0 => "turn to port",
            pilot::Plan::Turn { .. } => "turn to starboard",
            pilot::Plan::Sweep { .. } => "frequency sweep",
        };
        let mut notes = format!(
            "caudal truth: {kind} from rest, coasting from {:.1} s",
            r.swim_s
        );
        if let Some(t) = cut {
            notes.push_str(&format!(
                "; stopped at {t:.2} s as the swimmer reached the tank wall"
            ));
        }
        let dir = &r.name;
        let kinematics = Kinematics { columns: m.columns };
        let rig = Some((&cam, m.blobs.as_slice()));
        for (file, bytes) in run_files(&meta(&case.design, dir, notes), &kinematics, rig) {
            files.insert(format!("{dir}/{file}"), bytes);
        }
        if case.frames {
            let mut by_frame: Vec<Vec<crate::io::markers::Blob>> = vec![Vec::new(); frames.len()];
            for b in &m.blobs {
                by_frame[b.frame].push(*b);
            }
            for (i, blobs) in by_frame.iter().enumerate() {
                if !m.dropped[i] {
                    files.insert(
                        format!("{dir}/frames/{i:06}.png"),
                        measure::frame_png(blobs, cam.image_size_px, &mut rng),
                    );
                }
            }
        }
    }
    Ok(files)
}
