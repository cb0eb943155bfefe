//! The tank swimmer's fluid loads, strip by strip and link by link, and the effects a truth
//! case can switch on. Where caudal's catalog (`crate::model::effects`) uses a simple form, the
//! tank uses a different, richer one, as the real effect would be:
//!
//! | effect | catalog form | tank form |
//! |---|---|---|
//! | `skin_friction` | one flat-plate law on the whole wetted area | local Blasius 0.664/√Re_x per strip, turbulent 0.0592 Re_x^−1/5 past a transition Re_x, Hoerner's form factor |
//! | `lift_stall` | a logistic separated share, lagged, blending the potential lift linearly to a floor (Øye 1991) | Kirchhoff's factor ((1 + √f)/2)² on the separation point f, Beddoes' two-exponential f(α), lagged 3 semichords (Leishman & Beddoes 1989) |
//! | `unsteady_lift` | a first-order lag | Wagner's indicial response, R.T. Jones' two-exponential fit (Jones 1940), two states |
//! | `body_sideslip_lift` | one force at a centre of pressure | distributed over the strips aft of the widest section (Allen & Perkins 1951 cross-flow) |
//! | `tether` | a spring-damper | a cable that is slack until taut, to a point moving with the dolly |
//! | `ambient_current` | uniform | uniform in the Kirchhoff terms, sheared across the tank in the strip drag |
//! | `wave_drag` | the transverse waves' exp(−2gh/u²) decay | Havelock's sum over the Kelvin pattern's directions, the divergent waves with the transverse ones ([`kelvin_wave_factor`]) |
//! | `body_reactive_thrust` | Lighthill's lateral force −u·m·w at the peduncle | a deeper peduncle: more added mass on the tail links, and Lighthill's large-amplitude trailing-edge reaction (½mw², −umw) in the peduncle's own frame |
//! | `tail_inertia` | a lumped recoil | a ballast mass on the fin core, in the chain's mass matrix |
//! | `peduncle_drag` | one cross-flow term | cross-flow drag on every strip of the tail plate and peduncle |

use super::body::{Chain, NQ, Pose, StripKind, add_point_force};

/// The caudal fin on the last link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fin {
    /// Planform area (m²), aspect ratio and Oswald factor.
    pub area: f64,
    /// Aspect ratio.
    pub aspect: f64,
    /// Oswald efficiency.
    pub oswald: f64,
    /// 3-D lift slope (per rad): Helmbold's formula with Diederich's sweep correction.
    pub lift_slope: f64,
    /// Profile drag coefficient.
    pub cd0: f64,
    /// Link-3 coordinate of the hydrodynamic centre (m).
    pub xi_hc: f64,
    /// Mean chord (m).
    pub mac: f64,
}

/// Helmbold–Diederich lift slope C_Lα = 2πA / (2 + √(4 + A²(1 + tan²Λ_½)/κ²)), κ = a0/2π
/// (Diederich 1951, NACA TN 2335), not Kuchemann's (the model's, thesis eq. 3.51).
pub fn helmbold_lift_slope(a0: f64, aspect: f64, sweep_half: f64) -> f64 {
    let kappa = a0 / std::f64::consts::TAU;
    let t = sweep_half.tan();
    std::f64::consts::TAU * aspect
        / (2.0 + (4.0 + aspect * aspect * (1.0 + t * t) / (kappa * kappa)).sqrt())
}

/// Effects switched on in a truth case, with their magnitudes (see the module's table).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TankEffects {
    /// Friction multiplier and transition Re_x.
    pub skin_friction: Option<(f64, f64)>,
    /// Static stall angle α1 (rad).
    pub lift_stall: Option<f64>,
    /// Wagner lag time multiplier (1 = Wagner).
    pub unsteady_lift: Option<f64>,
    /// Cross-flow lift coefficient of the aft fore-body.
    pub body_sideslip_lift: Option<f64>,
    /// Tether: stiffness (N/m), damping (N s/m), slack length (m), anchor i x (m), attach b x (m).
    pub tether: Option<[f64; 5]>,
    /// Current: speed (m/s), direction from i x (rad), shear across the tank (fraction per 0.3 m).
    pub ambient_current: Option<[f64; 3]>,
    /// Wave drag coefficient on the frontal area and the depth of the body's axis (m).
    pub wave_drag: Option<(f64, f64)>,
    /// Added peduncle fairing height (m), in added mass only.
    pub body_reactive_thrust: Option<f64>,
    /// Ballast on the fin core (kg).
    pub tail_inertia: Option<f64>,
    /// Peduncle cross-flow drag: coefficient and height (m).
    pub peduncle_drag: Option<(f64, f64)>,
    /// The tank's own baseline, not an effect: the fin plate's added mass on the fin core's
    /// accelerations only, without its Munk couple (`body::Link::plate`; the case's
    /// `[tank] kutta_fin`). Off by default, the tank its recoveries were measured on.
    pub kutta_fin: bool,
    /// The tank's own baseline, not an effect: both silicone joints' stiffness (and their
    /// Maxwell arms and damping with it) times this (the case's `[tank]
    /// tail_stiffness_scale`); `None` is 1, the assumed joints.
    pub tail_stiffness_scale: Option<f64>,
    /// The tank's own baseline, not an effect: its axial pressure drag, its fin's lift slope
    /// and its links' lateral added mass times these (a prototype whose coefficients differ
    /// from the calibrated one's); `None` is 1, 1, 1.
    pub baseline_scale: Option<[f64; 3]>,
    /// Outside the catalog: a bent fore-body, a side force at a fixed incidence on the strips
    /// aft of the widest section, −½ρ·c·2r_z·ds·u|u| (c this coefficient; the sign sets the
    /// side). No catalog term has this form: a diagnosis should call it unexplained.
    pub keel_asymmetry: Option<f64>,
}

/// The baseline's and the effects' load coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Loads {
    /// Water density (kg/m³) and kinematic viscosity (m²/s).
    pub rho: f64,
    /// Kinematic viscosity (m²/s).
    pub nu: f64,
    /// Axial pressure drag coefficient of the fore-body on its frontal area.
    pub cd_axial: f64,
    /// Frontal area (m²), body length (m) and maximum diameter (m).
    pub frontal_area: f64,
    /// Body length (m).
    pub length: f64,
    /// Hoerner's form factor 1 + 1.5 (d/l)^1.5 + 7 (d/l)³.
    pub form_factor: f64,
    /// Fore-body link coordinate aft of which the body sheds cross-flow vortices (m).
    pub sideslip_from_xi: f64,
    /// The fin.
    pub fin: Fin,
    /// What is switched on.
    pub effects: TankEffects,
}

/// The auxiliary states the loads read: Wagner's two lag states, the separation point and the
/// dolly's position and rate along i y.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Aux {
    /// Jones' lag states z1, z2 (rad).
    pub wagner: [f64; 2],
    /// Kirchhoff separation point f (1 attached).
    pub separation: f64,
    /// Dolly i y (m) and its rate (m/s).
    pub dolly: [f64; 2],
}

/// What the fin sees, for the auxiliary states' rates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FinState {
    /// Quasi-steady angle of attack (rad).
    pub alpha: f64,
    /// Effective angle after the circulation lag (rad).
    pub alpha_e: f64,
    /// Speed through the water (m/s).
    pub speed: f64,
    /// Lift and drag along the fin's path (N), for reports.
    pub lift: f64,
}

/// Normal force coefficient of a flat plate broadside to the flow at the fin's aspect ratio
/// (Hoerner 1965, ch. 3: 1.2 at AR ~ 7 rising to 2 in 2-D; 1.6 between).
pub const CD90: f64 = 1.6;

/// Jones' fit of Wagner's function: φ(s) = 1 − A1 e^{−b1 s} − A2 e^{−b2 s}, s in semichords.
pub const JONES: [(f64, f64); 2] = [(0.165, 0.0455), (0.335, 0.3)];

/// Beddoes' steady separation point f(α) for a static stall angle `a1` (rad), S1 = 2°, S2 = 4°
/// (Leishman & Beddoes 1989, eq. 4).
pub fn separation_point(alpha: f64, a1: f64) -> f64 {
    let (s1, s2) = (2f64.to_radians(), 4f64.to_radians());
    let a = alpha.abs();
    if a <= a1 {
        1.0 - 0.3 * ((a - a1) / s1).exp()
    } else {
        0.04 + 0.66 * ((a1 - a) / s2).exp()
    }
}

/// Local skin friction coefficient at Re_x: laminar 0.664/√Re_x (Blasius), turbulent
/// 0.0592 Re_x^−1/5 (Prandtl) past `transition`.
pub fn local_friction(re_x: f64, transition: f64) -> f64 {
    let re = re_x.max(1e3);
    if re < transition {
        0.664 / re.sqrt()
    } else {
        0.0592 / re.powf(0.2)
    }
}

/// The tank's wave drag factor at ε = g·h/u² (h the depth of the body's axis): Havelock's wave
/// resistance of a submerged source summed over the directions θ of the Kelvin pattern, each
/// wave of wavenumber (g/u²)·sec²θ decaying as exp(−ε sec²θ) with depth,
/// ∫₀^{π/2} e^{−2ε sec²θ} sec³θ dθ (Havelock 1932, Proc. R. Soc. A 138; Newman 1977, §6.19),
/// scaled by its large-ε limit √(π/8ε)·e^{−2ε} to the transverse waves' exp(−2ε), which is all
/// the catalog keeps (`model::effects::wave_drag`). With t = tan θ and t = s/√(2ε):
/// W(ε) = e^{−2ε}·(2/√π)∫₀^∞ e^{−s²}·√(1 + s²/2ε) ds, which tends to e^{−2ε}(1 + 1/8ε) deep
/// down and grows as the body nears the surface, where the divergent waves add (Simpson's
/// rule on s in [0, 6], 48 intervals; e^{−36} is nothing).
pub fn kelvin_wave_factor(eps: f64) -> f64 {
    if eps.is_nan() || eps <= 0.0 || eps > 200.0 {
        return 0.0;
    }
    const N: usize = 48;
    let (top, h) = (6.0, 6.0 / N as f64);
    let f = |s: f64| (-s * s).exp() * (1.0 + s * s / (2.0 * eps)).sqrt();
    let mut sum = f(0.0) + f(top);
    for i in 1..N {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    (-2.0 * eps).exp() * 2.0 / std::f64::consts::PI.sqrt() * sum * h / 3.0
}

/// Cross-flow drag coefficient of an elliptic section of half-width `ry` and half-height `rz`
/// in sway, on its face 2·rz: 1.2 round, towards 2.0 for a plate across the flow (Hoerner
/// 1965, ch. 3).
pub fn cross_flow_cd(ry: f64, rz: f64) -> f64 {
    2.0 - 0.8 * (ry / rz.max(1e-9)).min(1.0)
}

impl Loads {
    /// The fore-body's sway drag area Σ C_D·2r_z·Δs over its strips (m²): its cross-flow drag
    /// is ½ρ times this times |w|·w at each strip. The catalog's `drag.lateral_scale` that
    /// matches it is this over the catalog's own area of the hull ahead of the tail plate.
    pub fn fore_body_sway_area(&self, chain: &Chain) -> f64 {
        chain.links[0]
            .strips
            .iter()
            .map(|s| cross_flow_cd(s.ry, s.rz) * 2.0 * s.rz * s.ds)
            .sum()
    }

    /// The catalog's `body_sideslip_lift` that matches the tank's cross-flow lift of strip
    /// coefficient `cy` on the straight fore-body in steady sideslip: (C_Yβ, x_cp (m)).
    /// The tank's side force is −½ρ·c_y·|u|·Σ a_i·v over the strips aft of the widest
    /// section (a_i = 2 r_z Δs their lateral area), at their area centroid; the catalog's is
    /// −½ρ·S_ref·C_Yβ·U·v at x_cp, so C_Yβ = c_y·Σa_i/S_ref and x_cp = Σa_i ξ_i/Σa_i
    /// (U = |u| to second order in β; the yaw rate's share, Σa_i ξ_i r, has no counterpart).
    pub fn sideslip_equivalent(&self, chain: &Chain, cy: f64, s_ref: f64) -> (f64, f64) {
        let (mut area, mut moment) = (0.0, 0.0);
        for s in chain.links[0]
            .strips
            .iter()
            .filter(|s| s.xi < self.sideslip_from_xi)
        {
            area += 2.0 * s.rz * s.ds;
            moment += s.xi * 2.0 * s.rz * s.ds;
        }
        (cy * area / s_ref, moment / area)
    }

    /// `body_reactive_thrust`'s reaction at the peduncle's trailing edge, its point and its
    /// inertial force (N); None when the effect is off. Lighthill's (1971) large-amplitude
    /// elongated-body reaction at the end of link 2: the lateral momentum m·w of the water
    /// leaves the body at the tangential speed u and its pressure adds ½·m·w² along the
    /// tangent, F = (½ m w², −u m w) in the link's frame, m = ρπh²/4.
    pub fn trailing_edge_reaction(
        &self,
        chain: &Chain,
        pose: &Pose,
    ) -> Option<([f64; 2], [f64; 2])> {
        let h = self.effects.body_reactive_thrust?;
        let p = pose.point(2, chain.links[2].next_joint_xi);
        let v = pose.velocity(&pose.jacobian(2, p));
        let c = self.current_at(p);
        let [u, w] = pose.to_link(2, [v[0] - c[0], v[1] - c[1]]);
        let m = self.rho * std::f64::consts::PI * 0.25 * h * h;
        Some((p, pose.out_of_link(2, [0.5 * m * w * w, -u * m * w])))
    }

    /// The current at an inertial point (m/s).
    pub fn current_at(&self, p: [f64; 2]) -> [f64; 2] {
        match self.effects.ambient_current {
            Some([speed, dir, shear]) => {
                let s = speed * (1.0 + shear * (p[0] - 0.3) / 0.3);
                [s * dir.cos(), s * dir.sin()]
            }
            None => [0.0; 2],
        }
    }

    /// The uniform part of the current, for the added mass' Kirchhoff terms (m/s).
    pub fn mean_current(&self) -> [f64; 2] {
        match self.effects.ambient_current {
            Some([speed, dir, _]) => [speed * dir.cos(), speed * dir.sin()],
            None => [0.0; 2],
        }
    }

    /// Generalised forces of every fluid load but the added mass, and what the fin sees.
    pub fn generalised(&self, chain: &Chain, pose: &Pose, aux: &Aux) -> ([f64; NQ], FinState) {
        let mut q = [0.0; NQ];
        let half_rho = 0.5 * self.rho;
        let e = &self.effects;
        for (k, link) in chain.links.iter().enumerate() {
            for s in &link.strips {
                let p = pose.point(k, s.xi);
                let jac = pose.jacobian(k, p);
                let v = pose.velocity(&jac);
                let c = self.current_at(p);
                let [u, w] = pose.to_link(k, [v[0] - c[0], v[1] - c[1]]);
                let cd = cross_flow_cd(s.ry, s.rz);
                let mut f = [0.0, -half_rho * cd * 2.0 * s.rz * s.ds * w.abs() * w];
                if let Some((scale, transition)) = e.skin_friction {
                    let cf = local_friction(u.abs() * s.from_nose / self.nu, transition);
                    f[0] -= half_rho
                        * scale
                        * self.form_factor
                        * cf
                        * s.perimeter()
                        * s.ds
                        * u.abs()
                        * u;
                }
                match link.kind {
                    StripKind::ForeBody => {
                        if let (Some(cy), true) =
                            (e.body_sideslip_lift, s.xi < self.sideslip_from_xi)
                        {
                            f[1] -= half_rho * cy * 2.0 * s.rz * s.ds * u.abs() * w;
                        }
                        if let (Some(c), true) = (e.keel_asymmetry, s.xi < self.sideslip_from_xi) {
                            f[1] -= half_rho * c * 2.0 * s.rz * s.ds * u.abs() * u;
                        }
                    }
                    StripKind::Tail => {
                        if let (Some((cdp, h)), true) = (e.peduncle_drag, k < 3) {
                            f[1] -= half_rho * cdp * h * s.ds * w.abs() * w;
                        }
                    }
                }
                add_point_force(&mut q, &jac, pose.out_of_link(k, f));
            }
        }
        // Axial pressure drag and wave drag of the fore-body, at its centre of mass.
        let g = pose.point(0, chain.links[0].xi_g);
        let jac = pose.jacobian(0, g);
        let v = pose.velocity(&jac);
        let c = self.current_at(g);
        let [u, _] = pose.to_link(0, [v[0] - c[0], v[1] - c[1]]);
        let mut cx = self.cd_axial;
        if let Some((cw, depth)) = e.wave_drag {
            cx += cw * kelvin_wave_factor(9.81 * depth / (u * u).max(1e-12));
        }
        add_point_force(
            &mut q,
            &jac,
            pose.out_of_link(0, [-half_rho * cx * self.frontal_area * u.abs() * u, 0.0]),
        );
        if let Some([k_t, c_t, slack, anchor_x, attach_x]) = e.tether {
            let p = pose.point(0, attach_x);
            let jac = pose.jacobian(0, p);
            let v = pose.velocity(&jac);
            let d = [p[0] - anchor_x, p[1] - aux.dolly[0]];
            let len = d[0].hypot(d[1]).max(1e-9);
            let rate = (d[0] * v[0] + d[1] * (v[1] - aux.dolly[1])) / len;
            if len > slack {
                let t = (k_t * (len - slack) + c_t * rate).max(0.0);
                add_point_force(&mut q, &jac, [-t * d[0] / len, -t * d[1] / len]);
            }
        }
        if let Some((p, f)) = self.trailing_edge_reaction(chain, pose) {
            add_point_force(&mut q, &pose.jacobian(2, p), f);
        }
        let fin = self.fin_load(pose, aux, &mut q);
        (q, fin)
    }

    fn fin_load(&self, pose: &Pose, aux: &Aux, q: &mut [f64; NQ]) -> FinState {
        let f = &self.fin;
        let p = pose.point(3, f.xi_hc);
        let jac = pose.jacobian(3, p);
        let v = pose.velocity(&jac);
        let c = self.current_at(p);
        let [u, w] = pose.to_link(3, [v[0] - c[0], v[1] - c[1]]);
        let speed = u.hypot(w);
        let alpha = w.atan2(u);
        let e = &self.effects;
        let alpha_e = if e.unsteady_lift.is_some() {
            let a: f64 = JONES.iter().map(|j| j.0).sum();
            alpha * (1.0 - a) + aux.wagner[0] + aux.wagner[1]
        } else {
            alpha
        };
        let sep = match e.lift_stall {
            Some(_) => ((1.0 + aux.separation.clamp(0.0, 1.0).sqrt()) / 2.0).powi(2),
            None => 1.0,
        };
        // Potential lift perpendicular to the path (its slope reduced by separation), drag
        // along it, and the cross-flow normal force of the separated flow at high angles,
        // normal to the chord: C_N = C_D90 sin α |sin α| (Polhamus 1966's vortex term in
        // Hoerner's cross-flow form), which a heaving plate at low advance ratio lives on.
        let cl = f.lift_slope * sep * alpha_e.sin() * alpha_e.cos();
        let cd = f.cd0 + cl * cl / (std::f64::consts::PI * f.oswald * f.aspect);
        let qa = 0.5 * self.rho * speed * speed * f.area;
        if speed > 1e-9 {
            let (lx, ly) = (w / speed, -u / speed);
            let (dx, dy) = (-u / speed, -w / speed);
            let sa = w / speed;
            let fl = [
                qa * (cl * lx + cd * dx),
                qa * (cl * ly + cd * dy - CD90 * sa * sa.abs()),
            ];
            add_point_force(q, &jac, pose.out_of_link(3, fl));
        }
        FinState {
            alpha,
            alpha_e,
            speed,
            lift: qa * cl,
        }
    }

    /// Rates of Jones' lag states and of the separation point.
    pub fn aux_rates(&self, aux: &Aux, fin: &FinState) -> ([f64; 2], f64) {
        let semichord_rate = 2.0 * fin.speed / self.fin.mac;
        let wagner = match self.effects.unsteady_lift {
            Some(scale) => [0, 1].map(|i| {
                let (a, b) = JONES[i];
                semichord_rate * b / scale * (a * fin.alpha - aux.wagner[i])
            }),
            None => [0.0; 2],
        };
        let sep = match self.effects.lift_stall {
            // The separation point lags its steady value by T_f = 3 semichords.
            Some(a1) => (separation_point(fin.alpha_e, a1) - aux.separation) * semichord_rate / 3.0,
            None => 0.0,
        };
        (wagner, sep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helmbold_tends_to_the_slender_wing_and_lifting_line_limits() {
        // Jones' slender wing: πA/2 as A → 0; the 2-D slope as A → ∞.
        let tau = std::f64::consts::TAU;
        let small = helmbold_lift_slope(tau, 0.01, 0.0);
        assert!((small / (std::f64::consts::PI * 0.01 / 2.0) - 1.0).abs() < 1e-4);
        assert!((helmbold_lift_slope(tau, 1e5, 0.0) / tau - 1.0).abs() < 1e-4);
    }

    #[test]
    fn jones_fit_starts_at_half_and_tends_to_one() {
        // Wagner's function is 1/2 at s = 0 and tends to 1 (Bisplinghoff et al. 1955, fig. 5-21).
        let phi = |s: f64| 1.0 - JONES.iter().map(|(a, b)| a * (-b * s).exp()).sum::<f64>();
        assert!((phi(0.0) - 0.5).abs() < 1e-12);
        assert!((phi(1e4) - 1.0).abs() < 1e-12);
        assert!(phi(2.0) > 0.5 && phi(2.0) < phi(10.0));
    }

    #[test]
    fn blasius_and_separation_point_values() {
        // Blasius: the plate's mean coefficient is twice the local one at its end (1.328/√Re).
        assert!((local_friction(1e5, 5e5) - 0.664 / 1e5f64.sqrt()).abs() < 1e-15);
        let a1 = 12f64.to_radians();
        assert!((separation_point(a1, a1) - 0.7).abs() < 1e-12);
        assert!(separation_point(0.0, a1) > 0.99);
        assert!(separation_point(40f64.to_radians(), a1) < 0.05);
    }
}
