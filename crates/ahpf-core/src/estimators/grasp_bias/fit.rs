//! The two least-squares fits of [`super::GraspBiasEstimator`]: each arm's link lengths from
//! vision ([`LengthFit`]) and its dynamic parameters and F/T bias from the joint torques
//! ([`ArmFit`]).

use nalgebra::{RealField, SMatrix, SVector, Vector3};

use super::{GRASP_BIAS_PARAMS, GraspBiasConfig};
use crate::regressors::ARM_DYN_PARAMS;

pub(super) type Vp<T> = SVector<T, GRASP_BIAS_PARAMS>;
pub(super) type Mp<T> = SMatrix<T, GRASP_BIAS_PARAMS, GRASP_BIAS_PARAMS>;
pub(super) type Rows<T> = SMatrix<T, 3, GRASP_BIAS_PARAMS>;

/// One arm's link lengths from vision and the encoders: `p_e − p_base = Σ_k l_k (C_k, S_k)`,
/// linear in the lengths with the link angles exact, a 3-parameter least squares per fresh
/// vision sample (the kinematic calibration of J. M. Hollerbach, C. W. Wampler, *Int. J.
/// Robot. Res.* 15(6), 1996, with the camera as the external measurement).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LengthFit<T: RealField + Copy> {
    /// Lengths, m.
    pub(super) l: Vector3<T>,
    /// Their covariance, m².
    pub(super) p: nalgebra::Matrix3<T>,
}

impl<T: RealField + Copy> LengthFit<T> {
    pub(super) fn new(l0: &Vector3<T>, rel: T) -> Self {
        let sd = l0.map(|v| v.abs() * rel);
        Self {
            l: *l0,
            p: nalgebra::Matrix3::from_diagonal(&sd.component_mul(&sd)),
        }
    }

    pub(super) fn update_row(&mut self, h: &Vector3<T>, y: T, r: T) {
        let ph = self.p * h;
        let s = r + h.dot(&ph);
        if !(s.is_finite() && s > T::zero()) {
            return;
        }
        self.l += ph * ((y - h.dot(&self.l)) / s);
        // `(ph phᵀ)/s` is exactly symmetric (`a·b = b·a` in floating point), so P stays so.
        self.p -= (ph * ph.transpose()) / s;
    }
}

/// One arm's least squares and its running block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ArmFit<T: RealField + Copy> {
    /// Unknowns in prior-σ units.
    pub(super) z: Vp<T>,
    /// Their covariance in the same units (prior: `I`).
    pub(super) p: Mp<T>,
    /// Prior 1σ of each unknown (the scale).
    pub(super) sigma: Vp<T>,
    /// Sum of the block's rows `[Y_d | −Ĵᵀ R]`.
    pub(super) sum_rows: Rows<T>,
    /// Sum of the block's `τ − Ĵᵀ F_meas`.
    pub(super) sum_lhs: Vector3<T>,
    /// Samples and time in the block.
    pub(super) n: u32,
    pub(super) t_s: T,
    /// Sum of the normalised squared innovations and their count.
    e2: T,
    updates: u32,
}

impl<T: RealField + Copy> ArmFit<T> {
    pub(super) fn new(
        theta_d0: &SVector<T, ARM_DYN_PARAMS>,
        cfg: &GraspBiasConfig<T>,
        t0_s: T,
    ) -> Self {
        let floor = T::from_subset(&1e-6);
        let mut sigma = Vp::<T>::zeros();
        for (s, th) in sigma.iter_mut().zip(theta_d0.iter()) {
            *s = (th.abs() * cfg.dynamics_prior_rel).max(floor);
        }
        sigma
            .fixed_rows_mut::<3>(ARM_DYN_PARAMS)
            .copy_from(&Vector3::new(
                cfg.bias_force_prior_n,
                cfg.bias_force_prior_n,
                cfg.bias_torque_prior_nm,
            ));
        let mut z = Vp::<T>::zeros();
        for ((zi, th), s) in z.iter_mut().zip(theta_d0.iter()).zip(sigma.iter()) {
            *zi = *th / *s;
        }
        Self {
            z,
            p: Mp::<T>::identity(),
            sigma,
            sum_rows: Rows::<T>::zeros(),
            sum_lhs: Vector3::zeros(),
            n: 0,
            t_s: t0_s,
            e2: T::zero(),
            updates: 0,
        }
    }

    /// One scalar row `y = hᵀθ` with noise variance `r` (physical units).
    pub(super) fn update_row(&mut self, h: &Vp<T>, y: T, r: T) {
        // Scaled regressor h' = h ∘ σ, normalised by √r.
        let inv_sd = T::one() / r.sqrt();
        let mut hs = Vp::<T>::zeros();
        for ((o, hi), s) in hs.iter_mut().zip(h.iter()).zip(self.sigma.iter()) {
            *o = *hi * *s * inv_sd;
        }
        let ys = y * inv_sd;
        let ph = self.p * hs;
        let s = T::one() + hs.dot(&ph);
        if !(s.is_finite() && s > T::zero()) {
            return;
        }
        let e = ys - hs.dot(&self.z);
        self.z += ph * (e / s);
        // Exactly symmetric, as in `LengthFit::update_row`.
        self.p -= (ph * ph.transpose()) / s;
        self.e2 += e * e / s;
        self.updates += 1;
    }

    /// Closes the block: the block means' three rows, whitened by the Cholesky factor `L` of
    /// their noise covariance `Ĵᵀ Σ_F Ĵ / N` (`j_t` = the block's last `Ĵᵀ`), one unit-variance
    /// update each.
    pub(super) fn close_block(&mut self, cfg: &GraspBiasConfig<T>, j_t: &nalgebra::Matrix3<T>) {
        if self.n == 0 {
            return;
        }
        let n = T::from_subset(&(self.n as f64));
        let (sf, st) = (cfg.force_noise_n, cfg.torque_noise_nm);
        let sigma_f = nalgebra::Matrix3::from_diagonal(&Vector3::new(sf * sf, sf * sf, st * st));
        let cov = j_t * sigma_f * j_t.transpose() / n;
        if let Some(ch) = cov.cholesky() {
            let l = ch.l();
            let rows = l.solve_lower_triangular(&(self.sum_rows / n));
            let lhs = l.solve_lower_triangular(&(self.sum_lhs / n));
            if let (Some(rows), Some(lhs)) = (rows, lhs) {
                for (row, y) in rows.row_iter().zip(lhs.iter()) {
                    self.update_row(&row.transpose(), *y, T::one());
                }
            }
        }
        self.sum_rows = Rows::<T>::zeros();
        self.sum_lhs = Vector3::zeros();
        self.n = 0;
    }

    pub(super) fn bias(&self) -> Vector3<T> {
        let k = ARM_DYN_PARAMS;
        self.z
            .fixed_rows::<3>(k)
            .component_mul(&self.sigma.fixed_rows::<3>(k))
    }

    pub(super) fn scale(&self) -> T {
        if self.updates == 0 {
            return T::one();
        }
        (self.e2 / T::from_subset(&(self.updates as f64))).max(T::one())
    }
}
