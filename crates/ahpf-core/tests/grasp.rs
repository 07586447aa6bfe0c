//! Grasp geometry (eqs. 3–4, 12–13, `docs/system.md#geometry`) against independent computations.
//!
//! The implementation runs in `T ∈ {f64, f32}`; every oracle runs in f64: rigid-body twist
//! transfer written from positions alone, pseudo-inverses from the normal equations (LU),
//! fourth-order central differences of the geometry along a rigid rotation. Errors are
//! `max |impl − oracle| / (1 + max |oracle|)`; each test prints its maximum error.

#[macro_use]
mod common;

use ahpf_core::grasp::{
    GraspGeometry, grasp_matrix, null_space_projector, squeeze_direction, tip_wrench_at_com,
    uncontrolled_internal,
};
use common::*;
use nalgebra::{Matrix3, RealField, SMatrix, Vector2, Vector3, Vector6};
use proptest::prelude::*;

/// A random grasp: grasp points at least 5 cm apart, tip and COM estimate anywhere within
/// ±1 m, a tip twist and a grasp wrench.
#[derive(Clone, Copy, Debug)]
struct Case {
    p1: [f64; 2],
    p2: [f64; 2],
    pt: [f64; 2],
    xo: [f64; 2],
    twist: [f64; 3],
    wrench: [f64; 6],
}

fn cases() -> impl Strategy<Value = Case> {
    let p = || prop::array::uniform2(-1.0..1.0f64);
    (
        p(),
        (0.05..0.8f64, -std::f64::consts::PI..std::f64::consts::PI),
        p(),
        p(),
        prop::array::uniform3(-2.0..2.0f64),
        prop::array::uniform6(-50.0..50.0f64),
    )
        .prop_map(|(p1, (d, a), pt, xo, twist, wrench)| Case {
            p1,
            p2: [p1[0] + d * a.cos(), p1[1] + d * a.sin()],
            pt,
            xo,
            twist,
            wrench,
        })
}

/// The case as `T` sees it: every input rounded through `T`, so that the f64 oracle and the
/// implementation work on the same numbers.
fn rounded<T: RealField + Copy + Into<f64>>(c: &Case) -> Case {
    let r = |x: f64| -> f64 { t::<T>(x).into() };
    Case {
        p1: c.p1.map(r),
        p2: c.p2.map(r),
        pt: c.pt.map(r),
        xo: c.xo.map(r),
        twist: c.twist.map(r),
        wrench: c.wrench.map(r),
    }
}

fn geom<T: RealField + Copy>(c: &Case) -> GraspGeometry<T> {
    GraspGeometry::new(&v2(c.p1), &v2(c.p2), &v2(c.pt), &v2(c.xo)).expect("distinct grasps")
}

/// Left pseudo-inverse `(MᵀM)⁻¹Mᵀ` of a full-column-rank 6×3 matrix (LU inverse of the
/// Gram matrix; not nalgebra's Golub–Kahan SVD, which can return a wrong decomposition for
/// near-repeated singular values, dimforge/nalgebra#1172 — see `tests/pinv.rs`).
fn pinv_6x3(m: &SMatrix<f64, 6, 3>) -> SMatrix<f64, 3, 6> {
    (m.transpose() * m).try_inverse().expect("full column rank") * m.transpose()
}

fn pinv_3x6(m: &SMatrix<f64, 3, 6>) -> SMatrix<f64, 6, 3> {
    pinv_6x3(&m.transpose()).transpose()
}

/// Rigid-body twist of a point at `p` from the twist `(v, ω)` of a point at `o`:
/// `v_p = v + ω S (p − o)`, `ω_p = ω`.
fn transfer(tw: &Vector3<f64>, o: &Vector2<f64>, p: &Vector2<f64>) -> Vector3<f64> {
    let v = tw.xy() + perp(&(p - o)) * tw.z;
    Vector3::new(v.x, v.y, tw.z)
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

// ---------------------------------------------------------------- squeeze and projector

/// eq. 13 and C3: `J_oᵀ𝓕ᵀ = 0`, `𝓕𝓕ᵀ = 1`, `N𝓕ᵀ = 𝓕ᵀ`, `N² = N = Nᵀ`, `N J_o = 0`, and
/// `N = I − J_o J_o⁺` with an independent pseudo-inverse.
fn check_squeeze_and_projector<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 512, tol, cases(), |c| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let f = to64(&g.squeeze);
        let jo = to64(&g.j_o);
        let n = to64(&null_space_projector::<T>(&g.r[0], &g.r[1]));
        let n_ref = SMatrix::<f64, 6, 6>::identity() - jo * pinv_6x3(&jo);
        let z3 = Vector3::zeros();
        let z66 = SMatrix::<f64, 6, 6>::zeros();
        [
            rel_err(&(jo.transpose() * f), &z3),
            (f.norm_squared() - 1.0).abs(),
            rel_err(&(n * f), &f),
            rel_err(&(n * n - n), &z66),
            rel_err(&(n - n.transpose()), &z66),
            rel_err(&(n * jo), &SMatrix::<f64, 6, 3>::zeros()),
            rel_err(&n, &n_ref),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    });
}
both!(
    squeeze_is_unit_internal_and_fixed_by_symmetric_idempotent_projector,
    check_squeeze_and_projector,
    1e-13,
    1e-5
);

/// `J_o` is the rigid map COM twist → grasp twists (eq. 3) and `p = (J_oᵀ)⁺`.
fn check_grasp_matrix<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 512, tol, cases(), |c| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let (p1, p2, xo) = (
            Vector2::from(c.p1),
            Vector2::from(c.p2),
            Vector2::from(c.xo),
        );
        let tw = Vector3::from(c.twist);
        let want = stack(&transfer(&tw, &xo, &p1), &transfer(&tw, &xo, &p2));
        let jo = to64(&g.j_o);
        let r_err = rel_err(&to64(&g.r[0]), &(p1 - xo))
            .max(rel_err(&to64(&g.r[1]), &(p2 - xo)))
            .max(rel_err(&to64(&g.r[2]), &(Vector2::from(c.pt) - xo)));
        let free = to64(&grasp_matrix::<T>(&g.r[0], &g.r[1]));
        rel_err(&(jo * tw), &want)
            .max(rel_err(&jo, &free))
            .max(rel_err(&to64(&g.p), &pinv_3x6(&jo.transpose())))
            .max(r_err)
    });
}
both!(
    grasp_matrix_is_rigid_twist_map_and_p_is_pinv_of_its_transpose,
    check_grasp_matrix,
    1e-13,
    1e-5
);

/// `G = J_o𝓡` equals the rigid-body map tip twist → grasp twists written from the
/// positions alone, `v_i = v_t + ω S (p_i − p_t)`, whatever the COM estimate; `G = J_o·𝓡`
/// as matrices; `W G = I` and `W = G⁺`.
fn check_g_and_w<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 512, tol, cases(), |c| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let (p1, p2, pt) = (
            Vector2::from(c.p1),
            Vector2::from(c.p2),
            Vector2::from(c.pt),
        );
        let tw = Vector3::from(c.twist);
        let want = stack(&transfer(&tw, &pt, &p1), &transfer(&tw, &pt, &p2));
        let gm = to64(&g.g);
        let w = to64(&g.w);
        rel_err(&(gm * tw), &want)
            .max(rel_err(&gm, &(to64(&g.j_o) * to64(&g.tip_map))))
            .max(rel_err(&(w * gm), &Matrix3::identity()))
            .max(rel_err(&w, &pinv_6x3(&gm)))
    });
}
both!(
    g_is_rigid_tip_to_grasp_twist_map_and_w_is_its_left_inverse,
    check_g_and_w,
    1e-13,
    1e-5
);

/// eq. 4: `𝓡⁻¹ = J_ot` maps the COM twist to the tip twist (`v_t = v_o + ω S r_t`),
/// `𝓡 𝓡⁻¹ = 𝓡⁻¹ 𝓡 = I`, and the tip wrench reaches the COM as `(f, r_t × f)`.
fn check_tip_map<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 512, tol, cases(), |c| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let (pt, xo) = (Vector2::from(c.pt), Vector2::from(c.xo));
        let tw = Vector3::from(c.twist);
        let rm = to64(&g.tip_map);
        let rinv = to64(&g.tip_map_inv);
        let i3 = Matrix3::identity();
        let f = Vector2::new(c.wrench[0], c.wrench[1]);
        let jt = Vector3::new(f.x, f.y, 0.0);
        let at_com = to64(&tip_wrench_at_com(&g, &from64::<T, 3, 1>(&jt)));
        let at_com_ref = Vector3::new(f.x, f.y, cross(&(pt - xo), &f));
        rel_err(&(rinv * tw), &transfer(&tw, &xo, &pt))
            .max(rel_err(&(rm * rinv), &i3))
            .max(rel_err(&(rinv * rm), &i3))
            .max(rel_err(&at_com, &at_com_ref))
    });
}
both!(
    tip_map_inverts_tip_map_inv_and_transfers_com_twist_to_tip,
    check_tip_map,
    1e-13,
    1e-5
);

/// eq. 12: `F_E + F_I = F_e`, `J_oᵀF_I = 0`, `J_oᵀF_E = J_oᵀF_e`; the uncontrolled part
/// is internal and orthogonal to the squeeze.
fn check_decompose<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    run_prop(name, 512, tol, cases(), |c| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let fe = Vector6::from(c.wrench);
        let (fm, fi) = g.decompose(&from64(&fe));
        let (fm, fi) = (to64(&fm), to64(&fi));
        let jo = to64(&g.j_o);
        let other = to64(&uncontrolled_internal(&g, &from64(&fe)));
        let f = to64(&g.squeeze);
        // Errors relative to the wrench scale (50 N).
        let scale = 1.0 + fe.amax();
        [
            (fm + fi - fe).amax() / scale,
            (jo.transpose() * fi).amax() / scale,
            (jo.transpose() * (fm - fe)).amax() / scale,
            (jo.transpose() * other).amax() / scale,
            other.dot(&f).abs() / scale,
            rel_err(&(other + f * f.dot(&fi)), &fi),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    });
}
both!(
    decompose_splits_wrench_into_motion_and_internal_parts,
    check_decompose,
    1e-13,
    1e-5
);

/// eq. 13 sign: grippers pushing towards each other with `k` N each give `λ_I = √2 k > 0`,
/// pulling apart gives `−√2 k`; adding any wrench that moves the object
/// (`(J_oᵀ)⁺ w`) leaves `λ_I` unchanged.
fn check_internal_force_sign<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        cases(),
        0.5..100.0f64,
        prop::array::uniform3(-50.0..50.0f64),
    );
    run_prop(name, 512, tol, strat, |(c, k, w)| {
        let c = rounded::<T>(&c);
        let g = geom::<T>(&c);
        let (p1, p2) = (Vector2::from(c.p1), Vector2::from(c.p2));
        let toward2 = (p2 - p1).normalize() * k;
        let push = Vector6::new(toward2.x, toward2.y, 0.0, -toward2.x, -toward2.y, 0.0);
        let lam_push: f64 = g.internal_force(&from64(&push)).into();
        let lam_pull: f64 = g.internal_force(&from64(&(-push))).into();
        let moving = to64(&g.p) * Vector3::from(w);
        let lam_moving: f64 = g.internal_force(&from64(&(push + moving))).into();
        let want = std::f64::consts::SQRT_2 * k;
        assert!(lam_push > 0.0 && lam_pull < 0.0);
        let scale = 1.0 + want.max(moving.amax());
        ((lam_push - want).abs() / scale)
            .max((lam_pull + want).abs() / scale)
            .max((lam_moving - want).abs() / scale)
    });
}
both!(
    internal_force_is_positive_when_grippers_push_toward_each_other,
    check_internal_force_sign,
    1e-13,
    1e-5
);

/// `squeeze_direction` is `None` for coincident grasp points (and `GraspGeometry::new`).
#[test]
fn squeeze_direction_is_none_for_coincident_grasp_points() {
    let p = Vector2::new(0.1, 0.6);
    assert!(squeeze_direction::<f64>(&p, &p).is_none());
    assert!(GraspGeometry::<f64>::new(&p, &p, &Vector2::zeros(), &Vector2::zeros()).is_none());
    let pf = Vector2::new(0.1f32, 0.6);
    assert!(squeeze_direction::<f32>(&pf, &pf).is_none());
    // A millimetre apart is fine.
    assert!(squeeze_direction::<f32>(&pf, &(pf + Vector2::new(1e-3, 0.0))).is_some());
}

// ---------------------------------------------------------------- time derivatives

/// All four points (grasps, tip, COM estimate) moving rigidly: rotating at `ω` about an
/// arbitrary pivot while translating. The f64 geometry at `t` (its formulas are proven
/// above).
fn moved(c: &Case, pivot: &Vector2<f64>, vel: &Vector2<f64>, omega: f64, t: f64) -> Case {
    let r = rot(omega * t);
    let m = |p: [f64; 2]| {
        let q = pivot + vel * t + r * (Vector2::from(p) - pivot);
        [q.x, q.y]
    };
    Case {
        p1: m(c.p1),
        p2: m(c.p2),
        pt: m(c.pt),
        xo: m(c.xo),
        ..*c
    }
}

/// `g_dot`, `tip_map_dot`, `squeeze_dot` equal fourth-order central differences of `G`,
/// `𝓡`, `𝓕ᵀ` along a rigid motion.
fn check_derivatives<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        cases(),
        prop::array::uniform2(-1.0..1.0f64),
        prop::array::uniform2(-1.0..1.0f64),
        -5.0..5.0f64,
    );
    run_prop(name, 512, tol, strat, |(c, pivot, vel, omega)| {
        let c = rounded::<T>(&c);
        let omega: f64 = t::<T>(omega).into();
        let (pivot, vel) = (Vector2::from(pivot), Vector2::from(vel));
        let at = |h: f64| geom::<f64>(&moved(&c, &pivot, &vel, omega, h));
        let h = 1e-4;
        let gd_fd = fd5(h, |h| at(h).g);
        let rd_fd = fd5(h, |h| at(h).tip_map);
        let fd_fd = fd5(h, |h| at(h).squeeze);
        let g = geom::<T>(&c);
        let w = t::<T>(omega);
        rel_err(&to64(&g.g_dot(w)), &gd_fd)
            .max(rel_err(&to64(&g.tip_map_dot(w)), &rd_fd))
            .max(rel_err(&to64(&g.squeeze_dot(w)), &fd_fd))
    });
}
both!(
    g_dot_tip_map_dot_squeeze_dot_equal_finite_differences_of_rigid_rotation,
    check_derivatives,
    1e-9,
    1e-5
);

mod sparse_rates {
    use ahpf_core::grasp::GraspGeometry;
    use ahpf_core::law::internal::InternalBasis;
    use nalgebra::{Vector2, Vector3};
    use proptest::prelude::*;

    fn p2() -> impl Strategy<Value = Vector2<f64>> {
        prop::array::uniform2(-1.0f64..1.0).prop_map(Vector2::from)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        // The rate products skip only the structurally zero entries, in nalgebra's order: the
        // same numbers as the dense products (== treats ±0 alike).
        #[test]
        fn rate_products_equal_the_dense_ones(
            p1 in p2(), p2_ in p2(), pt in p2(), xo in p2(),
            x in prop::array::uniform3(-10.0f64..10.0), omega in -5.0f64..5.0, l in 0.1f64..2.0,
        ) {
            let x = Vector3::from(x);
            prop_assume!((p1 - p2_).norm() > 1e-3);
            let g = GraspGeometry::new(&p1, &p2_, &pt, &xo);
            prop_assume!(g.is_some());
            let Some(g) = g else { unreachable!() };
            prop_assert_eq!(g.g_dot_times(omega, &x), g.g_dot(omega) * x);
            prop_assert_eq!(g.tip_map_dot_times(omega, &x), g.tip_map_dot(omega) * x);
            let Some(b) = InternalBasis::new(&p1, &p2_, l) else { unreachable!() };
            prop_assert_eq!(b.apply_dot_times(omega, &x), b.apply_dot(omega) * x);
        }
    }
}
