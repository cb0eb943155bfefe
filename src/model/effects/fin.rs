//! The catalog's two changes to the caudal fin's own load (`caudal_fin.rs`
//! `CaudalFin::load_at`): `lift_stall` and `unsteady_lift`. The fin's force laws themselves
//! (the thesis' linear law and the large-angle law, base-model options) are
//! `caudal_fin::FinLaw`.

use crate::model::num::Real;

/// `lift_stall`: dynamic stall in Øye's form (Øye 1991, *Dynamic stall simulated as time lag
/// of separation*, IEA 4th symposium on aerodynamics of wind turbines; Hansen, Gaunaa & Madsen
/// 2004, Risø-R-1354(EN), §2.3). Past the stall angle the flow separates from the fin's
/// suction side and its potential (circulatory) lift falls from the attached value towards
/// the fully separated one, r·C_L,p: Kirchhoff's flat plate with separation point f keeps
/// ((1 + √f)/2)² of its potential normal force, 1/4 once the flow is fully separated (f = 0;
/// Thwaites 1960, *Incompressible Aerodynamics*, §5.27; Leishman 2006, *Principles of
/// Helicopter Aerodynamics*, §10.7.1), so r's default is 1/4. The blend's weight σ_d, the
/// separated share, lags its steady value σ(α) by τ semichords of travel, as the separation
/// point moves along the chord at a finite rate (Leishman & Beddoes 1989's T_f = 3, the default):
///
/// ```text
/// C_L,p → C_L,p·(1 − (1 − r)·σ_d)          (and its induced drag with it)
/// dσ_d/dt = (σ(α) − σ_d)·2U/(τ·c̄),   σ(α) = 1/(1 + exp(−M(|α| − α_c)))
/// ```
///
/// with α the angle the potential lift sees (α_e under `unsteady_lift`), U the fin's speed
/// through the water, c̄ its mean chord and M = [`STALL_SHARPNESS`] (σ from 0.12 to 0.88 over
/// α_c ± 4°: low-aspect-ratio swept fins stall softly). σ_d is an added state
/// (`state::idx::SEP`). The separated flow's own normal force, the large-angle law's K_v term
/// ([`LargeAngle`]), does not depend on where the flow separates and is left as it is; under
/// the linear law there is none.
///
/// The design's stall angle α_s is the angle of the steady curve's maximum lift, the stall
/// angle's textbook meaning, not the logistic's centre α_c: for the linear law's
/// a·α·(1 − (1 − r)σ(α)), the maximum is where 1 − bσ = b·m·σ(1 − σ) with b = 1 − r and
/// m = M·α_s, so σ* = (b(m + 1) − √(b²(m + 1)² − 4bm))/(2bm) and α_c = α_s + ln((1 − σ*)/σ*)/M
/// ([`Stall::centre_for`]). Where the floor is too high for the lift ever to fall
/// (b(m + 1)² < 4m), the discriminant is taken at 0, which keeps α_c continuous; the steady
/// curve's slope is then least near α_s (at 6.2° for α_s = 5°, r = 1/2). Under the large-angle
/// law's (a/2)·sin 2α the maximum falls 0.1° below α_s at 10°, 0.4° at 20°, 1° at 30° and
/// 3.4° at 45°, where sin 2α itself peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall<T = f64> {
    /// The logistic's centre α_c (rad), from the stall angle ([`Stall::centre_for`]).
    pub centre: T,
    /// 1 − r: the share of the potential lift that full separation takes away.
    pub loss: T,
    /// 2/(τ·c̄) (1/m).
    pub two_over_tc: T,
}

crate::model::num::gather_fields!(Stall {
    centre,
    loss,
    two_over_tc
});

/// The logistic weight's sharpness M (per rad).
pub const STALL_SHARPNESS: f64 = 30.0;

/// The default fully separated share of the potential lift r: Kirchhoff's ((1 + √f)/2)² at
/// f = 0.
pub const DEFAULT_STALL_FLOOR: f64 = 0.25;

/// The default separation lag τ (semichords): Leishman & Beddoes' T_f (1989, J. Am. Helicopter
/// Soc. 34(3), table 1).
pub const DEFAULT_STALL_LAG_SEMICHORDS: f64 = 3.0;

impl Stall {
    /// The logistic's centre α_c (rad) that puts the linear law's maximum lift at the stall
    /// angle `alpha_s` (rad) with the separated share `floor` r (above).
    pub fn centre_for(alpha_s: f64, floor: f64) -> f64 {
        let b = (1.0 - floor).max(1e-6);
        let m = STALL_SHARPNESS * alpha_s;
        let disc = (b * b * (m + 1.0).powi(2) - 4.0 * b * m).max(0.0);
        let s = (b * (m + 1.0) - disc.sqrt()) / (2.0 * b * m);
        alpha_s + ((1.0 - s) / s).ln() / STALL_SHARPNESS
    }

    /// The effect for stall angle `alpha_s` (rad), floor r and lag `tau` semichords on a fin
    /// of mean chord `mac_m`.
    pub fn new(alpha_s: f64, floor: f64, tau: f64, mac_m: f64) -> Self {
        Self {
            centre: Self::centre_for(alpha_s, floor),
            loss: 1.0 - floor,
            two_over_tc: 2.0 / (tau * mac_m),
        }
    }
}

impl<T: Real> Stall<T> {
    /// The steady separated share σ(α).
    #[inline(always)]
    pub fn steady(&self, alpha: T) -> T {
        let one = T::c(1.0);
        one / (one + ((alpha.abs() - self.centre) * -STALL_SHARPNESS).exp())
    }

    /// dσ_d/dt of the lagging share `sep` at angle `alpha` and fin speed `speed`.
    #[inline(always)]
    pub fn rate(&self, alpha: T, sep: T, speed: T) -> T {
        (self.steady(alpha) - sep) * speed * self.two_over_tc
    }

    /// The factor on the potential lift at separated share `sep`.
    #[inline(always)]
    pub fn factor(&self, sep: T) -> T {
        T::c(1.0) - self.loss * sep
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
/// (A lag of the whole angle, dα_e/dt = (α − α_e)·2U/(k·c̄), has φ(0) = 0: at the swimmer's
/// κ ≈ 0.5 it lags the lift by 56° where Wagner's lags it by 15°, and at κ = 1 it keeps 0.32 of
/// the lift where Wagner's keeps 0.54; beside the tank's Jones states on the tank's own runs no
/// k brings its α_e closer than 0.28 rad RMS.)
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

    /// `lift_stall`, steady: the linear law's lift a·α·(1 − (1 − r)σ(α)) peaks at the stall
    /// angle (the closed form of `Stall::centre_for`, found here by a search), keeps r of the
    /// potential lift far past it and nearly all of it well below; with the floor too high for
    /// the lift to fall, its slope is least near α_s. Under the large-angle law the maximum
    /// sits 0-1° below α_s up to 30° and 3.4° below at 45° (its sin 2α bends over there).
    #[test]
    fn stall_peaks_at_its_stall_angle() {
        let a = 3.0;
        let lift = |st: &Stall, al: f64| a * st.factor(st.steady(al)) * al;
        // The local maximum near the stall (the linear law's floor r·a·α grows again far
        // past it).
        let argmax = |f: &dyn Fn(f64) -> f64, around: f64| {
            let n = ((0.5 * around + 10f64.to_radians()) / 1e-5) as usize;
            (0..n)
                .map(|k| 0.5 * around + k as f64 * 1e-5)
                .max_by(|x, y| f(*x).total_cmp(&f(*y)))
                .unwrap()
        };
        for deg in [5.0, 10.0, 20.0, 30.0, 45.0] {
            for floor in [0.0, 0.25, 0.5] {
                let al_s = f64::to_radians(deg);
                let st = Stall::new(al_s, floor, 3.0, 0.05);
                let b = 1.0 - floor;
                let m = STALL_SHARPNESS * al_s;
                if b * (m + 1.0).powi(2) < 4.0 * m {
                    continue;
                }
                let peak = argmax(&|x| lift(&st, x), al_s);
                assert!(
                    (peak - al_s).abs() < 2e-4,
                    "{deg}° r {floor}: peak at {}°",
                    peak.to_degrees()
                );
                let la = |x: f64| a * st.factor(st.steady(x)) * x.sin() * x.cos();
                let d = (argmax(&la, al_s) - al_s).to_degrees();
                let lo = if deg > 30.0 { -3.5 } else { -1.0 };
                assert!(
                    (lo..=0.0).contains(&d),
                    "{deg}° r {floor}: large-angle {d}°"
                );
                assert_relative_eq!(lift(&st, 1.4) / (a * 1.4), floor, epsilon = 1e-4);
                // 10° below the stall the flow is within 1 % of attached.
                if deg >= 20.0 {
                    let x = al_s - 10f64.to_radians();
                    assert!(lift(&st, x) / (a * x) > 0.99, "{deg}° r {floor}");
                }
                // Even in α: the share follows |α|.
                assert_eq!(st.steady(-0.3), st.steady(0.3));
            }
        }
        // 5° with r = 0.5 has no maximum near the stall: α_s is where the slope is least.
        let (al_s, floor) = (5f64.to_radians(), 0.5);
        let st = Stall::new(al_s, floor, 3.0, 0.05);
        let slope = |x: f64| (lift(&st, x + 1e-6) - lift(&st, x - 1e-6)) / 2e-6;
        let least = (1..20_000)
            .map(|k| k as f64 * 1e-5)
            .min_by(|x, y| slope(*x).total_cmp(&slope(*y)))
            .unwrap();
        assert!(
            (least - al_s).abs() < 1.5f64.to_radians(),
            "least slope at {least}"
        );
        assert!(slope(least) > 0.0);
        // The centre is continuous where the maximum disappears (b(m + 1)² = 4m).
        let m = STALL_SHARPNESS * al_s;
        let edge = 1.0 - 4.0 * m / (m + 1.0).powi(2);
        let (c0, c1) = (
            Stall::centre_for(al_s, edge - 1e-7),
            Stall::centre_for(al_s, edge + 1e-7),
        );
        assert!((c0 - c1).abs() < 1e-3, "{c0} {c1}");
    }

    /// `lift_stall`'s lag: with α held past the stall from an attached start, the separated
    /// share follows σ(α)(1 − e^{−s/τ}) over s semichords travelled (a first-order lag in
    /// the distance, whatever the speed).
    #[test]
    fn separation_lags_by_tau_semichords() {
        let (tau, mac) = (3.0, 0.04);
        let st = Stall::new(12f64.to_radians(), 0.25, tau, mac);
        let (alpha, speed) = (0.5, 0.2);
        let target = st.steady(alpha);
        assert!(target > 0.99);
        let dt = 1e-4;
        let mut x = 0.0;
        for k in 1..=2000 {
            // RK2 is plenty at this step.
            let mid = x + 0.5 * dt * st.rate(alpha, x, speed);
            x += dt * st.rate(alpha, mid, speed);
            let s = k as f64 * dt * speed / (mac / 2.0);
            assert!(
                (x - target * (1.0 - (-s / tau).exp())).abs() < 1e-6,
                "at {s}"
            );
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
    /// Theodorsen's ½ at high κ; a lag of the whole angle at k = 3 would be 0.41 off at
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
