//! Wrist wrenches fused from the F/T sensors and the arms' joint torques (beyond the paper).
//!
//! The F/T noise reaches the true internal wrench through the internal-force integral of
//! eq. 26/44: the law's feedforward `Y_fI θ̂_fI λ_I` and proportional term `Δλ_I` of the
//! measured `λ_I` nearly cancel, and what is left is the integral `γ ∫ Δλ_I`, which closes the
//! loop at about `γ` rad/s (the internal wrench follows the torque algebraically in a rigid
//! chain), so it passes the noise in a band of `γ/4` Hz whatever filter sits inside the loop.
//! Measured at 2× the README's F/T noise (1 N): 0.46 N RMS of true squeeze in S2, scaling as
//! `√γ` (0.33 N at γ = 30, 0.82 N at γ = 500).
//!
//! A second, noise-free measurement of each wrist wrench is in the arm's own dynamics (eq. 31,
//! each arm alone): `τ_i = M_i(q_i)q̈_i + C_i q̇_i + g_i(q_i) + J_iᵀ F_ei`, i.e.
//!
//! `F̂_ei,model = Ĵ_i⁻ᵀ (τ_i − Y_d,i(q_i, q̇_i, q̇_i, q̈_i) θ̂_d,i)`,
//!
//! with the torque applied over the last period, `q̈` the encoder rate's difference over it,
//! and the arm model: the joint-torque fit's identified `θ_d` and vision-fitted lengths when
//! [`super::grasp_bias`] runs (the default law's AHPF), else the law's estimated lengths `θ̂_k`
//! and dynamics `θ̂_d` (the momentum-free form of the
//! model-based external-force estimates of A. De Luca, R. Mattone, *ICRA* 2005). It is exact
//! where the model is: its error is the arms' model error (gravity and inertia of
//! mis-estimated links), large (link masses ×0.6–1.5: ~10 N) but slow, a function of the
//! configuration. The F/T sensor is the opposite: unbiased by the model, white noise. The
//! complementary filter (W. T. Higgins, *IEEE Trans. Aerosp. Electron. Syst.* AES-11(3), 1975)
//! takes each where it is good:
//!
//! `ĉ ← ĉ + k (F_meas − F_model − ĉ)`, `k = dt/(τ_c + dt)`, `F̂ = F_model + ĉ`:
//!
//! the F/T reading low-pass filtered with time constant `τ_c` plus the high-pass of the model,
//! so the F/T noise is divided by `√((2τ_c + dt)/dt)` (10 at `τ_c` = 50 ms) and the model's
//! error appears only through its rate of change, times `τ_c`. The F/T biases stay in `F̂`
//! (its low frequencies are the sensor's), so the identification's bias handling is
//! unchanged. Where `Ĵ_i` is singular (no model wrench) or before the first applied torque,
//! `F̂` is the F/T reading.

use nalgebra::{RealField, SVector, Vector3, Vector6};

use crate::kinematics::{DualArm, DualTrig};
use crate::regressors::{ARM_DYN_PARAMS, arm_dynamics_regressors};

/// State of the wrench fusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchFusion<T: RealField + Copy> {
    /// The fused wrenches `F̂_e1, F̂_e2` of the last step (world axes, at the grasp points).
    pub wrench: [Vector3<T>; 2],
    /// The low-passed F/T-minus-model correction `ĉ` per arm.
    pub correction: [Vector3<T>; 2],
    /// Torque applied over the coming period and the joint rates at its start (set by
    /// [`Self::applied`]).
    last: Option<(Vector6<T>, Vector6<T>)>,
    primed: bool,
}

impl<T: RealField + Copy> Default for WrenchFusion<T> {
    fn default() -> Self {
        Self {
            wrench: [Vector3::zeros(); 2],
            correction: [Vector3::zeros(); 2],
            last: None,
            primed: false,
        }
    }
}

/// The model wrist wrenches `Ĵ_i⁻ᵀ(τ_i − Y_d,i(q, q̇, q̇, q̈) θ̂_d,i)` (module doc), `None`
/// where a Jacobian is singular.
#[allow(clippy::too_many_arguments)]
pub fn model_wrenches<T: RealField + Copy>(
    arm: &DualArm<T>,
    theta_k: &Vector6<T>,
    theta_d: &[SVector<T, ARM_DYN_PARAMS>; 2],
    q: &Vector6<T>,
    qd: &Vector6<T>,
    qdd: &Vector6<T>,
    tau: &Vector6<T>,
    gravity: T,
) -> Option<[Vector3<T>; 2]> {
    model_wrenches_with_trig(arm, &arm.trig(q), theta_k, theta_d, qd, qdd, tau, gravity)
}

/// [`model_wrenches`] from the link trigonometry of `q` ([`DualArm::trig`]), which the control
/// step computes once for everything that needs it.
#[allow(clippy::too_many_arguments)]
pub fn model_wrenches_with_trig<T: RealField + Copy>(
    arm: &DualArm<T>,
    trig: &DualTrig<T>,
    theta_k: &Vector6<T>,
    theta_d: &[SVector<T, ARM_DYN_PARAMS>; 2],
    qd: &Vector6<T>,
    qdd: &Vector6<T>,
    tau: &Vector6<T>,
    gravity: T,
) -> Option<[Vector3<T>; 2]> {
    let y = arm_dynamics_regressors(trig, qd, qd, qdd, gravity);
    let j = arm.jacobian_with(trig, theta_k);
    let [t1, t2, t3, t4, t5, t6] = [tau[0], tau[1], tau[2], tau[3], tau[4], tau[5]];
    let taus = [Vector3::new(t1, t2, t3), Vector3::new(t4, t5, t6)];
    let mut out = [Vector3::zeros(); 2];
    for ((((o, yi), th), ji), ti) in out
        .iter_mut()
        .zip(y.iter())
        .zip(theta_d.iter())
        .zip(j.iter())
        .zip(taus.iter())
    {
        let rest = ti - yi.mul(th);
        *o = ji.transpose().lu().solve(&rest)?;
        if !crate::all_finite(o.as_slice()) {
            return None;
        }
    }
    Some(out)
}

impl<T: RealField + Copy> WrenchFusion<T> {
    /// The filter after one F/T reading `f_meas`, at joints `q` and rates `qd` (after the
    /// period the last [`Self::applied`] torque acted over), with time constant `tau_c_s` (s)
    /// and period `dt` (s).
    #[allow(clippy::too_many_arguments)]
    pub fn updated(
        &self,
        arm: &DualArm<T>,
        theta_k: &Vector6<T>,
        theta_d: &[SVector<T, ARM_DYN_PARAMS>; 2],
        q: &Vector6<T>,
        qd: &Vector6<T>,
        f_meas: &[Vector3<T>; 2],
        gravity: T,
        tau_c_s: T,
        dt: T,
    ) -> Self {
        let trig = arm.trig(q);
        self.updated_with_trig(
            arm, &trig, theta_k, theta_d, qd, f_meas, gravity, tau_c_s, dt,
        )
    }

    /// [`Self::updated`] with the link trigonometry of `q` ([`DualArm::trig`]) given.
    // Not inlined: its regressors and LU stay off the law's (16 KiB-budget) step frame.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn updated_with_trig(
        &self,
        arm: &DualArm<T>,
        trig: &DualTrig<T>,
        theta_k: &Vector6<T>,
        theta_d: &[SVector<T, ARM_DYN_PARAMS>; 2],
        qd: &Vector6<T>,
        f_meas: &[Vector3<T>; 2],
        gravity: T,
        tau_c_s: T,
        dt: T,
    ) -> Self {
        let model = self.last.and_then(|(tau, qd_prev)| {
            let qdd = (qd - qd_prev) / dt;
            model_wrenches_with_trig(arm, trig, theta_k, theta_d, qd, &qdd, &tau, gravity)
        });
        let Some(model) = model else {
            // No model wrench: the reading as given, the correction primed from it next time.
            return Self {
                wrench: *f_meas,
                correction: self.correction,
                last: None,
                primed: false,
            };
        };
        let k = if self.primed {
            dt / (tau_c_s + dt)
        } else {
            T::one()
        };
        let mut next = *self;
        for (((c, w), fm), mo) in next
            .correction
            .iter_mut()
            .zip(next.wrench.iter_mut())
            .zip(f_meas.iter())
            .zip(model.iter())
        {
            *c += (fm - mo - *c) * k;
            *w = mo + *c;
        }
        next.primed = true;
        next
    }

    /// The filter told the torque `tau` the law commands for the coming period (after
    /// saturation) and the joint rates `qd` it starts from.
    pub fn applied(&self, tau: &Vector6<T>, qd: &Vector6<T>) -> Self {
        Self {
            last: Some((*tau, *qd)),
            ..*self
        }
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::kinematics::DualArm;
    use nalgebra::SVector;

    /// The model wrench is the wrench whose `Jᵀ F` closes the static torque balance: with
    /// `q̇ = q̈ = 0`, `τ = g(q) + Jᵀ F` gives back `F` (the gravity torque computed
    /// independently, from the regressor at zero rates).
    #[test]
    fn model_wrench_inverts_the_static_torque_balance() {
        let arm = DualArm::<f64>::paper();
        let theta_k = Vector6::new(0.4, 0.285, 0.22, 0.4, 0.285, 0.22);
        let th = SVector::<f64, 9>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
        let theta_d = [th, th * 1.1];
        let q = Vector6::new(1.0, 1.5, 0.1, -1.0, -1.5, -0.1);
        let z = Vector6::zeros();
        let f = [Vector3::new(3.0, -2.0, 0.4), Vector3::new(-1.0, 5.0, -0.2)];
        let trig = arm.trig(&q);
        let y = arm_dynamics_regressors(&trig, &z, &z, &z, 9.81);
        let j = arm.jacobian(&theta_k, &q);
        let t1 = y[0].mul(&theta_d[0]) + j[0].transpose() * f[0];
        let t2 = y[1].mul(&theta_d[1]) + j[1].transpose() * f[1];
        let tau = Vector6::new(t1.x, t1.y, t1.z, t2.x, t2.y, t2.z);
        let m = model_wrenches(&arm, &theta_k, &theta_d, &q, &z, &z, &tau, 9.81).unwrap();
        for i in 0..2 {
            assert!((m[i] - f[i]).amax() < 1e-9, "{:?} vs {:?}", m[i], f[i]);
        }
    }

    /// With an exact model the fused wrench follows a step of the true wrench at once (the
    /// model's part), and a constant F/T bias appears with the filter's time constant.
    #[test]
    fn fused_wrench_is_the_model_at_high_and_the_sensor_at_low_frequency() {
        let arm = DualArm::<f64>::paper();
        let theta_k = Vector6::new(0.4, 0.285, 0.22, 0.4, 0.285, 0.22);
        let th = SVector::<f64, 9>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
        let theta_d = [th, th];
        let q = Vector6::new(1.0, 1.5, 0.1, -1.0, -1.5, -0.1);
        let z = Vector6::zeros();
        let trig = arm.trig(&q);
        let y = arm_dynamics_regressors(&trig, &z, &z, &z, 9.81);
        let j = arm.jacobian(&theta_k, &q);
        let torque = |f: [Vector3<f64>; 2]| {
            let t1 = y[0].mul(&theta_d[0]) + j[0].transpose() * f[0];
            let t2 = y[1].mul(&theta_d[1]) + j[1].transpose() * f[1];
            Vector6::new(t1.x, t1.y, t1.z, t2.x, t2.y, t2.z)
        };
        let (dt, tau_c) = (1e-3, 0.05);
        let bias = Vector3::new(1.0, 0.0, 0.0);
        let f0 = [Vector3::new(0.0, 5.0, 0.0), Vector3::new(0.0, 5.0, 0.0)];
        let mut w = WrenchFusion::default().applied(&torque(f0), &z);
        for _ in 0..10 {
            w = w
                .updated(
                    &arm,
                    &theta_k,
                    &theta_d,
                    &q,
                    &z,
                    &[f0[0] + bias, f0[1]],
                    9.81,
                    tau_c,
                    dt,
                )
                .applied(&torque(f0), &z);
        }
        // Primed on the first reading: bias included from the start.
        assert!((w.wrench[0] - (f0[0] + bias)).amax() < 1e-9);
        // A step of the true wrench: the fused one moves with it the same period.
        let f1 = [Vector3::new(2.0, 5.0, 0.0), Vector3::new(-2.0, 5.0, 0.0)];
        w = w.applied(&torque(f1), &z).updated(
            &arm,
            &theta_k,
            &theta_d,
            &q,
            &z,
            &[f1[0] + bias, f1[1]],
            9.81,
            tau_c,
            dt,
        );
        assert!(
            (w.wrench[0] - (f1[0] + bias)).amax() < 1e-9,
            "{:?}",
            w.wrench
        );
        assert!((w.wrench[1] - f1[1]).amax() < 1e-9);
    }
}
