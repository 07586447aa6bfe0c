//! The crate's tests: the checked-in header, the error paths through the extern functions,
//! the ABI against the Rust API bit for bit, and random inputs through the ABI.

// Tests fail by panicking.
#![allow(
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::type_complexity
)]

mod bitwise;
mod errors;
mod fuzz;
mod header;
mod support;
mod tare;
