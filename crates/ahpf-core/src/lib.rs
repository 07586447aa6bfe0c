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

pub use config::{Config, ConfigBuilder, Gains, Scheme};
pub use error::{ConfigError, StepError};
pub use law::{Controller, Diagnostics, State};
pub use surface::Surface;
pub use types::{Command, Measurement, Reference};

/// Standard gravity used by the paper's planar model, m/s² (acts along −y).
pub const GRAVITY_M_PER_S2: f64 = 9.81;
