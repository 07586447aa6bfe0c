//! The ABI's functions, generic over the scalar; `abi_f64` and `abi_f32` export them.
//!
//! Each checks every pointer (NULL, alignment, size, tag) and every input before it writes
//! anything, so a failed call leaves every buffer and output as it was.

use core::ffi::c_void;

use ahpf_core::{Config, ConfigBuilder, Controller, State};

use crate::status::{AhpfArg, AhpfCode, AhpfStatus};
use crate::storage::{check_buffer, check_ptr, read_in, ref_in, slot_mut, slot_ref, write_slot};
use crate::types::{
    AhpfCommandOf, AhpfConfigSpecOf, AhpfDiagnosticsOf, AhpfGainsOf, AhpfMeasurementOf,
    AhpfReferenceOf, Real, preset_of, scheme_of,
};

fn bad_enum(field: &'static core::ffi::CStr) -> AhpfStatus {
    AhpfStatus::new(AhpfCode::InvalidEnum, AhpfArg::Spec).field(field)
}

/// The builder of a spec's preset and scheme, or `AHPF_CODE_INVALID_ENUM`.
fn builder<T: Real>(preset: u32, scheme: u32) -> Result<ConfigBuilder<T>, AhpfStatus> {
    let p = preset_of(preset).ok_or_else(|| bad_enum(c"preset"))?;
    let s = scheme_of(scheme).ok_or_else(|| bad_enum(c"scheme"))?;
    Ok(ConfigBuilder::preset(p, s))
}

/// The spec of `preset` for `scheme`, with the preset's gains.
pub fn config_default<T: Real>(
    preset: u32,
    scheme: u32,
) -> Result<AhpfConfigSpecOf<T>, AhpfStatus> {
    let b = builder::<T>(preset, scheme)?;
    Ok(AhpfConfigSpecOf {
        preset,
        scheme,
        gains: AhpfGainsOf::from_core(b.config.gains()),
    })
}

/// The validated configuration of a spec: the preset's, with the spec's gains.
pub fn build<T: Real>(spec: &AhpfConfigSpecOf<T>) -> Result<Config<T>, AhpfStatus> {
    let b = builder::<T>(spec.preset, spec.scheme)?;
    Ok(b.gains(spec.gains.to_core()).build()?)
}

/// Validates the spec at `spec`.
///
/// # Safety
/// `spec` is NULL or readable for one spec.
pub unsafe fn config_validate<T: Real>(spec: *const AhpfConfigSpecOf<T>) -> Result<(), AhpfStatus> {
    // SAFETY: forwarded contract.
    let spec = unsafe { read_in(spec, AhpfArg::Spec)? };
    build(&spec).map(|_| ())
}

/// Writes the spec of `preset` and `scheme` to `out`.
///
/// # Safety
/// `out` is NULL or writable for one spec.
pub unsafe fn config_default_into<T: Real>(
    preset: u32,
    scheme: u32,
    out: *mut AhpfConfigSpecOf<T>,
) -> Result<(), AhpfStatus> {
    check_ptr(out, AhpfArg::Out)?;
    let spec = config_default::<T>(preset, scheme)?;
    // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
    unsafe { out.write(spec) };
    Ok(())
}

/// Builds the spec's controller into `storage` and points `*out` at it.
///
/// # Safety
/// `storage` is NULL or writable for `storage_size` bytes and not in use by anything else;
/// `spec` is NULL or readable for one spec; `out` is NULL or writable for one pointer.
pub unsafe fn controller_init<T: Real>(
    storage: *mut c_void,
    storage_size: usize,
    spec: *const AhpfConfigSpecOf<T>,
    out: *mut *mut c_void,
) -> Result<(), AhpfStatus> {
    check_ptr(out, AhpfArg::Out)?;
    let slot = check_buffer::<Controller<T>>(storage, storage_size)?;
    // SAFETY: forwarded contract.
    let spec = unsafe { read_in(spec, AhpfArg::Spec)? };
    let ctrl = Controller::new(build(&spec)?);
    // SAFETY: `check_buffer` accepted `slot`; writable and unused (the caller's contract).
    unsafe { write_slot(slot, T::CONTROLLER_TAG, ctrl) };
    // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
    unsafe { out.write(storage) };
    Ok(())
}

/// The controller at `ctrl`.
///
/// # Safety
/// `ctrl` is NULL, or from a successful `controller_init::<T>` and not written during `'a`,
/// or points at 8 readable bytes.
unsafe fn controller<'a, T: Real>(ctrl: *const c_void) -> Result<&'a Controller<T>, AhpfStatus> {
    // SAFETY: forwarded contract.
    unsafe { slot_ref(ctrl, T::CONTROLLER_TAG, AhpfArg::Controller) }
}

/// Writes `ctrl`'s initial state into `storage` and points `*out` at it.
///
/// # Safety
/// `ctrl` as for `controller`; `storage` as for [`controller_init`], not overlapping
/// `ctrl`; `out` is NULL or writable for one pointer.
pub unsafe fn state_init<T: Real>(
    ctrl: *const c_void,
    storage: *mut c_void,
    storage_size: usize,
    out: *mut *mut c_void,
) -> Result<(), AhpfStatus> {
    check_ptr(out, AhpfArg::Out)?;
    // SAFETY: forwarded contract.
    let ctrl = unsafe { controller::<T>(ctrl)? };
    let slot = check_buffer::<State<T>>(storage, storage_size)?;
    let state = ctrl.initial_state();
    // SAFETY: `check_buffer` accepted `slot`; writable, unused, not the controller's.
    unsafe { write_slot(slot, T::STATE_TAG, state) };
    // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
    unsafe { out.write(storage) };
    Ok(())
}

/// The state at `state`, exclusive.
///
/// # Safety
/// `state` is NULL, or from a successful `state_init::<T>` and not otherwise accessed during
/// `'a`, or points at 8 readable bytes.
unsafe fn state_mut<'a, T: Real>(state: *mut c_void) -> Result<&'a mut State<T>, AhpfStatus> {
    // SAFETY: forwarded contract.
    unsafe { slot_mut(state, T::STATE_TAG, AhpfArg::State) }
}

/// Puts the state back to `ctrl`'s initial state (every estimate at its initial value).
///
/// # Safety
/// As for `controller` and `state_mut`; the two do not overlap.
pub unsafe fn state_reset<T: Real>(
    ctrl: *const c_void,
    state: *mut c_void,
) -> Result<(), AhpfStatus> {
    // SAFETY: forwarded contract.
    let (ctrl, state) = unsafe { controller_and_state::<T>(ctrl, state)? };
    *state = ctrl.initial_state();
    Ok(())
}

/// The controller at `ctrl` and the state at `state`, checked.
///
/// # Safety
/// As for `controller` and `state_mut`; the two do not overlap.
pub unsafe fn controller_and_state<'a, T: Real>(
    ctrl: *const c_void,
    state: *mut c_void,
) -> Result<(&'a Controller<T>, &'a mut State<T>), AhpfStatus> {
    // SAFETY: forwarded contract.
    let ctrl = unsafe { controller::<T>(ctrl)? };
    // SAFETY: forwarded contract.
    let state = unsafe { state_mut::<T>(state)? };
    Ok((ctrl, state))
}

/// The number of successful steps of the state, into `out`.
///
/// # Safety
/// As for `state_mut`; `out` is NULL or writable for one `u64`.
pub unsafe fn state_steps<T: Real>(state: *mut c_void, out: *mut u64) -> Result<(), AhpfStatus> {
    check_ptr(out, AhpfArg::Out)?;
    // SAFETY: forwarded contract.
    let n = unsafe { state_mut::<T>(state)? }.steps();
    // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
    unsafe { out.write(n) };
    Ok(())
}

/// One control period: the command (and, when `diag` is not NULL, the diagnostics) for the
/// measurement, reference and `dt` (s since the previous successful step).
///
/// # Safety
/// `ctrl` and `state` as for `controller` and `state_mut`, not overlapping; `m`, `r`
/// NULL or readable for one of their type; `cmd` NULL or writable for one command; `diag`
/// NULL or writable for one diagnostics; `cmd` and `diag` not overlapping `ctrl` or `state`.
pub unsafe fn step<T: Real>(
    ctrl: *const c_void,
    state: *mut c_void,
    m: *const AhpfMeasurementOf<T>,
    r: *const AhpfReferenceOf<T>,
    dt: T,
    cmd: *mut AhpfCommandOf<T>,
    diag: *mut AhpfDiagnosticsOf<T>,
) -> Result<(), AhpfStatus> {
    // SAFETY: forwarded contract.
    let ctrl = unsafe { controller::<T>(ctrl)? };
    // SAFETY: forwarded contract; the inputs are read into the core's types here, before
    // any output is written.
    let m = unsafe { ref_in(m, AhpfArg::Measurement)? }.to_core()?;
    // SAFETY: as above.
    let r = unsafe { ref_in(r, AhpfArg::Reference)? }.to_core()?;
    check_ptr(cmd, AhpfArg::Command)?;
    if !diag.is_null() {
        check_ptr(diag, AhpfArg::Diagnostics)?;
    }
    // SAFETY: forwarded contract.
    let state = unsafe { state_mut::<T>(state)? };
    // Read in place: moving the command out of the result would copy it (0.4 KB in f64).
    let res = ctrl.step(state, &m, &r, dt);
    let c = match &res {
        Ok(c) => c,
        Err(e) => return Err(AhpfStatus::from(*e)),
    };
    // SAFETY: non-NULL and aligned (checked), writable and not the controller's or the
    // state's (the caller's contract); the borrows of both ended with the step.
    unsafe { cmd.write(AhpfCommandOf::from_core(c)) };
    if !diag.is_null() {
        // SAFETY: as for `cmd`.
        unsafe { diag.write(AhpfDiagnosticsOf::from_core(&c.diagnostics)) };
    }
    Ok(())
}
