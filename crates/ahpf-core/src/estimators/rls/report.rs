//! What the RLS reports: the estimate in physical form, the wrist biases and the
//! uncertainties (module doc of [`super`], "Uncertainty").

use nalgebra::{Matrix2, RealField, Vector2, Vector3, Vector4};

use crate::grasp::rot2;

use super::{BiasFrame, Cov, RlsConfig, RlsEstimator, RlsTheta};

/// What the RLS has identified, in physical form.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct InertialEstimate<T: RealField + Copy> {
    /// Object mass `m̂_o`, kg.
    pub mass_kg: T,
    /// Tip→COM vector in the object frame, m.
    pub tip_to_com_obj: Vector2<T>,
    /// Inertia about the COM `Î_o`, kg·m².
    pub inertia_kgm2: T,
}

/// One-standard-deviation uncertainties of the estimate: the covariance `P` scaled by the
/// online long-run residual variance, propagated to physical quantities by the delta method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsStdDevs<T: RealField + Copy> {
    /// Mass, kg.
    pub mass_kg: T,
    /// Tip→COM vector, object frame, m (per component).
    pub tip_to_com_obj_m: Vector2<T>,
    /// Inertia about the COM, kg·m².
    pub inertia_kgm2: T,
    /// Each wrist's bias `(b_x N, b_y N, τ N·m)`, in the axes of [`BiasFrame`] (object axes
    /// for `Wrist`).
    pub bias: [Vector3<T>; 2],
    /// Every raw parameter, in the units of [`RlsTheta`].
    pub theta: RlsTheta<T>,
}

impl<T: RealField + Copy> RlsEstimator<T> {
    /// The current estimate in physical form. If the identified mass is not positive the
    /// COM is reported at the tip.
    pub fn estimate(&self) -> InertialEstimate<T> {
        let th = self.payload_reported();
        let m = th.x;
        let mc = Vector2::new(th.y, th.z);
        let c = if m > T::zero() {
            mc / m
        } else {
            Vector2::zeros()
        };
        InertialEstimate {
            mass_kg: m,
            tip_to_com_obj: c,
            inertia_kgm2: th.w - m * c.norm_squared(),
        }
    }

    /// The bias axes' rotation at the last sample: identity for world-fixed biases, `R(θ)`
    /// for wrist-fixed ones.
    fn bias_rotation(&self) -> Matrix2<T> {
        match (self.bias_frame, self.prev) {
            (BiasFrame::Wrist, Some(p)) => rot2(p.x_t.z),
            _ => Matrix2::identity(),
        }
    }

    /// The estimated bias of each wrist sensor `(N, N, N·m)`, in world axes at the last
    /// sample's heading: subtract it from the measured wrenches.
    pub fn bias_wrenches(&self) -> [Vector3<T>; 2] {
        let b = self.biases();
        let rm = self.bias_rotation();
        let f1 = rm * Vector2::new(b.x, b.y);
        let f2 = rm * Vector2::new(b.w, b.a);
        [Vector3::new(f1.x, f1.y, b.z), Vector3::new(f2.x, f2.y, b.b)]
    }

    /// The measured wrenches with the estimated biases removed (N, N·m).
    pub fn unbiased(&self, f_e: &[Vector3<T>; 2]) -> [Vector3<T>; 2] {
        let [b1, b2] = self.bias_wrenches();
        let [f1, f2] = *f_e;
        [f1 - b1, f2 - b2]
    }

    /// The reported covariance `σ²_LR P` of `θ`, widened by `ν/(ν − 2)` for the `ν` blocks
    /// behind `σ²_LR` (the variance of a Student t with ν degrees of freedom; ×3 below four
    /// blocks): a scale estimated from few blocks would otherwise understate the error.
    fn reported_cov(&self) -> Cov<T> {
        self.cov * self.reported_scale()
    }

    /// The factor of [`Self::reported_cov`]: `σ²_LR · ν/(ν − 2)`.
    fn reported_scale(&self) -> T {
        let nu = self.scale.blocks;
        let two = T::from_subset(&2.0);
        let three = T::from_subset(&3.0);
        let widen = if nu > T::from_subset(&4.0) {
            nu / (nu - two)
        } else if nu > T::zero() {
            three
        } else {
            T::one()
        };
        self.scale.var.max(T::zero()) * widen
    }

    /// One standard deviation of `gᵀθ` under the reported covariance.
    fn std_along(&self, g: &RlsTheta<T>) -> T {
        g.dot(&(self.reported_cov() * g)).max(T::zero()).sqrt()
    }

    /// One-standard-deviation uncertainty of every estimate (see [`RlsStdDevs`]). With a
    /// mass at or below 1 g the COM and inertia uncertainties are computed at 1 g (huge).
    pub fn std_devs(&self) -> RlsStdDevs<T> {
        let pc = self.reported_cov();
        let diag = pc.diagonal().map(|v| v.max(T::zero()).sqrt());
        let th = self.payload_reported();
        let m = th.x.max(T::from_subset(&1.0e-3));
        let (mcx, mcy) = (th.y, th.z);
        let z = T::zero();
        let grad = |g: [T; 4]| {
            let mut v = RlsTheta::zeros();
            v.fixed_rows_mut::<4>(0).copy_from_slice(&g);
            v
        };
        let m2 = m * m;
        let gx = grad([-mcx / m2, T::one() / m, z, z]);
        let gy = grad([-mcy / m2, z, T::one() / m, z]);
        let two = T::from_subset(&2.0);
        let gi = grad([
            (mcx * mcx + mcy * mcy) / m2,
            -two * mcx / m,
            -two * mcy / m,
            T::one(),
        ]);
        let b = diag.fixed_rows::<6>(4).into_owned();
        RlsStdDevs {
            mass_kg: diag.fixed_rows::<1>(0).x,
            tip_to_com_obj_m: Vector2::new(self.std_along(&gx), self.std_along(&gy)),
            inertia_kgm2: self.std_along(&gi),
            bias: [Vector3::new(b.x, b.y, b.z), Vector3::new(b.w, b.a, b.b)],
            theta: diag,
        }
    }

    /// One standard deviation (N) of the bias-corrected contact-force estimate
    /// `λ̂_t = −n·(f₁ + f₂ − b̂₁ − b̂₂ + m̂ g⃗)` due to the uncertainty of `m̂` and of the
    /// force biases (their correlation included), for the unit normal `n` and gravity `g`
    /// (m/s², typical 9.81). The wrench noise of the sample itself is not included.
    pub fn contact_force_std(&self, normal: &Vector2<T>, gravity: T) -> T {
        let tn = self.bias_rotation().transpose() * normal;
        let z = T::zero();
        let g = RlsTheta::from_column_slice(&[
            gravity * normal.y,
            z,
            z,
            z,
            tn.x,
            tn.y,
            z,
            tn.x,
            tn.y,
            z,
        ]);
        self.std_along(&g)
    }

    /// One standard deviation (N) of one sample of the bias-corrected contact-force estimate:
    /// [`Self::contact_force_std`] and the sample's own wrist-force noise along the normal,
    /// `force_noise_n` (both wrists) times the online residual scale. The error bound to put
    /// on a raw `λ̂_t`; a filtered `λ̂_t` keeps the first part and loses most of the second.
    pub fn contact_force_sample_std(
        &self,
        cfg: &RlsConfig<T>,
        normal: &Vector2<T>,
        gravity: T,
    ) -> T {
        let e = self.contact_force_std(normal, gravity);
        let n2 = normal.norm_squared();
        let w = cfg.force_noise_n * cfg.force_noise_n * n2 * self.scale.var.max(T::zero());
        (e * e + w).sqrt()
    }

    /// The estimator with its reported payload projected onto `m ∈ [m_lo, m_hi]` (kg) and a
    /// tip→COM distance of at most `max_c_m` (m); the first-moment entries are rescaled to
    /// keep the identified COM direction. Only what [`Self::estimate`] and
    /// [`Self::com_world`] report is projected: the fit's own `θ` ([`Self::theta`]) is
    /// kept, since moving it without its covariance would make the next innovations fight
    /// the projection (with ten parameters the first samples' posterior mean is often far
    /// outside the bounds for a few milliseconds). Biases and covariance are unchanged.
    pub fn projected(&self, m_lo: T, m_hi: T, max_c_m: T) -> Self {
        let mut next = *self;
        next.project(m_lo, m_hi, max_c_m);
        next
    }

    /// [`Self::projected`] in place.
    pub fn project(&mut self, m_lo: T, m_hi: T, max_c_m: T) {
        self.bounds = Some((m_lo, m_hi, max_c_m));
    }

    /// The mass and inertia entries of [`Self::std_devs`] (kg, kg·m²), the same numbers
    /// (bit for bit) without the rest: only the 4×4 payload block of the reported
    /// covariance enters them (the other gradient entries are zero).
    pub fn payload_std_devs(&self) -> (T, T) {
        let f = self.reported_scale();
        let [c0, c1, c2, c3, ..] = &self.cov.data.0;
        let th = self.payload_reported();
        let m = th.x.max(T::from_subset(&1.0e-3));
        let (mcx, mcy) = (th.y, th.z);
        let m2 = m * m;
        let two = T::from_subset(&2.0);
        let g = [
            (mcx * mcx + mcy * mcy) / m2,
            -two * mcx / m,
            -two * mcy / m,
            T::one(),
        ];
        // (σ²P g)_i for i < 4 in the product's order (column by column), then gᵀ(σ²P g).
        let mut y = [T::zero(); 4];
        for (k, (col, gk)) in [c0, c1, c2, c3].into_iter().zip(g).enumerate() {
            for (yi, c) in y.iter_mut().zip(col) {
                let t = *c * f * gk;
                *yi = if k == 0 { t } else { *yi + t };
            }
        }
        let [g0, g1, g2, g3] = g;
        let [y0, y1, y2, y3] = y;
        let var_i = g0 * y0 + g1 * y1 + g2 * y2 + g3 * y3;
        let mass = c0
            .first()
            .map_or(T::zero(), |p| (*p * f).max(T::zero()).sqrt());
        (mass, var_i.max(T::zero()).sqrt())
    }

    /// The payload `(m, m c_x, m c_y, I_P)` as reported: projected onto the bounds of the
    /// last [`Self::projected`] call, if any.
    fn payload_reported(&self) -> Vector4<T> {
        let th = self.payload();
        let Some((m_lo, m_hi, max_c_m)) = self.bounds else {
            return th;
        };
        let m = th.x.max(m_lo).min(m_hi);
        let mc = Vector2::new(th.y, th.z);
        let c_norm = mc.norm() / m;
        let mc = if c_norm > max_c_m {
            mc * (max_c_m / c_norm)
        } else {
            mc
        };
        Vector4::new(m, mc.x, mc.y, th.w)
    }

    /// Estimated COM in world coordinates, m, for tip pose `x_t`.
    pub fn com_world(&self, x_t: &Vector3<T>) -> Vector2<T> {
        let e = self.estimate();
        Vector2::new(x_t.x, x_t.y) + rot2(x_t.z) * e.tip_to_com_obj
    }
}
