//! The controller-owned tare maneuver (`ahpf_tare_begin`, `ahpf_tare_end` and their
//! `ahpf_f32_` twins): the controller runs its configuration's tare plan itself, replacing
//! the task reference's tip motion by the maneuver about a start pose for the plan's
//! duration; the force set points and the surface stay the task's. The phase advances only
//! with successful steps; `AhpfDiagnostics::tare_active` and `tare_remaining_s` report it.

use core::ffi::c_void;

use nalgebra::Vector3;

use crate::status::{AhpfArg, AhpfCode, AhpfStatus, status_of};
use crate::storage::{AhpfController, AhpfF32Controller, AhpfF32State, AhpfState, check_ptr};
use crate::types::Real;

impl From<ahpf_core::error::TareError> for AhpfStatus {
    fn from(e: ahpf_core::error::TareError) -> Self {
        use ahpf_core::error::TareError as E;
        match e {
            E::NotConfigured => AhpfStatus::new(AhpfCode::TareNotConfigured, AhpfArg::Controller),
            E::NonFiniteStart => AhpfStatus::new(AhpfCode::NonFinite, AhpfArg::Start),
        }
    }
}

/// Enters the tare phase about `start` (three values: `(x m, y m, θ rad)`, or NULL for the
/// first tare step's task pose).
///
/// # Safety
/// As `api::state_reset`; `start` is NULL or readable for three scalars.
unsafe fn begin<T: Real>(
    ctrl: *const c_void,
    state: *mut c_void,
    start: *const T,
) -> Result<(), AhpfStatus> {
    let start = if start.is_null() {
        None
    } else {
        check_ptr(start, AhpfArg::Start)?;
        // SAFETY: non-NULL and aligned (checked), readable for three scalars (contract).
        Some(Vector3::from(unsafe { start.cast::<[T; 3]>().read() }))
    };
    // SAFETY: forwarded contract.
    let (ctrl, state) = unsafe { crate::api::controller_and_state::<T>(ctrl, state)? };
    ctrl.begin_tare(state, start.as_ref())?;
    Ok(())
}

/// Leaves the tare phase at once.
///
/// # Safety
/// As `api::state_reset`.
unsafe fn end<T: Real>(ctrl: *const c_void, state: *mut c_void) -> Result<(), AhpfStatus> {
    // SAFETY: forwarded contract.
    let (ctrl, state) = unsafe { crate::api::controller_and_state::<T>(ctrl, state)? };
    ctrl.end_tare(state);
    Ok(())
}

/// Enters the tare phase: from the next step the controller runs its configuration's tare
/// maneuver about `start` (`double[3]`: `(x m, y m, θ rad)`, e.g. the measured tip pose; NULL:
/// the first tare step's task reference pose), then the task resumes. Restarts a tare in
/// progress. `AHPF_CODE_TARE_NOT_CONFIGURED` where the configuration has no tare plan or does
/// not identify the payload; `AHPF_CODE_NON_FINITE` for a non-finite `start`; the state is
/// then unchanged.
///
/// # Safety
/// `ctrl`, `state` as for `ahpf_state_reset`; `start` NULL or readable for three doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_tare_begin(
    ctrl: *const AhpfController,
    state: *mut AhpfState,
    start: *const f64,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { begin::<f64>(ctrl.cast(), state.cast(), start) })
}

/// Leaves the tare phase at once (the task reference acts from the next step).
///
/// # Safety
/// As `ahpf_state_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_tare_end(
    ctrl: *const AhpfController,
    state: *mut AhpfState,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { end::<f64>(ctrl.cast(), state.cast()) })
}

/// `ahpf_tare_begin` for `f32` (`start`: three floats or NULL).
///
/// # Safety
/// As `ahpf_tare_begin`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_tare_begin(
    ctrl: *const AhpfF32Controller,
    state: *mut AhpfF32State,
    start: *const f32,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { begin::<f32>(ctrl.cast(), state.cast(), start) })
}

/// `ahpf_tare_end` for `f32`.
///
/// # Safety
/// As `ahpf_state_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_tare_end(
    ctrl: *const AhpfF32Controller,
    state: *mut AhpfF32State,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { end::<f32>(ctrl.cast(), state.cast()) })
}
