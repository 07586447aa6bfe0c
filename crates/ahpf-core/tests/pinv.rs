//! The Gaussian-damped pseudoinverse (eq. 27, `docs/system.md#geometry`) against independent
//! computations.
//!
//! Oracles (f64): `try_inverse` and nalgebra's 3×3 SVD `pseudo_inverse` far from
//! singularity, and everywhere eq. 27 evaluated from a one-sided (Hestenes) Jacobi SVD
//! written here. nalgebra's 3×3 SVD (the implementation's) goes through the eigenvectors of
//! `JᵀJ`; the Jacobi SVD shares no code with it and keeps small singular values accurate.
//! nalgebra's general (Golub–Kahan) SVD is not used as an oracle: for near-repeated singular
//! values it can return a wrong decomposition (dimforge/nalgebra#1172; seen here on
//! `blockdiag(J, 10)` with σ₁ − σ₂ = 1e-5: `‖UΣVᵀ − A‖ = 0.3`).

#[macro_use]
mod common;

use std::f64::consts::PI;
use std::sync::mpsc;
use std::time::Duration;

use ahpf_core::kinematics::jacobian;
use ahpf_core::pinv::{
    Damping, PinvError, damped_pinv3, damped_pinv3_no_svd, damped_pinv3_svd, damped_pinv3_warm,
};
use common::*;
use nalgebra::{Matrix3, RealField, Rotation3, Vector3};
use proptest::prelude::*;

fn paper_damping<T: RealField + Copy>() -> Damping<T> {
    Damping {
        lambda_max: t(0.1),
        epsilon: t(0.05),
    }
}

/// `λ(σ)` of eq. 27 in f64.
fn lambda64(sigma: f64) -> f64 {
    0.1 * (-(sigma / 0.05).powi(2)).exp()
}

/// One-sided Jacobi SVD `A = U Σ Vᵀ` (columns of `A V` orthogonalised by plane rotations
/// until every pair is orthogonal to machine precision). Returns `(σ, U, V)`, σ unsorted;
/// a zero column of `A V` gets a zero `U` column.
fn jacobi_svd(a: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let mut w = *a;
    let mut v = Matrix3::identity();
    for _sweep in 0..100 {
        let mut off = 0.0f64;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let alpha = w.column(p).norm_squared();
            let beta = w.column(q).norm_squared();
            let gamma = w.column(p).dot(&w.column(q));
            if alpha == 0.0 || beta == 0.0 || gamma == 0.0 {
                continue;
            }
            off = off.max(gamma.abs() / (alpha * beta).sqrt());
            let zeta = (beta - alpha) / (2.0 * gamma);
            let tn = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
            let c = 1.0 / (1.0 + tn * tn).sqrt();
            let s = c * tn;
            for m in [&mut w, &mut v] {
                let (cp, cq) = (m.column(p).into_owned(), m.column(q).into_owned());
                m.set_column(p, &(cp * c - cq * s));
                m.set_column(q, &(cp * s + cq * c));
            }
        }
        if off < 1e-15 {
            break;
        }
    }
    let sigma = Vector3::from_fn(|i, _| w.column(i).norm());
    let mut u = Matrix3::zeros();
    for i in 0..3 {
        if sigma[i] > 0.0 {
            u.set_column(i, &(w.column(i) / sigma[i]));
        }
    }
    (sigma, u, v)
}

/// Eq. 27 from the Jacobi SVD: `Σ σ/(σ² + λ(σ)²) v uᵀ`.
fn eq27_ref(j: &Matrix3<f64>) -> Matrix3<f64> {
    let (sigma, u, v) = jacobi_svd(j);
    let mut out = Matrix3::zeros();
    for i in 0..3 {
        let s = sigma[i];
        out += v.column(i) * u.column(i).transpose() * (s / (s * s + lambda64(s).powi(2)));
    }
    out
}

/// Singular values of a 3×3 matrix, descending (Jacobi SVD).
fn singular_values_ref(j: &Matrix3<f64>) -> [f64; 3] {
    let mut s: [f64; 3] = jacobi_svd(j).0.into();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// `sup_σ σ/(σ² + λ(σ)²)`: the largest singular value eq. 27 can give, on a fine grid.
fn gain_sup() -> f64 {
    (1..=200_000)
        .map(|k| {
            let s = k as f64 * 1e-6;
            s / (s * s + lambda64(s).powi(2))
        })
        .fold(0.0, f64::max)
}

/// A random matrix `U diag(σ) Vᵀ` with `σ` in `[lo, hi]` and a random sign of the
/// determinant, rounded through `T` (the oracles see the rounded matrix).
fn matrices(lo: f64, hi: f64) -> impl Strategy<Value = Matrix3<f64>> {
    let rot = || prop::array::uniform3(-PI..PI);
    (rot(), rot(), prop::array::uniform3(lo..hi), prop::bool::ANY).prop_map(|(a, b, s, flip)| {
        let u = Rotation3::from_euler_angles(a[0], a[1], a[2]).into_inner();
        let v = Rotation3::from_euler_angles(b[0], b[1], b[2]).into_inner();
        let d = Matrix3::from_diagonal(&Vector3::new(if flip { -s[0] } else { s[0] }, s[1], s[2]));
        u * d * v.transpose()
    })
}

fn rounded<T: RealField + Copy + Into<f64>>(m: &Matrix3<f64>) -> (Matrix3<T>, Matrix3<f64>) {
    let mt: Matrix3<T> = from64(m);
    (mt, to64(&mt))
}

/// Random 3R arm Jacobians (eq. 1): lengths 0.1–0.6 m, any joints, either base angle.
fn arm_jacobians() -> impl Strategy<Value = Matrix3<f64>> {
    (
        prop::bool::ANY,
        prop::array::uniform3(0.1..0.6f64),
        prop::array::uniform3(-PI..PI),
    )
        .prop_map(|(b, l, q)| {
            jacobian(
                if b { PI } else { 0.0 },
                &Vector3::from(l),
                &Vector3::from(q),
            )
        })
}

// ---------------------------------------------------------------- far from singularity

/// Far from singularity (σ_min ≥ 0.25 ≫ ε = 0.05) both paths equal the inverse and the
/// Moore–Penrose pseudo-inverse: random matrices with σ ∈ [0.25, 3] and arm Jacobians
/// whose smallest singular value is at least 0.25.
fn check_equals_inverse<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let arms =
        arm_jacobians().prop_filter("near-singular arm", |j| singular_values_ref(j)[2] >= 0.25);
    let strat = prop_oneof![matrices(0.25, 3.0), arms];
    run_prop(name, 1024, tol, strat, |m| {
        let (mt, m64) = rounded::<T>(&m);
        let inv = m64.try_inverse().expect("invertible");
        let mp = m64.svd(true, true).pseudo_inverse(1e-12).expect("svd");
        let d = paper_damping::<T>();
        let fast = to64(&damped_pinv3(&mt, &d).expect("finite"));
        let svd = to64(&damped_pinv3_svd(&mt, &d).expect("finite"));
        rel_err(&fast, &inv)
            .max(rel_err(&svd, &inv))
            .max(rel_err(&fast, &mp))
            .max(rel_err(&svd, &mp))
    });
}
both!(
    damped_pinv_equals_inverse_and_moore_penrose_far_from_singularity,
    check_equals_inverse,
    1e-12,
    2e-5
);

/// Whether damping leaves `w(σ) = σ/(σ² + λ²)` equal to `1/σ` to rounding in `T`
/// (`λ(σ)² ≤ ε_T σ²`, the criterion `damped_pinv3` uses), evaluated in f64.
fn undamped_in<T: RealField + Copy>(sigma: f64) -> bool {
    let eps = if std::mem::size_of::<T>() == 4 {
        f64::from(f32::EPSILON)
    } else {
        f64::EPSILON
    };
    sigma > 0.0 && lambda64(sigma).powi(2) <= eps * sigma * sigma
}

/// The SVD-free path (`damped_pinv3_no_svd`: inverse, or inverse plus a rank-one correction
/// of the smallest singular value) equals the SVD form and eq. 27 from the independent SVD,
/// inside and outside the damped region, and falls back to the SVD only where it must. The
/// sample covers: σ₃ undamped, σ₃ damped (down to exactly 0) with σ₂ undamped, and two damped
/// singular values; each class is counted and must occur. Errors relative to `sup ‖J†‖`.
fn check_rank_one_path<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    // (undamped σ₃, rank-one path taken with σ₃ damped, SVD fallback)
    let counts = std::cell::Cell::new((0u32, 0u32, 0u32));
    let near = (matrices(0.3, 3.0), 0.0..0.25f64, 0u8..4).prop_map(|(m, s3, kind)| {
        let (mut sigma, u, v) = jacobi_svd(&m);
        let imin = sigma.imin();
        // Exactly 0, tiny (1e-12 to 1e-6), or anywhere in [0, 0.25].
        sigma[imin] = match kind {
            0 => 0.0,
            1 => 10f64.powf(-12.0 + 24.0 * s3),
            _ => s3,
        };
        u * Matrix3::from_diagonal(&sigma) * v.transpose()
    });
    let strat = prop_oneof![
        near,
        arm_jacobians(),
        matrices(0.0, 0.3),
        matrices(0.05, 3.0)
    ];
    let sup = gain_sup();
    run_prop(name, 4096, tol, strat, |m| {
        let (mt, m64) = rounded::<T>(&m);
        let d = paper_damping::<T>();
        let sv = singular_values_ref(&m64);
        let svd = to64(&damped_pinv3_svd(&mt, &d).expect("finite"));
        let full = to64(&damped_pinv3(&mt, &d).expect("finite"));
        let (a, b, c) = counts.get();
        match damped_pinv3_no_svd(&mt, &d) {
            Some(p) => {
                let p = to64(&p);
                // The public entry point returns exactly this.
                assert_eq!(p, full);
                counts.set(if undamped_in::<T>(sv[2]) {
                    (a + 1, b, c)
                } else {
                    (a, b + 1, c)
                });
                let want = eq27_ref(&m64);
                (p - svd).amax().max((p - want).amax()) / sup
            }
            None => {
                // Falls back only where σ₂ is damped too (or at the criterion's edge).
                assert!(!undamped_in::<T>(sv[1] * 0.95), "fell back with σ = {sv:?}");
                counts.set((a, b, c + 1));
                assert_eq!(svd, full);
                0.0
            }
        }
    });
    let (a, b, c) = counts.get();
    eprintln!("{name}: inverse {a}, rank-one correction {b}, SVD fallback {c}");
    assert!(a >= 400 && b >= 1000 && c >= 100, "{a} / {b} / {c}");
}
both!(
    rank_one_path_equals_svd_form_inside_and_outside_the_damped_region,
    check_rank_one_path,
    1e-12,
    5e-5
);

/// Newton warm-started from any hint (`damped_pinv3_warm`) gives the cold start's result to
/// rounding: hints from the previous control step (the `σ₃²` the warm routine returned for a
/// nearby Jacobian, above or below the new root), anywhere in `[0, 10]`, and garbage
/// (negative, `±∞`, NaN). The `σ₃²` it returns is the independent SVD's wherever the SVD-free
/// path ran with σ₃ damped.
fn check_warm_start<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let near = (matrices(0.3, 3.0), 0.0..0.25f64).prop_map(|(m, s3)| {
        let (mut sigma, u, v) = jacobi_svd(&m);
        let imin = sigma.imin();
        sigma[imin] = s3;
        u * Matrix3::from_diagonal(&sigma) * v.transpose()
    });
    let strat = (
        prop_oneof![near, arm_jacobians()],
        prop::array::uniform9(-1e-3..1e-3f64),
        0u8..5,
        0.0..10.0f64,
    );
    let sup = gain_sup();
    let warm_roots = std::cell::Cell::new(0u32);
    run_prop(name, 4096, tol, strat, |(m, dm, kind, any)| {
        let (mt, m64) = rounded::<T>(&m);
        let d = paper_damping::<T>();
        let cold = to64(&damped_pinv3(&mt, &d).expect("finite"));
        // The previous step's Jacobian: this one moved by up to 1e-3 per entry.
        let (prev, _) = rounded::<T>(&(m + Matrix3::from_iterator(dm)));
        let hint: T = match kind {
            0 => damped_pinv3_warm(&prev, &d, T::zero()).expect("finite").1,
            1 => t::<T>(any),
            2 => t::<T>(-any),
            3 => t::<T>(if any > 5.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }),
            _ => t::<T>(f64::NAN),
        };
        let (warm, mu) = damped_pinv3_warm(&mt, &d, hint).expect("finite");
        let warm = to64(&warm);
        let sv = singular_values_ref(&m64);
        let mut err = (warm - cold).amax() / sup;
        if damped_pinv3_no_svd(&mt, &d).is_some() && !undamped_in::<T>(sv[2]) {
            // σ₃² to the accuracy `c₁`'s rounding allows: relative to σ₁².
            let mu: f64 = mu.into();
            err = err.max((mu - sv[2] * sv[2]).abs() / (sv[0] * sv[0]));
            if kind == 0 {
                warm_roots.set(warm_roots.get() + 1);
            }
        }
        err
    });
    // The realistic case ran often enough to mean something.
    assert!(warm_roots.get() >= 300, "{}", warm_roots.get());
}
both!(
    warm_started_newton_equals_the_cold_start_for_any_hint,
    check_warm_start,
    1e-12,
    5e-5
);

/// Arm Jacobians as the elbow straightens, `q₂ = ±10⁻ᵏ` (k = 1…16) and exactly 0, for
/// several arms and poses: the SVD-free path is taken at every point (only σ₃ → 0) and equals
/// the SVD form and eq. 27 from the independent SVD.
fn check_q2_sweep<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let d = paper_damping::<T>();
    let sup = gain_sup();
    let mut worst = 0.0f64;
    let mut points = 0;
    for (lengths, base, q1, q3) in [
        ([0.400, 0.285, 0.220], 0.0, PI / 3.0, 0.0),
        ([0.400, 0.285, 0.220], PI, -PI / 3.0, 0.4),
        ([0.320, 0.228, 0.176], 0.0, -1.0, 0.7),
        ([0.5, 0.5, 0.1], PI, 2.0, -1.3),
    ] {
        let l = Vector3::<T>::new(t(lengths[0]), t(lengths[1]), t(lengths[2]));
        let mut q2s = vec![0.0];
        for k in 1..=16 {
            let x = 10f64.powi(-k);
            q2s.extend([x, -x, 3.0 * x]);
        }
        for q2 in q2s {
            let j = jacobian(t(base), &l, &Vector3::new(t(q1), t(q2), t(q3)));
            let j64 = to64(&j);
            let p = to64(&damped_pinv3_no_svd(&j, &d).expect("rank-one path at q₂ → 0"));
            let svd = to64(&damped_pinv3_svd(&j, &d).expect("finite"));
            let want = eq27_ref(&j64);
            worst = worst.max((p - svd).amax().max((p - want).amax()) / sup);
            points += 1;
        }
    }
    assert_eq!(points, 4 * 49);
    check_err(name, worst, tol);
}
both!(
    rank_one_path_through_straight_elbow_q2_to_zero,
    check_q2_sweep,
    1e-12,
    5e-5
);

/// Exactly rank-deficient matrices: rank 2 (integer matrices whose determinant is exactly 0
/// in floating point, random `U diag(σ₁, σ₂, 0) Vᵀ`), rank 1 and the zero matrix: `damped_pinv3`
/// equals eq. 27 from the independent SVD (σ = 0 contributes nothing).
fn check_rank_deficient<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let d = paper_damping::<T>();
    let sup = gain_sup();
    let exact = [
        Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0) * 0.25,
        Matrix3::new(0.5, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0, 0.5),
        Matrix3::new(-0.25, 0.5, 0.25, 1.0, 1.0, 2.0, 0.75, 1.5, 2.25),
        Matrix3::from_diagonal(&Vector3::new(2.0, 0.5, 0.0)),
        Matrix3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0),
        Matrix3::zeros(),
    ];
    let mut worst = 0.0f64;
    for m in exact {
        let (mt, m64) = rounded::<T>(&m);
        assert_eq!(m64, m, "exactly representable");
        let p = to64(&damped_pinv3(&mt, &d).expect("finite"));
        worst = worst.max((p - eq27_ref(&m64)).amax() / sup);
    }
    let rot = || prop::array::uniform3(-PI..PI);
    let strat = (rot(), rot(), 0.25..3.0f64, 0.25..3.0f64, prop::bool::ANY).prop_map(
        |(a, b, s1, s2, rank1)| {
            let u = Rotation3::from_euler_angles(a[0], a[1], a[2]).into_inner();
            let v = Rotation3::from_euler_angles(b[0], b[1], b[2]).into_inner();
            let s = Vector3::new(s1, if rank1 { 0.0 } else { s2 }, 0.0);
            u * Matrix3::from_diagonal(&s) * v.transpose()
        },
    );
    run_prop(name, 1024, tol, strat, |m| {
        let (mt, m64) = rounded::<T>(&m);
        let p = to64(&damped_pinv3(&mt, &d).expect("finite"));
        (p - eq27_ref(&m64)).amax() / sup
    });
    check_err(name, worst, tol);
}
both!(
    rank_deficient_matrices_match_eq27,
    check_rank_deficient,
    1e-12,
    5e-5
);

/// Scaled matrices `k·M`, `k` from 1e-8 to 1e6 (all singular values damped, some, or none):
/// `damped_pinv3` is as close to eq. 27 from the independent SVD (of the rounded matrix, in
/// f64) as the SVD form is, relative to the larger of `max |J†|` and 1. Both forms carry the
/// inverse's `κ·ε` error, unbounded here (κ reaches 1e6 at k = 1e6), so the bar is on the
/// excess over the SVD form's own error: `err(damped_pinv3) − 4·err(SVD form)`.
fn check_scaled<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let strat = (
        prop_oneof![matrices(0.0, 3.0), arm_jacobians()],
        prop::sample::select(vec![1e-8, 1e-4, 0.02, 0.1, 0.5, 2.0, 10.0, 1e3, 1e6]),
    );
    run_prop(name, 2048, tol, strat, |(m, k)| {
        let (mt, m64) = rounded::<T>(&(m * k));
        let d = paper_damping::<T>();
        let p = to64(&damped_pinv3(&mt, &d).expect("finite"));
        let svd = to64(&damped_pinv3_svd(&mt, &d).expect("finite"));
        let want = eq27_ref(&m64);
        let norm = want.amax().max(1.0);
        // Both forms carry the inverse's `κ·ε` rounding error, and κ is unbounded here (an arm
        // Jacobian with two nearly parallel columns scaled by 1e3 is undamped with κ ~ 1e5:
        // the forms then part by 3.5e-12 in f64, either one as far from the independent
        // reference). So the bar is on the excess of the fast form's error over the SVD form's
        // own, both against the independent reference: `err(damped_pinv3) − 4·err(SVD form)`.
        // (Regression pin: judged against the SVD form directly this failed ~10 % of runs in
        // f64, e.g. p−svd 7.4e-13 but p−ref 5.3e-12 with svd−ref 4.6e-12.)
        ((p - want).amax() - 4.0 * (svd - want).amax()) / norm
    });
}
both!(scaled_matrices_match_svd_form, check_scaled, 1e-12, 5e-5);

// ---------------------------------------------------------------- damped region

/// Everywhere, including at and near singularity (σ_min ∈ [0, 0.2]) and with repeated
/// singular values, both paths converge and equal eq. 27 evaluated from an independent SVD.
/// Errors relative to `sup ‖J†‖`.
fn check_equals_eq27<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    // Two singular values in [0.3, 3], the third in [0, 0.2] or exactly 0.
    let near = (matrices(0.3, 3.0), 0.0..0.2f64, prop::bool::ANY).prop_map(|(m, s3, exact)| {
        let (mut sigma, u, v) = jacobi_svd(&m);
        let imin = sigma.imin();
        sigma[imin] = if exact { 0.0 } else { s3 };
        u * Matrix3::from_diagonal(&sigma) * v.transpose()
    });
    // Repeated singular values (σ, σ, s) and (σ, s, s), and multiples of rotations.
    let rot = || prop::array::uniform3(-PI..PI);
    let repeated = (rot(), rot(), 0.0..3.0f64, 0.0..3.0f64, prop::bool::ANY).prop_map(
        |(a, b, x, y, pair_first)| {
            let u = Rotation3::from_euler_angles(a[0], a[1], a[2]).into_inner();
            let v = Rotation3::from_euler_angles(b[0], b[1], b[2]).into_inner();
            let sigma = if pair_first {
                Vector3::new(x, x, y)
            } else {
                Vector3::new(x, y, y)
            };
            u * Matrix3::from_diagonal(&sigma) * v.transpose()
        },
    );
    let strat = prop_oneof![near, repeated, arm_jacobians(), matrices(0.0, 0.3)];
    let sup = gain_sup();
    run_prop(name, 1024, tol, strat, |m| {
        let (mt, m64) = rounded::<T>(&m);
        let want = eq27_ref(&m64);
        let d = paper_damping::<T>();
        let fast = to64(&damped_pinv3(&mt, &d).expect("finite"));
        let svd = to64(&damped_pinv3_svd(&mt, &d).expect("finite"));
        (fast - want).amax().max((svd - want).amax()) / sup
    });
}
both!(
    damped_pinv_equals_eq27_from_independent_svd_including_singular_matrices,
    check_equals_eq27,
    1e-12,
    5e-5
);

/// `‖J†‖₂ ≤ sup_σ σ/(σ² + λ(σ)²)` (≈ 14.4 for the paper's λ_max = 0.1, ε = 0.05) for
/// every matrix, singular or not, scaled from 1e-6 to 10; the zero matrix maps to zero.
fn check_bounded<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let sup = gain_sup();
    eprintln!("{name}: sup σ/(σ² + λ²) = {sup:.4}");
    assert!((14.0..15.0).contains(&sup), "sup {sup}");
    let strat = (
        prop_oneof![matrices(0.0, 3.0), arm_jacobians()],
        prop::sample::select(vec![1e-6, 1e-3, 0.03, 0.06, 0.1, 1.0, 10.0]),
    );
    let peak = std::cell::Cell::new(0.0f64);
    run_prop(name, 1024, tol, strat, |(m, k)| {
        let (mt, _) = rounded::<T>(&(m * k));
        let d = paper_damping::<T>();
        let p = to64(&damped_pinv3(&mt, &d).expect("finite"));
        let norm = singular_values_ref(&p)[0];
        peak.set(peak.get().max(norm / sup));
        ((norm - sup) / sup).max(0.0)
    });
    // The sample reaches the bound, so the bound is tight, not vacuous.
    eprintln!("{name}: largest ‖J†‖/sup = {:.6}", peak.get());
    assert!(peak.get() > 0.99, "{}", peak.get());
    let zero = damped_pinv3(&Matrix3::<T>::zeros(), &paper_damping()).expect("finite");
    assert_eq!(zero, Matrix3::zeros());
}
both!(
    damped_pinv_norm_never_exceeds_sup_of_sigma_over_sigma2_plus_lambda2,
    check_bounded,
    1e-9,
    1e-4
);

/// Sweeping an arm through its straight-elbow singularity `q₂ = 0` (hitting it exactly):
/// the pinv changes by at most `L·δ` between neighbouring joints `δ` apart, with the same
/// Lipschitz bound `L` at two resolutions (a jump would make the smaller `δ` fail), and
/// never exceeds the norm bound. The plain inverse over the same sweep blows up, so the
/// sweep does pass through the singularity.
fn check_continuous<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let d = paper_damping::<T>();
    let sup = gain_sup();
    let mut worst_rate = 0.0f64;
    for (lengths, q1, q3) in [
        ([0.400, 0.285, 0.220], PI / 3.0, 0.0),
        ([0.320, 0.228, 0.176], -1.0, 0.7),
        ([0.400, 0.285, 0.220], 2.0, -1.3),
    ] {
        let l = Vector3::<T>::new(t(lengths[0]), t(lengths[1]), t(lengths[2]));
        let pinv_at = |q2: f64| -> Matrix3<f64> {
            let j = jacobian(T::zero(), &l, &Vector3::new(t(q1), t(q2), t(q3)));
            to64(&damped_pinv3(&j, &d).expect("finite"))
        };
        for (delta, n) in [(1e-4, 2000i32), (1e-5, 2000)] {
            let mut prev = pinv_at(-f64::from(n) * delta);
            for k in (-n + 1)..=n {
                let q2 = f64::from(k) * delta;
                let p = pinv_at(q2);
                assert!(p.amax() <= sup * 1.0001, "unbounded at q2 = {q2}");
                worst_rate = worst_rate.max((p - prev).amax() / delta);
                prev = p;
            }
        }
        // The undamped inverse near q₂ = 0 is huge: the sweep meets the singularity.
        let j_near = jacobian(0.0, &Vector3::from(lengths), &Vector3::new(q1, 1e-5, q3));
        assert!(j_near.try_inverse().expect("regular").amax() > 1e3);
    }
    check_err(name, worst_rate, tol);
}
both!(
    damped_pinv_is_lipschitz_continuous_through_q2_zero_singularity,
    check_continuous,
    40.0,
    40.0
);

// ---------------------------------------------------------------- bad input

/// Runs `f` on a helper thread and fails if it does not return within 5 s.
fn within_5s<R: Send + 'static>(f: impl FnOnce() -> R + Send + 'static) -> R {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(5))
        .expect("did not return within 5 s")
}

/// NaN or ±∞ in any entry gives `Err(NonFinite)` from both entry points, promptly; huge but
/// finite entries (whose squares overflow) return promptly with an error or a finite
/// result, never a hang or a panic.
fn check_non_finite<T: RealField + Copy + Into<f64> + Send + 'static>(_name: &str, _tol: f64) {
    let big = if std::mem::size_of::<T>() == 4 {
        1e30
    } else {
        1e300
    };
    within_5s(move || {
        let base: Matrix3<T> = from64(&jacobian(
            0.0,
            &Vector3::new(0.4, 0.285, 0.22),
            &Vector3::new(1.0, 1.5, 0.0),
        ));
        let d = paper_damping::<T>();
        for idx in 0..9 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut m = base;
                m[idx] = t(bad);
                assert_eq!(
                    damped_pinv3(&m, &d),
                    Err(PinvError::NonFinite),
                    "{bad} at {idx}"
                );
                assert_eq!(
                    damped_pinv3_svd(&m, &d),
                    Err(PinvError::NonFinite),
                    "{bad} at {idx}"
                );
                assert_eq!(damped_pinv3_no_svd(&m, &d), None, "{bad} at {idx}");
            }
            let mut m = base;
            m[idx] = t(big);
            // An error is fine; a result must be finite.
            for p in [damped_pinv3(&m, &d), damped_pinv3_svd(&m, &d)]
                .into_iter()
                .flatten()
            {
                assert!(p.iter().all(|x| x.is_finite()));
            }
        }
        let huge = base * t::<T>(big);
        for p in [damped_pinv3(&huge, &d), damped_pinv3_svd(&huge, &d)]
            .into_iter()
            .flatten()
        {
            assert!(p.iter().all(|x| x.is_finite()));
        }
    });
}
both!(
    non_finite_input_gives_non_finite_error_and_never_hangs,
    check_non_finite,
    0.0,
    0.0
);

/// The oracle itself: the Jacobi SVD recomposes random and singular matrices with
/// orthonormal `U` (non-zero columns) and `V`, including repeated singular values.
#[test]
fn jacobi_svd_oracle_recomposes_with_orthonormal_factors() {
    let strat = prop_oneof![
        matrices(0.0, 3.0),
        arm_jacobians(),
        Just(Matrix3::identity()),
        Just(Matrix3::from_diagonal(&Vector3::new(2.274_01, 2.274, 0.13))),
        Just(Matrix3::zeros()),
    ];
    run_prop("jacobi_svd_oracle", 2048, 1e-14, strat, |m| {
        let (sigma, u, v) = jacobi_svd(&m);
        let recomposed = u * Matrix3::from_diagonal(&sigma) * v.transpose();
        let mut err =
            rel_err(&recomposed, &m).max(rel_err(&(v.transpose() * v), &Matrix3::identity()));
        for i in 0..3 {
            for k in 0..3 {
                if sigma[i] > 1e-8 && sigma[k] > 1e-8 {
                    let want = if i == k { 1.0 } else { 0.0 };
                    err = err.max((u.column(i).dot(&u.column(k)) - want).abs());
                }
            }
        }
        err
    });
}
