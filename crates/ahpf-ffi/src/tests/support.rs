//! What the tests share: boxed storage, a controller and state built through the ABI, and
//! the testbed's S2 samples in the ABI's types.

use std::boxed::Box;

use ahpf_testbed::plant::{self, Plant, s2_reference};

use crate::abi_f64::*;
use crate::status::{AhpfCode, AhpfStatus};
use crate::storage::{AhpfController, AhpfControllerStorage, AhpfState, AhpfStateStorage};
use crate::types::{AhpfCommand, AhpfConfigSpec, AhpfMeasurement, AhpfReference, AhpfSurface};

/// Zeroed storage of `T` on the heap.
pub fn zeroed<T>() -> Box<T> {
    // SAFETY: the storage types are arrays of `u64`, for which all-zero is a value.
    unsafe { Box::new_zeroed().assume_init() }
}

/// An `f64` controller and state in boxed caller storage.
pub struct Setup {
    pub _ctrl_mem: Box<AhpfControllerStorage>,
    pub _state_mem: Box<AhpfStateStorage>,
    pub ctrl: *mut AhpfController,
    pub state: *mut AhpfState,
}

pub fn ok(s: AhpfStatus) {
    assert_eq!(s.code, AhpfCode::Ok, "{s:?}");
}

/// A spec of `preset` and `scheme` values.
pub fn spec(preset: u32, scheme: u32) -> AhpfConfigSpec {
    let mut out = core::mem::MaybeUninit::<AhpfConfigSpec>::uninit();
    // SAFETY: `out` is writable for one spec.
    ok(unsafe { ahpf_config_default(preset, scheme, out.as_mut_ptr()) });
    // SAFETY: written by the successful call.
    unsafe { out.assume_init() }
}

impl Setup {
    /// The controller of `spec` and its initial state.
    pub fn new(spec: &AhpfConfigSpec) -> Self {
        let mut ctrl_mem = zeroed::<AhpfControllerStorage>();
        let mut state_mem = zeroed::<AhpfStateStorage>();
        let mut ctrl = core::ptr::null_mut();
        let mut state = core::ptr::null_mut();
        let cp: *mut AhpfControllerStorage = &mut *ctrl_mem;
        // SAFETY: the boxes are writable for their size, the out-pointers are locals.
        unsafe {
            ok(ahpf_controller_init(
                cp.cast(),
                core::mem::size_of::<AhpfControllerStorage>(),
                spec,
                &mut ctrl,
            ));
            let sp: *mut AhpfStateStorage = &mut *state_mem;
            ok(ahpf_state_init(
                ctrl,
                sp.cast(),
                core::mem::size_of::<AhpfStateStorage>(),
                &mut state,
            ));
        }
        Self {
            _ctrl_mem: ctrl_mem,
            _state_mem: state_mem,
            ctrl,
            state,
        }
    }

    /// The full-wrench AHPF law.
    pub fn default_law() -> Self {
        Self::new(&spec(3, 0))
    }

    /// One step through the ABI.
    pub fn step(
        &mut self,
        m: &AhpfMeasurement,
        r: &AhpfReference,
        dt: f64,
        cmd: &mut AhpfCommand,
    ) -> AhpfStatus {
        // SAFETY: every pointer is valid; the outputs are locals of the caller.
        unsafe { ahpf_step(self.ctrl, self.state, m, r, dt, cmd, core::ptr::null_mut()) }
    }

    /// A copy of the state (its value: `State`'s equality ignores the scratch a failed
    /// step may leave in its spare buffers, which no later step reads).
    pub fn state_value(&self) -> ahpf_core::State<f64> {
        // SAFETY: initialised by `ahpf_state_init`; not written during the copy.
        *unsafe { crate::storage::slot_value::<ahpf_core::State<f64>>(self.state.cast()) }
    }

    /// The controller.
    pub fn controller(&self) -> &ahpf_core::Controller<f64> {
        // SAFETY: initialised by `ahpf_controller_init`; never written again.
        unsafe { crate::storage::slot_value(self.ctrl.cast()) }
    }
}

pub fn s2_plant() -> Plant {
    Plant::s2_in_contact(plant::LAMBDA_TD / plant::K_T, plant::LAMBDA_ID)
        .unwrap_or_else(|e| std::panic!("plant: {e:?}"))
}

fn pair(v: &[nalgebra::Vector3<f64>; 2]) -> [f64; 6] {
    let [a, b] = v;
    [a.x, a.y, a.z, b.x, b.y, b.z]
}

/// The plant's measurement in the ABI's type.
pub fn measurement(p: &Plant) -> AhpfMeasurement {
    measurement_abi(&p.measurement())
}

/// A measurement in the ABI's type.
pub fn measurement_abi(m: &ahpf_core::Measurement<f64>) -> AhpfMeasurement {
    AhpfMeasurement {
        q: m.q.into(),
        qd: m.qd.into(),
        x_e: pair(&m.x_e),
        xd_e: pair(&m.xd_e),
        x_t: m.x_t.into(),
        xd_t: m.xd_t.into(),
        f_e: pair(&m.f_e),
        vision_fresh: u8::from(m.vision_fresh),
    }
}

/// The S2 reference at the plant's time in the ABI's type.
pub fn reference(p: &Plant) -> AhpfReference {
    reference_abi(&s2_reference(p.time_s()))
}

/// A reference on a flat surface in the ABI's type.
pub fn reference_abi(r: &ahpf_core::Reference<f64>) -> AhpfReference {
    let surface = match r.surface {
        ahpf_core::Surface::Flat { point, normal } => AhpfSurface {
            kind: 1,
            point: point.into(),
            normal: normal.into(),
            radius: 0.0,
        },
        _ => std::panic!("S2 is flat"),
    };
    AhpfReference {
        x_td: r.x_td.into(),
        xd_td: r.xd_td.into(),
        xdd_td: r.xdd_td.into(),
        lambda_id: r.lambda_id,
        lambda_td: r.lambda_td,
        surface,
    }
}

/// A command filled with a sentinel, to see whether a call wrote it.
pub fn sentinel_command() -> AhpfCommand {
    AhpfCommand {
        tau: [1234.5; 6],
        saturated: [true; 6],
    }
}
