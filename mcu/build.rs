//! Puts the MPS2 memory map where cortex-m-rt's `link.x` looks for `memory.x` (OUT_DIR on the
//! linker search path). The file is named `memory-mps2.x` on purpose: a `memory.x` in the crate
//! root would also be found (the linker runs there) and silently take precedence.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory-mps2.x", out.join("memory.x")).expect("copy memory-mps2.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-mps2.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=AHPF_MCU_NAME");
    println!("cargo:rerun-if-env-changed=AHPF_MCU_VARIANT");
}
