//! `ahpf-ffi`: the C ABI of [`ahpf_core`], the adaptive hybrid position/force controller of
//! two cooperating planar 3R arms.
//!
//! `#![no_std]`, no allocator, no hidden state: as in CMSIS-DSP, the caller owns every
//! buffer. A controller and its state live in caller-provided storage whose sizes and
//! alignments are constants of `include/ahpf.h` ([`storage`]); every other argument is a
//! `#[repr(C)]` plain-data struct ([`types`]). Every function returns an [`AhpfStatus`]
//! naming what went wrong and which argument, field and index caused it ([`status`]); none
//! can panic across the boundary (the profiles abort on panic, and [`mod@panic`] traps).
//!
//! Two scalar types: `f64` (`ahpf_*`, [`abi_f64`]) and `f32` (`ahpf_f32_*`, [`abi_f32`]),
//! both thin wrappers of the generic [`api`].
//!
//! Units are SI throughout: m, rad, N, N·m, s (and their rates). Arrays of six hold arm 1
//! first: `q[6]` is arm 1's joints 1–3, then arm 2's; a pose `(x m, y m, θ rad)` and a wrench
//! `(f_x N, f_y N, τ_z N·m)` are three consecutive elements.

#![no_std]
#![forbid(unsafe_op_in_unsafe_fn)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented,
    clippy::undocumented_unsafe_blocks
)]
#![warn(missing_docs)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod abi_f32;
pub mod abi_f64;
pub mod api;
pub mod panic;
pub mod status;
pub mod storage;
pub mod tare;
#[cfg(feature = "testbed")]
pub mod testbed;
pub mod types;

#[cfg(test)]
mod tests;

pub use status::{AhpfArg, AhpfCode, AhpfInput, AhpfStatus};
