#![no_std]
#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented
)]
#![warn(missing_docs)]
// `!(x > 0)` is used on purpose: unlike `x <= 0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

// The optional `clap` derive (host command lines only) names `::std`.
#[cfg(feature = "clap")]
extern crate std;

pub mod config;
pub mod error;
pub mod estimators;
pub mod grasp;
pub mod kinematics;
pub mod law;
pub mod pinv;
pub mod regressors;
/// The paper's scenarios as data (references, surfaces, set points, metric window), shared
/// by the simulator and the embedded testbed.
pub mod scenario;
pub mod surface;
pub mod trig;
pub mod types;

/// Whether every element is finite, as `x − x == 0` (`+0` for finite `x`, NaN for `±∞` and
/// NaN): over the plain slice (nalgebra's iterators cost several times more) and without
/// short-circuiting, so the test has no branches. (`is_finite`, `|x| < ∞`, cost 70 more
/// instructions per f64 control cycle: callgrind, paper preset.)
#[inline]
#[allow(clippy::eq_op)] // `x − x` is the test: 0 or NaN.
pub(crate) fn all_finite<T: nalgebra::RealField + Copy>(v: &[T]) -> bool {
    let z = T::zero();
    v.iter().fold(true, |ok, x| ok & ((*x - *x) == z))
}

/// `Σ (x − x)`: exactly `0` when every element is finite (a sum of `+0`s), NaN when any is
/// `±∞` or NaN. Probes of several arrays add, so one comparison tests them all (the fast
/// path of `law::validate`); in order, so no vector code, which over a few short arrays is
/// cheaper than one [`all_finite`] test each.
#[inline]
#[allow(clippy::eq_op)] // `x − x` is the test: 0 or NaN.
pub(crate) fn nan_probe<T: nalgebra::RealField + Copy>(v: &[T]) -> T {
    v.iter().fold(T::zero(), |acc, x| acc + (*x - *x))
}

/// `Σ_k Σ_i v_k,i` over the slices `parts`, in order: finite whenever every element is
/// finite and the sum does not overflow, never finite when an element is NaN or `±∞` (a sum
/// holding `±∞` is `±∞` or NaN, and NaN stays NaN). So a finite result proves every element
/// finite, for one addition per element (`nan_probe`'s `x − x` costs a subtraction more,
/// and a load); a non-finite one (also a finite overflow, ≳ 1e308 in f64) is decided by
/// [`all_finite_parts`].
#[inline(always)]
pub(crate) fn sum_parts<T: nalgebra::RealField + Copy, const N: usize>(parts: &[&[T]; N]) -> T {
    parts
        .iter()
        .fold(T::zero(), |acc, p| p.iter().fold(acc, |a, x| a + *x))
}

/// Every element of every slice finite: the exact test behind [`sum_parts`]'s fast path
/// (the [`nan_probe`] sum, `0` exactly when all are finite).
#[cold]
#[inline(never)]
pub(crate) fn all_finite_parts<T: nalgebra::RealField + Copy, const N: usize>(
    parts: &[&[T]; N],
) -> bool {
    parts.iter().fold(T::zero(), |acc, p| acc + nan_probe(p)) == T::zero()
}

/// Every element of every slice finite: [`sum_parts`], and [`all_finite_parts`] only when
/// the sum is not finite.
#[inline(always)]
pub(crate) fn parts_finite<T: nalgebra::RealField + Copy, const N: usize>(
    parts: &[&[T]; N],
) -> bool {
    sum_parts(parts).is_finite() || all_finite_parts(parts)
}

pub use config::{Config, ConfigBuilder, Gains, Scheme};
pub use error::{ConfigError, StepError, TareError};
pub use law::{Controller, Diagnostics, State};
pub use surface::Surface;
pub use types::{Command, Measurement, Reference};

/// Standard gravity used by the paper's planar model, m/s² (acts along −y).
pub const GRAVITY_M_PER_S2: f64 = 9.81;

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;

    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -10.0f64..10.0,
            1 => Just(f64::MAX),
            1 => Just(-f64::MAX),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(f64::NAN),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        // The sum's fast path and its fallback decide exactly as the element-wise test:
        // also for finite sums that overflow (`±f64::MAX` twice) and for `∞ − ∞`.
        #[test]
        fn parts_finite_is_the_element_wise_test(
            a in prop::collection::vec(value(), 0..6),
            b in prop::collection::vec(value(), 0..6),
            c in prop::collection::vec(value(), 0..6),
        ) {
            let parts: [&[f64]; 3] = [&a, &b, &c];
            let exact = parts.iter().all(|p| p.iter().all(|x| x.is_finite()));
            prop_assert_eq!(parts_finite(&parts), exact);
            prop_assert_eq!(all_finite_parts(&parts), exact);
            if sum_parts(&parts).is_finite() {
                prop_assert!(exact);
            }
            let a32: std::vec::Vec<f32> = a.iter().map(|x| *x as f32).collect();
            let parts32: [&[f32]; 1] = [&a32];
            prop_assert_eq!(parts_finite(&parts32), a32.iter().all(|x| x.is_finite()));
        }
    }
}
