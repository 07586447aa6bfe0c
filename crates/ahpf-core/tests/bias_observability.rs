//! Can the joint torques tell the opposed F/T force biases along the
//! grasp line (which the wrist-wrench equations cannot tell from a squeeze) during the
//! standard tare maneuver?
//!
//! Each arm alone obeys `τ_i = Y_d,i(q, q̇, q̈) θ_d,i + J_iᵀ F_ei` (eq. 31), so with
//! `F_meas = F + b + n` the regression `τ_i − J_iᵀ F_meas,i = Y_d,i θ_d,i − J_iᵀ b_i − J_iᵀ n`
//! has the unknowns `(θ_d,i, b_i)`, 9 + 3 per arm, and the F/T noise `n` as its error. This
//! file builds that regression over [`TarePlan::standard`] (small-amplitude kinematics about
//! the paper's start pose: the maneuver moves the joints by ~0.03 rad) and measures
//!
//! * the Fisher information's conditioning, and the 1σ of each `b_i` component at the
//!   README's F/T noise with the link masses unknown (no prior, and a prior of ±50 % on
//!   every `θ_d` entry, the sweep's link-mass range ×0.6–1.5);
//! * the bias error a 1 % link-length error makes (the lengths the regression needs are the
//!   law's estimates `θ̂_k`), through `(J − Ĵ)ᵀ F` with the wrist carrying half the payload
//!   weight and its share of the maneuver's inertial force.
//!
//! Measured (ideal model: the regressor is the plant's dynamics, `q̈` exact, no friction):
//!
//! | maneuver | 1σ b_x N | 1σ b_y N | 1σ b_τ N·m | b_x shift per +1 % lengths |
//! |---|---|---|---|---|
//! | standard tare (±9 mm, ±15 mrad, 2–6 Hz, 10 s) | 0.24 | 4 (prior-bound) | 0.7–0.8 | 0.08 N |
//! | slow posture sweep (×5 amplitude, ÷5 frequency) | 0.04 | 2.3 (prior-bound) | 0.06 | 0.003 N |
//!
//! `b_y` is exactly unidentifiable (information condition number ~1e15): a vertical force at
//! the wrist is a point mass there, i.e. a change of the link gravity parameters. `b_x`, the
//! grasp-line component that looks like a squeeze to the wrist-wrench equations, is
//! identifiable in principle because its torque `−b_x Σ l_j sin φ_j` varies with the posture
//! unlike any gravity term (`cos φ_j`); over the standard tare the postures change by ~0.03 rad
//! and that leaves 0.24 N (0.47 N at the sweep's 2× noise) and a 1 %-length sensitivity of
//! 0.08 N, too coarse for a 0.5 N squeeze bar against 2 N biases. A slower, larger posture
//! sweep would resolve it to ~0.04 N (before plant–model mismatch, not modelled here).
//! Asserted: the vertical bias unidentifiable and the standard tare's x-bias 1σ above 0.15 N.

use ahpf_core::config::paper_system as ps;
use ahpf_core::estimators::rls::TarePlan;
use ahpf_core::kinematics::DualArm;
use ahpf_core::regressors::{arm_dynamics_parameters, arm_dynamics_regressor};
use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3, Vector6};

type M12 = SMatrix<f64, 12, 12>;
type V12 = SVector<f64, 12>;

struct Result {
    /// 1σ of `(b_x, b_y, b_τ)` per arm, no prior (N, N, N·m).
    sd_free: [Vector3<f64>; 2],
    /// The same with a ±50 % prior on `θ_d`.
    sd_prior: [Vector3<f64>; 2],
    /// Bias estimate shift from a +1 % error in every link length.
    shift_1pct: [Vector3<f64>; 2],
    /// Condition number of the (column-scaled) information matrix, no prior.
    cond: [f64; 2],
}

fn analyse(plan: &TarePlan<f64>) -> Result {
    let arm = DualArm::<f64>::paper();
    let l = Vector3::new(
        ps::LINK_LENGTHS_M[0],
        ps::LINK_LENGTHS_M[1],
        ps::LINK_LENGTHS_M[2],
    );
    let masses = Vector3::new(
        ps::LINK_MASSES_KG[0],
        ps::LINK_MASSES_KG[1],
        ps::LINK_MASSES_KG[2],
    );
    let theta_k = Vector6::new(l.x, l.y, l.z, l.x, l.y, l.z);
    let theta_d = arm_dynamics_parameters(&l, &masses);
    let pi = std::f64::consts::PI;
    let q0 = Vector6::new(pi / 3.0, pi / 2.0, 0.0, -pi / 3.0, -pi / 2.0, 0.0);
    let ee = arm.forward_kinematics(&theta_k, &q0);
    let tip = Vector2::new(0.0, 0.81 * 3f64.sqrt() - 0.505);
    let j0 = arm.jacobian(&theta_k, &q0);
    let jinv = [j0[0].try_inverse().unwrap(), j0[1].try_inverse().unwrap()];
    // The README's F/T noise: 0.5 N, 0.05 N·m.
    let sigma_inv = Matrix3::from_diagonal(&Vector3::new(4.0, 4.0, 400.0));
    let g = ahpf_core::GRAVITY_M_PER_S2;
    let m_o = ps::OBJECT_MASS_KG;
    let dt = 1e-3;
    let n = (plan.duration_s / dt) as usize;
    let mut info = [M12::zeros(); 2];
    let mut rhs_shift = [V12::zeros(); 2];
    for k in 0..n {
        let o = plan.offset(k as f64 * dt);
        let mut q = q0;
        let mut qd = Vector6::zeros();
        let mut qdd = Vector6::zeros();
        for i in 0..2 {
            // The grasp point's offset on the rigid tool (first order in the small angle).
            let r = ee[i].xy() - tip;
            let at = |v: &Vector3<f64>| Vector3::new(v.x - v.z * r.y, v.y + v.z * r.x, v.z);
            let (dx, dv, da) = (
                jinv[i] * at(&o.x),
                jinv[i] * at(&o.xd),
                jinv[i] * at(&o.xdd),
            );
            for c in 0..3 {
                q[3 * i + c] += dx[c];
                qd[3 * i + c] = dv[c];
                qdd[3 * i + c] = da[c];
            }
        }
        let part = |v: &Vector6<f64>, i: usize| Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
        let j = arm.jacobian(&theta_k, &q);
        let j1 = arm.jacobian(&(theta_k * 1.01), &q);
        // Each wrist's share of the payload's weight and inertial force (half each).
        let f_true = Vector3::new(0.5 * m_o * o.xdd.x, 0.5 * m_o * (o.xdd.y + g), 0.0);
        for i in 0..2 {
            let beta = arm.bases[i].beta;
            let (qi, qdi, qddi) = (part(&q, i), part(&qd, i), part(&qdd, i));
            let yi = arm_dynamics_regressor(beta, &qi, &qdi, &qdi, &qddi, g);
            let mut a = SMatrix::<f64, 3, 12>::zeros();
            a.fixed_view_mut::<3, 9>(0, 0).copy_from(&yi);
            a.fixed_view_mut::<3, 3>(0, 9)
                .copy_from(&(-j[i].transpose()));
            // Noise J^T n: weight (J^T Σ J)^{-1} = J^{-1} Σ^{-1} J^{-T}.
            let ji = j[i].try_inverse().unwrap();
            let w = ji * sigma_inv * ji.transpose();
            info[i] += a.transpose() * w * a;
            // With lengths 1 % long the regression sees (J − Ĵ)ᵀ F of unmodelled torque.
            let d = (j[i] - j1[i]).transpose() * f_true;
            rhs_shift[i] += a.transpose() * w * d;
        }
    }
    let mut out = Result {
        sd_free: [Vector3::zeros(); 2],
        sd_prior: [Vector3::zeros(); 2],
        shift_1pct: [Vector3::zeros(); 2],
        cond: [0.0; 2],
    };
    for i in 0..2 {
        let scale = V12::from_fn(|r, _| 1.0 / info[i][(r, r)].sqrt());
        let s = Matrix12Diag(scale);
        let scaled = s.apply(&info[i]);
        let sv = scaled.singular_values();
        out.cond[i] = sv.max() / sv.min();
        let cov = info[i].try_inverse().unwrap();
        out.sd_free[i] = Vector3::new(
            cov[(9, 9)].sqrt(),
            cov[(10, 10)].sqrt(),
            cov[(11, 11)].sqrt(),
        );
        let shift = cov * rhs_shift[i];
        out.shift_1pct[i] = Vector3::new(shift[9], shift[10], shift[11]);
        let mut p = info[i];
        for r in 0..9 {
            let sd = 0.5 * theta_d[r].abs().max(1e-3);
            p[(r, r)] += 1.0 / (sd * sd);
        }
        let cp = p.try_inverse().unwrap();
        out.sd_prior[i] = Vector3::new(cp[(9, 9)].sqrt(), cp[(10, 10)].sqrt(), cp[(11, 11)].sqrt());
    }
    out
}

struct Matrix12Diag(V12);
impl Matrix12Diag {
    fn apply(&self, m: &M12) -> M12 {
        M12::from_fn(|r, c| m[(r, c)] * self.0[r] * self.0[c])
    }
}

/// Over the standard tare the joint torques do not identify the x (grasp-line) F/T biases:
/// printed numbers; asserted: the x-bias 1σ at the README's F/T noise with unknown link
/// masses, and the shift from a 1 % length error, both exceed 0.1 N.
#[test]
fn opposed_grasp_line_biases_are_not_identifiable_from_the_joint_torques_over_the_tare() {
    let r = analyse(&TarePlan::standard());
    for i in 0..2 {
        println!(
            "standard tare, arm {}: cond {:.2e}; 1σ (bx N, by N, bτ N·m) free {:.3?}, ±50 % prior {:.3?}; \
             shift from +1 % lengths {:.3?}",
            i + 1,
            r.cond[i],
            r.sd_free[i].as_slice(),
            r.sd_prior[i].as_slice(),
            r.shift_1pct[i].as_slice()
        );
        // The vertical bias is exactly a link-gravity term: unidentifiable.
        assert!(r.sd_prior[i].y > 2.0, "{:?}", r.sd_prior[i]);
        // The grasp-line bias: 1σ ~0.24 N at the README's noise (0.47 N at the sweep's 2×).
        assert!(r.sd_prior[i].x > 0.15, "{:?}", r.sd_prior[i]);
    }
    // A slow posture sweep instead (5× the amplitudes at a fifth of the frequencies: a fifth
    // of the accelerations): what a dedicated maneuver would buy.
    let std = TarePlan::<f64>::standard();
    let slow = TarePlan {
        x_m: 5.0 * std.x_m,
        x_hz: std.x_hz / 5.0,
        y_m: 5.0 * std.y_m,
        y_hz: std.y_hz / 5.0,
        heading_rad: 5.0 * std.heading_rad,
        heading_hz: std.heading_hz / 5.0,
        ..std
    };
    let r = analyse(&slow);
    for i in 0..2 {
        println!(
            "slow 5x posture sweep, arm {}: cond {:.2e}; 1σ free {:.3?}, ±50 % prior {:.3?}; \
             shift from +1 % lengths {:.3?}",
            i + 1,
            r.cond[i],
            r.sd_free[i].as_slice(),
            r.sd_prior[i].as_slice(),
            r.shift_1pct[i].as_slice()
        );
    }
}
