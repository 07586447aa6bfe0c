//! `ahpf`: the adaptive hybrid position/force controller of two cooperating planar arms.
//!
//! This umbrella crate re-exports the embeddable controller ([`core`], `#![no_std]`) and the
//! simulator that reproduces the paper's scenarios ([`sim`]). The top-level `tests/` and
//! `benches/` live here.
#![forbid(unsafe_code)]

pub use ahpf_core as core;
pub use ahpf_sim as sim;
