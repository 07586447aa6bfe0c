//! Constraint surfaces (eqs. 5–7, `docs/system.md#parameters`) against hand computations of the
//! scenarios S2 (sloped ceiling) and S3 (disc), and rejection of invalid surfaces.
//!
//! The hand values are written as decimal literals worked out from `docs/system.md`'s
//! formulas; the property tests compare against those formulas evaluated in f64.

#[macro_use]
mod common;

use std::f64::consts::PI;

use ahpf_core::Surface;
use common::*;
use nalgebra::{RealField, Vector2, Vector3};
use proptest::prelude::*;

/// S2 as `docs/system.md` writes it: environment `x/2 + y − (y₀ + 0.03) > 0`.
fn s2<T: RealField + Copy>() -> Surface<T> {
    Surface::flat_from_line(t(0.5), t(1.0), t(Y0 + 0.03)).expect("valid line")
}

/// S3: the disc of radius 0.4 about `(0, y₀ + 0.43)`.
fn s3<T: RealField + Copy>() -> Surface<T> {
    Surface::Disc {
        centre: v2([0.0, Y0 + 0.43]),
        radius: t(0.4),
    }
}

/// `(d, n_x, n_y)` of `surface` at `p`, in f64.
fn at64<T: RealField + Copy + Into<f64>>(surface: &Surface<T>, p: [f64; 2]) -> Vector3<f64> {
    let sp = surface.at(&v2(p)).expect("surface defined at p");
    Vector3::new(
        sp.penetration_m.into(),
        sp.normal.x.into(),
        sp.normal.y.into(),
    )
}

/// Hand values (`docs/system.md`): S2 at three points and S3 at three points,
/// `(x, y) → (d, n_x, n_y)`; `√1.25 = 1.118033989`.
fn check_hand_values<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let n2 = [-0.447_213_595_5, -0.894_427_191_0];
    let s2_cases = [
        // On the line.
        ([0.0, Y0 + 0.03], [0.0, n2[0], n2[1]]),
        // The tip at t = 0, 30 mm below the line: d = −0.03/√1.25.
        ([0.0, Y0], [-0.026_832_815_73, n2[0], n2[1]]),
        // At x = 0.1, 0.1 m (vertically) above the line: d = +0.1/√1.25.
        ([0.1, Y0 + 0.03 + 0.05], [0.089_442_719_10, n2[0], n2[1]]),
    ];
    let s3_cases = [
        // The tip at t = 0: 0.43 below the centre, d = −0.03, n straight down.
        ([0.0, Y0], [-0.03, 0.0, -1.0]),
        // 0.3 right of the centre: inside, d = 0.1, n = +x.
        ([0.3, Y0 + 0.43], [0.1, 1.0, 0.0]),
        // (−0.3, −0.4) from the centre: |r| = 0.5, d = −0.1, n = (−0.6, −0.8).
        ([-0.3, Y0 + 0.03], [-0.1, -0.6, -0.8]),
    ];
    let mut err = 0.0f64;
    for (p, want) in s2_cases {
        err = err.max((at64(&s2::<T>(), p) - Vector3::from(want)).amax());
    }
    for (p, want) in s3_cases {
        err = err.max((at64(&s3::<T>(), p) - Vector3::from(want)).amax());
    }
    check_err(name, err, tol);
}
both!(
    s2_and_s3_penetration_and_normal_match_hand_values,
    check_hand_values,
    1e-10,
    1e-6
);

/// `docs/system.md`'s formulas at random points: S2 `d = (x/2 + y − y₀ − 0.03)/√1.25`,
/// `n = −(0.5, 1)/√1.25`; S3 `d = 0.4 − |p − c|`, `n = (p − c)/|p − c|`; `J_t = (n, 0)`.
fn check_formulas<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    // Away from the disc's centre, where its normal is ill-conditioned.
    let strat = prop::array::uniform2(-1.0..1.0f64)
        .prop_map(|[x, y]| [x, Y0 + y])
        .prop_filter("near the disc centre", |p| {
            (Vector2::from(*p) - Vector2::new(0.0, Y0 + 0.43)).norm() > 0.1
        });
    run_prop(name, 512, tol, strat, |p| {
        // The oracle sees the same (rounded) input as the implementation.
        let p = [t::<T>(p[0]).into(), t::<T>(p[1]).into()];
        let (x, y) = (p[0], p[1]);
        let r5 = 1.25f64.sqrt();
        let want2 = Vector3::new((x / 2.0 + y - Y0 - 0.03) / r5, -0.5 / r5, -1.0 / r5);
        let rc = Vector2::new(x, y - Y0 - 0.43);
        let want3 = Vector3::new(0.4 - rc.norm(), rc.x / rc.norm(), rc.y / rc.norm());
        let jt2 = to64(&s2::<T>().j_t(&v2(p)));
        let jt3 = to64(&s3::<T>().j_t(&v2(p)));
        (at64(&s2::<T>(), p) - want2)
            .amax()
            .max((at64(&s3::<T>(), p) - want3).amax())
            .max((jt2 - Vector3::new(want2.y, want2.z, 0.0)).amax())
            .max((jt3 - Vector3::new(want3.y, want3.z, 0.0)).amax())
    });
}
both!(
    s2_and_s3_match_design_note_formulas_at_random_points,
    check_formulas,
    1e-14,
    1e-6
);

/// The scenario paths (`docs/system.md`) lie on their surfaces: S2's
/// `(0.08 cos 0.2πt − 0.08, y₀ + 0.04(1 − cos 0.2πt) + 0.03)` has `d = 0` on S2, S3's
/// `(−0.4 sin ψ, y₀ + 0.4(1 − cos ψ) + 0.03)` has `d = 0` and `n = (−sin ψ, −cos ψ)` on S3.
fn check_paths_on_surfaces<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let mut err = 0.0f64;
    for k in 0..=1000 {
        let time = k as f64 * 0.01;
        let c = (0.2 * PI * time).cos();
        let p2 = [0.08 * c - 0.08, Y0 + 0.04 * (1.0 - c) + 0.03];
        err = err.max(at64(&s2::<T>(), p2).x.abs());
        let psi = 0.12 * PI * (0.2 * PI * time).sin();
        let p3 = [-0.4 * psi.sin(), Y0 + 0.4 * (1.0 - psi.cos()) + 0.03];
        let want = Vector3::new(0.0, -psi.sin(), -psi.cos());
        err = err.max((at64(&s3::<T>(), p3) - want).amax());
    }
    check_err(name, err, tol);
}
both!(
    scenario_paths_have_zero_penetration_on_their_surfaces,
    check_paths_on_surfaces,
    1e-14,
    1e-6
);

/// `flat_from_line(a, b, c)` for any line: `d = (a x + b y − c)/|(a, b)|`,
/// `n = −(a, b)/|(a, b)|`, valid; the same surface for `(a, b, c)` scaled by any `k > 0`,
/// including scales whose squares overflow or underflow.
fn check_flat_from_line<T: RealField + Copy + Into<f64>>(name: &str, tol: f64) {
    let big = if std::mem::size_of::<T>() == 4 {
        1e30
    } else {
        1e200
    };
    let strat = (
        -PI..PI,
        -2.0..2.0f64,
        prop::array::uniform2(-1.0..1.0f64),
        prop::sample::select(vec![1.0, 1e-3, 7.5, big, 1.0 / big]),
    );
    run_prop(name, 512, tol, strat, |(ang, c, p, k)| {
        let (a, b) = (ang.cos(), ang.sin());
        let (at, bt, ct) = (t::<T>(a * k), t::<T>(b * k), t::<T>(c * k));
        let s = Surface::<T>::flat_from_line(at, bt, ct).expect("a non-zero finite line");
        assert!(s.is_valid(), "{s:?} from ({a}, {b}, {c}) × {k}");
        // The oracle sees the rounded coefficients and point, brought back to unit scale in
        // f64 (whose range holds every scale tried here).
        let back = |x: T| -> f64 { x.into() / k };
        let (a, b, c) = (back(at), back(bt), back(ct));
        let p = [t::<T>(p[0]).into(), t::<T>(p[1]).into()];
        let n = a.hypot(b);
        let want = Vector3::new((a * p[0] + b * p[1] - c) / n, -a / n, -b / n);
        (at64(&s, p) - want).amax()
    });
}
both!(
    flat_from_line_gives_signed_distance_and_outward_normal_at_any_scale,
    check_flat_from_line,
    1e-14,
    2e-6
);

/// Free space has no surface point and `J_t = 0`; a disc's centre has no normal.
#[test]
fn free_space_and_disc_centre_have_no_surface_point() {
    let none = Surface::<f64>::None;
    assert!(none.is_free_space() && none.is_valid());
    assert!(none.at(&Vector2::new(0.1, 0.2)).is_none());
    assert_eq!(none.j_t(&Vector2::new(0.1, 0.2)), Vector3::zeros());
    let disc = s3::<f64>();
    let c = Vector2::new(0.0, Y0 + 0.43);
    assert!(!disc.is_free_space());
    assert!(disc.at(&c).is_none());
    assert_eq!(disc.j_t(&c), Vector3::zeros());
    assert!(s3::<f32>().at(&v2([0.0, Y0 + 0.43])).is_none());
}

/// Invalid surfaces are rejected: `flat_from_line` with a zero or non-finite line gives
/// `None`; `is_valid` is false for non-unit, zero or non-finite normals, non-finite points,
/// and non-positive or non-finite radii or centres.
fn check_invalid<T: RealField + Copy + Into<f64>>(_name: &str, _tol: f64) {
    let (nan, inf) = (t::<T>(f64::NAN), t::<T>(f64::INFINITY));
    let (z, o) = (T::zero(), T::one());
    for (a, b, c) in [
        (z, z, o),
        (nan, o, o),
        (o, nan, o),
        (o, o, nan),
        (inf, o, o),
        (o, -inf, o),
        (o, o, inf),
    ] {
        assert!(
            Surface::flat_from_line(a, b, c).is_none(),
            "line ({a:?}, {b:?}, {c:?})"
        );
    }
    let flat = |p: [T; 2], n: [T; 2]| Surface::Flat {
        point: Vector2::new(p[0], p[1]),
        normal: Vector2::new(n[0], n[1]),
    };
    let disc = |c: [T; 2], r: T| Surface::Disc {
        centre: Vector2::new(c[0], c[1]),
        radius: r,
    };
    let invalid = [
        flat([z, z], [o, o]),
        flat([z, z], [z, z]),
        flat([z, z], [t(1.01), z]),
        flat([z, z], [nan, z]),
        flat([z, z], [inf, z]),
        flat([nan, z], [z, o]),
        flat([z, inf], [z, o]),
        disc([z, z], z),
        disc([z, z], t(-0.4)),
        disc([z, z], nan),
        disc([z, z], inf),
        disc([nan, z], t(0.4)),
        disc([z, -inf], t(0.4)),
    ];
    for s in invalid {
        assert!(!s.is_valid(), "{s:?} accepted");
    }
    // …and the valid ones next to them are accepted.
    assert!(flat([z, z], [z, -o]).is_valid());
    assert!(flat([z, z], [t(1.0005), z]).is_valid());
    assert!(disc([z, z], t(0.4)).is_valid());
    assert!(s2::<T>().is_valid() && s3::<T>().is_valid());
}
both!(invalid_surfaces_are_rejected, check_invalid, 0.0, 0.0);
