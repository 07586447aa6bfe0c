//! A consistent instant of the paper system for the stages' unit tests: the paper's
//! configuration `q₁ = (π/3, π/2, 0)`, `q₂ = (−π/3, −π/2, 0)` with the true link lengths, the
//! tip 0.3 m above the grasp midpoint, and a rigid object twist realised exactly by the joint
//! rates (`q̇ᵢ = Jᵢ⁻¹ (G v_t)ᵢ`).

use core::f64::consts::PI;

use nalgebra::{Vector2, Vector3, Vector6};

use crate::config::{Preset, paper_system};
use crate::grasp::GraspGeometry;
use crate::law::{Estimates, join, split, xy};
use crate::surface::Surface;
use crate::types::{Measurement, Reference};
use crate::{ConfigBuilder, Controller, Scheme};

use super::sensing::Poses;

pub(crate) struct Fixture {
    pub ctrl: Controller<f64>,
    pub m: Measurement<f64>,
}

impl Fixture {
    pub fn paper() -> Self {
        Self::with(Preset::Paper)
    }

    pub fn full_wrench() -> Self {
        Self::with(Preset::FullWrench)
    }

    pub fn true_lengths(&self) -> Vector6<f64> {
        let [a, b, c] = paper_system::LINK_LENGTHS_M;
        Vector6::new(a, b, c, a, b, c)
    }

    fn with(preset: Preset) -> Self {
        let cfg = ConfigBuilder::<f64>::preset(preset, Scheme::Ahpf)
            .build()
            .expect("preset is valid");
        let ctrl = Controller::new(cfg);
        let q = Vector6::new(PI / 3.0, PI / 2.0, 0.0, -PI / 3.0, -PI / 2.0, 0.0);
        let mut f = Self {
            ctrl,
            m: Measurement {
                q,
                qd: Vector6::zeros(),
                x_e: [Vector3::zeros(); 2],
                xd_e: [Vector3::zeros(); 2],
                x_t: Vector3::zeros(),
                xd_t: Vector3::zeros(),
                f_e: [Vector3::zeros(); 2],
                vision_fresh: true,
            },
        };
        let l = f.true_lengths();
        let arm = f.ctrl.config().arm;
        let [x1, x2] = arm.forward_kinematics(&l, &q);
        let pt = (xy(&x1) + xy(&x2)) / 2.0 + Vector2::new(0.0, 0.3);
        let v_t = Vector3::new(0.05, -0.02, 0.1);
        let geom = GraspGeometry::new(&xy(&x1), &xy(&x2), &pt, &pt).expect("grasp");
        let ve = split(&(geom.g * v_t));
        let j = arm.jacobian(&l, &q);
        let inv = |k: usize| j[k].try_inverse().expect("not singular") * ve[k];
        f.m.qd = join(&inv(0), &inv(1));
        f.m.x_e = [x1, x2];
        f.m.xd_e = ve;
        f.m.x_t = Vector3::new(pt.x, pt.y, 0.0);
        f.m.xd_t = v_t;
        f
    }

    /// The poses as the stages read them (the measurement unfiltered).
    pub fn poses(&self) -> Poses<f64> {
        Poses {
            x_t: self.m.x_t,
            p1: xy(&self.m.x_e[0]),
            p2: xy(&self.m.x_e[1]),
            pt: xy(&self.m.x_t),
            omega: self.m.xd_t.z,
        }
    }

    /// Hold the tip where it is with a 10 N squeeze, in free space.
    pub fn reference(&self) -> Reference<f64> {
        Reference {
            x_td: self.m.x_t,
            xd_td: Vector3::zeros(),
            xdd_td: Vector3::zeros(),
            lambda_id: 10.0,
            lambda_td: 0.0,
            surface: Surface::None,
        }
    }
}

/// Stages 2–7 of one step at the fixture's instant, from the initial state with the true
/// link lengths, in free space.
pub(crate) struct Chain {
    pub poses: Poses<f64>,
    pub surf: super::sensing::SurfaceAtTip<f64>,
    pub geom: GraspGeometry<f64>,
    pub basis: Option<crate::law::internal::InternalBasis<f64>>,
    pub internal: super::grasp::InternalMeasurement<f64>,
    pub forces: super::forces::ForceErrors<f64>,
    pub kin: super::kinematics::EstimatedKinematics<f64>,
    pub tip: super::tip_error::TipErrors<f64>,
    pub motion: super::rates::ReferenceMotion<f64>,
    pub state: crate::State<f64>,
}

impl Fixture {
    /// [`Chain`] for reference `r` and internal reference `lambda_id`.
    pub fn chain(&self, r: &Reference<f64>, lambda_id: &Vector3<f64>) -> Chain {
        use super::{forces, grasp, kinematics, payload, rates, sensing, tip_error};
        let cfg = self.ctrl.config();
        let mut state = self.ctrl.initial_state();
        let i = crate::law::state::Buffered::new(Estimates {
            theta_k: self.true_lengths(),
            ..*state.estimates()
        });
        state.est = i;
        let poses = self.poses();
        let surf = sensing::surface_at_tip(&r.surface, &poses.pt).expect("surface");
        let rls = state.rls();
        let pay = payload::identified_payload(cfg, rls, state.estimates(), &poses);
        let obj = payload::object_point(cfg, &state.com, &poses, &pay, 1e-3);
        let chord = grasp::grasp_chord(cfg, &poses).expect("grasp");
        let geom = grasp::grasp_geometry(&poses, &chord, &obj.x_o);
        let f_e6 = grasp::internal_wrench_reading(cfg, &state.grasp_bias, &self.m, &poses);
        let basis = grasp::internal_basis(&chord);
        let internal = grasp::internal_measurement(&chord, &geom, basis.as_ref(), &f_e6, lambda_id);
        let forces =
            forces::force_errors(cfg, &state, &self.m, r, rls, &pay, &surf, &internal, 1e-3);
        let trig = cfg.arm.trig(&self.m.q);
        let kin =
            kinematics::estimated_kinematics(cfg, state.estimates(), None, &trig, &self.m, &geom)
                .expect("kinematics");
        let appr = tip_error::approach(cfg, surf.point.as_ref(), false, 0.0, 1e-3);
        let tip = tip_error::tip_errors(cfg, r, &poses.x_t, &kin.xd_t_hat, &surf, &forces, appr);
        let motion = rates::reference_motion(
            cfg,
            &rates::MotionInput {
                r,
                m: &self.m,
                geom: &geom,
                basis: basis.as_ref(),
                forces: &forces,
                jpinv: &kin.jpinv,
                tip: &tip,
                n3: &surf.n3,
                prev: None,
                prev_approach_m: 0.0,
                omega: poses.omega,
                dt: 1e-3,
            },
        );
        Chain {
            poses,
            surf,
            geom,
            basis,
            internal,
            forces,
            kin,
            tip,
            motion,
            state,
        }
    }

    /// Stage 8 at the chain's instant, with the force errors `forces` and configuration `cfg`.
    pub fn regressors(
        &self,
        c: &Chain,
        forces: &super::forces::ForceErrors<f64>,
        cfg: &crate::Config<f64>,
    ) -> super::regressors::Regressors<f64> {
        let trig = cfg.arm.trig(&self.m.q);
        super::regressors::regressors(
            cfg,
            &super::regressors::RegressorInput {
                trig: &trig,
                m: &self.m,
                geom: &c.geom,
                basis: c.basis.as_ref(),
                internal: &c.internal,
                forces,
                motion: &c.motion,
                surf: &c.surf,
                xd_tr: &c.tip.xd_tr,
                omega: c.poses.omega,
            },
        )
    }
}
