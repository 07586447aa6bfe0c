//! Kinematics (eqs. 1–2, `docs/regressors.md#kinematics`) against independent computations.
//!
//! The implementation under test is evaluated in `T ∈ {f64, f32}`; every oracle (an
//! independent forward kinematics written here, fourth-order central finite differences) runs
//! in f64. Errors are measured as `max |impl − oracle| / (1 + max |oracle|)`. Each property
//! test prints its maximum error (`cargo test -- --nocapture`).

use std::f64::consts::PI;

use ahpf_core::kinematics::{
    ArmBase, DualArm, forward_kinematics, jacobian, jacobian_dot, kinematic_affine,
    kinematic_regressor, link_angles,
};
use nalgebra::{Matrix3, RealField, SMatrix, Vector2, Vector3};
use proptest::prelude::*;

#[macro_use]
mod common;
use common::{BASE_X, fd5, run_prop, t, to64, v3, v6};

// ---------------------------------------------------------------- helpers

/// `max |a − b| / (1 + max |b|)`, b the oracle.
fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

/// Independent planar forward kinematics (f64): tip of the chain `Σ l_j (cos φ_j, sin φ_j)`.
fn fk_ref(px: f64, py: f64, beta: f64, l: [f64; 3], q: [f64; 3]) -> Vector3<f64> {
    let mut phi = beta;
    let (mut x, mut y) = (px, py);
    for j in 0..3 {
        phi += q[j];
        x += l[j] * phi.cos();
        y += l[j] * phi.sin();
    }
    Vector3::new(x, y, phi)
}

/// Jacobian of `fk_ref` by `fd5`, column k along `e_k`.
fn jacobian_fd(beta: f64, l: [f64; 3], q: [f64; 3]) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    for k in 0..3 {
        let col = fd5(1e-3, |h| {
            let mut qq = q;
            qq[k] += h;
            fk_ref(0.0, 0.0, beta, l, qq)
        });
        j.set_column(k, &col);
    }
    j
}

fn angles() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-PI..PI)
}
fn rates() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-3.0..3.0f64)
}
fn lengths() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(0.1..0.6f64)
}
fn beta() -> impl Strategy<Value = f64> {
    prop::bool::ANY.prop_map(|b| if b { PI } else { 0.0 })
}

// ---------------------------------------------------------------- checks

/// `docs/system.md#parameters`: the paper's initial joints with the true lengths put EE1 at
/// (0.150, 0.59891, 150°) and EE2 at (−0.150, 0.59891, 30°).
fn check_fk_paper_initial_pose<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let arm = DualArm::<T>::paper();
    let theta_k = v6::<T>([0.400, 0.285, 0.220, 0.400, 0.285, 0.220]);
    let q = v6::<T>([PI / 3.0, PI / 2.0, 0.0, -PI / 3.0, -PI / 2.0, 0.0]);
    let [e1, e2] = arm.forward_kinematics(&theta_k, &q);
    let want1 = Vector3::new(0.150, 0.59891, 150f64.to_radians());
    let want2 = Vector3::new(-0.150, 0.59891, 30f64.to_radians());
    let err = (to64(&e1) - want1).amax().max((to64(&e2) - want2).amax());
    eprintln!("{name}: max error {err:.3e} (tolerance {tol:.0e})");
    assert!(err <= tol, "EE1 {e1:?}, EE2 {e2:?}");
}
both!(
    fk_of_paper_initial_joints_gives_the_paper_initial_poses,
    check_fk_paper_initial_pose,
    1e-5,
    1e-5
);

/// `forward_kinematics` equals the independent chain sum (with base offset), and
/// `link_angles` its partial angle sums.
fn check_fk_matches_reference<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        beta(),
        prop::array::uniform2(-1.0..1.0f64),
        lengths(),
        angles(),
    );
    run_prop(name, 256, tol, strat, |(b, p, l, q)| {
        let base = ArmBase {
            position: Vector2::new(t::<T>(p[0]), t(p[1])),
            beta: t::<T>(b),
        };
        let got = to64(&forward_kinematics(&base, &v3::<T>(l), &v3::<T>(q)));
        let want = fk_ref(p[0], p[1], b, l, q);
        let phi = to64(&link_angles(t::<T>(b), &v3::<T>(q)));
        let phi_want = Vector3::new(b + q[0], b + q[0] + q[1], b + q[0] + q[1] + q[2]);
        rel_err(&got, &want).max(rel_err(&phi, &phi_want))
    });
}
both!(
    fk_equals_independent_chain_sum,
    check_fk_matches_reference,
    1e-14,
    1e-5
);

/// eq. 1: `jacobian` equals the central finite-difference Jacobian of the forward kinematics.
fn check_jacobian_fd<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(
        name,
        256,
        tol,
        (beta(), lengths(), angles()),
        |(b, l, q)| {
            let got = to64(&jacobian(t::<T>(b), &v3::<T>(l), &v3::<T>(q)));
            rel_err(&got, &jacobian_fd(b, l, q))
        },
    );
}
both!(
    jacobian_equals_fd_of_forward_kinematics,
    check_jacobian_fd,
    1e-10,
    1e-5
);

/// `jacobian_dot` equals the central finite difference of `jacobian` along `q̇`
/// (`d/dt J(q + t q̇)` at t = 0; the f64 `jacobian` is proven by the test above).
fn check_jacobian_dot_fd<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(
        name,
        256,
        tol,
        (beta(), lengths(), angles(), rates()),
        |(b, l, q, qd)| {
            let got = to64(&jacobian_dot(
                t::<T>(b),
                &v3::<T>(l),
                &v3::<T>(q),
                &v3::<T>(qd),
            ));
            let q0 = Vector3::from(q);
            let qd0 = Vector3::from(qd);
            let want = fd5(1e-4, |h| jacobian(b, &Vector3::from(l), &(q0 + qd0 * h)));
            rel_err(&got, &want)
        },
    );
}
both!(
    jacobian_dot_equals_fd_of_jacobian_along_qd,
    check_jacobian_dot_fd,
    1e-10,
    1e-5
);

/// eq. 2 with the affine term: `Y_k(q, q̇) l + (0, 0, Σq̇) = J(q) q̇`, J the FD Jacobian of
/// the independent FK.
fn check_kinematic_regressor<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(
        name,
        256,
        tol,
        (beta(), lengths(), angles(), rates()),
        |(b, l, q, qd)| {
            let (bt, lt, qt, qdt) = (t::<T>(b), v3::<T>(l), v3::<T>(q), v3::<T>(qd));
            let got = to64(&(kinematic_regressor(bt, &qt, &qdt) * lt + kinematic_affine(&qdt)));
            // Exact identity against the (FD-proven) closed-form Jacobian in the same precision…
            let exact = to64(&(jacobian(bt, &lt, &qt) * qdt));
            // …and against the FD Jacobian of the independent FK.
            let fd = jacobian_fd(b, l, q) * Vector3::from(qd);
            (rel_err(&got, &exact) * 10.0).max(rel_err(&got, &fd))
        },
    );
}
both!(
    kinematic_regressor_times_lengths_plus_affine_equals_j_qd,
    check_kinematic_regressor,
    1e-10,
    2e-5
);

/// `DualArm`: the paper's bases, and each block of FK / J_D / Y_k,D is the single-arm map of
/// that arm's base, lengths and joints (arm 1 first).
fn check_dual_arm_blocks<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let arm = DualArm::<T>::paper();
    let [b1, b2] = arm.bases;
    let base_err = (to64(&b1.position) - Vector2::new(BASE_X, 0.0))
        .amax()
        .max((to64(&b2.position) - Vector2::new(-BASE_X, 0.0)).amax())
        .max(b1.beta.into().abs())
        .max((b2.beta.into() - PI).abs());
    assert!(base_err <= tol, "bases {:?}", arm.bases);
    let strat = (
        prop::array::uniform6(0.1..0.6f64),
        prop::array::uniform6(-PI..PI),
        prop::array::uniform6(-3.0..3.0f64),
    );
    run_prop(name, 128, tol, strat, |(l, q, qd)| {
        let (lt, qt, qdt) = (v6::<T>(l), v6::<T>(q), v6::<T>(qd));
        let [f1, f2] = arm.forward_kinematics(&lt, &qt);
        let [j1, j2] = arm.jacobian(&lt, &qt);
        let [y1, y2] = arm.kinematic_regressor(&qt, &qdt);
        let (l1, l2) = ([l[0], l[1], l[2]], [l[3], l[4], l[5]]);
        let (q1, q2) = ([q[0], q[1], q[2]], [q[3], q[4], q[5]]);
        let (qd1, qd2) = ([qd[0], qd[1], qd[2]], [qd[3], qd[4], qd[5]]);
        let mut err = rel_err(&to64(&f1), &fk_ref(BASE_X, 0.0, 0.0, l1, q1))
            .max(rel_err(&to64(&f2), &fk_ref(-BASE_X, 0.0, PI, l2, q2)));
        let bt = [t::<T>(0.0), T::pi()];
        for (i, (jj, yy, li, qi, qdi)) in [(j1, y1, l1, q1, qd1), (j2, y2, l2, q2, qd2)]
            .into_iter()
            .enumerate()
        {
            err = err
                .max(rel_err(
                    &to64(&jj),
                    &to64(&jacobian(bt[i], &v3::<T>(li), &v3::<T>(qi))),
                ))
                .max(rel_err(
                    &to64(&yy),
                    &to64(&kinematic_regressor(bt[i], &v3::<T>(qi), &v3::<T>(qdi))),
                ));
        }
        err
    });
}
both!(
    dual_arm_uses_paper_bases_and_its_blocks_are_the_single_arm_maps,
    check_dual_arm_blocks,
    1e-14,
    1e-5
);
