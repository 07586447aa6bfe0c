//! The `f64` functions (`ahpf_*`) and the scalar-independent ones (the status names).
//!
//! Every function checks its pointers before any dereference (NULL, alignment, size, the
//! storage tag) and returns an `AhpfStatus`; on failure nothing was written. No function
//! keeps a pointer after it returns, and none allocates.

use core::ffi::{c_char, c_void};

use crate::api;
use crate::status::{self, AhpfStatus, status_of};
use crate::storage::{AhpfController, AhpfState};
use crate::types::{AhpfCommand, AhpfConfigSpec, AhpfDiagnostics, AhpfMeasurement, AhpfReference};

/// The name of an `AhpfCode` value, e.g. `"AHPF_CODE_NON_FINITE"` (static, NUL-terminated;
/// `"AHPF_CODE_UNKNOWN"` for a value that is no code).
#[unsafe(no_mangle)]
pub extern "C" fn ahpf_code_name(code: u32) -> *const c_char {
    status::code_name(code).as_ptr()
}

/// The name of an `AhpfArg` value, e.g. `"AHPF_ARG_MEASUREMENT"` (static, NUL-terminated).
#[unsafe(no_mangle)]
pub extern "C" fn ahpf_arg_name(arg: u32) -> *const c_char {
    status::arg_name(arg).as_ptr()
}

/// The name of an `AhpfInput` value, e.g. `"AHPF_INPUT_JOINT_ANGLES"` (static,
/// NUL-terminated).
#[unsafe(no_mangle)]
pub extern "C" fn ahpf_input_name(input: u32) -> *const c_char {
    status::input_name(input).as_ptr()
}

/// Fills `*out` with the configuration of `preset` (an `AhpfPreset`) for `scheme` (an
/// `AhpfScheme`), the preset's gains included; edit the gains, then
/// `ahpf_controller_init`.
///
/// # Safety
/// `out` is NULL or points at a writable `AhpfConfigSpec`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_config_default(
    preset: u32,
    scheme: u32,
    out: *mut AhpfConfigSpec,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::config_default_into(preset, scheme, out) })
}

/// Validates a configuration without building a controller: `AHPF_CODE_OK`, or the code
/// and `field` of the first bad parameter.
///
/// # Safety
/// `spec` is NULL or points at a readable `AhpfConfigSpec`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_config_validate(spec: *const AhpfConfigSpec) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::config_validate(spec) })
}

/// Validates `spec` and builds its controller in `storage` (at least
/// `AHPF_CONTROLLER_SIZE` bytes aligned to `AHPF_CONTROLLER_ALIGN`, e.g. an
/// `AhpfControllerStorage`); `*out` then points at it (into `storage`). The controller is
/// read-only from then on.
///
/// # Safety
/// `storage` is NULL or writable for `storage_size` bytes and not in use; `spec` is NULL or
/// readable; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_controller_init(
    storage: *mut c_void,
    storage_size: usize,
    spec: *const AhpfConfigSpec,
    out: *mut *mut AhpfController,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::controller_init::<f64>(storage, storage_size, spec, out.cast()) })
}

/// Writes `ctrl`'s initial state in `storage` (at least `AHPF_STATE_SIZE` bytes aligned to
/// `AHPF_STATE_ALIGN`, e.g. an `AhpfStateStorage`); `*out` then points at it.
///
/// # Safety
/// `ctrl` is NULL or from `ahpf_controller_init`; `storage` is NULL or writable for
/// `storage_size` bytes, not in use and not overlapping `ctrl`; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_state_init(
    ctrl: *const AhpfController,
    storage: *mut c_void,
    storage_size: usize,
    out: *mut *mut AhpfState,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::state_init::<f64>(ctrl.cast(), storage, storage_size, out.cast()) })
}

/// Puts `state` back to `ctrl`'s initial state: every estimate at its initial value, the
/// integrators at zero, no step taken.
///
/// # Safety
/// `ctrl` is NULL or from `ahpf_controller_init`; `state` is NULL or from `ahpf_state_init`
/// and not overlapping `ctrl`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_state_reset(
    ctrl: *const AhpfController,
    state: *mut AhpfState,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::state_reset::<f64>(ctrl.cast(), state.cast()) })
}

/// The number of successful steps since `state` was initialised or reset, into `*out`.
///
/// # Safety
/// `state` is NULL or from `ahpf_state_init`; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_state_steps(state: *const AhpfState, out: *mut u64) -> AhpfStatus {
    // SAFETY: forwarded contract (the state is only read).
    status_of(unsafe { api::state_steps::<f64>(state.cast_mut().cast(), out) })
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
/// `ctrl` is NULL or from `ahpf_controller_init`; `state` NULL or from `ahpf_state_init`;
/// `m`, `r` NULL or readable; `cmd` NULL or writable; `diag` NULL or writable; `cmd`, `diag`
/// do not overlap `ctrl`, `state` or each other.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_step(
    ctrl: *const AhpfController,
    state: *mut AhpfState,
    m: *const AhpfMeasurement,
    r: *const AhpfReference,
    dt: f64,
    cmd: *mut AhpfCommand,
    diag: *mut AhpfDiagnostics,
) -> AhpfStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { api::step::<f64>(ctrl.cast(), state.cast(), m, r, dt, cmd, diag) })
}
