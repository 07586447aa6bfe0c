//! Unit tests of the RLS's row update (module [`super`]).
#![allow(clippy::indexing_slicing)]

extern crate std;
use super::*;

/// Wrenches and poses of a shaken object with some deterministic pseudo-noise, through the
/// free-space rows then the contact rows (both row sets and the forgetting run).
fn samples(n: usize) -> impl Iterator<Item = RlsSample<f64>> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n).map(move |k| {
        let t = k as f64 * 1e-3;
        let (w1, w2, w3) = (2.1 * t, 3.3 * t, 1.7 * t);
        let x_t = Vector3::new(0.5 + 0.05 * w1.sin(), 0.2 + 0.04 * w2.cos(), 0.3 * w3.sin());
        let xd_t = Vector3::new(0.105 * w1.cos(), -0.132 * w2.sin(), 0.51 * w3.cos());
        let p_e = [
            Vector2::new(x_t.x - 0.1, x_t.y + 0.25),
            Vector2::new(x_t.x + 0.1, x_t.y + 0.25),
        ];
        let mut f = |a: f64| Vector3::new(2.0 * a + noise(), 5.0 - a + noise(), 0.1 * noise());
        RlsSample {
            x_t,
            xd_t,
            p_e,
            f_e: [f(w1.sin()), f(-w2.sin())],
            normal: (k >= n / 2).then(|| Vector2::new(0.6, 0.8)),
        }
    })
}

/// Regression test for the in-place row update: it must give the out-of-place update's
/// `θ` and `P` bit for bit, and keep `max |P_ij|` under its bound.
#[test]
fn in_place_row_update_is_bit_identical_to_the_out_of_place_one() {
    for cfg in [
        RlsConfig::standard(),
        RlsConfig::untared(),
        RlsConfig::tared_by_maneuver(),
    ] {
        let guess = InertialEstimate {
            mass_kg: 1.0,
            tip_to_com_obj: Vector2::new(0.0, 0.1),
            inertia_kgm2: 0.02,
        };
        let mut fast = RlsEstimator::new(&cfg, &guess);
        let mut slow = fast;
        let mut in_place_rows = 0u32;
        for s in samples(4000) {
            let before = fast.cov;
            fast.update(&cfg, &s, 9.81, 1e-3);
            if fast.cov != before && fast.cov_abs_bound != max_abs(fast.cov.as_slice()) {
                in_place_rows += 1;
            }
            // The out-of-place path every time: no room left under the limit.
            slow.cov_abs_bound = f64::INFINITY;
            slow.update(&cfg, &s, 9.81, 1e-3);
            assert_eq!(fast.theta, slow.theta);
            assert_eq!(fast.cov, slow.cov);
            assert_eq!(
                fast.cov,
                fast.cov.transpose(),
                "P must stay exactly symmetric"
            );
            let m = max_abs(fast.cov.as_slice());
            assert!(m <= fast.cov_abs_bound * (1.0 + 1e-9), "{m} > bound");
        }
        assert!(
            in_place_rows > 1000,
            "the in-place path ran {in_place_rows} times"
        );
        assert_ne!(fast.theta, RlsEstimator::new(&cfg, &guess).theta);
    }
}

/// One row against the recursion of the module doc written out independently:
/// `ε = μ − (1 − μ)/r` (`r = hᵀ P h`) while `P` is within its prior, else 1;
/// `θ ← θ + P h (y − hᵀ θ)/(1 + ε r)`, `P ← P − ε (P h)(P h)ᵀ/(1 + ε r)`, from a full
/// (non-diagonal) `P` reached by running samples first. Without forgetting, and with a weak
/// row under forgetting, where `ε < 0` (information removed along `h`).
#[test]
fn row_update_matches_the_recursion_written_out() {
    let guess = InertialEstimate {
        mass_kg: 1.0,
        tip_to_com_obj: Vector2::new(0.0, 0.1),
        inertia_kgm2: 0.02,
    };
    for (mu, h_scale, eps_negative) in [(1.0, 1.0, false), (0.99, 0.05, true)] {
        let mut cfg = RlsConfig::<f64>::untared();
        cfg.forgetting = mu;
        let mut est: RlsEstimator<f64> = RlsEstimator::new(&cfg, &guess);
        for s in samples(1000) {
            est.update(&cfg, &s, 9.81, 1e-3);
        }
        let (p, theta, s2) = (est.cov, est.theta, est.scale.var);
        assert!(p.upper_triangle() != Cov::<f64>::from_diagonal(&p.diagonal()));
        let h = RlsTheta::from_fn(|i, _| h_scale * (0.3 + 0.1 * i as f64 - 0.02 * (i * i) as f64));
        let y = 1.7 * h_scale;
        // The same row read from a separate `P` into a `P` full of NaN (how the law's step
        // updates its spare RLS) gives the in-place result bit for bit.
        let mut spare = est;
        spare.cov = Cov::from_element(f64::NAN);
        let (post, applied) = est.rls_row(&cfg, &h, y, None);
        assert!(applied);
        let from_p = spare.rls_row(&cfg, &h, y, Some(&p));
        assert_eq!(
            (from_p, spare.cov, spare.theta),
            ((post, true), est.cov, est.theta)
        );
        let direct: f64 = y - (0..RLS_PARAMS).map(|i| h[i] * est.theta[i]).sum::<f64>();
        assert!(
            (post - direct).abs() <= 1e-12 * y.abs(),
            "{post} vs {direct}"
        );
        let mut ph = RlsTheta::<f64>::zeros();
        for i in 0..RLS_PARAMS {
            for j in 0..RLS_PARAMS {
                ph[i] += p[(i, j)] * h[j];
            }
        }
        let r: f64 = (0..RLS_PARAMS).map(|i| h[i] * ph[i]).sum();
        let within = (0..RLS_PARAMS).all(|i| p[(i, i)] * s2 <= est.prior_var[i])
            && p.trace() * s2 <= cfg.max_covariance_trace;
        let eps = if within && mu < 1.0 {
            mu - (1.0 - mu) / r
        } else {
            1.0
        };
        assert_eq!(eps < 0.0, eps_negative, "ε = {eps}, r = {r}");
        let denom = 1.0 + eps * r;
        let err = y - (0..RLS_PARAMS).map(|i| h[i] * theta[i]).sum::<f64>();
        for i in 0..RLS_PARAMS {
            let want: f64 = theta[i] + ph[i] * err / denom;
            assert!(
                (est.theta[i] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "θ[{i}]"
            );
            for j in 0..RLS_PARAMS {
                let want: f64 = p[(i, j)] - eps * ph[i] * ph[j] / denom;
                let tol = 1e-12 * (p[(i, i)] * p[(j, j)]).sqrt();
                assert!(
                    (est.cov[(i, j)] - want).abs() <= tol,
                    "P[{i},{j}] (μ = {mu})"
                );
            }
        }
        assert_eq!(est.cov, est.cov.transpose());
    }
}

/// The RLS's own 10-element dot product sums in nalgebra's order: the same bits on
/// pseudo-random vectors with mixed signs and magnitudes.
#[test]
fn row_dot_matches_nalgebra_dot_bit_for_bit() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        u * 10f64.powi(((seed >> 3) % 13) as i32 - 6)
    };
    for _ in 0..2000 {
        let a = RlsTheta::<f64>::from_fn(|_, _| next());
        let b = RlsTheta::<f64>::from_fn(|_, _| next());
        assert_eq!(super::row::dot(&a, &b).to_bits(), a.dot(&b).to_bits());
        let (a32, b32) = (a.cast::<f32>(), b.cast::<f32>());
        assert_eq!(
            super::row::dot(&a32, &b32).to_bits(),
            a32.dot(&b32).to_bits()
        );
    }
}

/// `update_into` (the law's step: the spare is written from the committed state) gives
/// `update`'s state bit for bit, every field (compared through `Debug`, which prints all of
/// them), whatever the spare held: here a state full of NaN, or the state two samples back.
#[test]
fn update_into_a_stale_or_nan_spare_is_update_bit_for_bit() {
    for cfg in [RlsConfig::standard(), RlsConfig::tared_by_maneuver()] {
        let guess = InertialEstimate {
            mass_kg: 1.0,
            tip_to_com_obj: Vector2::new(0.0, 0.1),
            inertia_kgm2: 0.02,
        };
        let mut reference = RlsEstimator::new(&cfg, &guess);
        let mut bufs = [reference, reference];
        let mut poisoned = reference;
        for (k, s) in samples(3000).enumerate() {
            reference.update(&cfg, &s, 9.81, 1e-3);
            let [a, b] = &mut bufs;
            let (cur, spare) = if k % 2 == 0 { (&*a, b) } else { (&*b, a) };
            cur.update_into(spare, &cfg, &s, 9.81, 1e-3);
            let mut nan = poisoned;
            nan.theta = RlsTheta::from_element(f64::NAN);
            nan.cov = Cov::from_element(f64::NAN);
            nan.h_filt = Rows::from_element(f64::NAN);
            nan.prev = None;
            poisoned.update_into(&mut nan, &cfg, &s, 9.81, 1e-3);
            poisoned = nan;
            let want = std::format!("{reference:?}");
            assert_eq!(std::format!("{:?}", bufs[(k + 1) % 2]), want, "sample {k}");
            assert_eq!(std::format!("{poisoned:?}"), want, "sample {k}");
        }
        assert!(reference.filter_mode == Some(true));
    }
}

/// Regression test for the single finiteness test of the row filters (`update`): a sample
/// whose rows overflow (a twist of 1e308 m/s: its finite difference is ±∞) or hold NaN must
/// restart the filters and leave `θ`, `P` and the scale as they were, in free space and in
/// contact, and the next good samples must start the filters again from their own rows.
#[test]
fn overflowing_or_nan_rows_restart_the_filters_and_touch_nothing_else() {
    let cfg = RlsConfig::standard();
    let guess = InertialEstimate {
        mass_kg: 1.0,
        tip_to_com_obj: Vector2::new(0.0, 0.1),
        inertia_kgm2: 0.02,
    };
    let all: std::vec::Vec<RlsSample<f64>> = samples(4000).collect();
    for (at, bad) in [
        (1500usize, 1e308),
        (1500, f64::NAN),
        (3500, -1e308),
        (3500, f64::NAN),
    ] {
        let mut est = RlsEstimator::new(&cfg, &guess);
        for s in &all[..at] {
            est.update(&cfg, s, 9.81, 1e-3);
        }
        assert!(est.filter_mode.is_some() && est.since_restart_s > 0.0);
        let before = est;
        let mut wild = all[at];
        wild.xd_t.x = bad;
        est.update(&cfg, &wild, 9.81, 1e-3);
        assert_eq!(
            est.filter_mode, None,
            "at {at}, {bad}: filters not restarted"
        );
        assert_eq!(est.since_restart_s, 0.0);
        assert!(
            est.h_filt
                .iter()
                .chain(est.y_filt.iter())
                .all(|x| *x == 0.0)
        );
        assert_eq!(
            (est.theta, est.cov),
            (before.theta, before.cov),
            "at {at}, {bad}"
        );
        assert_eq!(est.scale, before.scale, "at {at}, {bad}");
        // The wild sample's twist is the next interval's start: one more restart, then the
        // filters run again from the good samples' rows.
        for s in &all[at + 1..at + 3] {
            est.update(&cfg, s, 9.81, 1e-3);
        }
        assert_eq!(est.filter_mode, Some(all[at + 2].normal.is_some()));
        assert!(est.h_filt.iter().all(|x| x.is_finite()) && est.h_filt.iter().any(|x| *x != 0.0));
    }
}
