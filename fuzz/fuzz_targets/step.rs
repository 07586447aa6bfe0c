//! libFuzzer target: arbitrary bytes → a sequence of `(Measurement, Reference, dt)` calls of
//! `Controller::step`, on f64 and f32, AHPF or CHPF (see `ahpf_fuzz::run` for the decoding
//! and the assertions). `cargo +nightly fuzz run step`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ahpf_fuzz::run(data);
});
