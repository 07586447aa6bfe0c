//! The `f32` functions (`ahpf_f32_*`): the `f64` ones of [`crate::abi_f64`] with `f32`
//! scalars and the `AhpfF32*` types; controllers and states of one scalar type are refused
//! by the other's functions (`AHPF_CODE_NOT_INITIALISED`).

use core::ffi::c_void;

use crate::api;
use crate::status::{AhpfStatus, status_of};
use crate::storage::{AhpfF32Controller, AhpfF32State};
use crate::types::{
    AhpfF32Command, AhpfF32ConfigSpec, AhpfF32Diagnostics, AhpfF32Measurement, AhpfF32Reference,
};

/// Fills `*out` with the configuration of `preset` (an `AhpfPreset`) for `scheme` (an
/// `AhpfScheme`), the preset's gains included; edit the gains, then
/// `ahpf_f32_controller_init`.
///
/// # Safety
/// `out` is NULL or points at a writable `AhpfF32ConfigSpec`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_config_default(
    preset: u32,
    scheme: u32,
    out: *mut AhpfF32ConfigSpec,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::config_default_into(preset, scheme, out) })
}

/// Validates a configuration without building a controller: `AHPF_CODE_OK`, or the code
/// and `field` of the first bad parameter.
///
/// # Safety
/// `spec` is NULL or points at a readable `AhpfF32ConfigSpec`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_config_validate(spec: *const AhpfF32ConfigSpec) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::config_validate(spec) })
}

/// Validates `spec` and builds its controller in `storage` (at least
/// `AHPF_F32_CONTROLLER_SIZE` bytes aligned to `AHPF_F32_CONTROLLER_ALIGN`, e.g. an
/// `AhpfF32ControllerStorage`); `*out` then points at it (into `storage`). The controller is
/// read-only from then on.
///
/// # Safety
/// `storage` is NULL or writable for `storage_size` bytes and not in use; `spec` is NULL or
/// readable; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_controller_init(
    storage: *mut c_void,
    storage_size: usize,
    spec: *const AhpfF32ConfigSpec,
    out: *mut *mut AhpfF32Controller,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::controller_init::<f32>(storage, storage_size, spec, out.cast()) })
}

/// Writes `ctrl`'s initial state in `storage` (at least `AHPF_F32_STATE_SIZE` bytes aligned to
/// `AHPF_F32_STATE_ALIGN`, e.g. an `AhpfF32StateStorage`); `*out` then points at it.
///
/// # Safety
/// `ctrl` is NULL or from `ahpf_f32_controller_init`; `storage` is NULL or writable for
/// `storage_size` bytes, not in use and not overlapping `ctrl`; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_state_init(
    ctrl: *const AhpfF32Controller,
    storage: *mut c_void,
    storage_size: usize,
    out: *mut *mut AhpfF32State,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::state_init::<f32>(ctrl.cast(), storage, storage_size, out.cast()) })
}

/// Puts `state` back to `ctrl`'s initial state: every estimate at its initial value, the
/// integrators at zero, no step taken.
///
/// # Safety
/// `ctrl` is NULL or from `ahpf_f32_controller_init`; `state` is NULL or from `ahpf_f32_state_init`
/// and not overlapping `ctrl`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_state_reset(
    ctrl: *const AhpfF32Controller,
    state: *mut AhpfF32State,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::state_reset::<f32>(ctrl.cast(), state.cast()) })
}

/// The number of successful steps since `state` was initialised or reset, into `*out`.
///
/// # Safety
/// `state` is NULL or from `ahpf_f32_state_init`; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_state_steps(
    state: *const AhpfF32State,
    out: *mut u64,
) -> AhpfStatus {
    // SAFETY: forwarded contract (the state is only read).
    status_of(unsafe { api::state_steps::<f32>(state.cast_mut().cast(), out) })
}

/// One control period: from the measurement `m`, the reference `r` and `dt` (s since the
/// previous successful step, in `(0, dt_max_s]`; typical 0.001) to the saturated joint
/// torques in `*cmd` and, when `diag` is not NULL, the step's signals in `*diag`.
///
/// On failure (bad pointer, non-finite or out-of-range input, numerical breakdown) the
/// status names the input, and neither `state` nor `*cmd` nor `*diag` changed: apply the
/// safe command (hold the last torque for a few periods at most, then brake) and try again
/// with the next sample.
///
/// # Safety
/// `ctrl` is NULL or from `ahpf_f32_controller_init`; `state` NULL or from `ahpf_f32_state_init`;
/// `m`, `r` NULL or readable; `cmd` NULL or writable; `diag` NULL or writable; `cmd`, `diag`
/// do not overlap `ctrl`, `state` or each other.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_f32_step(
    ctrl: *const AhpfF32Controller,
    state: *mut AhpfF32State,
    m: *const AhpfF32Measurement,
    r: *const AhpfF32Reference,
    dt: f32,
    cmd: *mut AhpfF32Command,
    diag: *mut AhpfF32Diagnostics,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::step::<f32>(ctrl.cast(), state.cast(), m, r, dt, cmd, diag) })
}
