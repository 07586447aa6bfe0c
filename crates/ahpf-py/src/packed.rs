//! The packed input of `Controller.step_packed`: the measurement and reference of one control
//! period in one contiguous float64 array, read without per-argument conversion.

use ahpf_core::{Measurement, Reference, Surface as CoreSurface};
use nalgebra::{Vector3, Vector6};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::args;

/// The layout of `Controller.step_packed`'s one input array: `(name, shape)` in order, the
/// arguments of `Controller.step` from `q` to `lambda_td` flattened in C order (47 floats).
pub const PACKED_INPUTS: [(&str, &[usize]); 12] = [
    ("q", &[6]),
    ("qd", &[6]),
    ("x_e", &[2, 3]),
    ("xd_e", &[2, 3]),
    ("x_t", &[3]),
    ("xd_t", &[3]),
    ("f_e", &[2, 3]),
    ("x_td", &[3]),
    ("xd_td", &[3]),
    ("xdd_td", &[3]),
    ("lambda_id", &[]),
    ("lambda_td", &[]),
];

/// Length of the packed input array.
pub const PACKED_LEN: usize = 47;

pub fn unpack(
    z: &[f64; PACKED_LEN],
    surface: CoreSurface<f64>,
) -> (Measurement<f64>, Reference<f64>) {
    let v3 = |k: usize| Vector3::new(z[k], z[k + 1], z[k + 2]);
    let v6 = |k: usize| Vector6::from_column_slice(&z[k..k + 6]);
    let m = Measurement {
        q: v6(0),
        qd: v6(6),
        x_e: [v3(12), v3(15)],
        xd_e: [v3(18), v3(21)],
        x_t: v3(24),
        xd_t: v3(27),
        f_e: [v3(30), v3(33)],
        vision_fresh: true,
    };
    let r = Reference {
        x_td: v3(36),
        xd_td: v3(39),
        xdd_td: v3(42),
        lambda_id: z[45],
        lambda_td: z[46],
        surface,
    };
    (m, r)
}

pub fn packed_input(obj: &Bound<'_, PyAny>) -> PyResult<[f64; PACKED_LEN]> {
    let a = obj.cast::<PyArray1<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "argument `inputs` must be a 1-D float64 numpy array of {PACKED_LEN} values \
             (see Controller.pack), got {}",
            args::type_name(obj)
        ))
    })?;
    let ro = a
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("argument `inputs` cannot be read: {e}")))?;
    let s = ro.as_slice().map_err(|_| {
        PyValueError::new_err("argument `inputs` must be contiguous (np.ascontiguousarray)")
    })?;
    <[f64; PACKED_LEN]>::try_from(s).map_err(|_| {
        PyValueError::new_err(format!(
            "argument `inputs` must have shape ({PACKED_LEN},), got ({},)",
            s.len()
        ))
    })
}
