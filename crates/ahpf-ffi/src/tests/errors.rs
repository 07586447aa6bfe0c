//! Every bad input through the extern functions: a named status, the offending argument and
//! field, and nothing written (storage, outputs and state bit-identical).

use core::ffi::{CStr, c_void};
use core::ptr::{null, null_mut};
use std::vec::Vec;

use super::support::*;
use crate::abi_f32::*;
use crate::abi_f64::*;
use crate::status::{AhpfArg, AhpfCode, AhpfInput, AhpfStatus};
use crate::storage::*;
use crate::types::{
    AhpfCommand, AhpfConfigSpec, AhpfDiagnostics, AhpfF32ConfigSpec, AhpfMeasurement,
};

fn expect(s: AhpfStatus, code: AhpfCode, arg: AhpfArg) {
    assert_eq!((s.code, s.arg), (code, arg), "{s:?}");
}

fn field(s: &AhpfStatus) -> &'static str {
    s.field_name().unwrap_or("")
}

#[test]
fn names_are_distinct_and_unknown_values_named() {
    let mut names = Vec::new();
    for v in 0..64u32 {
        // SAFETY: the names are static C strings.
        let n = unsafe { CStr::from_ptr(ahpf_code_name(v)) }
            .to_str()
            .unwrap_or("");
        if n != "AHPF_CODE_UNKNOWN" {
            assert!(!names.contains(&n), "{n} twice");
            names.push(n);
        }
    }
    assert_eq!(names.len(), 23);
    // SAFETY: as above.
    let name = |p| unsafe { CStr::from_ptr(p) }.to_str().unwrap_or("");
    assert_eq!(name(ahpf_code_name(20)), "AHPF_CODE_NON_FINITE");
    assert_eq!(name(ahpf_code_name(u32::MAX)), "AHPF_CODE_UNKNOWN");
    assert_eq!(name(ahpf_arg_name(5)), "AHPF_ARG_MEASUREMENT");
    assert_eq!(name(ahpf_arg_name(99)), "AHPF_ARG_UNKNOWN");
    assert_eq!(name(ahpf_input_name(1)), "AHPF_INPUT_JOINT_ANGLES");
    assert_eq!(name(ahpf_input_name(99)), "AHPF_INPUT_UNKNOWN");
}

#[test]
fn config_default_rejects_unknown_enums_and_null() {
    let mut out = core::mem::MaybeUninit::<AhpfConfigSpec>::uninit();
    // SAFETY: `out` is writable; NULL is checked.
    unsafe {
        let s = ahpf_config_default(4, 0, out.as_mut_ptr());
        expect(s, AhpfCode::InvalidEnum, AhpfArg::Spec);
        assert_eq!(field(&s), "preset");
        let s = ahpf_config_default(0, 2, out.as_mut_ptr());
        assert_eq!(field(&s), "scheme");
        expect(
            ahpf_config_default(0, 0, null_mut()),
            AhpfCode::NullPointer,
            AhpfArg::Out,
        );
    }
}

#[test]
fn bad_gains_are_named() {
    let base = spec(3, 0);
    let cases: [(fn(&mut AhpfConfigSpec), AhpfCode, &str); 5] = [
        (|s| s.gains.k_p = f64::NAN, AhpfCode::ConfigNonFinite, "k_p"),
        (
            |s| s.gains.alpha = 0.0,
            AhpfCode::ConfigNotPositive,
            "alpha",
        ),
        (
            |s| s.gains.sigma_d = -1.0,
            AhpfCode::ConfigNegative,
            "sigma_d",
        ),
        (
            |s| s.gains.com_nu = f64::INFINITY,
            AhpfCode::ConfigNonFinite,
            "com_nu",
        ),
        (
            |s| s.gains.damping_epsilon = -0.0,
            AhpfCode::ConfigNotPositive,
            "damping_epsilon",
        ),
    ];
    for (edit, code, name) in cases {
        let mut s = base;
        edit(&mut s);
        // SAFETY: `s` is a readable spec.
        let st = unsafe { ahpf_config_validate(&s) };
        assert_eq!((st.code, field(&st)), (code, name), "{st:?}");
        // A rejected init writes neither the storage nor `out`.
        let mut mem = zeroed::<AhpfControllerStorage>();
        let mut out = 0x10 as *mut AhpfController;
        let p: *mut AhpfControllerStorage = &mut *mem;
        // SAFETY: valid pointers.
        let st2 = unsafe { ahpf_controller_init(p.cast(), AHPF_CONTROLLER_SIZE, &s, &mut out) };
        assert_eq!((st2.code, st2.arg, st2.field), (st.code, st.arg, st.field));
        assert!(mem.words.iter().all(|w| *w == 0));
        assert_eq!(out as usize, 0x10);
    }
    let mut s = base;
    s.scheme = 9;
    // SAFETY: `s` is readable.
    let st = unsafe { ahpf_config_validate(&s) };
    assert_eq!((st.code, field(&st)), (AhpfCode::InvalidEnum, "scheme"));
    // SAFETY: NULL is checked.
    expect(
        unsafe { ahpf_config_validate(null()) },
        AhpfCode::NullPointer,
        AhpfArg::Spec,
    );
}

#[test]
fn storage_is_checked_before_any_write() {
    let s = spec(0, 0);
    let mut words: Vec<u64> = std::vec![0; AHPF_STATE_SIZE / 8 + 2];
    let base = words.as_mut_ptr().cast::<u8>();
    let mut out = null_mut();
    // SAFETY: every pointer is into `words` (large enough) or a local; the calls check them.
    unsafe {
        let misaligned = base.add(4).cast::<c_void>();
        let st = ahpf_controller_init(misaligned, AHPF_CONTROLLER_SIZE, &s, &mut out);
        expect(st, AhpfCode::Misaligned, AhpfArg::Storage);
        let st = ahpf_controller_init(base.cast(), AHPF_CONTROLLER_SIZE / 2, &s, &mut out);
        expect(st, AhpfCode::StorageTooSmall, AhpfArg::Storage);
        let st = ahpf_controller_init(null_mut(), AHPF_CONTROLLER_SIZE, &s, &mut out);
        expect(st, AhpfCode::NullPointer, AhpfArg::Storage);
        let st = ahpf_controller_init(base.cast(), AHPF_CONTROLLER_SIZE, null(), &mut out);
        expect(st, AhpfCode::NullPointer, AhpfArg::Spec);
        let st = ahpf_controller_init(base.cast(), AHPF_CONTROLLER_SIZE, &s, null_mut());
        expect(st, AhpfCode::NullPointer, AhpfArg::Out);
        let spec_mis = base.add(4).cast::<AhpfConfigSpec>();
        let st = ahpf_config_validate(spec_mis);
        expect(st, AhpfCode::Misaligned, AhpfArg::Spec);
    }
    assert!(
        words.iter().all(|w| *w == 0),
        "a rejected call wrote the storage"
    );
    assert!(out.is_null());

    let mut set = Setup::new(&s);
    let mut st_out = null_mut();
    // SAFETY: as above.
    unsafe {
        let st = ahpf_state_init(set.ctrl, base.add(4).cast(), AHPF_STATE_SIZE, &mut st_out);
        expect(st, AhpfCode::Misaligned, AhpfArg::Storage);
        let st = ahpf_state_init(set.ctrl, base.cast(), AHPF_STATE_SIZE / 2, &mut st_out);
        expect(st, AhpfCode::StorageTooSmall, AhpfArg::Storage);
        let st = ahpf_state_init(null(), base.cast(), AHPF_STATE_SIZE, &mut st_out);
        expect(st, AhpfCode::NullPointer, AhpfArg::Controller);
        // Uninitialised storage is not a controller; a state is not one either.
        let st = ahpf_state_init(base.cast(), base.cast(), AHPF_STATE_SIZE, &mut st_out);
        expect(st, AhpfCode::NotInitialised, AhpfArg::Controller);
        let st = ahpf_state_init(set.state.cast(), base.cast(), AHPF_STATE_SIZE, &mut st_out);
        expect(st, AhpfCode::NotInitialised, AhpfArg::Controller);
        let mis = (set.ctrl as *mut u8).add(4).cast::<AhpfController>();
        let st = ahpf_state_init(mis, base.cast(), AHPF_STATE_SIZE, &mut st_out);
        expect(st, AhpfCode::Misaligned, AhpfArg::Controller);
    }
    assert!(
        words.iter().all(|w| *w == 0),
        "a rejected call wrote the storage"
    );
    assert!(st_out.is_null());
    let _ = &mut set;
}

#[test]
fn scalar_types_do_not_mix() {
    let set = Setup::new(&spec(0, 0));
    let mut spec32 = core::mem::MaybeUninit::<AhpfF32ConfigSpec>::uninit();
    let mut mem = zeroed::<AhpfF32StateStorage>();
    let mut out = null_mut();
    let p: *mut AhpfF32StateStorage = &mut *mem;
    // SAFETY: valid pointers; the f64 controller is refused by the f32 function.
    unsafe {
        ok(ahpf_f32_config_default(0, 0, spec32.as_mut_ptr()));
        let st = ahpf_f32_state_init(set.ctrl.cast(), p.cast(), AHPF_F32_STATE_SIZE, &mut out);
        expect(st, AhpfCode::NotInitialised, AhpfArg::Controller);
        let mut n = 0u64;
        expect(
            ahpf_f32_state_steps(set.state.cast(), &mut n),
            AhpfCode::NotInitialised,
            AhpfArg::State,
        );
        ok(ahpf_state_steps(set.state, &mut n));
        assert_eq!(n, 0);
    }
}

/// Each measurement field set to NaN, ±∞ in turn: the step names it and writes nothing.
#[test]
fn non_finite_measurements_are_named_and_change_nothing() {
    let mut set = Setup::default_law();
    let mut plant = s2_plant();
    // A few good steps first, so the state is not the initial one.
    for _ in 0..5 {
        let mut cmd = sentinel_command();
        ok(set.step(&measurement(&plant), &reference(&plant), 1e-3, &mut cmd));
        plant
            .step(&nalgebra::Vector6::from(cmd.tau), 1e-3)
            .unwrap_or_else(|e| std::panic!("{e:?}"));
    }
    let m0 = measurement(&plant);
    let r0 = reference(&plant);
    let fields: [(AhpfInput, usize); 7] = [
        (AhpfInput::JointAngles, 0),
        (AhpfInput::JointRates, 6),
        (AhpfInput::EndEffectorPose, 12),
        (AhpfInput::EndEffectorTwist, 18),
        (AhpfInput::TipPose, 24),
        (AhpfInput::TipTwist, 27),
        (AhpfInput::WristWrench, 30),
    ];
    let lens = [6, 6, 6, 6, 3, 3, 6];
    let before = set.state_value();
    for ((input, start), len) in fields.into_iter().zip(lens) {
        for i in 0..len {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut m = m0;
                let p: *mut AhpfMeasurement = &mut m;
                // SAFETY: the struct starts with 36 consecutive doubles.
                unsafe { p.cast::<f64>().add(start + i).write(bad) };
                let mut cmd = sentinel_command();
                let s = set.step(&m, &r0, 1e-3, &mut cmd);
                assert_eq!(
                    (s.code, s.arg, s.input),
                    (AhpfCode::NonFinite, AhpfArg::Measurement, input),
                    "{s:?}"
                );
                let per_arm = matches!(
                    input,
                    AhpfInput::EndEffectorPose
                        | AhpfInput::EndEffectorTwist
                        | AhpfInput::WristWrench
                );
                if per_arm {
                    assert_eq!(s.index, i32::from(i >= 3), "{s:?}");
                }
                assert_eq!(cmd, sentinel_command(), "the command was written");
                assert!(set.state_value() == before, "the state changed");
            }
        }
    }
    // The reference and dt.
    let mut cmd = sentinel_command();
    for (bad_dt, code) in [
        (f64::NAN, AhpfCode::NonFinite),
        (f64::INFINITY, AhpfCode::NonFinite),
        (0.0, AhpfCode::InvalidTimeStep),
        (-1e-3, AhpfCode::InvalidTimeStep),
        (1.0, AhpfCode::InvalidTimeStep),
    ] {
        let s = set.step(&m0, &r0, bad_dt, &mut cmd);
        assert_eq!(
            (s.code, s.arg, s.input),
            (code, AhpfArg::Dt, AhpfInput::TimeStep),
            "{s:?}"
        );
    }
    let mut r = r0;
    r.lambda_td = f64::NAN;
    let s = set.step(&m0, &r, 1e-3, &mut cmd);
    assert_eq!(
        (s.code, s.arg, s.input),
        (
            AhpfCode::NonFinite,
            AhpfArg::Reference,
            AhpfInput::Reference
        )
    );
    let mut r = r0;
    r.surface.kind = 7;
    let s = set.step(&m0, &r, 1e-3, &mut cmd);
    assert_eq!(
        (s.code, s.input, field(&s)),
        (AhpfCode::InvalidEnum, AhpfInput::Surface, "surface.kind")
    );
    let mut r = r0;
    r.surface.normal = [0.0, 0.0];
    let s = set.step(&m0, &r, 1e-3, &mut cmd);
    assert_eq!(
        (s.arg, s.input),
        (AhpfArg::Reference, AhpfInput::Surface),
        "{s:?}"
    );
    let mut m = m0;
    m.vision_fresh = 2;
    let s = set.step(&m, &r0, 1e-3, &mut cmd);
    assert_eq!(
        (s.code, s.input),
        (AhpfCode::InvalidFlag, AhpfInput::VisionFresh)
    );
    let mut m = m0;
    m.q[4] = 10.0;
    let s = set.step(&m, &r0, 1e-3, &mut cmd);
    assert_eq!((s.code, s.index), (AhpfCode::JointOutOfRange, 4), "{s:?}");
    let mut m = m0;
    m.x_e[3] += 0.2;
    let s = set.step(&m, &r0, 1e-3, &mut cmd);
    assert_eq!(s.code, AhpfCode::GraspInconsistent, "{s:?}");
    assert!(s.value.is_finite() && s.value > 0.0, "{s:?}");
    let mut m = m0;
    m.f_e[3] = 1e6;
    let s = set.step(&m, &r0, 1e-3, &mut cmd);
    assert_eq!((s.code, s.index), (AhpfCode::WrenchTooLarge, 1), "{s:?}");
    assert_eq!(cmd, sentinel_command(), "the command was written");
    assert!(set.state_value() == before, "the state changed");
    // And the state still steps.
    ok(set.step(&m0, &r0, 1e-3, &mut cmd));
    assert!(set.state_value() != before);
}

#[test]
fn step_checks_every_pointer_first() {
    let set = Setup::default_law();
    let plant = s2_plant();
    let m = measurement(&plant);
    let r = reference(&plant);
    let mut cmd = sentinel_command();
    let mut words: Vec<u64> = std::vec![0; 64];
    let odd = words.as_mut_ptr().cast::<u8>().wrapping_add(4);
    let before = set.state_value();
    let nd: *mut AhpfDiagnostics = null_mut();
    // SAFETY: the calls check every pointer before any dereference; the valid ones are.
    unsafe {
        let (c, s) = (set.ctrl, set.state);
        expect(
            ahpf_step(null(), s, &m, &r, 1e-3, &mut cmd, nd),
            AhpfCode::NullPointer,
            AhpfArg::Controller,
        );
        expect(
            ahpf_step(c, null_mut(), &m, &r, 1e-3, &mut cmd, nd),
            AhpfCode::NullPointer,
            AhpfArg::State,
        );
        expect(
            ahpf_step(c, s, null(), &r, 1e-3, &mut cmd, nd),
            AhpfCode::NullPointer,
            AhpfArg::Measurement,
        );
        expect(
            ahpf_step(c, s, &m, null(), 1e-3, &mut cmd, nd),
            AhpfCode::NullPointer,
            AhpfArg::Reference,
        );
        expect(
            ahpf_step(c, s, &m, &r, 1e-3, null_mut(), nd),
            AhpfCode::NullPointer,
            AhpfArg::Command,
        );
        expect(
            ahpf_step(c, s, odd.cast(), &r, 1e-3, &mut cmd, nd),
            AhpfCode::Misaligned,
            AhpfArg::Measurement,
        );
        expect(
            ahpf_step(c, s, &m, &r, 1e-3, odd.cast(), nd),
            AhpfCode::Misaligned,
            AhpfArg::Command,
        );
        expect(
            ahpf_step(c, s, &m, &r, 1e-3, &mut cmd, odd.cast()),
            AhpfCode::Misaligned,
            AhpfArg::Diagnostics,
        );
        expect(
            ahpf_step(c.cast(), c.cast(), &m, &r, 1e-3, &mut cmd, nd),
            AhpfCode::NotInitialised,
            AhpfArg::State,
        );
        expect(
            ahpf_step(s.cast(), s, &m, &r, 1e-3, &mut cmd, nd),
            AhpfCode::NotInitialised,
            AhpfArg::Controller,
        );
        expect(
            ahpf_state_reset(c, null_mut()),
            AhpfCode::NullPointer,
            AhpfArg::State,
        );
        expect(
            ahpf_state_reset(null(), s),
            AhpfCode::NullPointer,
            AhpfArg::Controller,
        );
        expect(
            ahpf_state_steps(s, null_mut()),
            AhpfCode::NullPointer,
            AhpfArg::Out,
        );
    }
    assert_eq!(cmd, sentinel_command());
    assert!(set.state_value() == before);
    assert!(words.iter().all(|w| *w == 0));
}

#[test]
fn reset_returns_to_the_initial_state() {
    let set = Setup::default_law();
    let initial = set.state_value();
    let plant = s2_plant();
    let mut cmd = AhpfCommand {
        tau: [0.0; 6],
        saturated: [false; 6],
    };
    let mut diag = core::mem::MaybeUninit::<AhpfDiagnostics>::uninit();
    // SAFETY: valid pointers.
    unsafe {
        ok(ahpf_step(
            set.ctrl,
            set.state,
            &measurement(&plant),
            &reference(&plant),
            1e-3,
            &mut cmd,
            diag.as_mut_ptr(),
        ));
        let d = diag.assume_init();
        assert!(d.in_contact || d.penetration_m.is_finite());
        let mut n = 0;
        ok(ahpf_state_steps(set.state, &mut n));
        assert_eq!(n, 1);
        ok(ahpf_state_reset(set.ctrl, set.state));
        ok(ahpf_state_steps(set.state, &mut n));
        assert_eq!(n, 0);
    }
    assert_eq!(set.state_value(), set.controller().initial_state());
    assert_eq!(initial, set.controller().initial_state());
}
