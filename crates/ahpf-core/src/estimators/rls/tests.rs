//! Unit tests of the RLS's in-place row update (module [`super`]).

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
