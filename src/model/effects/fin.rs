//! The catalog's two changes to the caudal fin's own load (`caudal_fin.rs`
//! `CaudalFin::load_at`), `lift_stall` and `unsteady_lift`, and the fin's large-angle law
//! ([`LargeAngle`], `[caudal_fin.large_angle]`), a design option of the base model.

use crate::model::num::Real;

/// `lift_stall`: past a stall angle α_s the fin's lift no longer grows as a·α (eq. 3.51) but
/// turns towards the normal force of a flat plate, C_N = C_D,90·sin α, with lift and drag
/// components C_N·cos α and C_N·sin α; the two are blended by a logistic weight
/// σ = 1/(1 + exp(−M(|α| − α_s))) of sharpness M = [`STALL_SHARPNESS`] (σ from 0.12 to 0.88
/// over α_s ± 4°: low-aspect-ratio swept fins stall softly):
///
/// ```text
/// C_L = (1 − σ)·a·α + σ·C_D,90·sin α·cos α
/// C_D = (1 − σ)·(C_D0 + C_L,lin²/(π e AR)) + σ·C_D,90·sin² α
/// ```
///
/// Hoerner & Borst (1985), *Fluid-Dynamic Lift*, ch. 4 (post-stall flat-plate normal force);
/// the blend as in Spoelstra's and Mahmood's flapping-wing models (e.g. Dickinson, Lehmann &
/// Sane 1999, Science 284, whose C_L and C_D reach 1.8 and 3.4 near 45° and 90° on a revolving
/// plate, larger than the steady C_D,90 of about 1.2-2 used here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall<T = f64> {
    /// Stall angle α_s (rad).
    pub alpha_s: T,
    /// Flat-plate normal force coefficient C_D,90.
    pub cd90: T,
}

crate::model::num::gather_fields!(Stall { alpha_s, cd90 });

/// The logistic blend's sharpness M (per rad).
pub const STALL_SHARPNESS: f64 = 30.0;

impl<T: Real> Stall<T> {
    /// C_L and C_D at angle of attack `alpha` from the attached-flow `cl_lin`, `cd_lin`.
    #[inline(always)]
    pub fn blend(&self, alpha: T, cl_lin: T, cd_lin: T) -> (T, T) {
        let one = T::c(1.0);
        let sigma = one / (one + ((alpha.abs() - self.alpha_s) * -STALL_SHARPNESS).exp());
        let (s, c) = alpha.sin_cos();
        (
            (one - sigma) * cl_lin + sigma * self.cd90 * s * c,
            (one - sigma) * cd_lin + sigma * self.cd90 * s * s,
        )
    }
}

/// The fin's lift at large angles of attack (`[caudal_fin.large_angle]`, a design option of the
/// base model, not a catalog effect): the thesis' C_L = a·α (eq. 3.52) holds for small α only,
/// and a fin starting from rest, or turning hard, meets the flow at tens of degrees. A flapping
/// low-aspect-ratio wing keeps a leading-edge vortex attached through its stroke, so it does not
/// stall in the steady wing's way: its measured quasi-steady lift goes as sin 2α, peaking near
/// 45° (Dickinson, Lehmann & Sane 1999, Science 284, fig. 3; Wang, Birch & Dickinson 2004,
/// J. Exp. Biol. 207, eq. 4: C_L = 1.2·sin 2α), and a tuna-like caudal fin carries such a
/// vortex too (Borazjani & Daghooghi 2013, Proc. R. Soc. B 280, 20122071). The law keeps the
/// thesis' slope a (eq. 3.51) at α → 0 in a lift (a/2)·sin 2α perpendicular to the flow with its
/// induced drag (eq. 3.53), and adds the separated cross-flow's normal force on the chord
/// (Polhamus 1966, NASA TN D-3767, its vortex term K_v·sin² α; Hoerner 1965, ch. 3, in its
/// cross-flow form), odd in α, whose drag is its own component along the flow:
///
/// ```text
/// C_L,p = a·sin α·cos α,   C_N,v = K_v·sin α·|sin α|
/// C_L = C_L,p + C_N,v·cos α,   C_D = C_D0 + C_L,p²/(π e AR) + C_N,v·sin α
/// ```
///
/// At 90° the fin is a plate broadside to the flow, C_L = 0 and C_D = C_D0 + K_v, so K_v is
/// also its broadside normal force coefficient (Hoerner 1965, *Fluid-Dynamic Drag*, ch. 3: 1.2
/// for a finite plate to 2 in 2-D). With `lift_stall` on, the stall blends from this law's C_L
/// and C_D instead of the linear ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LargeAngle<T = f64> {
    /// Polhamus' vortex-lift (cross-flow normal force) coefficient K_v (≥ 0).
    pub k_v: T,
}

crate::model::num::gather_fields!(LargeAngle { k_v });

impl<T: Real> LargeAngle<T> {
    /// C_L and C_D at angle `alpha` for lift slope `a`, profile drag `cd0` and induced-drag
    /// factor `1/(π e AR)` = `k_i`, the potential lift at `effective`, the effective angle
    /// where `unsteady_lift` gives one (at `alpha` otherwise). Wagner's lag is the
    /// circulation's; the separated flow's normal force is not circulatory and stays at the
    /// instantaneous angle, as the attached and vortex parts are split in Beddoes-Leishman's
    /// model (Leishman 2006, §10.7).
    #[inline(always)]
    pub fn coefficients(&self, alpha: T, effective: Option<T>, a: T, cd0: T, k_i: T) -> (T, T) {
        let (s, c) = alpha.sin_cos();
        let (sp, cp) = effective.map_or((s, c), |e| e.sin_cos());
        let cl_p = a * sp * cp;
        let cn_v = self.k_v * s * s.abs();
        (cl_p + cn_v * c, cd0 + k_i * cl_p * cl_p + cn_v * s)
    }
}

/// `unsteady_lift`: the fin's circulation, and so its lift, lags its quasi-steady angle of
/// attack α (eq. 3.45). Wagner's indicial response φ(s), the lift s semichords after a step in
/// α as a fraction of its steady value, starts at φ(0) = ½ (the half of the circulation the
/// step sets up at once) and tends to 1 as the starting vortex is left behind. The catalog
/// keeps both ends with one exponential, φ(s) = 1 − ½·e^{−s/k}, k = `lag_semichords`: the
/// effective angle is α_e = α/2 + x, whose lagging half x is an added state,
///
/// ```text
/// dx/dt = (α/2 − x)·2U/(k·c̄),   α_e = α/2 + x,   C_L = a·α_e (and the stall and induced drag at α_e)
/// ```
///
/// with U the fin's speed through the water and c̄ its mean aerodynamic chord. At reduced
/// frequency κ = ωc̄/(2U) the lift is scaled by C(κ) = (1 + ½ikκ)/(1 + ikκ), which tends to
/// Theodorsen's ½ at high κ. k = 5 (the default) fits R.T. Jones' two-exponential Wagner
/// function (1938, NACA Report 629: φ = 1 − 0.165e^{−0.0455s} − 0.335e^{−0.3s}) over
/// κ = 0.1-1 to 0.035 RMS in C (least squares on a 0.02 grid; 0.08 at κ = 0.1, 0.01 at 1; at
/// κ = 0.5, |C| 0.595 and −16.9° against Jones' 0.612 and −15.4°). Wagner 1925; Leishman 2006, *Principles of Helicopter
/// Aerodynamics*, §8.14. The flow direction, and so the lift's and drag's directions, stay
/// instantaneous. A replay starts x at 0 (α_e at α/2); its transient lasts a few semichords
/// (a few hundredths of a second).
///
/// (A first version lagged the whole angle, dα_e/dt = (α − α_e)·2U/(k·c̄): φ(0) = 0, so at the
/// swimmer's κ ≈ 0.5 it lagged the lift by 56° where Wagner's lags it by 15°, and at κ = 1 it
/// kept 0.32 of the lift where Wagner's keeps 0.54. Found setting its α_e beside the tank's
/// Jones states on the tank's own runs, where no k brought it closer than 0.28 rad RMS.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unsteady<T = f64> {
    /// 2/(k·c̄) (1/m).
    pub two_over_kc: T,
}

crate::model::num::gather_fields!(Unsteady { two_over_kc });

/// The default lag k (semichords): the one exponential's least-squares fit of Jones' Wagner
/// function over κ = 0.1-1 (above).
pub const DEFAULT_LAG_SEMICHORDS: f64 = 5.0;

/// φ(0): the share of a step in α that the circulation follows at once.
pub const WAGNER_INSTANT: f64 = 0.5;

impl<T: Real> Unsteady<T> {
    /// dx/dt of the lagging half `lagged` at quasi-steady angle `alpha` and fin speed `speed`.
    #[inline(always)]
    pub fn rate(&self, alpha: T, lagged: T, speed: T) -> T {
        (alpha * (1.0 - WAGNER_INSTANT) - lagged) * speed * self.two_over_kc
    }

    /// The effective angle α_e at quasi-steady angle `alpha` with the lagging half `lagged`.
    #[inline(always)]
    pub fn effective(alpha: T, lagged: T) -> T {
        alpha * WAGNER_INSTANT + lagged
    }

    /// The lagging half's steady value at a held angle `alpha`.
    #[inline(always)]
    pub fn steady(alpha: T) -> T {
        alpha * (1.0 - WAGNER_INSTANT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// `lift_stall`: attached flow well below α_s, the flat plate's C_L = C_D,90/2 at 45° and
    /// C_L = 0, C_D = C_D,90 at 90°; lift peaks near α_s.
    #[test]
    fn stall_blends_to_the_flat_plate() {
        let st = Stall {
            alpha_s: 15f64.to_radians(),
            cd90: 1.2,
        };
        let a = 4.0;
        let lin = |al: f64| (a * al, 0.01 + (a * al).powi(2) / (PI * 7.0 * 0.8));
        let at = |al: f64| {
            let (cl, cd) = lin(al);
            st.blend(al, cl, cd)
        };
        // σ(0.05) = 1/(1 + e^{30·(0.262 − 0.05)}) = 1.7e-3.
        let (cl, cd) = at(0.05);
        assert_relative_eq!(cl, lin(0.05).0, max_relative = 2e-3);
        assert_relative_eq!(cd, lin(0.05).1, max_relative = 2e-3);
        assert_relative_eq!(at(PI / 4.0).0, 0.6, max_relative = 1e-6);
        let (cl90, cd90) = at(PI / 2.0);
        assert!(cl90.abs() < 1e-12);
        assert_relative_eq!(cd90, 1.2, max_relative = 1e-9);
        // Odd in α, and the peak lift is near the stall angle.
        assert_relative_eq!(at(-0.5).0, -at(0.5).0, max_relative = 1e-12);
        let peak = (0..900)
            .map(|k| k as f64 * 0.001)
            .max_by(|x, y| at(*x).0.total_cmp(&at(*y).0))
            .unwrap();
        assert!((peak - st.alpha_s).abs() < 0.05, "peak at {peak}");
    }

    /// The large-angle law: the thesis' a·α and its induced drag as α → 0, the lift
    /// a/2 + K_v·sin² α·cos α at 45°, where without the vortex term it peaks (as the flapping
    /// wings' measured sin 2α does), a broadside plate (C_L = 0, C_D = C_D0 + K_v) at 90°, lift
    /// odd and drag even in α, and the vortex term's force normal to the chord.
    #[test]
    fn large_angle_law_keeps_the_thesis_slope_and_turns_broadside() {
        let (a, cd0, ar, e) = (4.0, 0.01, 6.0, 0.8);
        let k_i = 1.0 / (PI * e * ar);
        let la = LargeAngle { k_v: 1.2 };
        let (cl, cd) = la.coefficients(1e-4, None, a, cd0, k_i);
        assert_relative_eq!(cl, a * 1e-4, max_relative = 1e-4);
        assert_relative_eq!(cd, cd0 + k_i * (a * 1e-4f64).powi(2), max_relative = 1e-6);
        let h = 0.5f64.sqrt();
        let (cl45, cd45) = la.coefficients(PI / 4.0, None, a, cd0, k_i);
        assert_relative_eq!(cl45, 0.5 * a + 1.2 * 0.5 * h, max_relative = 1e-12);
        assert_relative_eq!(
            cd45,
            cd0 + k_i * (0.5 * a).powi(2) + 1.2 * 0.5 * h,
            max_relative = 1e-12
        );
        let potential = LargeAngle { k_v: 0.0 };
        let peak = (0..1500)
            .map(|k| k as f64 * 0.001)
            .max_by(|x, y| {
                let c = |al: f64| potential.coefficients(al, None, a, cd0, k_i).0;
                c(*x).total_cmp(&c(*y))
            })
            .unwrap();
        assert!((peak - PI / 4.0).abs() < 2e-3, "peak at {peak}");
        let (cl90, cd90) = la.coefficients(PI / 2.0, None, a, cd0, k_i);
        assert!(cl90.abs() < 1e-12);
        assert_relative_eq!(cd90, cd0 + 1.2, max_relative = 1e-12);
        for al in [0.1, 0.7, 2.0] {
            let (p, q) = (
                la.coefficients(al, None, a, cd0, k_i),
                la.coefficients(-al, None, a, cd0, k_i),
            );
            assert_relative_eq!(p.0, -q.0, max_relative = 1e-12);
            assert_relative_eq!(p.1, q.1, max_relative = 1e-12);
            // The vortex term alone (a = 0, C_D0 = 0), with the flow along x and lift along
            // +y: its force (−C_D, C_L) has no component along the chord (cos α, sin α), and
            // points along its normal (−sin α, cos α).
            let (l, d) = la.coefficients(al, None, 0.0, 0.0, k_i);
            assert!((-d * al.cos() + l * al.sin()).abs() < 1e-12);
            assert!(l * al.cos() + d * al.sin() > 0.0);
        }
    }

    /// Under `unsteady_lift` only the potential lift takes the effective angle: the vortex
    /// term alone does not see it, and the potential part alone sees nothing else.
    #[test]
    fn the_lag_reaches_the_potential_lift_only() {
        let (a, cd0, k_i) = (4.0, 0.01, 0.05);
        let (vortex, potential) = (LargeAngle { k_v: 1.2 }, LargeAngle { k_v: 0.0 });
        for (al, ae) in [(0.6, 0.35), (-0.9, -0.2), (0.2, 0.5)] {
            let (l, d) = vortex.coefficients(al, Some(ae), 0.0, 0.0, k_i);
            let (l0, d0) = vortex.coefficients(al, None, 0.0, 0.0, k_i);
            assert_relative_eq!(l, l0, max_relative = 1e-12);
            assert_relative_eq!(d, d0, max_relative = 1e-12);
            let (l, d) = potential.coefficients(al, Some(ae), a, cd0, k_i);
            let (l1, d1) = potential.coefficients(ae, None, a, cd0, k_i);
            assert_relative_eq!(l, l1, max_relative = 1e-12);
            assert_relative_eq!(d, d1, max_relative = 1e-12);
            assert_relative_eq!(l, a * ae.sin() * ae.cos(), max_relative = 1e-12);
        }
    }

    /// `unsteady_lift`: a step in α at constant speed U gives α_e = α·(1 − ½e^{−t/τ}) with
    /// τ = k·c̄/(2U) (RK4 on the rate against the closed form), and a sinusoidal α at reduced
    /// frequency κ = ωc̄/(2U) comes out scaled by |C| = √((1 + (kκ/2)²)/(1 + (kκ)²)).
    #[test]
    fn unsteady_lift_follows_half_a_step_at_once() {
        let (k, c, speed) = (3.0, 0.015, 0.2);
        let u = Unsteady {
            two_over_kc: 2.0 / (k * c),
        };
        let tau = k * c / (2.0 * speed);
        let (mut ae, dt) = (0.0, tau / 1000.0);
        for _ in 0..1000 {
            let f = |a: f64| u.rate(0.1, a, speed);
            let (k1, k2) = (f(ae), f(ae + 0.5 * dt * f(ae)));
            let k3 = f(ae + 0.5 * dt * k2);
            let k4 = f(ae + dt * k3);
            ae += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        assert_relative_eq!(
            Unsteady::effective(0.1, ae),
            0.1 * (1.0 - 0.5 * (-1.0f64).exp()),
            max_relative = 1e-9
        );
        assert_relative_eq!(Unsteady::effective(0.1, 0.0), 0.05);
        assert_relative_eq!(Unsteady::effective(0.1, Unsteady::steady(0.1)), 0.1);
        // Sinusoid: integrate 40 periods, take the last one's amplitude.
        let kappa = 0.3;
        let omega = kappa * 2.0 * speed / c;
        let (mut ae, mut t, mut peak) = (0.0f64, 0.0, 0.0f64);
        let dt = 2.0 * PI / omega / 2000.0;
        for step in 0..80_000 {
            let f = |tt: f64, a: f64| u.rate(0.1 * (omega * tt).sin(), a, speed);
            let k1 = f(t, ae);
            let k2 = f(t + 0.5 * dt, ae + 0.5 * dt * k1);
            let k3 = f(t + 0.5 * dt, ae + 0.5 * dt * k2);
            let k4 = f(t + dt, ae + dt * k3);
            ae += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            t += dt;
            if step >= 78_000 {
                peak = peak.max(Unsteady::effective(0.1 * (omega * t).sin(), ae).abs());
            }
        }
        let kk = (k * kappa).powi(2);
        assert_relative_eq!(
            peak,
            0.1 * ((1.0 + kk / 4.0) / (1.0 + kk)).sqrt(),
            max_relative = 1e-4
        );
    }

    /// The default k = 5 against R.T. Jones' two-exponential Wagner function (NACA Report 629,
    /// φ = 1 − 0.165e^{−0.0455s} − 0.335e^{−0.3s}), whose lift at reduced frequency κ is
    /// C_J = 1 − Σ a·iκ/(iκ + b): within 0.08 in C at κ = 0.1, 0.05 at 0.25 and 0.01 at 1
    /// (one exponential cannot follow the slow pole's long tail), and tending to
    /// Theodorsen's ½ at high κ; the first version's whole-angle lag at k = 3 was 0.41 off at
    /// κ = 0.5.
    #[test]
    fn the_default_lag_fits_wagners_function() {
        // (re, im) arithmetic: 1 − Σ a·iκ/(iκ + b) and (1 + ½ikκ)/(1 + ikκ).
        let div = |(a, b): (f64, f64), (c, d): (f64, f64)| {
            let n = c * c + d * d;
            ((a * c + b * d) / n, (b * c - a * d) / n)
        };
        let jones = |kappa: f64| {
            let mut c = (1.0, 0.0);
            for (a, b) in [(0.165, 0.0455), (0.335, 0.3)] {
                let t = div((0.0, a * kappa), (b, kappa));
                c = (c.0 - t.0, c.1 - t.1);
            }
            c
        };
        let k = DEFAULT_LAG_SEMICHORDS;
        let ours = |k: f64, kappa: f64| div((1.0, 0.5 * k * kappa), (1.0, k * kappa));
        for (kappa, tol) in [
            (0.1, 0.08),
            (0.25, 0.051),
            (0.5, 0.024),
            (0.75, 0.014),
            (1.0, 0.01),
        ] {
            let (j, c) = (jones(kappa), ours(k, kappa));
            let d = (j.0 - c.0).hypot(j.1 - c.1);
            assert!(d < tol, "κ = {kappa}: C {c:?} against Jones' {j:?}");
        }
        let far = ours(k, 100.0);
        assert_relative_eq!(far.0.hypot(far.1), 0.5, max_relative = 1e-3);
        let old = div((1.0, 0.0), (1.0, 3.0 * 0.5));
        let j = jones(0.5);
        assert!((j.0 - old.0).hypot(j.1 - old.1) > 0.4);
    }
}
