//! The native module `ahpf._ahpf`: the bindings of `crates/ahpf-py` (its `#[pymodule]`,
//! whose `PyInit__ahpf` this cdylib exports), linked into the shared library that maturin
//! puts in the wheel. Nothing else is here, so that the bindings compile as an rlib, beside
//! the crates they use (see `crates/ahpf-py/Cargo.toml`).

pub use ahpf_py;
