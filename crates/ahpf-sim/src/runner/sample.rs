//! One period's [`Sample`]: the plant's ground truth beside what the controller measured,
//! estimated and commanded (the trace the metrics are computed from).

use ahpf_core::grasp::{GraspGeometry, uncontrolled_internal};
use ahpf_core::{Diagnostics, Measurement};
use nalgebra::{Vector2, Vector6};

use super::Simulation;
use crate::environment;
use crate::plant::PlantState;
use crate::trace::Sample;

fn xy(a: &[f64; 3]) -> Vector2<f64> {
    Vector2::new(a[0], a[1])
}

impl Simulation {
    /// The sample of the period whose plant state was `ps`, reference `d`, measurement
    /// `meas`, torque `tau` and controller diagnostics `diag`.
    pub(super) fn sample(
        &self,
        ps: &PlantState,
        d: &crate::scenario::Desired,
        meas: &Measurement<f64>,
        tau: &[f64; 6],
        diag: &Diagnostics<f64>,
    ) -> Sample {
        let sc = &self.opts.scenario;
        let com = Vector2::new(ps.com[0], ps.com[1]);
        let (p1, p2, pt) = (xy(&ps.x_e[0]), xy(&ps.x_e[1]), xy(&ps.x_t));
        let f_true = Vector6::new(
            ps.f_e[0][0],
            ps.f_e[0][1],
            ps.f_e[0][2],
            ps.f_e[1][0],
            ps.f_e[1][1],
            ps.f_e[1][2],
        );
        let (lambda_i_true, other) = match GraspGeometry::new(&p1, &p2, &pt, &com) {
            Some(g) => (
                g.internal_force(&f_true),
                uncontrolled_internal(&g, &f_true).norm(),
            ),
            None => (f64::NAN, f64::NAN),
        };
        let f_meas = Vector6::new(
            meas.f_e[0].x,
            meas.f_e[0].y,
            meas.f_e[0].z,
            meas.f_e[1].x,
            meas.f_e[1].y,
            meas.f_e[1].z,
        );
        let lambda_i_meas = ahpf_core::grasp::squeeze_direction(
            &xy(&[meas.x_e[0].x, meas.x_e[0].y, 0.0]),
            &xy(&[meas.x_e[1].x, meas.x_e[1].y, 0.0]),
        )
        .map_or(f64::NAN, |f| f.dot(&f_meas));
        let env = self.opts.scenario.surface();
        let (penetration, normal) = if env.is_free_space() {
            (0.0, [0.0, 0.0])
        } else {
            environment::penetration(&env, [ps.x_t[0], ps.x_t[1]])
        };
        let cf = ps.contact_force;
        let lambda_t_true = (cf[0] * cf[0] + cf[1] * cf[1]).sqrt();
        let est = self.state.estimates();
        let third = 1.0 / 3.0;
        let centroid = [(p1.x + p2.x + pt.x) * third, (p1.y + p2.y + pt.y) * third];
        let params = &self.opts.plant.params;
        let mut joints = [[0.0; 2]; 8];
        for arm in 0..2 {
            let base = params.base_pos_m[arm];
            let q = [ps.q[3 * arm], ps.q[3 * arm + 1], ps.q[3 * arm + 2]];
            let phi = params.link_angles(arm, &q);
            let mut p = base;
            joints[4 * arm] = p;
            for j in 0..3 {
                p = [
                    p[0] + params.link_lengths_m[j] * phi[j].cos(),
                    p[1] + params.link_lengths_m[j] * phi[j].sin(),
                ];
                joints[4 * arm + j + 1] = p;
            }
        }
        let mut theta_d = [0.0; 18];
        for (k, v) in est.theta_d[0]
            .iter()
            .chain(est.theta_d[1].iter())
            .enumerate()
        {
            theta_d[k] = *v;
        }
        Sample {
            t_s: ps.t_s - self.t0_s,
            q: ps.q,
            qd: ps.qd,
            tau: *tau,
            x_t: ps.x_t,
            x_td: d.x,
            xd_t: ps.xd_t,
            xd_td: d.xd,
            lambda_id: sc.lambda_id_n,
            lambda_td: if sc.id.has_contact() {
                sc.lambda_td_n
            } else {
                0.0
            },
            lambda_i_true,
            lambda_i_meas,
            internal_other: other,
            lambda_t_true,
            lambda_t_hat: diag.lambda_t_hat,
            penetration_m: penetration,
            normal,
            in_contact: diag.in_contact,
            com_true: ps.com,
            centroid_true: centroid,
            com_eq19: [diag.com_eq19.x, diag.com_eq19.y],
            com_rls: [diag.com_rls.x, diag.com_rls.y],
            mass_rls_kg: diag.mass_rls_kg,
            theta_k: core::array::from_fn(|i| est.theta_k[i]),
            theta_d,
            theta_jod: core::array::from_fn(|i| est.theta_jod[i]),
            theta_ft: core::array::from_fn(|i| est.theta_ft[i]),
            theta_fi: core::array::from_fn(|i| est.theta_fi[i]),
            dl_ft: diag.dl_ft,
            dl_fi: diag.dl_fi,
            chain_violation_m: ps.chain_violation_m,
            joints_xy: joints,
        }
    }
}
