//! The RLS's sample rows: the signals of one sample ([`RlsSample`]), the regressor rows and
//! measurements of the interval between two samples, and the excitation gate (module doc of
//! [`super`], "Model", "Signals", "Excitation gate").

use nalgebra::{Matrix2, RealField, Vector2, Vector3};

use crate::grasp::{cross2, perp, wrap_angle as wrap};

use super::{BiasFrame, RlsConfig, RlsEstimator, Rows};

/// One sample of the signals the RLS needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsSample<T: RealField + Copy> {
    /// Tip position (m) and object angle (rad): the tip pose from vision.
    pub x_t: Vector3<T>,
    /// Tip twist from vision (m/s, rad/s).
    pub xd_t: Vector3<T>,
    /// Grasp positions, m.
    pub p_e: [Vector2<T>; 2],
    /// Wrist wrenches on the object as measured (bias included) (N, N·m).
    pub f_e: [Vector3<T>; 2],
    /// Unit surface normal at the tip when a surface is present (then only the tangential and
    /// moment rows are used).
    pub normal: Option<Vector2<T>>,
}

impl<T: RealField + Copy> RlsEstimator<T> {
    /// The excitation gate (see [`RlsConfig::excitation_snr`]): updates the filtered
    /// acceleration and its running mean squares, and returns the factors (1 or 0) for the
    /// linear and the angular acceleration in the regressor.
    pub(super) fn excitation_gate(
        &mut self,
        cfg: &RlsConfig<T>,
        snr: T,
        acc: &Vector3<T>,
        dt: T,
    ) -> (T, T) {
        let one = T::one();
        let two = T::from_subset(&2.0);
        let k = dt / (cfg.filter_tau_s + dt);
        self.acc_filt += (acc - self.acc_filt) * k;
        let f = self.acc_filt;
        if !crate::all_finite(f.as_slice()) {
            self.acc_filt = Vector3::zeros();
            self.acc_ms = Vector2::zeros();
            return (T::zero(), T::zero());
        }
        let kw = dt / (cfg.scale_block_s + dt);
        let sq = Vector2::new(f.x * f.x + f.y * f.y, f.z * f.z);
        self.acc_ms += (sq - self.acc_ms) * kw;
        // Variance of the differenced white velocity noise σ_v after the filter:
        // 2 σ_v² k² / ((2 − k) dt²) per component.
        let sv = cfg.vision_velocity_noise;
        let floor = two * sv * sv * k * k / ((two - k) * dt * dt);
        let thr = snr * snr * floor;
        let on = |ms: T, comps: T| if ms > thr * comps { one } else { T::zero() };
        (on(self.acc_ms.x, two), on(self.acc_ms.y, one))
    }
}

/// The sample's regressor rows and measurements over the interval from `p` to `s` (module
/// doc, "Signals"), normalised by the noise levels: the three world rows in free space, or
/// the tangential and moment rows (third row zero) in contact. `acc` and `alpha` are the
/// (gated) accelerations at the interval's middle, `omega` the rate there.
#[allow(clippy::too_many_arguments)]
pub(super) fn sample_rows<T: RealField + Copy>(
    cfg: &RlsConfig<T>,
    p: &RlsSample<T>,
    s: &RlsSample<T>,
    acc: &Vector3<T>,
    omega: T,
    alpha: T,
    gravity: T,
    dt: T,
) -> (Rows<T>, Vector3<T>) {
    let half = T::from_subset(&0.5);
    let theta = s.x_t.z - wrap(s.x_t.z - p.x_t.z) * half;
    let a = Vector2::new(acc.x, acc.y + gravity); // a_P − g⃗
    let z = T::zero();
    let one = T::one();
    let two = T::from_subset(&2.0);
    let w2 = omega * omega;
    // Force rows: [a, (αS − ω²I) R, 0], with R = R(θ) = [[c, −s], [s, c]] expanded; one
    // `sin_cos` for every use of R(θ) below.
    let (sn, cs) = crate::trig::sin_cos(theta);
    let rot = Matrix2::new(cs, -sn, sn, cs);
    let b00 = -w2 * cs - alpha * sn;
    let b01 = w2 * sn - alpha * cs;
    let b10 = alpha * cs - w2 * sn;
    let b11 = -alpha * sn - w2 * cs;
    // Moment row: [0, (Rᵀ(a_y, −a_x))ᵀ, α].
    let mrow = rot.transpose() * Vector2::new(a.y, -a.x);
    // Bias columns: M b_i in the force rows, r_i × (M b_i) + τ_i in the moment row.
    let rm = match cfg.bias_frame {
        BiasFrame::World => Matrix2::identity(),
        BiasFrame::Wrist => rot,
    };
    // The tip→grasp vectors at the interval's middle.
    let tip_sum = Vector2::new(p.x_t.x + s.x_t.x, p.x_t.y + s.x_t.y);
    let [p1p, p2p] = p.p_e;
    let [p1c, p2c] = s.p_e;
    let (r1, r2) = ((p1p + p1c - tip_sum) * half, (p2p + p2c - tip_sum) * half);
    // r × (M b) = (−r_y, r_x) · (M b).
    let lever = |r: &Vector2<T>| -> Vector2<T> { rm.transpose() * Vector2::new(-r.y, r.x) };
    let (l1, l2) = (lever(&r1), lever(&r2));
    #[rustfmt::skip]
    let h = Rows::<T>::from_row_slice(&[
        a.x, b00, b01, z, rm.m11, rm.m12, z, rm.m11, rm.m12, z,
        a.y, b10, b11, z, rm.m21, rm.m22, z, rm.m21, rm.m22, z,
        z, mrow.x, mrow.y, alpha, l1.x, l1.y, one, l2.x, l2.y, one,
    ]);
    let (yp, yc) = (measured(p), measured(s));
    // The wrench at the interval's middle: the mean of its two ends for instantaneous
    // samples, weighted towards the newer one for samples delayed by `wrench_delay_s`.
    let delay = cfg.wrench_delay_s;
    let wn = (half + delay / dt).min(one);
    let mid = |a: T, b: T| {
        if delay > z {
            a * (one - wn) + b * wn
        } else {
            (a + b) * half
        }
    };
    let moment = mid(yp.z, yc.z);
    let (sf, sm) = (cfg.force_noise_n, cfg.moment_noise_nm);
    // Decorrelated moment row (GLS): the moment about the tip carries the lever-arm moment
    // of the wrist force noise, correlated with the force rows; removing its regression on
    // them leaves the moment about the grasp midpoint (free space) or its tangential
    // analogue (contact), with the residual variance below.
    let rbar = (r1 + r2) * half;
    let sw2 = sf * sf * half;
    let st2 = cfg.torque_noise_nm * cfg.torque_noise_nm;
    let (rows, ys) = match s.normal {
        Some(n) => {
            // Each sample's force on its own tangent: the normal force cancels exactly.
            let tc = perp(&n);
            let tp = p.normal.map_or(tc, |np| perp(&np));
            let y_t = mid(
                tp.dot(&Vector2::new(yp.x, yp.y)),
                tc.dot(&Vector2::new(yc.x, yc.y)),
            );
            let tm = (tp + tc) * half;
            let h_t = h.row(0) * tm.x + h.row(1) * tm.y;
            let (h_m, y_m, s_m) = if cfg.decorrelate_moment {
                let beta = cross2(&rbar, &tm);
                let var = st2 + sw2 * (r1.norm_squared() + r2.norm_squared() - beta * beta * two);
                (h.row(2) - h_t * beta, moment - y_t * beta, var.sqrt())
            } else {
                (h.row(2).into_owned(), moment, sm)
            };
            let mut rows = Rows::<T>::zeros();
            rows.set_row(0, &(h_t / sf));
            rows.set_row(1, &(h_m / s_m));
            (rows, Vector3::new(y_t / sf, y_m / s_m, z))
        }
        None => {
            let (fx, fy) = (mid(yp.x, yc.x), mid(yp.y, yc.y));
            let (h_m, y_m, s_m) = if cfg.decorrelate_moment {
                let var = st2 + sw2 * (r1 - r2).norm_squared() * half;
                (
                    h.row(2) - h.row(1) * rbar.x + h.row(0) * rbar.y,
                    moment - (rbar.x * fy - rbar.y * fx),
                    var.sqrt(),
                )
            } else {
                (h.row(2).into_owned(), moment, sm)
            };
            let mut rows = h / sf;
            rows.set_row(2, &(h_m / s_m));
            (rows, Vector3::new(fx / sf, fy / sf, y_m / s_m))
        }
    };
    (rows, ys)
}

/// The measured side of one sample: `(f₁ + f₂, τ₁ + τ₂ + r₁×f₁ + r₂×f₂)`, with `r_i` the
/// tip→grasp vectors (N, N, N·m).
fn measured<T: RealField + Copy>(s: &RlsSample<T>) -> Vector3<T> {
    let [f1, f2] = s.f_e;
    let p_t = Vector2::new(s.x_t.x, s.x_t.y);
    let moment = f1.z
        + f2.z
        + cross2(&(s.p_e[0] - p_t), &Vector2::new(f1.x, f1.y))
        + cross2(&(s.p_e[1] - p_t), &Vector2::new(f2.x, f2.y));
    Vector3::new(f1.x + f2.x, f1.y + f2.y, moment)
}
