//! Candidate groups: each catalog effect's load evaluated along the recorded trajectory in the
//! weak form (a column per coefficient, the model's own load term differenced against the
//! calibrated design), and the parametric group (shifts of the calibrated coefficients).
//!
//! A coefficient that enters its load linearly gets one column per unit of it. A shape
//! parameter that does not (the stall angle, the lag's length, the dolly's lag) is spanned by a
//! grid of shapes, each a column set of its own; selection takes the best shape, and the null
//! distribution is computed the same way, so the grid's extra freedom is paid for.

use crate::design::Design;
use crate::design::catalog::{CATALOG, Columns, Effect, bounds_in};
use crate::design::keys::{self, Key};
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
    /// The catalog effect (none for the parametric group, whose shifts are applied by
    /// [`shifted`]).
    effect: Option<&'static Effect>,
}

fn key(name: &str) -> &'static Key {
    keys::key(name).expect("a catalog key is registered")
}

fn put(d: &mut Design, name: &str, v: f64) {
    // The effect is on (its start ran), so each of its keys has a place.
    let _ = key(name).set(d, v);
}

impl Group {
    /// `design` with the group at shape `s` and coefficients `beta` (clamped to the bounds),
    /// every key it sets within its bounds in the design, so that the result validates.
    pub fn applied(&self, s: usize, beta: &[f64], design: &Design, mean_x: f64) -> Design {
        let mut d = design.clone();
        let Some(e) = self.effect else {
            return d;
        };
        let b: Vec<f64> = beta
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
            .collect();
        at_shape(e, &mut d, s, mean_x);
        let plausible: Vec<&str> = e.plausible.iter().map(|p| p.0).collect();
        match e.columns {
            Columns::Linear { .. } | Columns::Central { .. } => {
                for (k, v) in plausible.iter().zip(&b) {
                    put(&mut d, k, *v);
                }
            }
            Columns::Amplitude { .. } => {}
            Columns::Lever {
                station,
                from_mean_x,
                ..
            } => {
                let origin = if from_mean_x { mean_x } else { 0.0 };
                put(&mut d, plausible[0], b[0]);
                put(
                    &mut d,
                    station,
                    if b[0] > 1e-9 { origin + b[1] / b[0] } else { origin },
                );
                for (k, v) in plausible[1..].iter().zip(&b[2..]) {
                    put(&mut d, k, *v);
                }
            }
        }
        for k in e.keys() {
            if let Some(v) = k.get(&d) {
                let [lo, hi] = bounds_in(&d, k);
                // An open lower bound (a mass, a height) keeps a millionth of the range above it.
                let lo = if k.open_low { lo + 1e-6 * (hi - lo) } else { lo };
                let _ = k.set(&mut d, v.clamp(lo, hi));
            }
        }
        d
    }
}

/// `d` with effect `e` on at its neutral start and its grid's shape `s`.
fn at_shape(e: &Effect, d: &mut Design, s: usize, mean_x: f64) {
    (e.start)(d, mean_x);
    if let Some((k, grid)) = e.grid {
        put(d, k, grid[s]);
    }
}

/// The effect groups a design does not already enable, in the catalog's order, with their
/// columns along `recs`; `base_rows` are the design's own residual rows, `mean_x` the runs'
/// mean i x (the tether's anchor's reference).
pub fn effect_groups(
    design: &Design,
    recs: &[Recording],
    layout: &Layout,
    base_rows: &[f64],
    mean_x: f64,
) -> Vec<Group> {
    CATALOG
        .iter()
        .filter(|e| !e.is_on(&design.effects))
        .map(|e| effect_group(e, design, recs, layout, base_rows, mean_x))
        .collect()
}

/// Effect `e`'s group on `design` (which does not have it on).
fn effect_group(
    e: &'static Effect,
    design: &Design,
    recs: &[Recording],
    layout: &Layout,
    base_rows: &[f64],
    mean_x: f64,
) -> Group {
    // The residual moves by −ΔF (r = ∫φ(M·ν̇ − F)): a column is the load's change, so a
    // residual the effect explains is the column times its coefficient.
    let col = |f: &dyn Fn(&mut Design), scale: f64| -> Vec<f64> {
        let mut d = design.clone();
        f(&mut d);
        residual(&d, recs, layout)
            .iter()
            .zip(base_rows)
            .map(|(a, b)| (b - a) / scale)
            .collect()
    };
    let diff = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| (x - y) / h).collect()
    };
    let plausible: Vec<&str> = e.plausible.iter().map(|p| p.0).collect();
    // Every plausible key at `v[j]`, on shape `s`.
    let set = |d: &mut Design, s: usize, v: &[f64]| {
        at_shape(e, d, s, mean_x);
        for (k, x) in plausible.iter().zip(v) {
            put(d, k, *x);
        }
    };
    let unit_vec = |j: usize, u: f64| -> Vec<f64> {
        (0..plausible.len())
            .map(|i| if i == j { u } else { 0.0 })
            .collect()
    };
    let (mut coefficients, mut lower, mut upper): (Vec<String>, Vec<f64>, Vec<f64>) = (
        plausible.iter().map(|k| k.to_string()).collect(),
        e.plausible.iter().map(|p| p.1).collect(),
        e.plausible.iter().map(|p| p.2).collect(),
    );
    let n_shapes = e.grid.map_or(1, |(_, g)| g.len());
    let shape_cols = |s: usize| -> Vec<Vec<f64>> {
        match e.columns {
            Columns::Linear { unit } => (0..plausible.len())
                .map(|j| col(&|d| set(d, s, &unit_vec(j, unit)), unit))
                .collect(),
            Columns::Amplitude { .. } => vec![col(&|d| at_shape(e, d, s, mean_x), 1.0)],
            Columns::Central { h } => (0..plausible.len())
                .map(|j| {
                    diff(
                        &col(&|d| set(d, s, &unit_vec(j, h)), 1.0),
                        &col(&|d| set(d, s, &unit_vec(j, -h)), 1.0),
                        2.0 * h,
                    )
                })
                .collect(),
            Columns::Lever {
                station,
                from_mean_x,
                ..
            } => {
                let origin = if from_mean_x { mean_x } else { 0.0 };
                let at = |d: &mut Design, first: f64, offset: f64, j: Option<usize>| {
                    let mut v = unit_vec(usize::MAX, 0.0);
                    v[0] = first;
                    if let Some(j) = j {
                        v[j] = 1.0;
                    }
                    set(d, s, &v);
                    put(d, station, origin + offset);
                };
                let a = col(&|d| at(d, 1.0, 0.0, None), 1.0);
                let b = col(&|d| at(d, 1.0, 0.1, None), 1.0);
                let mut cols = vec![a.clone(), diff(&b, &a, 0.1)];
                for j in 1..plausible.len() {
                    cols.push(col(&|d| at(d, 0.0, 0.0, Some(j)), 1.0));
                }
                cols
            }
        }
    };
    match e.columns {
        Columns::Amplitude { max } => {
            coefficients = vec![format!("amplitude (1 = the catalog's {})", e.name)];
            lower = vec![0.0];
            upper = vec![max];
        }
        Columns::Lever { lever, label, .. } => {
            coefficients.insert(1, label.to_string());
            lower.insert(1, lever[0]);
            upper.insert(1, lever[1]);
        }
        _ => {}
    }
    let shapes = (0..n_shapes)
        .map(|s| Shape {
            label: e.grid.map_or(String::new(), |(k, g)| {
                format!("{} = {}", k.rsplit('.').next().unwrap_or(k), g[s])
            }),
            cols: shape_cols(s),
        })
        .collect();
    Group {
        name: e.name.to_string(),
        coefficients,
        lower,
        upper,
        shapes,
        effect: Some(e),
    }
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
        effect: None,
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
