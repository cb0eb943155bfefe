//! Lowering a design to the [`Swimmer`] the step runs: the hull slices, the mass properties,
//! the added mass, the drag stations, the fins and the transmission, all computed once.

use super::{Design, FinSpec, ProfileKind};
use crate::model::added_mass::AddedMass;
use crate::model::caudal_fin::{CaudalFin, LinearTransmission, TailCommand, Transmission};
use crate::model::drag::BodyDrag;
use crate::model::hull::{Hull, Profile};
use crate::model::hydrostatics::Hydrostatics;
use crate::model::lifting_surface::Planform;
use crate::model::pectoral_fin::{PectoralCommand, PectoralFins};
use crate::model::rigid_body::{MassProperties, PointMass};
use crate::model::swimmer::{Inputs, Swimmer};

impl Design {
    /// The body as slices.
    pub fn hull(&self) -> Hull {
        let b = &self.body;
        let profile = match b.profile {
            ProfileKind::Ellipsoid => Profile::Ellipsoid,
            ProfileKind::Stations => Profile::Stations {
                x_frac: b.station_x_frac.clone().unwrap_or_default(),
                radius_frac: b.station_radius_frac.clone().unwrap_or_default(),
            },
        };
        Hull::new(
            b.length_m,
            b.nose_x_m,
            b.max_width_m,
            b.max_height_m,
            &profile,
            b.slices,
        )
    }

    /// A fin's planform from its span or its area, aspect ratio, taper and sweep.
    pub fn planform(f: &FinSpec) -> Planform {
        let sweep = f.sweep_le_deg.to_radians();
        match (f.span_m, f.area_m2) {
            (Some(b), _) => Planform::from_span(b, f.aspect_ratio, f.taper, sweep),
            (None, Some(s)) => Planform::from_area(s, f.aspect_ratio, f.taper, sweep),
            (None, None) => Planform::from_span(f64::NAN, f.aspect_ratio, f.taper, sweep),
        }
    }

    /// Caudal fin planform.
    pub fn caudal_planform(&self) -> Planform {
        Self::planform(&self.caudal_fin.fin)
    }

    /// Tail length L_t from the tail plate to the fin's hydrodynamic centre (m).
    pub fn tail_length_m(&self) -> f64 {
        self.tail.plate_x_m - self.caudal_fin.hc_x_m
    }

    /// The design's default commands.
    pub fn default_inputs(&self) -> Inputs {
        Inputs {
            tail: TailCommand {
                freq_hz: self.tail.freq_hz,
                amp_rad: self.tail.amp_deg.to_radians(),
                bias_rad: self.tail.bias_deg.to_radians(),
            },
            pectoral: self
                .pectoral_fins
                .as_ref()
                .map(|p| PectoralCommand {
                    collective_rad: p.collective_deg.to_radians(),
                    differential_rad: p.differential_deg.to_radians(),
                })
                .unwrap_or_default(),
        }
    }

    pub(super) fn mass_properties(&self, hull: &Hull) -> Option<MassProperties> {
        let points: Vec<PointMass> = self
            .mass
            .points
            .iter()
            .map(|p| PointMass {
                mass_kg: p.mass_kg,
                position_m: p.position_m,
            })
            .collect();
        MassProperties::from_lumped_masses(hull, self.mass.mass_kg, &points)
    }

    pub(super) fn added_mass(&self, hull: &Hull) -> AddedMass {
        let mut am = AddedMass::from_strip_theory(
            hull,
            self.fluid.density_kg_m3,
            self.added_mass.end_correction,
        );
        let s = self.added_mass.scale;
        for (i, row) in am.m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v *= (s[i] * s[j]).sqrt();
            }
        }
        am
    }

    /// The swimmer with every constant the step needs precomputed.
    pub fn swimmer(&self) -> Swimmer {
        self.swimmer_unchecked()
            .expect("a validated design assembles (validate() checks this)")
    }

    pub(super) fn swimmer_unchecked(&self) -> Option<Swimmer> {
        let hull = self.hull();
        let rho = self.fluid.density_kg_m3;
        let mass = self.mass_properties(&hull)?;
        let added = self.added_mass(&hull);
        let hydro = Hydrostatics {
            weight_n: mass.mass_kg * self.fluid.gravity_m_s2,
            buoyancy_n: rho * hull.volume_m3() * self.fluid.gravity_m_s2,
            com_m: mass.com_m,
            cob_m: hull.centre_of_buoyancy_m(),
        };
        let drag = BodyDrag::from_hull(
            &hull,
            rho,
            self.drag.lateral_scale,
            self.drag.axial_scale,
            (self.tail.plate_x_m, self.drag.aft_scale),
        );
        let cf = &self.caudal_fin.fin;
        let cp = self.caudal_planform();
        let caudal = CaudalFin {
            x_m: self.caudal_fin.hc_x_m,
            half_rho_s: 0.5 * rho * cp.area_m2,
            lift_slope_per_rad: cp.lift_slope_per_rad(cf.section_lift_slope_per_rad)
                * cf.lift_slope_scale,
            aspect_ratio: cp.aspect_ratio,
            oswald: cf.oswald,
            cd0: cf.cd0,
            pivot_x_m: self.tail.plate_x_m,
            stall: self.effects.lift_stall.as_ref().map(|s| {
                crate::model::caudal_fin::Stall::new(
                    s.stall_deg.to_radians(),
                    s.floor,
                    s.lag_semichords,
                    cp.mac_m(),
                )
            }),
            unsteady: self.effects.unsteady_lift.as_ref().map(|u| {
                crate::model::caudal_fin::Unsteady {
                    two_over_kc: 2.0 / (u.lag_semichords * cp.mac_m()),
                }
            }),
            law: match self.caudal_fin.large_angle {
                None => crate::model::caudal_fin::FinLaw::Linear,
                Some(l) => crate::model::caudal_fin::FinLaw::LargeAngle(
                    crate::model::caudal_fin::LargeAngle { k_v: l.k_v },
                ),
            },
            arc: self
                .caudal_fin
                .arc
                .then(|| crate::model::caudal_fin::FinArc {
                    radius_m: self.tail_length_m(),
                }),
        };
        let transmission = match &self.volterra {
            Some(v) if self.tail.transmission == super::TransmissionKind::Volterra => {
                Transmission::Volterra(v.clone())
            }
            _ => Transmission::Linear(LinearTransmission::new(
                self.tail_length_m(),
                self.tail.pitch_heave_ratio,
                self.tail.pitch_phase_deg.to_radians(),
                self.tail.pitch_bias_gain,
            )),
        };
        let pectoral = self.pectoral_fins.as_ref().map(|p| {
            let pf = Self::planform(&p.fin);
            PectoralFins {
                x_m: p.hc_m[0],
                y_m: p.hc_m[1],
                half_rho_s_each: 0.5 * rho * pf.area_m2 / 2.0,
                lift_slope_per_rad: pf.lift_slope_per_rad(p.fin.section_lift_slope_per_rad)
                    * p.fin.lift_slope_scale,
                aspect_ratio: pf.aspect_ratio,
                oswald: p.fin.oswald,
                plate_cd: p.plate_cd,
                cd0: p.fin.cd0,
            }
        });
        let mut sw = Swimmer::new(
            mass,
            added,
            hydro,
            drag,
            caudal,
            transmission,
            pectoral,
            self.body.length_m,
            self.fluid.kinematic_viscosity_m2_s,
        )?;
        sw.set_effects(self.lower_effects(&hull));
        Some(sw)
    }

    /// The catalog's additive effects, lowered (see `model::effects`).
    fn lower_effects(&self, hull: &crate::model::hull::Hull) -> crate::model::effects::Effects {
        use crate::model::effects::{PeduncleDrag, SideslipLift, SkinFriction, Tether, WaveDrag};
        let rho = self.fluid.density_kg_m3;
        let e = &self.effects;
        crate::model::effects::Effects {
            skin_friction: e.skin_friction.as_ref().map(|s| {
                SkinFriction::new(
                    rho,
                    hull.wetted_area_m2,
                    hull.length_m,
                    self.fluid.kinematic_viscosity_m2_s,
                    hull.max_ry_m + hull.max_rz_m,
                    s.scale,
                    s.transition_re,
                )
            }),
            body_sideslip_lift: e.body_sideslip_lift.as_ref().map(|s| SideslipLift {
                k: 0.5 * rho * hull.lateral_area_m2() * s.cy_beta,
                x_cp_m: s.x_cp_m,
            }),
            peduncle_drag: e.peduncle_drag.as_ref().map(|p| {
                PeduncleDrag::new(
                    rho,
                    p.cd,
                    p.height_m,
                    self.tail.plate_x_m,
                    self.caudal_fin.hc_x_m,
                )
            }),
            tether: e.tether.as_ref().map(|t| Tether {
                stiffness: t.stiffness_n_m,
                damping: t.damping_n_s_m,
                anchor_x_m: t.anchor_x_m,
                attach_x_m: t.attach_x_m,
                dolly_lag_s: t.dolly_lag_s,
            }),
            tail_inertia: e
                .tail_inertia
                .as_ref()
                .map(|t| crate::model::effects::TailInertia {
                    mass_kg: t.mass_kg,
                    pivot_x_m: self.tail.plate_x_m,
                    tail_length_m: self.tail_length_m(),
                    fin_mass_kg: t.fin_mass_kg,
                    fin_x_m: self.caudal_fin.hc_x_m,
                }),
            body_reactive_thrust: e.body_reactive_thrust.as_ref().map(|r| {
                crate::model::effects::ReactiveThrust {
                    m_a: r.scale * std::f64::consts::PI * rho * (0.5 * r.height_m).powi(2),
                    fin_x_m: self.caudal_fin.hc_x_m,
                    tail_length_m: self.tail_length_m(),
                }
            }),
            ambient_current: e
                .ambient_current
                .as_ref()
                .map(|a| crate::model::effects::Current {
                    v: [a.x_m_s, a.y_m_s, 0.0],
                }),
            wave_drag: e.wave_drag.as_ref().map(|w| WaveDrag {
                k: 0.5 * rho * hull.frontal_area_m2() * w.cw,
                two_g_h: 2.0 * self.fluid.gravity_m_s2 * w.depth_m,
            }),
        }
    }
}
