//! The F/T bias along the grasp line, identified from the arms' joint torques (beyond the
//! paper; `docs/law.md#estimators`).
//!
//! A pair of force biases `(+b, −b)` along the grasp line `p₁ − p₂` is a squeeze to every
//! object equation: the wrist-wrench identification ([`super::rls`]) cannot see it, and the
//! internal-force loop then regulates the *biased* squeeze (2 N opposed biases on the paper
//! grasp: 3.2 N RMS of true squeeze error in S1, `ahpf-sim`'s `tests/grasp_bias.rs`). Each arm's own dynamics can see it (eq. 31, each arm alone):
//!
//! `τ_i − Ĵ_iᵀ F_meas,i = Y_d,i(q, q̇, q̇, q̈) θ_d,i − Ĵ_iᵀ b_i − Ĵ_iᵀ n_i`,
//!
//! linear in the arm's dynamic parameters `θ_d,i` (9, `docs/regressors.md#dynamics`) and its F/T bias
//! `b_i = (b_x, b_y, τ_b)` (world axes, or the wrist frame turned by the encoder heading),
//! with the F/T noise `n_i` as its error. The vertical bias is a point mass at the wrist
//! (a change of the gravity parameters) and stays at its prior; the grasp-line component is
//! identifiable because its torque `−b_x (y_e − y_j)` on joint `j` varies with the posture
//! unlike any gravity term (`X_k cos φ_k`) — the joint-torque identification of
//! payload-and-offset of C. H. An, C. G. Atkeson, J. M. Hollerbach, *Model-Based Control of a
//! Robot Manipulator*, MIT Press 1988, ch. 4, and of the sensor offset in D. Kubus, T. Kröger,
//! F. M. Wahl, *IEEE ICRA* 2008, here with the arm's link parameters as nuisance unknowns.
//!
//! # Method
//!
//! * **Link lengths from vision** ([`GraspBiasEstimator::lengths`]): the torque rows need
//!   `Ĵ`, and the law's adaptive `θ̂_k` is only as good as its velocity-error adaptation
//!   makes it (1–5 % off at 10 s in S2, which moves a bias by ~1 N through `ΔĴᵀF`). With the
//!   link angles exact from the encoders, `p_e − p_base = Σ_k l_k (cos φ_k, sin φ_k)` is
//!   linear in the lengths: a 3-parameter least squares per arm and fresh vision frame
//!   (kinematic calibration with an external measurement, J. M. Hollerbach, C. W. Wampler,
//!   *Int. J. Robot. Res.* 15(6), 1996). The torque rows start once every length's 1σ is
//!   below `length_settled_m`.
//! * **Torque rows**, per arm a Bayesian least squares over the 12 unknowns with the prior
//!   `θ_d ~ N(θ̂_d(0), (ρ θ̂_d(0))²)` (`ρ` = [`GraspBiasConfig::dynamics_prior_rel`], the
//!   link-mass uncertainty) and `b ~ N(0, diag(σ_b², σ_b², σ_τb²))`, no forgetting (every
//!   unknown is constant). The rows are **block means** over `block_s` (typical 20 ms): the
//!   mean of `q̈ = Δq̇/dt` telescopes, so the encoder rates are differentiated over the
//!   block, not the sample, and the 12-parameter update (three rows, ~1 000
//!   multiplications) runs once per arm per block instead of every period (arm 2's blocks
//!   are offset by half a block, so no period carries both). A block's three rows share the F/T noise through `Ĵᵀ`;
//!   they are whitened by the Cholesky factor of `Ĵᵀ Σ_F Ĵ / N` (generalised least squares,
//!   Aitken 1935), so the covariance is honest for white F/T noise (`testbed`'s
//!   `tests/grasp_bias.rs`: 47 of 48 errors inside 2σ, RMS(error/σ) 1.01). The unknowns are
//!   scaled by their prior 1σ, so `P` starts at `I` (the same conditioning in f32 and f64).
//!   The reported 1σ ([`GraspBiasEstimator::bias_std`]) is `√P` times the online innovation
//!   scale `√(mean eᵢ²/sᵢ)` (never below 1), capped at the prior.
//! * **Fusion with the RLS** ([`GraspBiasEstimator::fuse_with`], once per closed block):
//!   the RLS's Gaussian of its six bias entries (its covariance floored at the assumed
//!   noise) times the joint torques' likelihood of each arm's bias (posterior information
//!   minus prior information), in information form. The RLS holds the external
//!   directions; the joint torques the squeeze and the opposed wrist moments, which the
//!   object equations cannot see at all, and with the RLS's moment row they pin the shear.
//!   The two fits share the F/T readings; the fusion treats their errors as independent.
//!
//! The law corrects its internal-wrench measurement only
//! ([`GraspBiasEstimator::internal_correction`]): along each internal direction (squeeze,
//! opposed wrist moments, shear) it subtracts the fused bias component soft-thresholded at
//! 2σ, so a bias the data do not detect is left alone. Without the threshold an unbiased
//! sensor was "corrected" by the estimate's own error: the shear, which the joint torques
//! reach only through the RLS's moment row and their torque biases amplified by `2/d`, took
//! 0.1–0.2 (N, N·m) of error on exact sensors (`tests/robustness.rs`' heavy plant: 0.2009
//! against its 0.2 bar); with it, exact sensors give the estimator-free law's numbers. The
//! contact estimate keeps the RLS's `m̂g⃗ − b̂₁ − b̂₂`.
//!
//! The torque `τ` of a row is the one the law commanded for the period (after its
//! saturation): an application whose drives saturate or filter further must not enable this
//! estimator without a torque measurement.

use nalgebra::{RealField, SMatrix, SVector, Vector2, Vector3, Vector6};

use crate::error::ConfigError;
use crate::estimators::rls::BiasFrame;
use crate::grasp::rot2;
use crate::kinematics::{DualArm, head3, tail3};
use crate::regressors::{ARM_DYN_PARAMS, arm_dynamics_regressors};

mod fit;
mod fusion;
#[cfg(test)]
mod tests;

use fit::{ArmFit, LengthFit, Rows};

/// Unknowns per arm: `θ_d` (9) then the bias `(b_x N, b_y N, τ_b N·m)`.
pub const GRASP_BIAS_PARAMS: usize = ARM_DYN_PARAMS + 3;

/// Settings of the joint-torque bias identification (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct GraspBiasConfig<T> {
    /// Length of a block mean, s (typical 0.02: 50 updates per arm per second).
    pub block_s: T,
    /// Assumed white noise of each F/T force component per sample, N (typical 0.5: the
    /// README's). A block's rows carry it through `Ĵᵀ`, correlated; they are whitened by the
    /// Cholesky factor of `Ĵᵀ Σ_F Ĵ / N` (generalised least squares).
    pub force_noise_n: T,
    /// Assumed white noise of the F/T torque per sample, N·m (typical 0.05: the README's).
    pub torque_noise_nm: T,
    /// Prior 1σ of each `θ_d` entry relative to its initial guess (typical 0.5: link masses
    /// ×0.6–1.5).
    pub dynamics_prior_rel: T,
    /// Prior 1σ of each force-bias component, N (typical 2).
    pub bias_force_prior_n: T,
    /// Prior 1σ of the torque bias, N·m (typical 0.2).
    pub bias_torque_prior_nm: T,
    /// Prior 1σ of each link length relative to the law's initial guess `θ̂_k(0)` (typical
    /// 0.3: the paper's guesses are 0.8× the plant's).
    pub length_prior_rel: T,
    /// Assumed white noise of a vision position component, m (typical 1e-4: the README's).
    pub vision_position_noise_m: T,
    /// The torque rows start once every link length's 1σ is below this, m (typical 2e-4:
    /// `ΔĴᵀF` then moves a bias by ~0.01 N). Rows taken with unsettled lengths would carry
    /// their error, and a bias column that drifts with them (spurious information on the
    /// vertical bias, which is otherwise exactly a change of the gravity parameters).
    pub length_settled_m: T,
}

impl<T: RealField + Copy> GraspBiasConfig<T> {
    /// The typical settings (each field's doc).
    pub fn standard() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            block_s: c(0.02),
            force_noise_n: c(0.5),
            torque_noise_nm: c(0.05),
            dynamics_prior_rel: c(0.5),
            bias_force_prior_n: c(2.0),
            bias_torque_prior_nm: c(0.2),
            length_prior_rel: c(0.3),
            vision_position_noise_m: c(1e-4),
            length_settled_m: c(2e-4),
        }
    }

    /// Checks every field: all finite and positive, the block at most 1 s.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |v: T| v.is_finite() && v > T::zero();
        let fields = [
            (self.block_s, "grasp_bias.block_s"),
            (self.force_noise_n, "grasp_bias.force_noise_n"),
            (self.torque_noise_nm, "grasp_bias.torque_noise_nm"),
            (self.dynamics_prior_rel, "grasp_bias.dynamics_prior_rel"),
            (self.bias_force_prior_n, "grasp_bias.bias_force_prior_n"),
            (self.bias_torque_prior_nm, "grasp_bias.bias_torque_prior_nm"),
            (self.length_prior_rel, "grasp_bias.length_prior_rel"),
            (
                self.vision_position_noise_m,
                "grasp_bias.vision_position_noise_m",
            ),
            (self.length_settled_m, "grasp_bias.length_settled_m"),
        ];
        for (v, name) in fields {
            if !pos(v) {
                return Err(ConfigError::NotPositive(name));
            }
        }
        if self.block_s > T::one() {
            return Err(ConfigError::OutOfRange("grasp_bias.block_s"));
        }
        Ok(())
    }
}

/// State of the joint-torque bias identification of both arms (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspBiasEstimator<T: RealField + Copy> {
    arms: [ArmFit<T>; 2],
    lengths: [LengthFit<T>; 2],
    /// Axes of the biases (the RLS's).
    frame: BiasFrame,
    /// The biases fused with the RLS's (bias frame), `(b₁; b₂)`, at the last closed block,
    /// and their covariance.
    fused: Vector6<T>,
    fused_cov: SMatrix<T, 6, 6>,
    /// Whether a block closed since the last fusion.
    stale: bool,
    /// Torque commanded for the coming period and the joint rates at its start.
    last: Option<(Vector6<T>, Vector6<T>)>,
}

impl<T: RealField + Copy> GraspBiasEstimator<T> {
    /// A fit at its prior: `θ_d` at the law's initial guesses, zero biases.
    pub fn new(
        theta_d0: &[SVector<T, ARM_DYN_PARAMS>; 2],
        theta_k0: &Vector6<T>,
        cfg: &GraspBiasConfig<T>,
        frame: BiasFrame,
    ) -> Self {
        let half = cfg.block_s * T::from_subset(&0.5);
        let (l1, l2) = (head3(theta_k0), tail3(theta_k0));
        let [th1, th2] = theta_d0;
        Self {
            arms: [
                ArmFit::new(th1, cfg, T::zero()),
                ArmFit::new(th2, cfg, half),
            ],
            lengths: [
                LengthFit::new(&l1, cfg.length_prior_rel),
                LengthFit::new(&l2, cfg.length_prior_rel),
            ],
            frame,
            fused: Vector6::zeros(),
            fused_cov: SMatrix::<T, 6, 6>::from_diagonal(&Vector6::new(
                cfg.bias_force_prior_n * cfg.bias_force_prior_n,
                cfg.bias_force_prior_n * cfg.bias_force_prior_n,
                cfg.bias_torque_prior_nm * cfg.bias_torque_prior_nm,
                cfg.bias_force_prior_n * cfg.bias_force_prior_n,
                cfg.bias_force_prior_n * cfg.bias_force_prior_n,
                cfg.bias_torque_prior_nm * cfg.bias_torque_prior_nm,
            )),
            stale: false,
            last: None,
        }
    }

    /// Each wrist's bias `(N, N, N·m)` in world axes at the wrist headings `phi` (rad; used
    /// with [`BiasFrame::Wrist`] only), fused with the RLS's at the last closed block
    /// ([`Self::fuse_with`]): subtract it from the F/T reading.
    pub fn bias_wrenches(&self, phi: &[T; 2]) -> [Vector3<T>; 2] {
        self.in_world([head3(&self.fused), tail3(&self.fused)], phi)
    }

    /// The wrist headings `β_i + Σq_i` (rad) the wrist-frame biases turn with, from the joint
    /// angles `q`; zeros with [`BiasFrame::World`], which does not read them.
    pub fn wrist_headings(&self, arm: &DualArm<T>, q: &Vector6<T>) -> [T; 2] {
        match self.frame {
            BiasFrame::World => [T::zero(); 2],
            BiasFrame::Wrist => {
                let [b1, b2] = &arm.bases;
                [b1.beta + q.x + q.y + q.z, b2.beta + q.w + q.a + q.b]
            }
        }
    }

    /// The joint torques' own estimate of each wrist's bias, before the fusion, world axes.
    pub fn joint_torque_bias(&self, phi: &[T; 2]) -> [Vector3<T>; 2] {
        let [a1, a2] = &self.arms;
        self.in_world([a1.bias(), a2.bias()], phi)
    }

    fn in_world(&self, mut b: [Vector3<T>; 2], phi: &[T; 2]) -> [Vector3<T>; 2] {
        if self.frame == BiasFrame::Wrist {
            for (v, ph) in b.iter_mut().zip(phi.iter()) {
                let f = rot2(*ph) * Vector2::new(v.x, v.y);
                *v = Vector3::new(f.x, f.y, v.z);
            }
        }
        b
    }

    /// 1σ of the joint torques' estimate of each wrist's bias `(b_x N, b_y N, τ_b N·m)`, bias
    /// frame.
    pub fn bias_std(&self) -> [Vector3<T>; 2] {
        let k = ARM_DYN_PARAMS;
        // Scaled by the innovation scale, but never above the prior.
        let arm = |a: &ArmFit<T>| {
            let var = a.p.fixed_view::<3, 3>(k, k).diagonal() * a.scale();
            var.map(|v| v.min(T::one()).max(T::zero()).sqrt())
                .component_mul(&a.sigma.fixed_rows::<3>(k))
        };
        let [a1, a2] = &self.arms;
        [arm(a1), arm(a2)]
    }

    /// The fused bias along the squeeze direction `𝓕ᵀ` of the grasp at `p1`, `p2` (m), `𝓕 b̂`,
    /// N: what the biases add to the measured squeeze `λ_I = 𝓕 F_e`. Zero if the points
    /// coincide.
    pub fn squeeze_bias(&self, phi: &[T; 2], p1: &Vector2<T>, p2: &Vector2<T>) -> T {
        let [b1, b2] = self.bias_wrenches(phi);
        match crate::grasp::squeeze_direction(p1, p2) {
            Some(f) => f.dot(&Vector6::new(b1.x, b1.y, b1.z, b2.x, b2.y, b2.z)),
            None => T::zero(),
        }
    }

    /// The identified dynamic parameters `θ_d` of each arm.
    pub fn theta_d(&self) -> [SVector<T, ARM_DYN_PARAMS>; 2] {
        let arm = |a: &ArmFit<T>| {
            a.z.fixed_rows::<ARM_DYN_PARAMS>(0)
                .component_mul(&a.sigma.fixed_rows::<ARM_DYN_PARAMS>(0))
        };
        let [a1, a2] = &self.arms;
        [arm(a1), arm(a2)]
    }

    /// The link lengths `(l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)` from vision and the encoders, m
    /// (the Jacobians of the torque rows use them).
    pub fn lengths(&self) -> Vector6<T> {
        let [LengthFit { l: a, .. }, LengthFit { l: b, .. }] = self.lengths;
        Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
    }

    /// The online noise scale of each arm's rows (1: the assumed noise is right).
    pub fn residual_scale(&self) -> [T; 2] {
        let [a1, a2] = &self.arms;
        [a1.scale(), a2.scale()]
    }

    /// Updates the fit with one period: the measurement `m` (F/T reading, joints and rates after the
    /// period the last [`Self::apply`] torque acted over; vision poses already predicted
    /// over the camera's latency), period `dt` (s). Adds a fresh vision sample to the length
    /// fits and the period's torque rows to each arm's block, and closes a block that is full.
    #[inline(never)]
    pub fn update(
        &mut self,
        cfg: &GraspBiasConfig<T>,
        arm: &DualArm<T>,
        m: &crate::types::Measurement<T>,
        gravity: T,
        dt: T,
    ) {
        self.update_with_trig(cfg, arm, &arm.trig(&m.q), m, gravity, dt);
    }

    /// [`Self::update`] with the link trigonometry of `m.q` already computed (the law's).
    #[inline(never)]
    pub(crate) fn update_with_trig(
        &mut self,
        cfg: &GraspBiasConfig<T>,
        arm: &DualArm<T>,
        trig: &crate::kinematics::DualTrig<T>,
        m: &crate::types::Measurement<T>,
        gravity: T,
        dt: T,
    ) {
        let next = self;
        if m.vision_fresh {
            let r = cfg.vision_position_noise_m * cfg.vision_position_noise_m;
            let per_arm = trig.0.iter().zip(arm.bases.iter()).zip(m.x_e.iter());
            for (lf, ((lt, base), x_e)) in next.lengths.iter_mut().zip(per_arm) {
                let d = Vector2::new(x_e.x, x_e.y) - base.position;
                if !(d.x.is_finite() && d.y.is_finite()) {
                    continue;
                }
                lf.update_row(&Vector3::from(lt.c), d.x, r);
                lf.update_row(&Vector3::from(lt.s), d.y, r);
            }
        }
        let Some((tau, qd_prev)) = next.last else {
            return;
        };
        let settled = cfg.length_settled_m * cfg.length_settled_m;
        let lengths_settled = next
            .lengths
            .iter()
            .all(|lf| lf.p.diagonal().iter().all(|v| *v < settled));
        if !(dt > T::zero() && lengths_settled) {
            return;
        }
        let qdd = (m.qd - qd_prev) / dt;
        let y = arm_dynamics_regressors(trig, &m.qd, &m.qd, &qdd, gravity);
        let j = arm.jacobian_with(trig, &next.lengths());
        let phi = next.wrist_headings(arm, &m.q);
        let frame = next.frame;
        let mut next_stale = false;
        let taus = [head3(&tau), tail3(&tau)];
        let per_arm = y.iter().zip(j.iter()).zip(taus.iter()).zip(m.f_e.iter());
        for ((fit, (((yi, ji), tau_i), f_e)), ph) in next.arms.iter_mut().zip(per_arm).zip(phi) {
            let ji_t = ji.transpose();
            let lhs = tau_i - ji_t * f_e;
            // Bias columns: −Ĵᵀ (world), −Ĵᵀ R(φ) (wrist frame; the torque bias does not turn).
            let mut bias_cols = -ji_t;
            match frame {
                BiasFrame::Wrist => {
                    let r = rot2(ph);
                    let f = ji_t.fixed_view::<3, 2>(0, 0) * r;
                    bias_cols.fixed_view_mut::<3, 2>(0, 0).copy_from(&(-f));
                }
                // A world-vertical bias is exactly a change of the gravity parameters
                // `X_k` (a point mass at the wrist): its column is left out, so it stays at
                // its prior with no information, and the true one is absorbed by `θ_d`. Kept,
                // it would only carry the `θ_d` prior's pull (the law's guesses, 0.8× the
                // plant) into the fusion.
                BiasFrame::World => bias_cols.column_mut(1).fill(T::zero()),
            }
            let ym = yi.matrix();
            let mut rows = Rows::<T>::zeros();
            rows.fixed_view_mut::<3, ARM_DYN_PARAMS>(0, 0)
                .copy_from(&ym);
            rows.fixed_view_mut::<3, 3>(0, ARM_DYN_PARAMS)
                .copy_from(&bias_cols);
            if !(crate::all_finite(rows.as_slice()) & crate::all_finite(lhs.as_slice())) {
                continue;
            }
            fit.sum_rows += rows;
            fit.sum_lhs += lhs;
            fit.n += 1;
            fit.t_s += dt;
            if fit.t_s >= cfg.block_s {
                fit.close_block(cfg, &ji_t);
                fit.t_s -= cfg.block_s;
                next_stale = true;
            }
        }
        next.stale |= next_stale;
    }

    /// Tells the fit the torque `tau` the law commands for the coming period (after
    /// saturation) and the joint rates `qd` it starts from.
    pub fn apply(&mut self, tau: &Vector6<T>, qd: &Vector6<T>) {
        self.last = Some((*tau, *qd));
    }
}
