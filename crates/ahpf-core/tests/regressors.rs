//! Regressors (eqs. 35–40, `docs/regressors.md`) against independent computations.
//!
//! The implementation under test is evaluated in `T ∈ {f64, f32}`; every oracle runs in f64
//! and is written here without the crate: a planar recursive Newton–Euler for the arm
//! dynamics, an independent forward kinematics differentiated by fourth-order central
//! differences for `J_D`, and an SVD pseudo-inverse for `P = (J_oᵀ)⁺`. Errors are
//! `max |impl − oracle| / (1 + max |oracle|)`; each test prints its maximum error
//! (`cargo test -- --nocapture`).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use ahpf_core::kinematics::DualArm;
use ahpf_core::regressors::{
    ARM_DYN_PARAMS, arm_dynamics_parameters, arm_dynamics_regressor, arm_mass_matrix,
    contact_regressor, internal_regressor, lambda_map, lumped_lengths, object_parameters,
    object_regressor,
};
use nalgebra::{Matrix3, RealField, SMatrix, SVector, Vector3, Vector6};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

#[macro_use]
mod common;
use common::{BASE_X, fd5, from64, run_prop, t, to64, v3, v6};

const G: f64 = 9.81;

// ---------------------------------------------------------------- helpers

/// `max |a − b| / (1 + max |b|)`, b the oracle.
fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

fn angles() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-PI..PI)
}
fn rates(r: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-r..r)
}
fn beta() -> impl Strategy<Value = f64> {
    prop::bool::ANY.prop_map(|b| if b { PI } else { 0.0 })
}

// ---------------------------------------------------------------- dynamics oracle

/// Physical parameters of one arm inside the p = 9 model: COM of link j on its axis at
/// distance `d_j` from joint j (any sign, any size), inertia `i_j` about the COM.
#[derive(Clone, Copy, Debug)]
struct Phys {
    l: [f64; 3],
    m: [f64; 3],
    d: [f64; 3],
    i: [f64; 3],
}

fn phys() -> impl Strategy<Value = Phys> {
    (
        prop::array::uniform3(0.1..0.6f64),
        prop::array::uniform3(0.2..5.0f64),
        prop::array::uniform3(-0.2..0.8f64),
        prop::array::uniform3(0.001..0.5f64),
    )
        .prop_map(|(l, m, d, i)| Phys { l, m, d, i })
}

/// θ_d of `docs/regressors.md#dynamics` from physical parameters (c_xj = d_j, c_yj = 0).
fn theta_d_of(p: &Phys) -> SVector<f64, 9> {
    let [l1, l2, _] = p.l;
    let [m1, m2, m3] = p.m;
    let [d1, d2, d3] = p.d;
    let [i1, i2, i3] = p.i;
    let z1 = i1 + m1 * d1 * d1 + (m2 + m3) * l1 * l1;
    let z2 = i2 + m2 * d2 * d2 + m3 * l2 * l2;
    let z3 = i3 + m3 * d3 * d3;
    let x1 = m1 * d1 + (m2 + m3) * l1;
    let x2 = m2 * d2 + m3 * l2;
    let x3 = m3 * d3;
    SVector::from([z1, z2, z3, l1 * x2, l1 * x3, l2 * x3, x1, x2, x3])
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Planar recursive Newton–Euler of a 3R arm in the vertical plane (gravity `g` along −y,
/// handled as an upward base acceleration): joint torques for `(q, q̇, q̈)`.
fn rne(beta: f64, p: &Phys, q: [f64; 3], qd: [f64; 3], qdd: [f64; 3], g: f64) -> Vector3<f64> {
    let mut phi = beta;
    let (mut w, mut wd) = (0.0, 0.0);
    let mut a_o = [0.0, g];
    let mut e = [[0.0; 2]; 3];
    let mut f_com = [[0.0; 2]; 3];
    let mut wdot = [0.0; 3];
    for j in 0..3 {
        phi += q[j];
        w += qd[j];
        wd += qdd[j];
        let ej = [phi.cos(), phi.sin()];
        let ep = [-ej[1], ej[0]];
        let a_c = [
            a_o[0] + wd * p.d[j] * ep[0] - w * w * p.d[j] * ej[0],
            a_o[1] + wd * p.d[j] * ep[1] - w * w * p.d[j] * ej[1],
        ];
        f_com[j] = [p.m[j] * a_c[0], p.m[j] * a_c[1]];
        a_o = [
            a_o[0] + wd * p.l[j] * ep[0] - w * w * p.l[j] * ej[0],
            a_o[1] + wd * p.l[j] * ep[1] - w * w * p.l[j] * ej[1],
        ];
        e[j] = ej;
        wdot[j] = wd;
    }
    let mut tau = [0.0; 3];
    let (mut f_next, mut n_next) = ([0.0; 2], 0.0);
    for j in (0..3).rev() {
        let r_c = [p.d[j] * e[j][0], p.d[j] * e[j][1]];
        let r_l = [p.l[j] * e[j][0], p.l[j] * e[j][1]];
        let n = p.i[j] * wdot[j] + cross(r_c, f_com[j]) + cross(r_l, f_next) + n_next;
        f_next = [f_com[j][0] + f_next[0], f_com[j][1] + f_next[1]];
        n_next = n;
        tau[j] = n;
    }
    Vector3::from(tau)
}

/// `M q̈_r + C(q, q̇) q̇_r + g(q)` by RNE: `RNE(q, 0, q̈_r)` plus the polarization
/// `¼[RNE_{g=0}(q, q̇+q̇_r, 0) − RNE_{g=0}(q, q̇−q̇_r, 0)]`.
fn slotine_li_rne(
    beta: f64,
    p: &Phys,
    q: [f64; 3],
    qd: [f64; 3],
    qd_r: [f64; 3],
    qdd_r: [f64; 3],
) -> Vector3<f64> {
    let plus: [f64; 3] = std::array::from_fn(|k| qd[k] + qd_r[k]);
    let minus: [f64; 3] = std::array::from_fn(|k| qd[k] - qd_r[k]);
    rne(beta, p, q, [0.0; 3], qdd_r, G)
        + 0.25 * (rne(beta, p, q, plus, [0.0; 3], 0.0) - rne(beta, p, q, minus, [0.0; 3], 0.0))
}

/// RNE mass matrix, column k = `RNE_{g=0}(q, 0, e_k)`.
fn mass_rne(beta: f64, p: &Phys, q: [f64; 3]) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        m.set_column(k, &rne(beta, p, q, [0.0; 3], e, 0.0));
    }
    m
}

// ---------------------------------------------------------------- dynamics checks

/// eq. 35 / `docs/regressors.md#dynamics`: `Y_d θ_d = M q̈_r + C q̇_r + g` against the RNE oracle,
/// random states and random physical parameters inside the p = 9 model, β ∈ {0, π}.
fn check_yd_vs_rne<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        beta(),
        phys(),
        angles(),
        rates(3.0),
        rates(3.0),
        rates(10.0),
    );
    run_prop(name, 512, tol, strat, |(b, p, q, qd, qd_r, qdd_r)| {
        let y = arm_dynamics_regressor(
            t::<T>(b),
            &v3::<T>(q),
            &v3::<T>(qd),
            &v3::<T>(qd_r),
            &v3::<T>(qdd_r),
            t::<T>(G),
        );
        let got = to64(&(y * from64::<T, 9, 1>(&theta_d_of(&p))));
        rel_err(&got, &slotine_li_rne(b, &p, q, qd, qd_r, qdd_r))
    });
}
both!(
    yd_times_theta_d_equals_rne_slotine_li_torque,
    check_yd_vs_rne,
    1e-12,
    3e-5
);

/// `arm_mass_matrix(θ_d, q)` equals the RNE mass matrix for random physical parameters.
fn check_mass_matrix_vs_rne<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 256, tol, (beta(), phys(), angles()), |(b, p, q)| {
        let got = to64(&arm_mass_matrix(
            &from64::<T, 9, 1>(&theta_d_of(&p)),
            &v3::<T>(q),
        ));
        rel_err(&got, &mass_rne(b, &p, q))
    });
}
both!(
    mass_matrix_from_theta_d_equals_rne_mass_matrix,
    check_mass_matrix_vs_rne,
    1e-13,
    1e-5
);

/// Property 2 (skew symmetry): `Ṁ − 2C` is skew, with `Ṁ` the central FD of
/// `arm_mass_matrix` (f64) along `q̇` and `C` read column-wise off `Y_d(q, q̇, e_i, 0, g = 0) θ_d`.
fn check_skew<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (beta(), phys(), angles(), rates(3.0));
    run_prop(name, 256, tol, strat, |(b, p, q, qd)| {
        let th = theta_d_of(&p);
        let q0 = Vector3::from(q);
        let qd0 = Vector3::from(qd);
        let m_dot = fd5(1e-4, |h| arm_mass_matrix(&th, &(q0 + qd0 * h)));
        let th_t = from64::<T, 9, 1>(&th);
        let mut c = Matrix3::zeros();
        for i in 0..3 {
            let mut e = [0.0; 3];
            e[i] = 1.0;
            let y = arm_dynamics_regressor(
                t::<T>(b),
                &v3::<T>(q),
                &v3::<T>(qd),
                &v3::<T>(e),
                &Vector3::zeros(),
                T::zero(),
            );
            c.set_column(i, &to64(&(y * th_t)));
        }
        let s = m_dot - 2.0 * c;
        (s + s.transpose()).amax() / (1.0 + m_dot.amax().max(c.amax()))
    });
}
both!(mdot_minus_2c_is_skew_symmetric, check_skew, 1e-9, 2e-5);

/// `arm_dynamics_parameters` is θ_d of mid-length COMs with `I = m l²/12`, and reproduces the
/// values printed in `docs/regressors.md#dynamics` for the paper's arms.
fn check_dyn_params<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let paper = to64(&arm_dynamics_parameters(
        &v3::<T>([0.400, 0.285, 0.220]),
        &v3::<T>([2.0, 1.5, 1.0]),
    ));
    let table = SVector::<f64, 9>::from([
        0.506667, 0.121837, 0.016133, 0.199500, 0.044000, 0.031350, 1.400000, 0.498750, 0.110000,
    ]);
    let e_table = (paper - table).amax();
    eprintln!("{name}: docs/regressors.md table max error {e_table:.3e}");
    assert!(e_table <= 6e-7, "{paper:?}");
    let strat = (
        prop::array::uniform3(0.1..0.6f64),
        prop::array::uniform3(0.2..5.0f64),
    );
    run_prop(name, 256, tol, strat, |(l, m)| {
        let p = Phys {
            l,
            m,
            d: [l[0] / 2.0, l[1] / 2.0, l[2] / 2.0],
            i: std::array::from_fn(|j| m[j] * l[j] * l[j] / 12.0),
        };
        rel_err(
            &to64(&arm_dynamics_parameters(&v3::<T>(l), &v3::<T>(m))),
            &theta_d_of(&p),
        )
    });
}
both!(
    dynamics_parameters_are_theta_d_of_uniform_links,
    check_dyn_params,
    1e-14,
    1e-5
);

/// Minimality (`docs/regressors.md#dynamics`): the stacked `Y_d` over 200 random states has rank 9, and
/// θ_d over random physical parameters spans ℝ⁹ (SVD of the 9×9 Gram matrices).
fn check_rank<T: RealField + Copy + Into<f64>>(name: &str, _tol: f64) {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strat = (beta(), angles(), rates(3.0), rates(3.0), rates(10.0));
    let mut gram = SMatrix::<f64, ARM_DYN_PARAMS, ARM_DYN_PARAMS>::zeros();
    for _ in 0..200 {
        let (b, q, qd, qd_r, qdd_r) = strat.new_tree(&mut runner).unwrap().current();
        let y = to64(&arm_dynamics_regressor(
            t::<T>(b),
            &v3::<T>(q),
            &v3::<T>(qd),
            &v3::<T>(qd_r),
            &v3::<T>(qdd_r),
            t::<T>(G),
        ));
        gram += y.transpose() * y;
    }
    let sv = gram.singular_values();
    // Singular values of the Gram matrix are the squares of those of the stacked Y_d.
    let ratio_y = (sv.min() / sv.max()).sqrt();
    let mut gram_th = SMatrix::<f64, 9, 9>::zeros();
    let pstrat = phys();
    for _ in 0..200 {
        let p = pstrat.new_tree(&mut runner).unwrap().current();
        let th = theta_d_of(&p);
        gram_th += th * th.transpose();
    }
    let sv_th = gram_th.singular_values();
    let ratio_th = (sv_th.min() / sv_th.max()).sqrt();
    eprintln!("{name}: σ_min/σ_max of stacked Y_d {ratio_y:.3e}, of stacked θ_d {ratio_th:.3e}");
    assert!(ratio_y > 1e-3, "stacked Y_d rank-deficient: {sv:?}");
    assert!(ratio_th > 1e-4, "θ_d does not span R^9: {sv_th:?}");
}
both!(
    stacked_yd_has_full_rank_9_and_theta_d_spans_r9,
    check_rank,
    0.0,
    0.0
);

// ---------------------------------------------------------------- object-term oracle

const BASES: [(f64, f64); 2] = [(BASE_X, 0.0), (-BASE_X, PI)];

/// Independent FK of arm i (position and heading).
fn fk_ref(i: usize, l: [f64; 3], q: [f64; 3]) -> Vector3<f64> {
    let (px, beta) = BASES[i];
    let mut phi = beta;
    let (mut x, mut y) = (px, 0.0);
    for j in 0..3 {
        phi += q[j];
        x += l[j] * phi.cos();
        y += l[j] * phi.sin();
    }
    Vector3::new(x, y, phi)
}

fn split(a: [f64; 6]) -> ([f64; 3], [f64; 3]) {
    ([a[0], a[1], a[2]], [a[3], a[4], a[5]])
}

/// `J_D = blockdiag(J₁, J₂)` by fourth-order central differences of `fk_ref`.
fn jd_fd(l: [f64; 6], q: [f64; 6]) -> SMatrix<f64, 6, 6> {
    let mut jd = SMatrix::<f64, 6, 6>::zeros();
    let (l1, l2) = split(l);
    let (q1, q2) = split(q);
    for (i, (li, qi)) in [(l1, q1), (l2, q2)].into_iter().enumerate() {
        for k in 0..3 {
            let col = fd5(1e-3, |h| {
                let mut qq = qi;
                qq[k] += h;
                fk_ref(i, li, qq)
            });
            jd.fixed_view_mut::<3, 1>(3 * i, 3 * i + k).copy_from(&col);
        }
    }
    jd
}

/// `J_oi = [[1, 0, −r_y], [0, 1, r_x], [0, 0, 1]]` (`docs/system.md#geometry`).
fn j_oi(r: [f64; 2]) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -r[1], 0.0, 1.0, r[0], 0.0, 0.0, 1.0)
}

/// `P = (J_oᵀ)⁺` by the SVD pseudo-inverse of `J_oᵀ`, `J_o = [J_o1; J_o2]`.
fn p_of(r1: [f64; 2], r2: [f64; 2]) -> SMatrix<f64, 6, 3> {
    let mut jo = SMatrix::<f64, 6, 3>::zeros();
    jo.fixed_view_mut::<3, 3>(0, 0).copy_from(&j_oi(r1));
    jo.fixed_view_mut::<3, 3>(3, 0).copy_from(&j_oi(r2));
    jo.transpose().pseudo_inverse(1e-12).unwrap()
}

fn vec2() -> impl Strategy<Value = [f64; 2]> {
    prop::array::uniform2(-0.3..0.3f64)
}

/// Random dual-arm configuration: six lengths and six joints.
fn config() -> impl Strategy<Value = ([f64; 6], [f64; 6])> {
    (
        prop::array::uniform6(0.1..0.6f64),
        prop::array::uniform6(-PI..PI),
    )
}

// ---------------------------------------------------------------- object-term checks

/// `docs/regressors.md#object-terms`: `J_Dᵀ v = Λ(q_D, v) ϑ` for random `v`, J_D by FD of the FK.
fn check_lambda<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (config(), prop::array::uniform6(-30.0..30.0f64));
    run_prop(name, 256, tol, strat, |((l, q), v)| {
        let arm = DualArm::<T>::paper();
        let lam = lambda_map(&arm, &v6::<T>(q), &v6::<T>(v));
        let got = to64(&(lam * lumped_lengths(&v6::<T>(l))));
        rel_err(&got, &(jd_fd(l, q).transpose() * Vector6::from(v)))
    });
}
both!(
    lambda_times_lumped_lengths_equals_jd_transpose_v,
    check_lambda,
    1e-10,
    1e-5
);

/// eq. 38: `Y_Jod θ_Jod = J_Dᵀ P (M_o ẍ_or + g_o)`, `M_o = diag(m_o, m_o, I_o)`,
/// `g_o = (0, m_o g, 0)`, P the SVD pseudo-inverse of `J_oᵀ` from random COM→grasp vectors.
fn check_object<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        config(),
        (vec2(), vec2()),
        (0.2..3.0f64, 0.001..0.1f64),
        prop::array::uniform3(-5.0..5.0f64),
    );
    run_prop(
        name,
        256,
        tol,
        strat,
        |((l, q), (r1, r2), (m_o, i_o), xdd)| {
            let arm = DualArm::<T>::paper();
            let p = p_of(r1, r2);
            let y = object_regressor(&arm, &v6::<T>(q), &from64(&p), &v3::<T>(xdd), t::<T>(G));
            let th = object_parameters(&v6::<T>(l), t::<T>(m_o), t::<T>(i_o));
            let got = to64(&(y * th));
            let wrench = Vector3::new(m_o * xdd[0], m_o * xdd[1] + m_o * G, i_o * xdd[2]);
            rel_err(&got, &(jd_fd(l, q).transpose() * p * wrench))
        },
    );
}
both!(
    object_regressor_times_theta_jod_equals_jd_t_p_object_wrench,
    check_object,
    1e-10,
    1e-5
);

/// eq. 39: `Y_ft ϑ = J_Dᵀ P 𝓡⁻ᵀ J_tᵀ`, `𝓡 = [[1, 0, r_ty], [0, 1, −r_tx], [0, 0, 1]]`,
/// `J_t = (n_x, n_y, 0)` for a random unit normal.
fn check_contact<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (config(), (vec2(), vec2(), vec2()), -PI..PI);
    run_prop(name, 256, tol, strat, |((l, q), (r1, r2, rt), ang)| {
        let arm = DualArm::<T>::paper();
        let p = p_of(r1, r2);
        let r_cal = Matrix3::new(1.0, 0.0, rt[1], 0.0, 1.0, -rt[0], 0.0, 0.0, 1.0);
        let r_inv_t = r_cal.try_inverse().unwrap().transpose();
        let jt = Vector3::new(ang.cos(), ang.sin(), 0.0);
        let r = r_inv_t * jt;
        let y = contact_regressor(&arm, &v6::<T>(q), &from64(&p), &from64(&r));
        let got = to64(&(y * lumped_lengths(&v6::<T>(l))));
        rel_err(&got, &(jd_fd(l, q).transpose() * p * r))
    });
}
both!(
    contact_regressor_times_theta_ft_equals_jd_t_p_rinvt_jt,
    check_contact,
    1e-10,
    1e-5
);

/// eq. 40: `Y_fI ϑ = J_Dᵀ 𝓕ᵀ`, `𝓕ᵀ = (−u, 0, u, 0)/√2`, u the unit vector from EE2 to EE1;
/// the first column of `Y_fI` is exactly zero (no moment rows).
fn check_internal<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 256, tol, config(), |(l, q)| {
        let arm = DualArm::<T>::paper();
        let (l1, l2) = split(l);
        let (q1, q2) = split(q);
        let d = fk_ref(0, l1, q1) - fk_ref(1, l2, q2);
        let n = d.xy().norm();
        let (ux, uy) = (d.x / n, d.y / n);
        let f_t = Vector6::new(-ux, -uy, 0.0, ux, uy, 0.0) * FRAC_1_SQRT_2;
        let y = internal_regressor(&arm, &v6::<T>(q), &from64(&f_t));
        let col0 = to64(&y.column(0).into_owned()).amax();
        let got = to64(&(y * lumped_lengths(&v6::<T>(l))));
        let e = rel_err(&got, &(jd_fd(l, q).transpose() * f_t));
        if col0 == 0.0 { e } else { f64::INFINITY }
    });
}
both!(
    internal_regressor_times_theta_fi_equals_jd_t_squeeze_and_col0_is_zero,
    check_internal,
    1e-10,
    1e-5
);

/// Layout of `ϑ = (1, l₁₁, …, l₂₃)` and `θ_Jod = (m_o ϑ; I_o ϑ)`.
fn check_param_layout<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let l = [0.4, 0.285, 0.22, 0.41, 0.29, 0.23];
    let th = to64(&lumped_lengths(&v6::<T>(l)));
    let want = SVector::<f64, 7>::from([1.0, l[0], l[1], l[2], l[3], l[4], l[5]]);
    let tj = to64(&object_parameters(&v6::<T>(l), t::<T>(1.5), t::<T>(0.02)));
    let mut want_j = SVector::<f64, 14>::zeros();
    want_j.fixed_rows_mut::<7>(0).copy_from(&(want * 1.5));
    want_j.fixed_rows_mut::<7>(7).copy_from(&(want * 0.02));
    let err = rel_err(&th, &want).max(rel_err(&tj, &want_j));
    eprintln!("{name}: max error {err:.3e}");
    assert!(err <= tol);
}
both!(
    lumped_lengths_and_object_parameters_have_the_documented_layout,
    check_param_layout,
    1e-15,
    1e-7
);

// ------------------------------------------------- compact products vs the dense matrices

mod compact {
    use ahpf_core::regressors::{ArmRegressor, LambdaMap, ObjectRegressor};
    use nalgebra::{SVector, Vector3, Vector6};
    use proptest::prelude::*;

    fn entries<const N: usize>() -> impl Strategy<Value = [f64; N]> {
        prop::array::uniform(-1e3f64..1e3)
    }
    fn lambda() -> impl Strategy<Value = LambdaMap<f64>> {
        (entries::<2>(), entries::<3>(), entries::<3>())
            .prop_map(|(h, p1, p2)| LambdaMap { h, p: [p1, p2] })
    }

    /// `|compact − dense| ≤ 16 ε (|M| |x|)` entry by entry: a sum of at most 14 products in
    /// any order is within `14 ε` of the exact `Mx` relative to `|M||x|`, so two orders are
    /// within twice that. Returns the largest error in units of that bound.
    fn rounding<const R: usize, const C: usize>(
        compact: &SVector<f64, R>,
        m: &nalgebra::SMatrix<f64, R, C>,
        x: &SVector<f64, C>,
    ) -> f64 {
        let dense = m * x;
        let scale = m.abs() * x.abs();
        (0..R)
            .map(|i| (compact[i] - dense[i]).abs() / (16.0 * f64::EPSILON * scale[i]).max(1e-300))
            .fold(0.0, f64::max)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        // The compact products factorise over the structure (shared rows and columns), so
        // they sum in another order than the dense products: equal to rounding.
        #[test]
        fn lambda_products_equal_dense(l in lambda(), th in entries::<7>(), s in entries::<6>()) {
            let th = SVector::<f64, 7>::from(th);
            let s = Vector6::from(s);
            prop_assert!(rounding(&l.mul(&th), &l.matrix(), &th) <= 1.0);
            prop_assert!(rounding(&l.tr_mul(&s), &l.matrix().transpose(), &s) <= 1.0);
        }

        #[test]
        fn object_products_equal_dense(
            m in lambda(), i in lambda(), th in entries::<14>(), s in entries::<6>()
        ) {
            let y = ObjectRegressor { mass: m, inertia: i };
            let th = SVector::<f64, 14>::from(th);
            let s = Vector6::from(s);
            prop_assert!(rounding(&y.mul(&th), &y.matrix(), &th) <= 1.0);
            prop_assert!(rounding(&y.tr_mul(&s), &y.matrix().transpose(), &s) <= 1.0);
        }

        #[test]
        fn arm_products_equal_dense(
            a in entries::<3>(), y4 in entries::<2>(), y5 in entries::<2>(), y6 in entries::<2>(),
            g in entries::<3>(), th in entries::<9>(), s in entries::<3>()
        ) {
            let y = ArmRegressor { a, y4, y5, y6, g };
            let th = SVector::<f64, 9>::from(th);
            let s = Vector3::from(s);
            prop_assert!(rounding(&y.mul(&th), &y.matrix(), &th) <= 1.0);
            prop_assert!(rounding(&y.tr_mul(&s), &y.matrix().transpose(), &s) <= 1.0);
        }
    }

    /// The tests above can fail: a product that drops or misplaces one term is far outside the
    /// rounding bound.
    #[test]
    fn a_misplaced_term_would_be_caught() {
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        let found = (0..200).all(|_| {
            let l = lambda().new_tree(&mut runner).map(|t| t.current());
            let s = entries::<6>().new_tree(&mut runner).map(|t| t.current());
            let (Ok(l), Ok(s)) = (l, s) else { return false };
            let s = Vector6::from(s);
            let mut wrong = l.tr_mul(&s);
            // `p₂` applied to `s₀` only (the `s₁` term dropped).
            wrong[2] = l.p[0][1] * s[0];
            rounding(&wrong, &l.matrix().transpose(), &s) > 1.0
        });
        assert!(found);
    }
    use proptest::strategy::ValueTree;
}
