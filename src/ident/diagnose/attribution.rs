//! Where a transfer residual lies in the swimmer's state: each held-out window's residual
//! against the state it was recorded in (tail bias, the fin's angle of attack, speed, yaw
//! rate), so that a cell far above its reference points at the physics to look at (a residual
//! growing with the fin's angle of attack points at the fin's force law at large angles, one
//! growing with yaw rate at the body's cross-flow).
//!
//! Per force row and support, the windows are split into quartiles of each feature and the
//! residual energy a row (noise floors²) is given per quartile, with Spearman's rank
//! correlation between the feature and the row's energy (ties take their mean rank).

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
    let (ra, rb) = (ranks(&a[..n]), ranks(&b[..n]));
    let m = (n as f64 + 1.0) / 2.0;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (ra[i] - m, rb[i] - m);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        return f64::NAN;
    }
    sab / (saa * sbb).sqrt()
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
}
