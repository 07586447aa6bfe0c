//! The crate's tests: the checked-in header, the error paths through the extern functions,
//! the ABI against the Rust API bit for bit, and random inputs through the ABI.

mod errors;
mod header;
mod support;
