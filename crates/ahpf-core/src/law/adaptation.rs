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
    // `Bounds::project` element by element, over plain arrays (nalgebra's strided iterators
    // cost several times more here).
    let mut p = *v;
    let mut at = false;
    for ((x, lo), hi) in arr_mut(&mut p).iter_mut().zip(arr(&b.lo)).zip(arr(&b.hi)) {
        // Selects, not `max`/`min` (whose NaN rule costs several instructions per element and
        // would replace a NaN by `lo`): a NaN stays NaN and fails the step's finiteness test.
        let y = if *x < *lo { *lo } else { *x };
        *x = if y > *hi { *hi } else { y };
        // Bitwise, not short-circuit: no branches, so the loop vectorises.
        at |= (lo < hi) & ((*x <= *lo) | (*x >= *hi));
    }
    (p, at)
}

/// The elements of a static vector as an array.
#[inline]
fn arr<T, const N: usize>(v: &SVector<T, N>) -> &[T; N] {
    let [a] = &v.data.0;
    a
}

#[inline]
fn arr_mut<T, const N: usize>(v: &mut SVector<T, N>) -> &mut [T; N] {
    let [a] = &mut v.data.0;
    a
}

/// One explicit-Euler step of an adaptation law, projected: [`project`] of
/// `θ + (gain·grad − (θ − θ₀)·leak [− (θ − θ_c)·k_c])`, element by element in a single loop (the
/// operations of the vector expression, in its order).
#[inline]
fn euler_projected<T: RealField + Copy, const N: usize>(
    b: &Bounds<T, N>,
    th: &SVector<T, N>,
    grad: &SVector<T, N>,
    gain: T,
    th0: &SVector<T, N>,
    leak: T,
    centre: Option<(&SVector<T, N>, T)>,
) -> (SVector<T, N>, bool) {
    let mut v = *th;
    let it = arr_mut(&mut v).iter_mut().zip(arr(grad)).zip(arr(th0));
    match centre {
        None => {
            for ((x, g), t0) in it {
                *x = *x + (*g * gain - (*x - *t0) * leak);
            }
        }
        Some((c, kc)) => {
            for (((x, g), t0), c) in it.zip(arr(c)) {
                let mut upd = *g * gain - (*x - *t0) * leak;
                upd -= (*x - *c) * kc;
                *x += upd;
            }
        }
    }
    project(b, &v)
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
    /// `(𝓡⁻¹J_o†)ᵀ K (x̃̇_t + αx̃_t)` split per arm (eq. 49 with the derivative, `docs/system.md`, errata).
    pub kin_error: &'a [Vector3<T>; 2],
    /// Centre of the `θ̂_Jod` leakage (the identified payload), if any.
    pub jod_centre: Option<SVector<T, 14>>,
    /// Centre of each arm's `θ̂_d` leakage (the joint-torque fit's identified `θ_d`), if any.
    pub d_centre: Option<[SVector<T, 9>; 2]>,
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
    /// Leakage of `θ̂_d` towards `d_centre`, 1/s.
    pub sigma_d: T,
    /// Step, s.
    pub dt_s: T,
}

/// One Euler step of eqs. 45–49 with projection:
///
/// - (45) `θ̂̇_d = L_d Y_dᵀ s`, (46) `θ̂̇_Jod = L_Jod Y_Jodᵀ s`, (47) `θ̂̇_ft = −L_ft Y_ftᵀ s λ_t`,
///   (48) `θ̂̇_fI = L_fI Y_fIᵀ s λ_I`, (49) `θ̂̇_k = −2 L_k Y_kᵀ (𝓡⁻¹J_o†)ᵀ K(x̃̇_t + αx̃_t)`,
/// - each minus `σ(θ̂ − θ̂(0))` when leakage is on, `θ̂_Jod` minus `σ_Jod(θ̂_Jod − θ_c)`
///   with `θ_c` the identified payload when given, and each arm's `θ̂_d` minus
///   `σ_d(θ̂_d − θ_d,fit)` with `θ_d,fit` the joint-torque fit's when given.
pub fn adapt<T: RealField + Copy>(
    est: &Estimates<T>,
    inp: &AdaptationInput<'_, T>,
    g: &AdaptationGains<T>,
    b: &ParamBounds<T>,
    i0: &InitialEstimates<T>,
) -> (Estimates<T>, AtBound) {
    let mut next = *est;
    let at = adapt_into(est, &mut next, inp, g, b, i0);
    (next, at)
}

/// [`adapt`] into `next`: every estimate of `next` is written, from `est` (no copy of `est`
/// first; the law's step writes its spare estimates this way, so a failed step leaves the
/// committed ones untouched without saving them).
pub fn adapt_into<T: RealField + Copy>(
    est: &Estimates<T>,
    next: &mut Estimates<T>,
    inp: &AdaptationInput<'_, T>,
    g: &AdaptationGains<T>,
    b: &ParamBounds<T>,
    i0: &InitialEstimates<T>,
) -> AtBound {
    let [l_d, l_jod, l_ft, l_fi, l_k] = g.l;
    let dt = g.dt_s;
    let leak = g.sigma * dt;
    let mut at = AtBound::default();
    let ss = super::split(inp.s);
    for a in 0..2 {
        if let (Some(out), Some(th), Some(y), Some(sa), Some(bd), Some(th0), Some(flag)) = (
            next.theta_d.get_mut(a),
            est.theta_d.get(a),
            inp.y_d.get(a),
            ss.get(a),
            b.theta_d.get(a),
            i0.theta_d.get(a),
            at.theta_d.get_mut(a),
        ) {
            let centre = inp
                .d_centre
                .as_ref()
                .and_then(|c| c.get(a))
                .map(|c| (c, g.sigma_d * dt));
            (*out, *flag) = euler_projected(bd, th, &y.tr_mul(sa), l_d * dt, th0, leak, centre);
        }
    }
    let s = inp.s;
    let centre = inp.jod_centre.as_ref().map(|c| (c, g.sigma_jod * dt));
    (next.theta_jod, at.theta_jod) = euler_projected(
        &b.theta_jod,
        &est.theta_jod,
        &inp.y_jod.tr_mul(s),
        l_jod * dt,
        &i0.theta_jod,
        leak,
        centre,
    );
    if let Some((y, lam_t)) = inp.y_ft {
        // −(g·k) = g·(−k) exactly.
        (next.theta_ft, at.theta_ft) = euler_projected(
            &b.theta_ft,
            &est.theta_ft,
            &y.tr_mul(s),
            -(l_ft * lam_t * dt),
            &i0.theta_ft,
            leak,
            None,
        );
    } else {
        next.theta_ft = est.theta_ft;
        at.theta_ft = project(&b.theta_ft, &est.theta_ft).1;
    }
    let (y_fi, lam_i) = inp.y_fi;
    (next.theta_fi, at.theta_fi) = euler_projected(
        &b.theta_fi,
        &est.theta_fi,
        &y_fi.tr_mul(s),
        l_fi * lam_i * dt,
        &i0.theta_fi,
        leak,
        None,
    );
    let two = T::one() + T::one();
    let [y_k1, y_k2] = inp.y_k;
    let [kv1, kv2] = inp.kin_error;
    let dk = super::join(&(y_k1.transpose() * kv1), &(y_k2.transpose() * kv2)) * (two * l_k * dt);
    // θ_k − dk − (θ_k − θ_k(0))·leak, element by element.
    let mut v = est.theta_k;
    for ((x, d), t0) in arr_mut(&mut v)
        .iter_mut()
        .zip(arr(&dk))
        .zip(arr(&i0.theta_k))
    {
        *x = *x - *d - (*x - *t0) * leak;
    }
    (next.theta_k, at.theta_k) = project(&b.theta_k, &v);
    at
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `(p, at)` of the vector expressions the one-pass forms replace.
    fn reference(
        b: &Bounds<f64, 7>,
        th: &SVector<f64, 7>,
        grad: &SVector<f64, 7>,
        gain: f64,
        th0: &SVector<f64, 7>,
        leak: f64,
        centre: Option<(&SVector<f64, 7>, f64)>,
    ) -> (SVector<f64, 7>, bool) {
        let mut upd = grad * gain - (th - th0) * leak;
        if let Some((c, kc)) = centre {
            upd -= (th - c) * kc;
        }
        let p = b.project(&(th + upd));
        let at = p
            .iter()
            .zip(b.lo.iter().zip(b.hi.iter()))
            .any(|(x, (lo, hi))| lo < hi && (x <= lo || x >= hi));
        (p, at)
    }

    /// `σ_d` leaks each arm's `θ̂_d` towards its own `d_centre` by `σ_d·dt·(c − θ̂_d)` in one
    /// step (with `s = 0` no gradient acts, the box is far), and without a centre `θ̂_d` stays.
    #[test]
    #[allow(
        clippy::indexing_slicing,
        clippy::expect_used,
        clippy::needless_range_loop
    )]
    fn theta_d_leaks_towards_its_centre_per_arm() {
        use crate::config::{ConfigBuilder, Preset, Scheme};
        use crate::regressors::{
            arm_dynamics_regressors, internal_regressor_with, object_regressor_with,
        };
        let cfg = ConfigBuilder::<f64>::preset(Preset::FullWrench, Scheme::Ahpf)
            .build()
            .expect("config");
        let i0 = *cfg.initial();
        let est = Estimates {
            theta_k: i0.theta_k,
            theta_d: i0.theta_d,
            theta_jod: i0.theta_jod,
            theta_ft: i0.theta_ft,
            theta_fi: i0.theta_fi,
        };
        let q = Vector6::new(1.0, 1.6, -0.3, -1.0, -1.5, 0.2);
        let trig = cfg.arm().trig(&q);
        let z6 = Vector6::zeros();
        let y_d = arm_dynamics_regressors(&trig, &z6, &z6, &z6, 9.81);
        let y_jod =
            object_regressor_with(&trig, &nalgebra::SMatrix::zeros(), &Vector3::zeros(), 9.81);
        let y_fi = internal_regressor_with(&trig, &z6);
        let y_k = [Matrix3::zeros(); 2];
        let kin = [Vector3::zeros(); 2];
        let centre = [i0.theta_d[0] * 1.5, i0.theta_d[1] * 0.5];
        let inp = |d_centre| AdaptationInput {
            s: &z6,
            y_d: &y_d,
            y_jod: &y_jod,
            y_ft: None,
            y_fi: (&y_fi, 0.0),
            y_k: &y_k,
            kin_error: &kin,
            jod_centre: None,
            d_centre,
        };
        let g = AdaptationGains {
            l: [3.0, 10.0, 0.5, 1.2, 5.0],
            sigma: 0.0,
            sigma_jod: 0.0,
            sigma_d: 1.0,
            dt_s: 1e-3,
        };
        let (next, at) = adapt(&est, &inp(Some(centre)), &g, cfg.bounds(), &i0);
        assert!(!at.any());
        for a in 0..2 {
            let want = est.theta_d[a] + (centre[a] - est.theta_d[a]) * 1e-3;
            assert!((next.theta_d[a] - want).amax() < 1e-15, "arm {a}");
            assert!(
                (next.theta_d[a] - est.theta_d[a]).amax() > 1e-6,
                "arm {a} moved"
            );
        }
        let (still, _) = adapt(&est, &inp(None), &g, cfg.bounds(), &i0);
        assert_eq!(still.theta_d, est.theta_d);
    }

    fn v7() -> impl Strategy<Value = SVector<f64, 7>> {
        prop::array::uniform7(-2.0f64..2.0).prop_map(SVector::from)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        #[test]
        fn euler_projected_equals_the_vector_form(
            th in v7(), grad in v7(), th0 in v7(), c in v7(), lo in v7(), w in v7(),
            gain in -1.0f64..1.0, leak in 0.0f64..0.1, kc in 0.0f64..0.1, centred: bool,
        ) {
            // Some zero-width boxes (a frozen parameter) among the ordinary ones.
            let hi = lo + w.map(|x| if x < -1.5 { 0.0 } else { x.abs() });
            let b = Bounds { lo, hi };
            let centre = centred.then_some((&c, kc));
            prop_assert_eq!(
                euler_projected(&b, &th, &grad, gain, &th0, leak, centre),
                reference(&b, &th, &grad, gain, &th0, leak, centre)
            );
        }
    }
}
