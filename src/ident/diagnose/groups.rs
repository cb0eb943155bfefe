//! Candidate groups: each catalog effect's load evaluated along the recorded trajectory in the
//! weak form (a column per coefficient, the model's own load term differenced against the
//! calibrated design), and the parametric group (shifts of the calibrated coefficients).
//!
//! A coefficient that enters its load linearly gets one column per unit of it. A shape
//! parameter that does not (the stall angle, the lag's length, the dolly's lag) is spanned by a
//! grid of shapes, each a column set of its own; selection takes the best shape, and the null
//! distribution is computed the same way, so the grid's extra freedom is paid for.

use crate::design::{
    CurrentSpec, Design, PeduncleSpec, ReactiveSpec, SideslipSpec, SkinFrictionSpec, StallSpec,
    TailInertiaSpec, TetherSpec, UnsteadySpec, WaveDragSpec,
};
use crate::ident::replay::Recording;
use crate::ident::weak::{Layout, residual};

/// One shape of a group: the design with the group's effect at this shape, and its columns.
#[derive(Debug, Clone)]
pub struct Shape {
    /// The shape in words (empty for a group of one shape).
    pub label: String,
    /// Columns: the weak-form load's change per unit of each coefficient (N, N m per unit),
    /// −∂r/∂β, so that a residual r the effect explains is Σ β·column.
    pub cols: Vec<Vec<f64>>,
}

/// A group of columns tested together.
#[derive(Debug, Clone)]
pub struct Group {
    /// The catalog's name, or "parametric".
    pub name: String,
    /// What each coefficient is.
    pub coefficients: Vec<String>,
    /// Physical bounds on each coefficient.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
    /// Its shapes.
    pub shapes: Vec<Shape>,
    /// How a fitted shape and coefficients set the design: `(shape, β, design)`.
    apply: fn(usize, &[f64], &mut Design, f64),
}

impl Group {
    /// `design` with the group at shape `s` and coefficients `beta` (clamped to the bounds).
    pub fn applied(&self, s: usize, beta: &[f64], design: &Design, mean_x: f64) -> Design {
        let mut d = design.clone();
        let b: Vec<f64> = beta
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
            .collect();
        (self.apply)(s, &b, &mut d, mean_x);
        d
    }
}

/// The grid of the stall's static angle (deg).
pub const STALL_GRID_DEG: [f64; 8] = [8.0, 10.0, 12.0, 14.0, 17.0, 20.0, 24.0, 28.0];
/// The grid of the circulation lag's length (semichords).
pub const LAG_GRID: [f64; 4] = [0.5, 1.0, 2.0, 4.0];
/// The grid of the dolly's lag behind the tether's attachment (s).
pub const DOLLY_GRID_S: [f64; 2] = [0.0, 0.6];

fn stall(d: &mut Design, deg: f64) {
    d.effects.lift_stall = Some(StallSpec {
        stall_deg: deg,
        ..StallSpec::default()
    });
}

fn tether(d: &mut Design, k: f64, c: f64, anchor: f64, lag: f64) {
    d.effects.tether = Some(TetherSpec {
        stiffness_n_m: k,
        damping_n_s_m: c,
        anchor_x_m: anchor,
        attach_x_m: 0.04,
        dolly_lag_s: lag,
    });
}

/// The effect groups a design does not already enable, with their columns along `recs`;
/// `base_rows` are the design's own residual rows, `mean_x` the runs' mean i x (the tether's
/// anchor's reference).
pub fn effect_groups(
    design: &Design,
    recs: &[Recording],
    layout: &Layout,
    base_rows: &[f64],
    mean_x: f64,
) -> Vec<Group> {
    let col = |f: &dyn Fn(&mut Design), scale: f64| -> Vec<f64> {
        let mut d = design.clone();
        f(&mut d);
        // The residual moves by −ΔF (r = ∫φ(M·ν̇ − F)): a column is the load's change, so a
        // residual the effect explains is the column times its coefficient.
        residual(&d, recs, layout)
            .iter()
            .zip(base_rows)
            .map(|(a, b)| (b - a) / scale)
            .collect()
    };
    let diff = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| (x - y) / h).collect()
    };
    let one = |cols: Vec<Vec<f64>>| {
        vec![Shape {
            label: String::new(),
            cols,
        }]
    };
    let e = &design.effects;
    let mut out = Vec::new();
    if e.skin_friction.is_none() {
        out.push(Group {
            name: "skin_friction".into(),
            coefficients: vec!["effects.skin_friction.scale".into()],
            lower: vec![0.0],
            upper: vec![20.0],
            shapes: one(vec![col(
                &|d| {
                    d.effects.skin_friction = Some(SkinFrictionSpec {
                        scale: 1.0,
                        transition_re: 5e5,
                    })
                },
                1.0,
            )]),
            apply: |_, b, d, _| {
                d.effects.skin_friction = Some(SkinFrictionSpec {
                    scale: b[0],
                    transition_re: 5e5,
                })
            },
        });
    }
    if e.lift_stall.is_none() {
        out.push(Group {
            name: "lift_stall".into(),
            coefficients: vec!["amplitude (1 = the catalog's stall)".into()],
            lower: vec![0.0],
            upper: vec![2.0],
            shapes: STALL_GRID_DEG
                .iter()
                .map(|&deg| Shape {
                    label: format!("stall_deg = {deg}"),
                    cols: vec![col(&|d| stall(d, deg), 1.0)],
                })
                .collect(),
            apply: |s, _, d, _| stall(d, STALL_GRID_DEG[s]),
        });
    }
    if e.unsteady_lift.is_none() {
        out.push(Group {
            name: "unsteady_lift".into(),
            coefficients: vec!["amplitude (1 = the catalog's lag)".into()],
            lower: vec![0.0],
            upper: vec![2.0],
            shapes: LAG_GRID
                .iter()
                .map(|&l| Shape {
                    label: format!("lag_semichords = {l}"),
                    cols: vec![col(
                        &|d| d.effects.unsteady_lift = Some(UnsteadySpec { lag_semichords: l }),
                        1.0,
                    )],
                })
                .collect(),
            apply: |s, _, d, _| {
                d.effects.unsteady_lift = Some(UnsteadySpec {
                    lag_semichords: LAG_GRID[s],
                })
            },
        });
    }
    if e.body_sideslip_lift.is_none() {
        let side = |d: &mut Design, x: f64| {
            d.effects.body_sideslip_lift = Some(SideslipSpec {
                cy_beta: 1.0,
                x_cp_m: x,
            })
        };
        let a = col(&|d| side(d, 0.0), 1.0);
        let b = col(&|d| side(d, 0.1), 1.0);
        out.push(Group {
            name: "body_sideslip_lift".into(),
            coefficients: vec![
                "effects.body_sideslip_lift.cy_beta".into(),
                "cy_beta × x_cp_m (m)".into(),
            ],
            lower: vec![0.0, -5.0],
            upper: vec![20.0, 5.0],
            shapes: one(vec![a.clone(), diff(&b, &a, 0.1)]),
            apply: |_, b, d, _| {
                d.effects.body_sideslip_lift = Some(SideslipSpec {
                    cy_beta: b[0],
                    x_cp_m: if b[0] > 1e-9 { b[1] / b[0] } else { 0.0 },
                })
            },
        });
    }
    if e.tether.is_none() {
        out.push(Group {
            name: "tether".into(),
            coefficients: vec![
                "effects.tether.stiffness_n_m".into(),
                "stiffness × anchor offset from the runs' mean x (N)".into(),
                "effects.tether.damping_n_s_m".into(),
            ],
            lower: vec![0.0, -2.0, 0.0],
            upper: vec![5.0, 2.0, 5.0],
            shapes: DOLLY_GRID_S
                .iter()
                .map(|&lag| {
                    let k = col(&|d| tether(d, 1.0, 0.0, mean_x, lag), 1.0);
                    let ka = col(&|d| tether(d, 1.0, 0.0, mean_x + 0.1, lag), 1.0);
                    let c = col(&|d| tether(d, 0.0, 1.0, mean_x, lag), 1.0);
                    Shape {
                        label: format!("dolly_lag_s = {lag}"),
                        cols: vec![k.clone(), diff(&ka, &k, 0.1), c],
                    }
                })
                .collect(),
            apply: |s, b, d, x| {
                let anchor = if b[0] > 1e-9 { x + b[1] / b[0] } else { x };
                tether(d, b[0], b[2], anchor, DOLLY_GRID_S[s]);
            },
        });
    }
    if e.ambient_current.is_none() {
        let cur = |d: &mut Design, x: f64, y: f64| {
            d.effects.ambient_current = Some(CurrentSpec { x_m_s: x, y_m_s: y })
        };
        let h = 0.01;
        let cx = diff(
            &col(&|d| cur(d, h, 0.0), 1.0),
            &col(&|d| cur(d, -h, 0.0), 1.0),
            2.0 * h,
        );
        let cy = diff(
            &col(&|d| cur(d, 0.0, h), 1.0),
            &col(&|d| cur(d, 0.0, -h), 1.0),
            2.0 * h,
        );
        out.push(Group {
            name: "ambient_current".into(),
            coefficients: vec![
                "effects.ambient_current.x_m_s".into(),
                "effects.ambient_current.y_m_s".into(),
            ],
            lower: vec![-0.1, -0.1],
            upper: vec![0.1, 0.1],
            shapes: one(vec![cx, cy]),
            apply: |_, b, d, _| {
                d.effects.ambient_current = Some(CurrentSpec {
                    x_m_s: b[0],
                    y_m_s: b[1],
                })
            },
        });
    }
    if e.wave_drag.is_none() {
        out.push(Group {
            name: "wave_drag".into(),
            coefficients: vec!["effects.wave_drag.cw".into()],
            lower: vec![0.0],
            upper: vec![10.0],
            shapes: one(vec![col(
                &|d| {
                    d.effects.wave_drag = Some(WaveDragSpec {
                        cw: 1.0,
                        depth_m: 0.02,
                    })
                },
                1.0,
            )]),
            apply: |_, b, d, _| {
                d.effects.wave_drag = Some(WaveDragSpec {
                    cw: b[0],
                    depth_m: 0.02,
                })
            },
        });
    }
    if e.body_reactive_thrust.is_none() {
        out.push(Group {
            name: "body_reactive_thrust".into(),
            coefficients: vec!["effects.body_reactive_thrust.scale".into()],
            lower: vec![0.0],
            upper: vec![10.0],
            shapes: one(vec![col(
                &|d| {
                    d.effects.body_reactive_thrust = Some(ReactiveSpec {
                        height_m: 0.015,
                        scale: 1.0,
                    })
                },
                1.0,
            )]),
            apply: |_, b, d, _| {
                d.effects.body_reactive_thrust = Some(ReactiveSpec {
                    height_m: 0.015,
                    scale: b[0],
                })
            },
        });
    }
    if e.tail_inertia.is_none() {
        let m = 0.01;
        let ti = |d: &mut Design, a: f64, b: f64| {
            d.effects.tail_inertia = Some(TailInertiaSpec {
                mass_kg: a,
                fin_mass_kg: b,
            })
        };
        out.push(Group {
            name: "tail_inertia".into(),
            coefficients: vec![
                "effects.tail_inertia.mass_kg".into(),
                "effects.tail_inertia.fin_mass_kg".into(),
            ],
            lower: vec![0.0, 0.0],
            upper: vec![0.2, 0.2],
            shapes: one(vec![col(&|d| ti(d, m, 0.0), m), col(&|d| ti(d, 0.0, m), m)]),
            apply: |_, b, d, _| {
                d.effects.tail_inertia = Some(TailInertiaSpec {
                    mass_kg: b[0],
                    fin_mass_kg: b[1],
                })
            },
        });
    }
    if e.peduncle_drag.is_none() {
        out.push(Group {
            name: "peduncle_drag".into(),
            coefficients: vec!["effects.peduncle_drag.cd".into()],
            lower: vec![0.0],
            upper: vec![20.0],
            shapes: one(vec![col(
                &|d| {
                    d.effects.peduncle_drag = Some(PeduncleSpec {
                        cd: 1.0,
                        height_m: 0.015,
                    })
                },
                1.0,
            )]),
            apply: |_, b, d, _| {
                d.effects.peduncle_drag = Some(PeduncleSpec {
                    cd: b[0],
                    height_m: 0.015,
                })
            },
        });
    }
    out
}

/// The parametric group: a column per free coefficient of `free` (design keys), the rows'
/// change per unit shift of it from the design's value, with the shifts' physical bounds.
pub fn parametric_group(
    design: &Design,
    free: &[String],
    recs: &[Recording],
    layout: &Layout,
    base_rows: &[f64],
) -> Group {
    let mut cols = Vec::new();
    let (mut lower, mut upper) = (Vec::new(), Vec::new());
    for name in free {
        let key = crate::design::keys::key(name).expect("a known coefficient");
        let v = key.get(design).unwrap_or(1.0);
        let (lo, hi) = crate::ident::fit::KNOWN
            .iter()
            .find(|c| c.name == name)
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |c| (c.lower, c.upper));
        let h = 0.01 * v.abs().max(0.1);
        let mut d = design.clone();
        let _ = key.set(&mut d, v + h);
        // −∂r/∂θ: the residual the shift removes, as the effects' columns.
        cols.push(
            residual(&d, recs, layout)
                .iter()
                .zip(base_rows)
                .map(|(a, b)| (b - a) / h)
                .collect(),
        );
        lower.push(lo - v);
        upper.push(hi - v);
    }
    Group {
        name: "parametric".into(),
        coefficients: free.to_vec(),
        lower,
        upper,
        shapes: vec![Shape {
            label: String::new(),
            cols,
        }],
        apply: |_, _, _, _| {},
    }
}

/// `design` with the parametric shifts `beta` of `free` added.
pub fn shifted(design: &Design, free: &[String], beta: &[f64]) -> Design {
    let mut d = design.clone();
    for (name, b) in free.iter().zip(beta) {
        if let Ok(key) = crate::design::keys::key(name) {
            let v = key.get(&d).unwrap_or(0.0);
            let _ = key.set(&mut d, v + b);
        }
    }
    d
}
