//! `include/ahpf.h` is what cbindgen generates from the source, byte for byte.

use std::path::Path;
use std::string::String;

fn generate() -> String {
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(Path::new(dir).join("cbindgen.toml"))
        .unwrap_or_else(|e| std::panic!("cbindgen.toml: {e}"));
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .unwrap_or_else(|e| std::panic!("cbindgen: {e}"));
    let mut out = std::vec::Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).unwrap_or_else(|e| std::panic!("header not UTF-8: {e}"))
}

/// Regenerates the header and compares; `AHPF_BLESS=1` writes it instead.
#[test]
fn header_is_generated() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/ahpf.h");
    let fresh = generate();
    if std::env::var_os("AHPF_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap_or_else(|e| std::panic!("write {path:?}: {e}"));
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == fresh,
        "include/ahpf.h differs from what cbindgen generates: run \
         `AHPF_BLESS=1 cargo test header` in crates/ahpf-ffi and commit it"
    );
}
