//! Random inputs through the ABI: every call returns (no panic crosses it), its status is
//! the Rust API's error for the same input, a rejected step leaves the state as it was and
//! the command unwritten, and an accepted one gives the Rust API's torques bit for bit,
//! finite and within the torque limits.

use ahpf_core::Controller;
use proptest::prelude::*;

use super::support::*;
use crate::status::{AhpfArg, AhpfCode, AhpfStatus};
use crate::types::{AhpfMeasurement, AhpfReference};

/// A value for one field: mostly near the valid one, sometimes extreme or not finite.
fn edit() -> impl Strategy<Value = (usize, f64, bool)> {
    let value = prop_oneof![
        6 => -1e-3..1e-3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(0.0),
        1 => -1e3..1e3f64,
    ];
    // 36 measurement doubles, 16 reference doubles, dt; `true`: add, `false`: replace.
    (0..53usize, value, any::<bool>())
}

fn apply(m: &mut AhpfMeasurement, r: &mut AhpfReference, dt: &mut f64, e: (usize, f64, bool)) {
    let (i, v, add) = e;
    let slot: &mut f64 = if i < 36 {
        let p: *mut AhpfMeasurement = m;
        // SAFETY: the measurement starts with 36 consecutive doubles.
        unsafe { &mut *p.cast::<f64>().add(i) }
    } else if i < 47 {
        let p: *mut AhpfReference = r;
        // SAFETY: the reference starts with 11 consecutive doubles.
        unsafe { &mut *p.cast::<f64>().add(i - 36) }
    } else if i < 52 {
        let s = &mut r.surface;
        match i - 47 {
            0 => &mut s.point[0],
            1 => &mut s.point[1],
            2 => &mut s.normal[0],
            3 => &mut s.normal[1],
            _ => &mut s.radius,
        }
    } else {
        dt
    };
    *slot = if add { *slot + v } else { v };
}

fn same_place(a: &AhpfStatus, b: &AhpfStatus) -> bool {
    (a.code, a.arg, a.input, a.index) == (b.code, b.arg, b.input, b.index)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn random_inputs_through_the_abi(
        law in 0u32..2,
        warm in 0usize..3,
        edits in prop::collection::vec(edit(), 0..4),
        fresh in prop_oneof![8 => Just(1u8), 1 => Just(0u8), 1 => any::<u8>()],
        kind in prop_oneof![8 => Just(1u32), 1 => 0u32..3, 1 => any::<u32>()],
    ) {
        let mut set = if law == 0 { Setup::new(&spec(0, 0)) } else { Setup::default_law() };
        let mut plant = s2_plant();
        for _ in 0..warm {
            let mut c = sentinel_command();
            ok(set.step(&measurement(&plant), &reference(&plant), 1e-3, &mut c));
            plant.step(&nalgebra::Vector6::from(c.tau), 1e-3).map_err(|e| TestCaseError::fail(std::format!("{e:?}")))?;
        }
        let (mut m, mut r, mut dt) = (measurement(&plant), reference(&plant), 1e-3);
        for e in edits {
            apply(&mut m, &mut r, &mut dt, e);
        }
        m.vision_fresh = fresh;
        r.surface.kind = kind;

        let before = set.state_value();
        let mut cmd = sentinel_command();
        let s = set.step(&m, &r, dt, &mut cmd);

        // The same input through the Rust API, on a copy of the state.
        let ctrl: Controller<f64> = *set.controller();
        let mut twin = before;
        let expected = match (m.to_core(), r.to_core()) {
            (Err(e), _) | (_, Err(e)) => Err(e),
            (Ok(cm), Ok(cr)) => ctrl.step(&mut twin, &cm, &cr, dt).map_err(AhpfStatus::from),
        };
        match expected {
            Ok(c) => {
                prop_assert_eq!(s.code, AhpfCode::Ok, "{:?}", s);
                for ((a, b), lim) in cmd.tau.iter().zip(c.tau.iter()).zip(ctrl.config().limits().tau_max.iter()) {
                    prop_assert_eq!(a.to_bits(), b.to_bits());
                    prop_assert!(a.is_finite() && a.abs() <= *lim);
                }
                prop_assert!(set.state_value() == twin);
            }
            Err(e) => {
                prop_assert!(same_place(&s, &e), "ABI {:?}, Rust {:?}", s, e);
                prop_assert!(s.code != AhpfCode::Ok && s.arg != AhpfArg::Command);
                prop_assert!(set.state_value() == before, "a rejected step changed the state");
                prop_assert_eq!(cmd, sentinel_command());
            }
        }
    }
}
