//! The test-only ABI (cargo feature `testbed`, not in `include/ahpf.h`; declared by
//! `c/testbed.h`): the testbed's S2 plant for a control loop written in C, and a reference
//! loop that runs the same closed loop through the Rust API, so that a C program can compare
//! the ABI's torques with the Rust loop's bit for bit, step by step, on any target.
//!
//! Both live in caller storage like the controller (`AHPF_TESTBED_*_SIZE` bytes, 8-aligned).

use core::ffi::c_void;

use ahpf_core::config::Preset;
use ahpf_core::{ConfigBuilder, Controller, Gains, Scheme, State};
use ahpf_testbed::plant::{
    self, DT, LAMBDA_ID, LAMBDA_TD, Plant, measurement_as, reference_as, s2_reference, torque_f64,
};
use nalgebra::Vector6;

use crate::status::{AhpfArg, AhpfCode, AhpfStatus, status_of};
use crate::storage::{check_buffer, check_ptr, slot_mut, slot_ref, write_slot};
use crate::types::{AhpfMeasurement, AhpfReference, AhpfSurface, Real};

/// Bytes of storage for a plant.
pub const AHPF_TESTBED_PLANT_SIZE: usize = 4096;
/// Bytes of storage for a reference loop.
pub const AHPF_TESTBED_REFERENCE_SIZE: usize = 20480;

const PLANT_TAG: u64 = u64::from_le_bytes(*b"AHPFtbP\0");
const REFERENCE_TAG: u64 = u64::from_le_bytes(*b"AHPFtbR\0");

const _: () = assert!(crate::storage::slot_layout::<Plant>().0 <= AHPF_TESTBED_PLANT_SIZE);
const _: () =
    assert!(crate::storage::slot_layout::<ReferenceLoop>().0 <= AHPF_TESTBED_REFERENCE_SIZE);

/// The laws the reference loop can run: the testbed's (`ConfigBuilder::paper(Ahpf)` with
/// `Gains::tuned()`, what `firmware/` and `mcu/` run), and the default law for each scheme.
pub const AHPF_TESTBED_LAW_PAPER_TUNED: u32 = 0;
/// `ConfigBuilder::preset(FullWrench, Ahpf)`.
pub const AHPF_TESTBED_LAW_FULL_WRENCH_AHPF: u32 = 1;
/// `ConfigBuilder::preset(FullWrench, Chpf)`.
pub const AHPF_TESTBED_LAW_FULL_WRENCH_CHPF: u32 = 2;

/// A testbed plant in caller storage (opaque).
pub struct AhpfTestbedPlant {
    _opaque: [u8; 0],
}

/// A reference loop in caller storage (opaque).
pub struct AhpfTestbedReference {
    _opaque: [u8; 0],
}

fn s2_plant() -> Result<Plant, AhpfStatus> {
    Plant::s2_in_contact(LAMBDA_TD / plant::K_T, LAMBDA_ID)
        .map_err(|_| AhpfStatus::new(AhpfCode::NonFiniteOutput, AhpfArg::Storage))
}

/// Writes the S2 plant (at rest, the tip in contact) into `storage`.
///
/// # Safety
/// As `ahpf_controller_init`'s storage and `out`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_plant_init(
    storage: *mut c_void,
    storage_size: usize,
    out: *mut *mut AhpfTestbedPlant,
) -> AhpfStatus {
    let r = (|| {
        check_ptr(out, AhpfArg::Out)?;
        let slot = check_buffer::<Plant>(storage, storage_size)?;
        let p = s2_plant()?;
        // SAFETY: accepted by `check_buffer`; writable and unused (the caller's contract).
        unsafe { write_slot(slot, PLANT_TAG, p) };
        // SAFETY: non-NULL and aligned (checked), writable.
        unsafe { out.write(storage.cast()) };
        Ok(())
    })();
    status_of(r)
}

fn surface_c(s: &ahpf_core::Surface<f64>) -> AhpfSurface {
    use ahpf_core::Surface as S;
    let (kind, point, normal, radius) = match *s {
        S::None => (0, [0.0; 2], [0.0; 2], 0.0),
        S::Flat { point, normal } => (1, point.into(), normal.into(), 0.0),
        S::Disc { centre, radius } => (2, centre.into(), [0.0; 2], radius),
    };
    AhpfSurface {
        kind,
        point,
        normal,
        radius,
    }
}

fn pair(v: &[nalgebra::Vector3<f64>; 2]) -> [f64; 6] {
    let [a, b] = v;
    [a.x, a.y, a.z, b.x, b.y, b.z]
}

/// The plant's measurement now and the S2 reference at the plant's time.
///
/// # Safety
/// `plant` from `ahpf_testbed_plant_init`; `m`, `r` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_sample(
    plant: *const AhpfTestbedPlant,
    m: *mut AhpfMeasurement,
    r: *mut AhpfReference,
) -> AhpfStatus {
    let res = (|| {
        // SAFETY: forwarded contract.
        let p: &Plant = unsafe { slot_ref(plant.cast(), PLANT_TAG, AhpfArg::State)? };
        check_ptr(m, AhpfArg::Measurement)?;
        check_ptr(r, AhpfArg::Reference)?;
        let pm = p.measurement();
        let pr = s2_reference(p.time_s());
        let mc = AhpfMeasurement {
            q: pm.q.into(),
            qd: pm.qd.into(),
            x_e: pair(&pm.x_e),
            xd_e: pair(&pm.xd_e),
            x_t: pm.x_t.into(),
            xd_t: pm.xd_t.into(),
            f_e: pair(&pm.f_e),
            vision_fresh: u8::from(pm.vision_fresh),
        };
        let rc = AhpfReference {
            x_td: pr.x_td.into(),
            xd_td: pr.xd_td.into(),
            xdd_td: pr.xdd_td.into(),
            lambda_id: pr.lambda_id,
            lambda_td: pr.lambda_td,
            surface: surface_c(&pr.surface),
        };
        // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
        unsafe {
            m.write(mc);
            r.write(rc);
        }
        Ok(())
    })();
    status_of(res)
}

/// Applies `tau` (N·m, ordered as `q`) for one period of 1 ms; a plant failure comes back
/// as `AHPF_CODE_NON_FINITE_OUTPUT`.
///
/// # Safety
/// `plant` from `ahpf_testbed_plant_init`; `tau` readable for six doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_apply(
    plant: *mut AhpfTestbedPlant,
    tau: *const f64,
) -> AhpfStatus {
    let res = (|| {
        // SAFETY: forwarded contract (six doubles).
        let tau = unsafe { crate::storage::read_in(tau.cast::<[f64; 6]>(), AhpfArg::Command)? };
        // SAFETY: forwarded contract.
        let p: &mut Plant = unsafe { slot_mut(plant.cast(), PLANT_TAG, AhpfArg::State)? };
        p.step(&Vector6::from(tau), DT)
            .map_err(|_| AhpfStatus::new(AhpfCode::NonFiniteOutput, AhpfArg::State))
    })();
    status_of(res)
}

/// The true contact force on the plant's tip, N (NaN for a bad pointer).
///
/// # Safety
/// `plant` from `ahpf_testbed_plant_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_contact_force(plant: *const AhpfTestbedPlant) -> f64 {
    // SAFETY: forwarded contract.
    let p: Result<&Plant, _> = unsafe { slot_ref(plant.cast(), PLANT_TAG, AhpfArg::State) };
    p.map_or(f64::NAN, |p| p.contact_force_n())
}

/// One closed loop through the Rust API: controller, state and its own plant.
struct Loop<T: Real> {
    ctrl: Controller<T>,
    state: State<T>,
    plant: Plant,
}

// In caller storage sized for the larger variant: nothing to gain from boxing the other.
#[allow(clippy::large_enum_variant)]
enum ReferenceLoop {
    F64(Loop<f64>),
    F32(Loop<f32>),
}

fn config<T: Real>(law: u32) -> Result<ahpf_core::Config<T>, AhpfStatus> {
    let b = match law {
        AHPF_TESTBED_LAW_PAPER_TUNED => {
            ConfigBuilder::<T>::paper(Scheme::Ahpf).gains(Gains::tuned())
        }
        AHPF_TESTBED_LAW_FULL_WRENCH_AHPF => {
            ConfigBuilder::preset(Preset::FullWrench, Scheme::Ahpf)
        }
        AHPF_TESTBED_LAW_FULL_WRENCH_CHPF => {
            ConfigBuilder::preset(Preset::FullWrench, Scheme::Chpf)
        }
        _ => return Err(AhpfStatus::new(AhpfCode::InvalidEnum, AhpfArg::Spec).field(c"law")),
    };
    Ok(b.build()?)
}

fn new_loop<T: Real>(law: u32) -> Result<Loop<T>, AhpfStatus> {
    let ctrl = Controller::new(config::<T>(law)?);
    let state = ctrl.initial_state();
    Ok(Loop {
        ctrl,
        state,
        plant: s2_plant()?,
    })
}

impl<T: Real> Loop<T> {
    /// One period, as `ahpf_testbed::plant::closed_loop` runs it; the applied torque.
    fn step(&mut self) -> Result<[f64; 6], AhpfStatus> {
        let m = measurement_as::<T>(&self.plant.measurement());
        let r = reference_as::<T>(&s2_reference(self.plant.time_s()));
        let dt = T::from_subset(&DT);
        let cmd = self.ctrl.step(&mut self.state, &m, &r, dt)?;
        let tau = torque_f64(&cmd.tau);
        self.plant
            .step(&tau, DT)
            .map_err(|_| AhpfStatus::new(AhpfCode::NonFiniteOutput, AhpfArg::State))?;
        Ok(tau.into())
    }
}

/// Writes a reference loop of `law` (`AHPF_TESTBED_LAW_*`) with scalar `f32` when
/// `use_f32` is 1, else `f64`, into `storage`.
///
/// # Safety
/// As `ahpf_controller_init`'s storage and `out`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_reference_init(
    storage: *mut c_void,
    storage_size: usize,
    law: u32,
    use_f32: u32,
    out: *mut *mut AhpfTestbedReference,
) -> AhpfStatus {
    let r = (|| {
        check_ptr(out, AhpfArg::Out)?;
        let slot = check_buffer::<ReferenceLoop>(storage, storage_size)?;
        let l = if use_f32 == 1 {
            ReferenceLoop::F32(new_loop::<f32>(law)?)
        } else {
            ReferenceLoop::F64(new_loop::<f64>(law)?)
        };
        // SAFETY: accepted by `check_buffer`; writable and unused (the caller's contract).
        unsafe { write_slot(slot, REFERENCE_TAG, l) };
        // SAFETY: non-NULL and aligned (checked), writable.
        unsafe { out.write(storage.cast()) };
        Ok(())
    })();
    status_of(r)
}

/// One period of the reference loop; the torque it applied (N·m, as `f64`) into `tau`.
///
/// # Safety
/// `reference` from `ahpf_testbed_reference_init`; `tau` writable for six doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ahpf_testbed_reference_step(
    reference: *mut AhpfTestbedReference,
    tau: *mut f64,
) -> AhpfStatus {
    let tau = tau.cast::<[f64; 6]>();
    let r = (|| {
        check_ptr(tau, AhpfArg::Command)?;
        // SAFETY: forwarded contract.
        let l: &mut ReferenceLoop =
            unsafe { slot_mut(reference.cast(), REFERENCE_TAG, AhpfArg::State)? };
        let t = match l {
            ReferenceLoop::F64(l) => l.step()?,
            ReferenceLoop::F32(l) => l.step()?,
        };
        // SAFETY: non-NULL and aligned (checked), writable (the caller's contract).
        unsafe { tau.write(t) };
        Ok(())
    })();
    status_of(r)
}
