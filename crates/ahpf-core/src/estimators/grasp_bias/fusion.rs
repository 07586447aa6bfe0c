//! The fusion of the joint torques' bias estimate with the wrist-wrench RLS's, and the
//! correction the law takes from it ([`super::GraspBiasEstimator::fuse_with`],
//! [`super::GraspBiasEstimator::internal_correction`]).

use nalgebra::{RealField, SMatrix, Vector2, Vector3, Vector6};

use super::GraspBiasEstimator;
use super::fit::ArmFit;
use crate::estimators::rls::BiasFrame;
use crate::grasp::rot2;
use crate::law::internal::InternalBasis;
use crate::regressors::ARM_DYN_PARAMS;

/// The joint torques' likelihood of one arm's bias in physical units: its information
/// `Λ` and information vector `η` (the posterior's minus the prior's, tempered by the
/// innovation scale), `None` if the block is not invertible.
fn likelihood<T: RealField + Copy>(a: &ArmFit<T>) -> Option<(nalgebra::Matrix3<T>, Vector3<T>)> {
    let k = ARM_DYN_PARAMS;
    let pbb: nalgebra::Matrix3<T> = a.p.fixed_view::<3, 3>(k, k).into_owned();
    let info = pbb.try_inverse()?;
    let zb = a.z.fixed_rows::<3>(k).into_owned();
    let temper = T::one() / a.scale();
    let eta = info * zb * temper;
    let lam = (info - nalgebra::Matrix3::identity()) * temper;
    // Physical units: b = S z.
    let sinv = a.sigma.fixed_rows::<3>(k).map(|v| T::one() / v);
    let s = nalgebra::Matrix3::from_diagonal(&sinv);
    Some((s * lam * s, eta.component_mul(&sinv)))
}

impl<T: RealField + Copy> GraspBiasEstimator<T> {
    /// The biases fused with the wrist-wrench RLS's: the RLS's Gaussian (mean and covariance
    /// of its six bias entries) times the joint torques' likelihood of each arm's bias
    /// (information form; the two fits share the F/T readings, whose noise this treats as
    /// independent between them). The RLS holds every external direction, the joint torques
    /// the internal ones it cannot see (module doc). Recomputed when a block has closed.
    pub fn fuse_with(&mut self, rls: &crate::estimators::RlsEstimator<T>) {
        if !self.stale {
            return;
        }
        self.stale = false;
        let cov = rls.covariance_at_least_assumed();
        let sigma_r: SMatrix<T, 6, 6> = cov.fixed_view::<6, 6>(4, 4).into_owned();
        let mu_r: Vector6<T> = rls.theta().fixed_rows::<6>(4).into_owned();
        let Some(ch) = sigma_r.cholesky() else {
            return;
        };
        let mut lam = ch.inverse();
        let mut eta = lam * mu_r;
        for (i, a) in self.arms.iter().enumerate() {
            let Some((l, e)) = likelihood(a) else {
                return;
            };
            let mut blk = lam.fixed_view_mut::<3, 3>(3 * i, 3 * i);
            blk += l;
            let mut eb = eta.fixed_rows_mut::<3>(3 * i);
            eb += e;
        }
        if let Some(c) = lam.cholesky() {
            let b = c.solve(&eta);
            let cov = c.inverse();
            if b.iter().chain(cov.iter()).all(|v| v.is_finite()) {
                self.fused = b;
                self.fused_cov = cov;
            }
        }
    }

    /// The fused biases `(b₁; b₂)` and their covariance in world axes at the wrist headings
    /// `phi` (rad; used with [`BiasFrame::Wrist`] only).
    pub fn fused_world(&self, phi: &[T; 2]) -> (Vector6<T>, SMatrix<T, 6, 6>) {
        if self.frame == BiasFrame::World {
            return (self.fused, self.fused_cov);
        }
        let mut r = SMatrix::<T, 6, 6>::identity();
        for (i, ph) in phi.iter().enumerate() {
            r.fixed_view_mut::<2, 2>(3 * i, 3 * i).copy_from(&rot2(*ph));
        }
        (r * self.fused, r * self.fused_cov * r.transpose())
    }

    /// The bias correction of the internal-wrench measurement at the grasp `p1`, `p2` (m):
    /// along each internal direction `e` (squeeze, opposed wrist moments, shear;
    /// orthonormal, [`crate::law::internal`] with `L` = 1 m), the fused bias component
    /// `eᵀb̂` soft-thresholded at `k` times its 1σ, `sign(eᵀb̂)·max(|eᵀb̂| − kσ_e, 0)`
    /// (D. L. Donoho, I. M. Johnstone, *Biometrika* 81(3), 1994): a direction whose bias is
    /// not detected is left alone, so an unbiased sensor is not "corrected" by the
    /// estimate's own error. Returns the 6-vector to subtract from `F_e`; zero if the points
    /// coincide.
    pub fn internal_correction(
        &self,
        phi: &[T; 2],
        p1: &Vector2<T>,
        p2: &Vector2<T>,
        k: T,
    ) -> Vector6<T> {
        // The law's internal basis at L = 1 m: orthonormal, so each direction's component and
        // variance are `eᵀb̂` and `eᵀΣe`.
        let Some(basis) = InternalBasis::new(p1, p2, T::one()) else {
            return Vector6::zeros();
        };
        let (b, cov) = self.fused_world(phi);
        let z = T::zero();
        let mut out = Vector6::zeros();
        for e in basis.apply.column_iter() {
            let c = e.dot(&b);
            let sd = e.dot(&(cov * e)).max(z).sqrt();
            let mag = (c.abs() - k * sd).max(z);
            out += e * if c < z { -mag } else { mag };
        }
        out
    }
}
