//! Where a transfer residual lies in the swimmer's state: each held-out window's residual
//! against the state it was recorded in (tail bias, the fin's angle of attack, speed, yaw
//! rate), so that a cell far above its reference points at the physics to look at (a residual
//! growing with the fin's angle of attack points at the fin's force law at large angles, one
//! growing with yaw rate at the body's cross-flow).
//!
//! Per force row and support, the windows are split into quartiles of each feature and the
//! residual energy a row (noise floors²) is given per quartile, with Spearman's rank
//! correlation between the feature and the row's energy (ties take their mean rank).
//!
//! And the signed residual against the row's own rigid-body terms ([`follow`]): the planar
//! rows of thesis eq. 3.56-3.61 are M·ν̇ + (velocity products) = F, so the weak residual
//! r = ∫φ(M·ν̇ − F) of a model whose inertia on a term exceeds the runs' by c (or whose loads
//! fall short of them in proportion to that term) is c times the window's mean of the term.
//! The two readings are one on the force rows alone: a model whose surge thrust and drag are
//! both too weak by a factor leaves the same residual along u̇ as one too heavy; a replay's
//! time constants (`caudal replay`) tell them apart.
//! Per row, the two terms: the row's acceleration (u̇, v̇, ṙ, as the weak form takes it,
//! −∫φ̇·ν) and its velocity product (v·r in surge, u·r in sway: the centripetal terms whose
//! coefficients are the sway and surge inertia; u·v in yaw, Munk's moment). For each, the
//! least-squares coefficient through the origin in physical units (kg, kg·m²), the Pearson
//! correlation and the share of the row's residual energy it removes.

use crate::ident::replay::Recording;
use crate::ident::weak::{FORCE_CHANNELS, SUPPORTS_S, Window};
use serde::Serialize;

/// The window features, in order: |mean fin pitch θ_CF| (the tail's bias, rad), the RMS of the
/// fin's angle of attack (rad), mean surge speed (m/s), mean |yaw rate| (rad/s).
pub const FEATURES: [&str; 4] = ["tail_bias_rad", "fin_alpha_rad", "speed_m_s", "yaw_rate_rad_s"];

/// Quartiles a feature's windows are split into.
pub const BINS: usize = 4;

/// One window's residual in one force row and the state it was recorded in.
#[derive(Debug, Clone, Serialize)]
pub struct WindowResidual {
    /// The split (index) that held the window's run out.
    pub split: usize,
    /// The run.
    pub run: String,
    /// Window centre (s from the run's first frame).
    pub centre_s: f64,
    /// Support (s).
    pub support_s: f64,
    /// The run's phase at the centre.
    pub phase: &'static str,
    /// X, Y or N.
    pub channel: &'static str,
    /// Signed residual (noise floors).
    pub z: f64,
    /// [`FEATURES`].
    pub features: [f64; 4],
    /// Signed residual in the row's units (N or N·m): `z` times the row's noise floor.
    pub residual: f64,
    /// The window's means of the row's two rigid-body terms ([`TERMS`]).
    pub terms: [f64; 2],
}

/// Each force row's two rigid-body terms (X, Y, N): its acceleration and its velocity product.
pub const TERMS: [[&str; 2]; 3] = [["u_dot", "v_r"], ["v_dot", "u_r"], ["r_dot", "u_v"]];
/// The unit of the coefficient on each of [`TERMS`].
pub const TERM_UNITS: [[&str; 2]; 3] = [["kg", "kg"], ["kg", "kg"], ["kg m^2", "kg m"]];

/// The means over window `w` of `rec` of force row `row`'s two [`TERMS`]: the acceleration as
/// the weak form integrates it, −∫φ̇·ν dt, and the velocity product ∫φ·(product) dt.
pub fn terms(rec: &Recording, w: &Window, row: usize) -> [f64; 2] {
    let n = rec.t.len();
    let dt = rec.period_s;
    let [u, v, r] = &rec.vel;
    let (a, (p, q)) = match row {
        0 => (u, (v, r)),
        1 => (v, (u, r)),
        _ => (r, (u, v)),
    };
    let (mut acc, mut prod) = (0.0, 0.0);
    for (j, (phi, dphi)) in w.phi.iter().zip(&w.dphi).enumerate() {
        let k = w.first + j;
        if k >= n {
            break;
        }
        acc -= dphi * a[k] * dt;
        prod += phi * p[k] * q[k] * dt;
    }
    [acc, prod]
}

/// The signed residual of one force row at one support against one of its rigid-body terms.
#[derive(Debug, Clone, Serialize)]
pub struct Follow {
    /// X, Y or N.
    pub channel: &'static str,
    /// Support (s).
    pub support_s: f64,
    /// One of [`TERMS`].
    pub term: &'static str,
    /// Its coefficient's unit.
    pub unit: &'static str,
    /// Windows.
    pub rows: usize,
    /// Least-squares coefficient through the origin, Σ r·a / Σ a²: how far the model's
    /// inertia on the term exceeds what the runs show (or its loads fall short).
    pub coefficient: f64,
    /// Pearson's correlation of the signed residual and the term.
    pub correlation: f64,
    /// Share of the row's residual energy the coefficient removes, (Σ r·a)² / (Σ a²·Σ r²).
    pub share: f64,
}

/// The residual of `windows` against each row's [`TERMS`], per row and support.
pub fn follow(windows: &[WindowResidual]) -> Vec<Follow> {
    let mut out = Vec::new();
    for (c, channel) in FORCE_CHANNELS.iter().enumerate() {
        for support_s in SUPPORTS_S {
            let ws: Vec<&WindowResidual> = windows
                .iter()
                .filter(|w| w.channel == *channel && w.support_s == support_s)
                .filter(|w| w.residual.is_finite() && w.terms.iter().all(|t| t.is_finite()))
                .collect();
            if ws.len() < 3 {
                continue;
            }
            let r: Vec<f64> = ws.iter().map(|w| w.residual).collect();
            for t in 0..2 {
                let a: Vec<f64> = ws.iter().map(|w| w.terms[t]).collect();
                let (sra, saa, srr) = r.iter().zip(&a).fold((0.0, 0.0, 0.0), |s, (x, y)| {
                    (s.0 + x * y, s.1 + y * y, s.2 + x * x)
                });
                let (coefficient, share) = if saa > 0.0 && srr > 0.0 {
                    (sra / saa, sra * sra / (saa * srr))
                } else {
                    (f64::NAN, f64::NAN)
                };
                out.push(Follow {
                    channel,
                    support_s,
                    term: TERMS[c][t],
                    unit: TERM_UNITS[c][t],
                    rows: ws.len(),
                    coefficient,
                    correlation: pearson(&a, &r),
                    share,
                });
            }
        }
    }
    out
}

/// Pearson's correlation of `a` and `b` (NaN for fewer than three pairs or a constant).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 3 {
        return f64::NAN;
    }
    let (ma, mb) = (
        a[..n].iter().sum::<f64>() / n as f64,
        b[..n].iter().sum::<f64>() / n as f64,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        return f64::NAN;
    }
    sab / (saa * sbb).sqrt()
}

/// One quartile of a feature.
#[derive(Debug, Clone, Serialize)]
pub struct Bin {
    /// The feature's range in the bin.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Rows.
    pub rows: usize,
    /// Residual energy a row (noise floors²).
    pub energy: f64,
}

/// A force row's residual against one feature at one support.
#[derive(Debug, Clone, Serialize)]
pub struct Attribution {
    /// X, Y or N.
    pub channel: &'static str,
    /// Support (s).
    pub support_s: f64,
    /// One of [`FEATURES`].
    pub feature: &'static str,
    /// Spearman's ρ between the feature and the row's energy z².
    pub rho: f64,
    /// The quartiles, low to high.
    pub bins: Vec<Bin>,
}

/// The features of window `w` of `rec`: weighted by |φ| over the window's frames. `x_t` is the
/// fin's hydrodynamic centre (m, body frame); the angle of attack is eq. 3.46's general form,
/// `θ_CF − atan2(v + r·x_T + ḣ_CF, u − r·h_CF)` (as `caudal_fin::CaudalFin::load_at`).
pub fn features(rec: &Recording, w: &Window, x_t: f64) -> [f64; 4] {
    let n = rec.t.len();
    let (mut sw, mut bias, mut a2, mut u, mut r) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (j, phi) in w.phi.iter().enumerate() {
        let k = w.first + j;
        if k >= n {
            break;
        }
        let wt = phi.abs();
        let h = &rec.tail[3];
        let (k0, k1) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let h_dot = if k1 > k0 {
            (h[k1] - h[k0]) / ((k1 - k0) as f64 * rec.period_s)
        } else {
            0.0
        };
        let (uk, vk, rk) = (rec.vel[0][k], rec.vel[1][k], rec.vel[2][k]);
        let alpha = rec.tail[2][k] - (vk + rk * x_t + h_dot).atan2(uk - rk * h[k]);
        sw += wt;
        bias += wt * rec.tail[2][k];
        a2 += wt * alpha * alpha;
        u += wt * uk;
        r += wt * rk.abs();
    }
    if sw <= 0.0 {
        return [f64::NAN; 4];
    }
    [(bias / sw).abs(), (a2 / sw).sqrt(), u / sw, r / sw]
}

/// Mean ranks of `v` (1-based, ties averaged).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut ix: Vec<usize> = (0..v.len()).collect();
    ix.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut out = vec![0.0; v.len()];
    let mut i = 0;
    while i < ix.len() {
        let mut j = i;
        while j + 1 < ix.len() && v[ix[j + 1]] == v[ix[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &ix[i..=j] {
            out[k] = mean;
        }
        i = j + 1;
    }
    out
}

/// Spearman's rank correlation of `a` and `b` (NaN for fewer than three pairs or a constant).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 3 {
        return f64::NAN;
    }
    // Pearson's correlation of the ranks.
    pearson(&ranks(&a[..n]), &ranks(&b[..n]))
}

/// The attribution table of `windows`: per force row, support and feature.
pub fn attribute(windows: &[WindowResidual]) -> Vec<Attribution> {
    let mut out = Vec::new();
    for channel in FORCE_CHANNELS {
        for support_s in SUPPORTS_S {
            let ws: Vec<&WindowResidual> = windows
                .iter()
                .filter(|w| w.channel == channel && w.support_s == support_s)
                .filter(|w| w.features.iter().all(|f| f.is_finite()) && w.z.is_finite())
                .collect();
            if ws.len() < BINS {
                continue;
            }
            let e: Vec<f64> = ws.iter().map(|w| w.z * w.z).collect();
            for (f, feature) in FEATURES.iter().enumerate() {
                let x: Vec<f64> = ws.iter().map(|w| w.features[f]).collect();
                let mut order: Vec<usize> = (0..x.len()).collect();
                order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
                let bins = (0..BINS)
                    .map(|b| {
                        let part = &order[b * order.len() / BINS..(b + 1) * order.len() / BINS];
                        Bin {
                            lo: x[part[0]],
                            hi: x[*part.last().unwrap_or(&part[0])],
                            rows: part.len(),
                            energy: part.iter().map(|&i| e[i]).sum::<f64>() / part.len() as f64,
                        }
                    })
                    .collect();
                out.push(Attribution {
                    channel,
                    support_s,
                    feature,
                    rho: spearman(&x, &e),
                    bins,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_is_one_for_any_increasing_map_and_matches_a_hand_count() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b: Vec<f64> = a.iter().map(|x: &f64| x.powi(3) + 7.0).collect();
        assert!((spearman(&a, &b) - 1.0).abs() < 1e-12);
        let rev: Vec<f64> = b.iter().map(|x| -x).collect();
        assert!((spearman(&a, &rev) + 1.0).abs() < 1e-12);
        // Ranks (1,2,3,4,5) against (2,1,4,3,5): Σd² = 4, ρ = 1 − 6·4/(5·24) = 0.8.
        assert!((spearman(&a, &[2.0, 1.0, 4.0, 3.0, 5.0]) - 0.8).abs() < 1e-12);
        // Tied values take their mean rank.
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn quartiles_partition_the_windows_and_find_where_the_energy_is() {
        // Energy that grows with the fin's angle of attack and not with the rest.
        let ws: Vec<WindowResidual> = (0..40)
            .map(|i| WindowResidual {
                split: 0,
                run: "r".into(),
                centre_s: i as f64,
                support_s: SUPPORTS_S[1],
                phase: "turning",
                channel: "X",
                z: if i >= 30 { 4.0 } else { 1.0 },
                features: [((i * 7) % 40) as f64, i as f64, 0.3, ((i * 13) % 40) as f64],
                residual: f64::NAN,
                terms: [f64::NAN; 2],
            })
            .collect();
        let t = attribute(&ws);
        assert_eq!(t.len(), FEATURES.len());
        for a in &t {
            assert_eq!(a.bins.iter().map(|b| b.rows).sum::<usize>(), 40);
        }
        let alpha = t.iter().find(|a| a.feature == "fin_alpha_rad").unwrap();
        assert_eq!(alpha.bins[3].energy, 16.0);
        assert_eq!(alpha.bins[0].energy, 1.0);
        assert!(alpha.rho > 0.7, "{}", alpha.rho);
        let speed = t.iter().find(|a| a.feature == "speed_m_s").unwrap();
        assert!(speed.rho.is_nan());
    }

    #[test]
    fn the_terms_are_the_windows_means_of_the_closed_form_acceleration_and_products() {
        // u = 0.05 + 0.02·t², v = 0.01·t, r = 0.3: u̇ = 0.04·t and v·r = 0.003·t, whose means
        // over a window symmetric about its centre c are 0.04·c and 0.003·c; v̇ = 0.01,
        // u·r = 0.3·(0.05 + 0.02·(c² + var)), ṙ = 0.
        let period_s = 1.0 / 30.0;
        let n = 300;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * period_s).collect();
        let u: Vec<f64> = t.iter().map(|t| 0.05 + 0.02 * t * t).collect();
        let v: Vec<f64> = t.iter().map(|t| 0.01 * t).collect();
        let rec = Recording {
            name: "r".into(),
            period_s,
            t: t.clone(),
            pose: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            vel: [u, v, vec![0.3; n]],
            acc: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tail: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            commands: None,
            marker_body_x_m: None,
            filled: vec![false; n],
            start: 0,
        };
        let layout = crate::ident::weak::Layout::new(std::slice::from_ref(&rec));
        assert!(layout.windows.len() > 10);
        for w in &layout.windows {
            let c = w.centre_s;
            let x = terms(&rec, w, 0);
            // The sum by parts of a sampled window is exact to its quadrature's error (a
            // 17-frame window's: 3e-4 of the value).
            assert!((x[0] - 0.04 * c).abs() < 1e-3 * 0.04 * c, "u̇ {} at {c}", x[0]);
            assert!((x[1] - 0.003 * c).abs() < 1e-9 * (1.0 + c), "v·r {} at {c}", x[1]);
            let y = terms(&rec, w, 1);
            assert!((y[0] - 0.01).abs() < 1e-3 * 0.01, "v̇ {}", y[0]);
            let nn = terms(&rec, w, 2);
            assert!(nn[0].abs() < 1e-9, "ṙ {}", nn[0]);
            // u·v = 0.01·t·(0.05 + 0.02·t²): its mean exceeds its value at c by the
            // window's spread, never falls below it for c > 0.
            assert!(nn[1] >= 0.01 * c * (0.05 + 0.02 * c * c) - 1e-12);
        }
    }

    #[test]
    fn follow_recovers_a_planted_inertia_and_ignores_an_unrelated_term() {
        // Residual 0.2 kg × u̇ plus a small part along a second, independent pattern.
        let ws: Vec<WindowResidual> = (0..60)
            .map(|i| {
                let a = ((i as f64) * 0.7).sin() * 0.03;
                let b = ((i as f64) * 1.9 + 0.4).cos() * 0.01;
                let wiggle = if i % 2 == 0 { 1e-4 } else { -1e-4 };
                WindowResidual {
                    split: 0,
                    run: "r".into(),
                    centre_s: i as f64,
                    support_s: SUPPORTS_S[1],
                    phase: "steady",
                    channel: "X",
                    z: f64::NAN,
                    features: [0.0; 4],
                    residual: 0.2 * a + wiggle,
                    terms: [a, b],
                }
            })
            .collect();
        let f = follow(&ws);
        assert_eq!(f.len(), 2);
        let (acc, prod) = (&f[0], &f[1]);
        assert_eq!((acc.term, acc.unit, acc.rows), ("u_dot", "kg", 60));
        assert!((acc.coefficient - 0.2).abs() < 0.01, "{}", acc.coefficient);
        assert!(acc.share > 0.95 && acc.correlation > 0.97, "{acc:?}");
        assert_eq!(prod.term, "v_r");
        assert!(prod.share < 0.1 && prod.correlation.abs() < 0.3, "{prod:?}");
        // Pearson against a hand count: (1,2,3) with (2,4,7) has deviations (−1,0,1) and
        // (−7/3,−1/3,8/3): Σxy = 5, Σx² = 2, Σy² = 114/9.
        let p = pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 7.0]);
        assert!((p - 5.0 / (2.0f64 * 114.0 / 9.0).sqrt()).abs() < 1e-12, "{p}");
    }
}
