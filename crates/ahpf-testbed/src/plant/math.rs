//! The few `libm` functions the plant needs, through nalgebra's `ComplexField`/`RealField`
//! (`no_std`: the `libm` crate underneath).

use nalgebra::{ComplexField, RealField, Vector2};

#[inline]
pub(crate) fn sin(x: f64) -> f64 {
    <f64 as ComplexField>::sin(x)
}
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    <f64 as ComplexField>::cos(x)
}
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    <f64 as ComplexField>::sqrt(x)
}
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    <f64 as RealField>::atan2(y, x)
}

pub(crate) const PI: f64 = core::f64::consts::PI;

/// Wraps an angle to `(−π, π]`.
pub(crate) fn wrap(mut a: f64) -> f64 {
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

pub(crate) fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}
