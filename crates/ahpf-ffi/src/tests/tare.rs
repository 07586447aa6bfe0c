//! The tare maneuver through the ABI: begun, reported by the diagnostics, ended; refused
//! (state unchanged) where not configured or with a non-finite start.

use core::ptr::null;

use super::support::*;
use crate::status::{AhpfArg, AhpfCode};
use crate::tare::{ahpf_tare_begin, ahpf_tare_end};
use crate::types::AhpfDiagnostics;

fn step_diag(set: &mut Setup, plant: &ahpf_testbed::plant::Plant) -> AhpfDiagnostics {
    let mut cmd = sentinel_command();
    let mut d = core::mem::MaybeUninit::<AhpfDiagnostics>::uninit();
    // SAFETY: valid pointers.
    ok(unsafe {
        crate::abi_f64::ahpf_step(
            set.ctrl,
            set.state,
            &measurement(plant),
            &reference(plant),
            1e-3,
            &mut cmd,
            d.as_mut_ptr(),
        )
    });
    // SAFETY: written by the successful step.
    unsafe { d.assume_init() }
}

#[test]
fn tare_runs_and_ends_through_the_abi() {
    let mut set = Setup::default_law();
    assert!(
        set.controller().tare_plan().is_some(),
        "full-wrench AHPF has a tare plan"
    );
    let plant = s2_plant();
    // SAFETY: valid pointers; NULL start is allowed.
    ok(unsafe { ahpf_tare_begin(set.ctrl, set.state, null()) });
    let d = step_diag(&mut set, &plant);
    assert!(d.tare_active && d.tare_remaining_s > 0.0, "{d:?}");
    // SAFETY: valid pointers.
    ok(unsafe { ahpf_tare_end(set.ctrl, set.state) });
    let d = step_diag(&mut set, &plant);
    assert!(!d.tare_active && d.tare_remaining_s == 0.0, "{d:?}");
}

#[test]
fn tare_refusals_change_nothing() {
    let set = Setup::default_law();
    let before = set.state_value();
    let bad = [0.0, f64::NAN, 0.0];
    // SAFETY: valid pointers, `bad` holds three doubles.
    let s = unsafe { ahpf_tare_begin(set.ctrl, set.state, bad.as_ptr()) };
    assert_eq!(
        (s.code, s.arg),
        (AhpfCode::NonFinite, AhpfArg::Start),
        "{s:?}"
    );
    // SAFETY: NULL is checked.
    let s = unsafe { ahpf_tare_begin(null(), set.state, null()) };
    assert_eq!(
        (s.code, s.arg),
        (AhpfCode::NullPointer, AhpfArg::Controller)
    );
    assert!(set.state_value() == before);

    let paper = Setup::new(&spec(0, 0));
    if paper.controller().tare_plan().is_none() {
        let before = paper.state_value();
        // SAFETY: valid pointers.
        let s = unsafe { ahpf_tare_begin(paper.ctrl, paper.state, null()) };
        assert_eq!(
            (s.code, s.arg),
            (AhpfCode::TareNotConfigured, AhpfArg::Controller)
        );
        assert!(paper.state_value() == before);
    }
}
