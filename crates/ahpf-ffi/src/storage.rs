//! Caller-owned storage: the sizes and alignments of the controller and state buffers, the
//! sizes of the plain-data structs (checked at compile time here and in `ahpf.h`), and the
//! pointer checks every function runs before any dereference.
//!
//! A controller or state is stored as a tag word followed by the value. The tag says that an
//! `*_init` function wrote the buffer, for which scalar type; a buffer with another tag
//! (never initialised, or of the other scalar type) is refused with
//! `AHPF_CODE_NOT_INITIALISED`. The library keeps no pointer to any buffer between calls.

use core::ffi::c_void;
use core::mem::{align_of, size_of};

use ahpf_core::{Controller, State};

use crate::status::{AhpfArg, AhpfCode, AhpfStatus};
use crate::types::{
    AhpfCommand, AhpfConfigSpec, AhpfDiagnostics, AhpfF32Command, AhpfF32ConfigSpec,
    AhpfF32Diagnostics, AhpfF32Measurement, AhpfF32Reference, AhpfMeasurement, AhpfReference,
};

/// Bytes of storage for an `f64` controller (`ahpf_controller_init`).
pub const AHPF_CONTROLLER_SIZE: usize = 3072;
/// Alignment of the storage for an `f64` controller, bytes.
pub const AHPF_CONTROLLER_ALIGN: usize = 8;
/// Bytes of storage for an `f64` state (`ahpf_state_init`).
pub const AHPF_STATE_SIZE: usize = 12288;
/// Alignment of the storage for an `f64` state, bytes.
pub const AHPF_STATE_ALIGN: usize = 8;
/// Bytes of storage for an `f32` controller (`ahpf_f32_controller_init`).
pub const AHPF_F32_CONTROLLER_SIZE: usize = 1536;
/// Alignment of the storage for an `f32` controller, bytes.
pub const AHPF_F32_CONTROLLER_ALIGN: usize = 8;
/// Bytes of storage for an `f32` state (`ahpf_f32_state_init`).
pub const AHPF_F32_STATE_SIZE: usize = 6144;
/// Alignment of the storage for an `f32` state, bytes.
pub const AHPF_F32_STATE_ALIGN: usize = 8;

/// `sizeof(AhpfConfigSpec)`.
pub const AHPF_CONFIG_SPEC_SIZE: usize = 160;
/// `sizeof(AhpfMeasurement)`.
pub const AHPF_MEASUREMENT_SIZE: usize = 296;
/// `sizeof(AhpfReference)`.
pub const AHPF_REFERENCE_SIZE: usize = 136;
/// `sizeof(AhpfCommand)`.
pub const AHPF_COMMAND_SIZE: usize = 56;
/// `sizeof(AhpfDiagnostics)`.
pub const AHPF_DIAGNOSTICS_SIZE: usize = 320;
/// `sizeof(AhpfF32ConfigSpec)`.
pub const AHPF_F32_CONFIG_SPEC_SIZE: usize = 84;
/// `sizeof(AhpfF32Measurement)`.
pub const AHPF_F32_MEASUREMENT_SIZE: usize = 148;
/// `sizeof(AhpfF32Reference)`.
pub const AHPF_F32_REFERENCE_SIZE: usize = 68;
/// `sizeof(AhpfF32Command)`.
pub const AHPF_F32_COMMAND_SIZE: usize = 32;
/// `sizeof(AhpfF32Diagnostics)`.
pub const AHPF_F32_DIAGNOSTICS_SIZE: usize = 164;

/// Storage for one `f64` controller, with the size and alignment it needs.
#[repr(C)]
pub struct AhpfControllerStorage {
    /// Opaque.
    pub words: [u64; 384],
}

/// Storage for one `f64` state.
#[repr(C)]
pub struct AhpfStateStorage {
    /// Opaque.
    pub words: [u64; 1536],
}

/// Storage for one `f32` controller.
#[repr(C)]
pub struct AhpfF32ControllerStorage {
    /// Opaque.
    pub words: [u64; 192],
}

/// Storage for one `f32` state.
#[repr(C)]
pub struct AhpfF32StateStorage {
    /// Opaque.
    pub words: [u64; 768],
}

/// An initialised `f64` controller in caller storage (opaque; from `ahpf_controller_init`).
pub struct AhpfController {
    _opaque: [u8; 0],
}

/// An initialised `f64` state in caller storage (opaque; from `ahpf_state_init`).
pub struct AhpfState {
    _opaque: [u8; 0],
}

/// An initialised `f32` controller in caller storage (opaque).
pub struct AhpfF32Controller {
    _opaque: [u8; 0],
}

/// An initialised `f32` state in caller storage (opaque).
pub struct AhpfF32State {
    _opaque: [u8; 0],
}

/// What a buffer holds after `*_init`: the tag, then the value.
#[repr(C)]
pub struct Slot<X> {
    tag: u64,
    value: X,
}

/// `size_of` and `align_of` of a slot of `X`.
pub const fn slot_layout<X>() -> (usize, usize) {
    (size_of::<Slot<X>>(), align_of::<Slot<X>>())
}

const fn fits<X>(size: usize, align: usize) -> bool {
    let (s, a) = slot_layout::<X>();
    s <= size && a <= align && size.is_multiple_of(8) && align.is_power_of_two()
}

const _: () = assert!(fits::<Controller<f64>>(
    AHPF_CONTROLLER_SIZE,
    AHPF_CONTROLLER_ALIGN
));
const _: () = assert!(fits::<State<f64>>(AHPF_STATE_SIZE, AHPF_STATE_ALIGN));
const _: () = assert!(fits::<Controller<f32>>(
    AHPF_F32_CONTROLLER_SIZE,
    AHPF_F32_CONTROLLER_ALIGN
));
const _: () = assert!(fits::<State<f32>>(
    AHPF_F32_STATE_SIZE,
    AHPF_F32_STATE_ALIGN
));
const _: () = assert!(size_of::<AhpfControllerStorage>() == AHPF_CONTROLLER_SIZE);
const _: () = assert!(size_of::<AhpfStateStorage>() == AHPF_STATE_SIZE);
const _: () = assert!(size_of::<AhpfF32ControllerStorage>() == AHPF_F32_CONTROLLER_SIZE);
const _: () = assert!(size_of::<AhpfF32StateStorage>() == AHPF_F32_STATE_SIZE);
const _: () = assert!(size_of::<AhpfConfigSpec>() == AHPF_CONFIG_SPEC_SIZE);
const _: () = assert!(size_of::<AhpfMeasurement>() == AHPF_MEASUREMENT_SIZE);
const _: () = assert!(size_of::<AhpfReference>() == AHPF_REFERENCE_SIZE);
const _: () = assert!(size_of::<AhpfCommand>() == AHPF_COMMAND_SIZE);
const _: () = assert!(size_of::<AhpfDiagnostics>() == AHPF_DIAGNOSTICS_SIZE);
const _: () = assert!(size_of::<AhpfF32ConfigSpec>() == AHPF_F32_CONFIG_SPEC_SIZE);
const _: () = assert!(size_of::<AhpfF32Measurement>() == AHPF_F32_MEASUREMENT_SIZE);
const _: () = assert!(size_of::<AhpfF32Reference>() == AHPF_F32_REFERENCE_SIZE);
const _: () = assert!(size_of::<AhpfF32Command>() == AHPF_F32_COMMAND_SIZE);
const _: () = assert!(size_of::<AhpfF32Diagnostics>() == AHPF_F32_DIAGNOSTICS_SIZE);

/// `p` non-NULL and aligned for `X`, or the status naming `arg`.
pub fn check_ptr<X>(p: *const X, arg: AhpfArg) -> Result<(), AhpfStatus> {
    if p.is_null() {
        return Err(AhpfStatus::new(AhpfCode::NullPointer, arg));
    }
    if !p.is_aligned() {
        return Err(AhpfStatus::new(AhpfCode::Misaligned, arg));
    }
    Ok(())
}

/// A copy of the caller's `*p`, after [`check_ptr`].
///
/// # Safety
/// `p` is NULL or points at `size_of::<X>()` readable bytes; `X` is a plain-data type for
/// which every bit pattern is a value (only integers and floats, as the input structs).
pub unsafe fn read_in<X: Copy>(p: *const X, arg: AhpfArg) -> Result<X, AhpfStatus> {
    check_ptr(p, arg)?;
    // SAFETY: non-NULL and aligned (checked), readable (the caller's contract); any bit
    // pattern is a valid `X`. A copy, so the caller's buffer may alias any other argument.
    Ok(unsafe { p.read() })
}

/// The caller's `*p` borrowed for the call, after [`check_ptr`] (no copy: the step reads
/// the fields straight into the core's types).
///
/// # Safety
/// As [`read_in`], and nothing writes `*p` during `'a` (the call: inputs are read before
/// any output is written, so an output may still overlap an input).
pub unsafe fn ref_in<'a, X>(p: *const X, arg: AhpfArg) -> Result<&'a X, AhpfStatus> {
    check_ptr(p, arg)?;
    // SAFETY: non-NULL and aligned (checked), readable and unwritten during 'a (the
    // caller's contract); any bit pattern is a valid `X`.
    Ok(unsafe { &*p })
}

/// A caller buffer for a slot of `X`: non-NULL, aligned, at least `size` bytes.
pub fn check_buffer<X>(p: *mut c_void, size: usize) -> Result<*mut Slot<X>, AhpfStatus> {
    let slot = p.cast::<Slot<X>>();
    check_ptr(slot, AhpfArg::Storage)?;
    if size < size_of::<Slot<X>>() {
        return Err(AhpfStatus::new(AhpfCode::StorageTooSmall, AhpfArg::Storage));
    }
    Ok(slot)
}

/// Writes a tagged `value` into a buffer [`check_buffer`] accepted.
///
/// # Safety
/// `slot` is writable for `size_of::<Slot<X>>()` bytes and nothing else refers to it.
pub unsafe fn write_slot<X>(slot: *mut Slot<X>, tag: u64, value: X) {
    // SAFETY: aligned and large enough (`check_buffer`), writable and unaliased (the
    // caller's contract); `write` does not read or drop the old bytes.
    unsafe { slot.write(Slot { tag, value }) }
}

/// The tag of the slot at `p` after [`check_ptr`], or `AHPF_CODE_NOT_INITIALISED`.
///
/// # Safety
/// `p` is NULL or points at at least 8 readable bytes.
unsafe fn check_tag<X>(p: *const Slot<X>, tag: u64, arg: AhpfArg) -> Result<(), AhpfStatus> {
    check_ptr(p, arg)?;
    // SAFETY: non-NULL, aligned for the slot and so for its first field (checked), readable
    // for the tag word (the caller's contract). Only the tag is read before it matches.
    let t = unsafe { (&raw const (*p).tag).read() };
    if t != tag {
        return Err(AhpfStatus::new(AhpfCode::NotInitialised, arg));
    }
    Ok(())
}

/// The value in an initialised slot, shared.
///
/// # Safety
/// `p` is NULL or points at a buffer passed to a successful `*_init` for `X` (the tag then
/// proves it holds an `X`), or at 8 readable bytes whose value is not `X`'s tag; nothing
/// writes it during the borrow `'a`.
pub unsafe fn slot_ref<'a, V>(
    p: *const c_void,
    tag: u64,
    arg: AhpfArg,
) -> Result<&'a V, AhpfStatus> {
    let slot = p.cast::<Slot<V>>();
    // SAFETY: forwarded contract.
    unsafe { check_tag(slot, tag, arg)? };
    // SAFETY: the tag proves a successful init wrote a `Slot<V>` here; no writer during 'a.
    Ok(unsafe { &(*slot).value })
}

/// The value in an initialised slot, exclusive.
///
/// # Safety
/// As [`slot_ref`], and nothing else reads or writes it during `'a`.
pub unsafe fn slot_mut<'a, V>(
    p: *mut c_void,
    tag: u64,
    arg: AhpfArg,
) -> Result<&'a mut V, AhpfStatus> {
    let slot = p.cast::<Slot<V>>();
    // SAFETY: forwarded contract.
    unsafe { check_tag(slot, tag, arg)? };
    // SAFETY: the tag proves a successful init wrote a `Slot<V>` here; exclusive during 'a.
    Ok(unsafe { &mut (*slot).value })
}

const _: () = assert!(size_of::<AhpfStatus>() == 32);

/// The value of an initialised slot, for the tests' comparisons.
///
/// # Safety
/// `p` is from a successful `*_init` for `V` and not written during `'a`.
#[cfg(test)]
pub(crate) unsafe fn slot_value<'a, V>(p: *const c_void) -> &'a V {
    // SAFETY: the caller's contract.
    unsafe { &(*p.cast::<Slot<V>>()).value }
}
