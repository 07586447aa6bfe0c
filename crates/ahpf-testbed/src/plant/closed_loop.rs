//! The S2 closed loop every consumer shares (firmware, Cortex-M build, benches, callgrind
//! example): measure, step, apply, with the conversions between the plant's f64 and the
//! controller's scalar type.

use ahpf_core::{Measurement, Reference, Surface};
use nalgebra::{RealField, Vector2, Vector3, Vector6};

use super::{DT, Plant, PlantError, s2_reference};

/// Converts a measurement to the controller's scalar type.
pub fn measurement_as<T: RealField + Copy>(m: &Measurement<f64>) -> Measurement<T> {
    let c3 = |v: &Vector3<f64>| v.map(|x| T::from_subset(&x));
    Measurement {
        q: m.q.map(|x| T::from_subset(&x)),
        qd: m.qd.map(|x| T::from_subset(&x)),
        x_e: [c3(&m.x_e[0]), c3(&m.x_e[1])],
        xd_e: [c3(&m.xd_e[0]), c3(&m.xd_e[1])],
        x_t: c3(&m.x_t),
        xd_t: c3(&m.xd_t),
        f_e: [c3(&m.f_e[0]), c3(&m.f_e[1])],
        vision_fresh: m.vision_fresh,
    }
}

/// Converts a reference to the controller's scalar type.
pub fn reference_as<T: RealField + Copy>(r: &Reference<f64>) -> Reference<T> {
    let c3 = |v: &Vector3<f64>| v.map(|x| T::from_subset(&x));
    let c2 = |v: &Vector2<f64>| v.map(|x| T::from_subset(&x));
    Reference {
        x_td: c3(&r.x_td),
        xd_td: c3(&r.xd_td),
        xdd_td: c3(&r.xdd_td),
        lambda_id: T::from_subset(&r.lambda_id),
        lambda_td: T::from_subset(&r.lambda_td),
        surface: match r.surface {
            Surface::None => Surface::None,
            Surface::Flat { point, normal } => Surface::Flat {
                point: c2(&point),
                normal: c2(&normal),
            },
            Surface::Disc { centre, radius } => Surface::Disc {
                centre: c2(&centre),
                radius: T::from_subset(&radius),
            },
        },
    }
}

/// Torques back to the plant's f64.
pub fn torque_f64<T: RealField + Copy>(tau: &Vector6<T>) -> Vector6<f64> {
    tau.map(|x| x.to_subset().unwrap_or(f64::NAN))
}

/// Why a closed-loop run stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoopError {
    /// The controller rejected a step (cycle index and error).
    Controller(usize, ahpf_core::StepError),
    /// The plant failed (cycle index and error).
    Plant(usize, PlantError),
}

/// Runs `n` cycles of the S2 closed loop at [`DT`]: measure, step, `visit(k, m, r, state,
/// command)` with the state *before* step `k` and the command (torque and diagnostics) the
/// step returned, apply the torque to the plant.
pub fn closed_loop<T: RealField + Copy>(
    ctrl: &ahpf_core::Controller<T>,
    state: &mut ahpf_core::State<T>,
    plant: &mut Plant,
    n: usize,
    mut visit: impl FnMut(
        usize,
        &Measurement<f64>,
        &Reference<f64>,
        &ahpf_core::State<T>,
        &ahpf_core::Command<T>,
    ),
) -> Result<(), LoopError> {
    let dt = T::from_subset(&DT);
    for k in 0..n {
        let m = plant.measurement();
        let r = s2_reference(plant.time_s());
        let before = *state;
        let cmd = ctrl
            .step(state, &measurement_as(&m), &reference_as(&r), dt)
            .map_err(|e| LoopError::Controller(k, e))?;
        visit(k, &m, &r, &before, &cmd);
        plant
            .step(&torque_f64(&cmd.tau), DT)
            .map_err(|e| LoopError::Plant(k, e))?;
    }
    Ok(())
}
