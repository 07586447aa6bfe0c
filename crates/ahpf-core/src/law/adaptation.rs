//! The adaptation laws (paper eqs. 45–49), explicit Euler, each followed by the projection onto
//! its box bounds; which estimates the projection stopped is reported, so that "bounded" is
//! never true merely by construction.

use nalgebra::{Matrix3, RealField, SVector, Vector3, Vector6};

use crate::config::{Bounds, InitialEstimates, ParamBounds};
use crate::regressors::{ArmRegressor, LambdaMap, ObjectRegressor};

use super::Estimates;

/// Which estimates sit at a bound of their box after this step's projection (a component
/// whose bounds coincide, such as the frozen leading 1 of `θ_ft`, never counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AtBound {
    /// `θ̂_k` (eq. 49).
    pub theta_k: bool,
    /// `θ̂_d` per arm (eq. 45).
    pub theta_d: [bool; 2],
    /// `θ̂_Jod` (eq. 46).
    pub theta_jod: bool,
    /// `θ̂_ft` (eq. 47).
    pub theta_ft: bool,
    /// `θ̂_fI` (eq. 48).
    pub theta_fi: bool,
    /// The identified mass at its `[lo, hi]`.
    pub mass: bool,
    /// The identified tip→COM distance at its maximum.
    pub com: bool,
}

impl AtBound {
    /// Any estimate at a bound.
    pub fn any(&self) -> bool {
        self.theta_k
            || self.theta_d.iter().any(|b| *b)
            || self.theta_jod
            || self.theta_ft
            || self.theta_fi
            || self.mass
            || self.com
    }
}

/// Projects `v` onto `b`; `true` when a component ends on a bound with `lo < hi`.
pub fn project<T: RealField + Copy, const N: usize>(
    b: &Bounds<T, N>,
    v: &SVector<T, N>,
) -> (SVector<T, N>, bool) {
    let p = b.project(v);
    let at = p
        .iter()
        .zip(b.lo.iter().zip(b.hi.iter()))
        .any(|(x, (lo, hi))| lo < hi && (x <= lo || x >= hi));
    (p, at)
}

/// The signals the adaptation laws need at one step.
#[derive(Clone, Copy, Debug)]
pub struct AdaptationInput<'a, T: RealField + Copy> {
    /// Sliding variable `s` as used in the torque, rad/s.
    pub s: &'a Vector6<T>,
    /// `Y_d` per arm.
    pub y_d: &'a [ArmRegressor<T>; 2],
    /// `Y_Jod`.
    pub y_jod: &'a ObjectRegressor<T>,
    /// `Y_ft` and the contact force `λ_t` it multiplies; `None` where gated off.
    pub y_ft: Option<(&'a LambdaMap<T>, T)>,
    /// `Y_fI` and the scalar it multiplies (`λ_I` in the paper; 1 when `Y_fI` was built from the
    /// whole internal wrench `Eλ_I`).
    pub y_fi: (&'a LambdaMap<T>, T),
    /// `Y_k` per arm (eq. 2).
    pub y_k: &'a [Matrix3<T>; 2],
    /// `(𝓡⁻¹J_o†)ᵀ K (x̃̇_t + αx̃_t)` split per arm (eq. 49 with the derivative, design note §3).
    pub kin_error: &'a [Vector3<T>; 2],
    /// Centre of the `θ̂_Jod` leakage (the identified payload), if any.
    pub jod_centre: Option<SVector<T, 14>>,
}

/// Adaptation gains and the step.
#[derive(Clone, Copy, Debug)]
pub struct AdaptationGains<T> {
    /// `L_d`, `L_Jod`, `L_ft`, `L_fI`, `L_k`.
    pub l: [T; 5],
    /// σ-leakage towards the initial values, 1/s.
    pub sigma: T,
    /// Leakage of `θ̂_Jod` towards `jod_centre`, 1/s.
    pub sigma_jod: T,
    /// Step, s.
    pub dt_s: T,
}

/// One Euler step of eqs. 45–49 with projection:
///
/// - (45) `θ̂̇_d = L_d Y_dᵀ s`, (46) `θ̂̇_Jod = L_Jod Y_Jodᵀ s`, (47) `θ̂̇_ft = −L_ft Y_ftᵀ s λ_t`,
///   (48) `θ̂̇_fI = L_fI Y_fIᵀ s λ_I`, (49) `θ̂̇_k = −2 L_k Y_kᵀ (𝓡⁻¹J_o†)ᵀ K(x̃̇_t + αx̃_t)`,
/// - each minus `σ(θ̂ − θ̂(0))` when leakage is on, and `θ̂_Jod` minus `σ_Jod(θ̂_Jod − θ_c)`
///   with `θ_c` the identified payload when given.
pub fn adapt<T: RealField + Copy>(
    est: &Estimates<T>,
    inp: &AdaptationInput<'_, T>,
    g: &AdaptationGains<T>,
    b: &ParamBounds<T>,
    i0: &InitialEstimates<T>,
) -> (Estimates<T>, AtBound) {
    let [l_d, l_jod, l_ft, l_fi, l_k] = g.l;
    let dt = g.dt_s;
    let leak = g.sigma * dt;
    let mut next = *est;
    let mut at = AtBound::default();
    let ss = super::split(inp.s);
    for a in 0..2 {
        if let (Some(th), Some(y), Some(sa), Some(bd), Some(th0), Some(flag)) = (
            next.theta_d.get_mut(a),
            inp.y_d.get(a),
            ss.get(a),
            b.theta_d.get(a),
            i0.theta_d.get(a),
            at.theta_d.get_mut(a),
        ) {
            let upd = y.tr_mul(sa) * (l_d * dt) - (*th - th0) * leak;
            let (p, f) = project(bd, &(*th + upd));
            *th = p;
            *flag = f;
        }
    }
    let s = inp.s;
    let mut upd = inp.y_jod.tr_mul(s) * (l_jod * dt) - (est.theta_jod - i0.theta_jod) * leak;
    if let Some(c) = &inp.jod_centre {
        upd -= (est.theta_jod - c) * (g.sigma_jod * dt);
    }
    (next.theta_jod, at.theta_jod) = project(&b.theta_jod, &(est.theta_jod + upd));
    if let Some((y, lam_t)) = inp.y_ft {
        let upd = -(y.tr_mul(s) * (l_ft * lam_t * dt)) - (est.theta_ft - i0.theta_ft) * leak;
        (next.theta_ft, at.theta_ft) = project(&b.theta_ft, &(est.theta_ft + upd));
    } else {
        at.theta_ft = project(&b.theta_ft, &est.theta_ft).1;
    }
    let (y_fi, lam_i) = inp.y_fi;
    let upd = y_fi.tr_mul(s) * (l_fi * lam_i * dt) - (est.theta_fi - i0.theta_fi) * leak;
    (next.theta_fi, at.theta_fi) = project(&b.theta_fi, &(est.theta_fi + upd));
    let two = T::one() + T::one();
    let [y_k1, y_k2] = inp.y_k;
    let [kv1, kv2] = inp.kin_error;
    let dk = super::join(&(y_k1.transpose() * kv1), &(y_k2.transpose() * kv2)) * (two * l_k * dt);
    (next.theta_k, at.theta_k) = project(
        &b.theta_k,
        &(est.theta_k - dk - (est.theta_k - i0.theta_k) * leak),
    );
    (next, at)
}
