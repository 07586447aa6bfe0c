//! The ABI's torques are the Rust API's, bit for bit, over the testbed's S2 closed loop.

use ahpf_core::{ConfigBuilder, Controller, Gains, Scheme};
use ahpf_testbed::plant::closed_loop;

use super::support::*;

fn paper_tuned_spec() -> crate::types::AhpfConfigSpec {
    let mut s = spec(0, 0);
    s.gains.gamma *= 10.0;
    s.gains.beta *= 10.0;
    s.gains.kappa *= 10.0;
    s
}

#[test]
fn abi_loop_matches_the_rust_loop_bit_for_bit() {
    let ctrl = Controller::new(
        ConfigBuilder::<f64>::paper(Scheme::Ahpf)
            .gains(Gains::tuned())
            .build()
            .unwrap_or_else(|e| std::panic!("{e}")),
    );
    let mut state = ctrl.initial_state();
    let mut plant = s2_plant();
    let mut set = Setup::new(&paper_tuned_spec());
    assert_eq!(
        set.controller(),
        &ctrl,
        "the ABI's configuration is the Rust one"
    );
    let mut compared = 0;
    let r = closed_loop(&ctrl, &mut state, &mut plant, 1500, |k, m, r, _, cmd| {
        let mut c = sentinel_command();
        ok(set.step(&measurement_abi(m), &reference_abi(r), 1e-3, &mut c));
        for (a, b) in c.tau.iter().zip(cmd.tau.iter()) {
            assert_eq!(a.to_bits(), b.to_bits(), "step {k}");
        }
        assert_eq!(c.saturated, cmd.saturated);
        compared += 1;
    });
    assert!(r.is_ok(), "{r:?}");
    assert_eq!(compared, 1500);
    assert_eq!(set.state_value(), state);
}
