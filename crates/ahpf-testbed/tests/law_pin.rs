//! Pins every torque of the S2 closed loop bit for bit, per preset, scheme and scalar type:
//! a refactor of the law (its stages, its data layout) must leave the `paper` preset's
//! command unchanged to the last bit. FNV-1a over the bit patterns of `τ` at every period of
//! 3 000 cycles (3 s: approach, contact, sliding, every estimator adapting).
//!
//! The `paper` digests never change: a change there is a defect. The default law's digest
//! changes only with a deliberate change of that law, recorded in `CHANGELOG.md`.

use ahpf_core::config::Preset;
use ahpf_core::{ConfigBuilder, Controller, Scheme};
use ahpf_testbed::plant::{self, Plant};
use nalgebra::RealField;

const CYCLES: usize = 3_000;

/// FNV-1a, 64 bit, over the little-endian bytes of each word.
fn fnv(h: u64, word: u64) -> u64 {
    word.to_le_bytes()
        .iter()
        .fold(h, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

fn digest<T: RealField + Copy + Into<f64>>(preset: Preset, scheme: Scheme) -> u64 {
    let cfg = ConfigBuilder::<T>::preset(preset, scheme)
        .build()
        .expect("preset is valid");
    let ctrl = Controller::new(cfg);
    let mut state = ctrl.initial_state();
    let mut p = Plant::s2_in_contact(plant::LAMBDA_TD / plant::K_T, plant::LAMBDA_ID)
        .expect("S2 start pose is reachable");
    let mut h = 0xcbf2_9ce4_8422_2325;
    plant::closed_loop(&ctrl, &mut state, &mut p, CYCLES, |_, _, _, _, cmd| {
        for t in cmd.tau.iter() {
            let t: f64 = (*t).into();
            h = fnv(h, t.to_bits());
        }
    })
    .expect("S2 closed loop runs");
    h
}

fn check(name: &str, got: u64, want: u64) {
    assert_eq!(got, want, "{name}: digest {got:#018x}, pinned {want:#018x}");
}

#[test]
fn paper_preset_torques_are_bit_identical() {
    check(
        "paper ahpf f64",
        digest::<f64>(Preset::Paper, Scheme::Ahpf),
        PAPER_AHPF_F64,
    );
    check(
        "paper chpf f64",
        digest::<f64>(Preset::Paper, Scheme::Chpf),
        PAPER_CHPF_F64,
    );
    check(
        "paper ahpf f32",
        digest::<f32>(Preset::Paper, Scheme::Ahpf),
        PAPER_AHPF_F32,
    );
}

#[test]
fn default_law_torques_are_as_recorded() {
    check(
        "full-wrench ahpf f64",
        digest::<f64>(Preset::FullWrench, Scheme::Ahpf),
        FULL_WRENCH_AHPF_F64,
    );
    check(
        "full-wrench ahpf f32",
        digest::<f32>(Preset::FullWrench, Scheme::Ahpf),
        FULL_WRENCH_AHPF_F32,
    );
}

const PAPER_AHPF_F64: u64 = 0x0d06_d4c1_3d9f_9468;
const PAPER_CHPF_F64: u64 = 0x53b6_6326_6ce8_e237;
const PAPER_AHPF_F32: u64 = 0xa4c6_9a25_16a4_90ae;
const FULL_WRENCH_AHPF_F64: u64 = 0xe5b1_8057_d556_8f94;
const FULL_WRENCH_AHPF_F32: u64 = 0xd5d5_2eb0_3ade_cc5d;
