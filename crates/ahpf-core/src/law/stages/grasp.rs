//! Stage 3: the grasp at this instant and its measured internal wrench. The grasp chord, the
//! grasp geometry (`J_o`, `𝓡`, `G`, `W`, eqs. 3–4, 17) about the object's reference point, the
//! wrist wrench
//! with the identified grasp-line F/T bias removed, and the internal components of eqs. 12–13
//! (the squeeze, or every internal direction of [`InternalBasis`]).

use nalgebra::{RealField, Vector2, Vector3, Vector6};

use crate::config::{Config, InternalControl};
use crate::error::StepError;
use crate::estimators::GraspBiasEstimator;
use crate::grasp::GraspGeometry;
use crate::law::internal::InternalBasis;
use crate::law::join;
use crate::types::Measurement;

use super::sensing::Poses;

/// The grasp chord and the internal directions it defines, checked before anything is built
/// from them (so the large stage results are returned by value, never through a `Result`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct GraspChord<T: RealField + Copy> {
    /// `p₁ − p₂`, m, and its length, m.
    pub chord: Vector2<T>,
    pub chord_m: T,
    /// The length scale of the internal basis, m, and the controlled internal directions: 1
    /// (the paper's squeeze) or 3.
    pub l_scale: T,
    pub columns: usize,
}

/// The measured grasp-point distance as the error reports it, m.
#[inline(always)]
fn inconsistent<T: RealField + Copy>(chord_m: T) -> StepError {
    StepError::GraspInconsistent {
        distance_m: chord_m.to_subset().unwrap_or(f64::NAN),
    }
}

/// The grasp chord of `poses`; an error where the grasp points coincide.
#[inline(always)]
pub(in crate::law) fn grasp_chord<T: RealField + Copy>(
    cfg: &Config<T>,
    poses: &Poses<T>,
) -> Result<GraspChord<T>, StepError> {
    let chord = poses.p1 - poses.p2;
    let chord_m = chord.norm();
    let (l_scale, columns) = match cfg.internal {
        InternalControl::Squeeze => (T::one(), 1),
        InternalControl::Full { length_scale_m } => (length_scale_m, 3),
    };
    if !(chord_m > <T as approx::AbsDiffEq>::default_epsilon())
        || !InternalBasis::is_defined(chord_m, l_scale)
    {
        return Err(inconsistent(chord_m));
    }
    Ok(GraspChord {
        chord,
        chord_m,
        l_scale,
        columns,
    })
}

/// The grasp geometry (`J_o`, `𝓡`, `G`, `W`, eqs. 3–4, 17) about `x_o` (m, world), by value
/// (built into a struct with other fields it was a 0.8 KB copy every step).
#[inline(always)]
pub(in crate::law) fn grasp_geometry<T: RealField + Copy>(
    poses: &Poses<T>,
    chord: &GraspChord<T>,
    x_o: &Vector2<T>,
) -> GraspGeometry<T> {
    let squeeze = crate::grasp::squeeze_from_chord(&chord.chord, chord.chord_m);
    GraspGeometry::with_squeeze(squeeze, &poses.p1, &poses.p2, &poses.pt, x_o)
}

/// The wrist wrenches `F_e = (f₁, τ₁, f₂, τ₂)` of `m` as the internal loop reads them, N,
/// N·m. With the joint-torque fit of the F/T bias on, its grasp-line part is removed (`gb`'s
/// pre-step fit; the internal components see only their internal part).
#[inline(always)]
pub(in crate::law) fn internal_wrench_reading<T: RealField + Copy>(
    cfg: &Config<T>,
    gb: &GraspBiasEstimator<T>,
    m: &Measurement<T>,
    poses: &Poses<T>,
) -> Vector6<T> {
    let f_e6 = join(&m.f_e[0], &m.f_e[1]);
    if cfg.grasp_bias.is_some() {
        let h = gb.wrist_headings(&cfg.arm, &m.q);
        let two = T::one() + T::one();
        f_e6 - gb.internal_correction(&h, &poses.p1, &poses.p2, two)
    } else {
        f_e6
    }
}

/// The internal basis where every internal direction is controlled (`None` with the paper's
/// squeeze alone, whose components come from the measuring basis).
#[inline(always)]
pub(in crate::law) fn internal_basis<T: RealField + Copy>(
    chord: &GraspChord<T>,
) -> Option<InternalBasis<T>> {
    (chord.columns == 3)
        .then(|| InternalBasis::from_chord(&chord.chord, chord.chord_m, chord.l_scale))
}

/// The internal wrench measured and its reference, in the controlled directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct InternalMeasurement<T: RealField + Copy> {
    /// Controlled internal directions: 1 (the paper's squeeze) or 3.
    pub columns: usize,
    /// The squeeze `λ_I = 𝓕F_e` (eq. 13), N.
    pub lambda_i: T,
    /// Every internal component `E_mᵀF_e` (squeeze, moment, shear), N, for the diagnostics.
    pub lambda_vec: Vector3<T>,
    /// The components the loop controls (the squeeze alone padded with zeros), N.
    pub lambda_i_meas: Vector3<T>,
    /// Their reference `λ_Id`, N.
    pub lambda_id_used: Vector3<T>,
}

/// Eqs. 12–13 (or every internal direction, `basis`) for the wrench reading `f_e6` (N, N·m)
/// at the grasp `geom` and the reference `lambda_id` (squeeze, moment, shear), N.
#[inline(always)]
pub(in crate::law) fn internal_measurement<T: RealField + Copy>(
    chord: &GraspChord<T>,
    geom: &GraspGeometry<T>,
    basis: Option<&InternalBasis<T>>,
    f_e6: &Vector6<T>,
    lambda_id: &Vector3<T>,
) -> InternalMeasurement<T> {
    let zero = T::zero();
    let columns = chord.columns;
    let lambda_i = geom.internal_force(f_e6);
    let lambda_vec = match basis {
        Some(b) => b.components(f_e6),
        None => {
            InternalBasis::components_from_chord(&chord.chord, chord.chord_m, chord.l_scale, f_e6)
        }
    };
    let (lambda_i_meas, lambda_id_used) = if columns == 1 {
        (
            Vector3::new(lambda_i, zero, zero),
            Vector3::new(lambda_id.x, zero, zero),
        )
    } else {
        (lambda_vec, *lambda_id)
    };
    InternalMeasurement {
        columns,
        lambda_i,
        lambda_vec,
        lambda_i_meas,
        lambda_id_used,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;

    #[test]
    fn coinciding_grasp_points_report_their_measured_distance() {
        let f = Fixture::paper();
        let state = f.ctrl.initial_state();
        let mut poses = f.poses();
        poses.p1 = Vector2::new(3e-17, 0.0);
        poses.p2 = Vector2::new(0.0, 4e-17);
        let _ = state;
        match grasp_chord(f.ctrl.config(), &poses) {
            Err(StepError::GraspInconsistent { distance_m }) => {
                assert!((distance_m - 5e-17).abs() < 1e-30, "{distance_m}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_pure_squeeze_is_measured_as_the_squeeze_alone() {
        for f in [Fixture::paper(), Fixture::full_wrench()] {
            let cfg = f.ctrl.config();
            let mut m = f.m;
            let poses = f.poses();
            // 7 N pressing the grippers together along the grasp line, no moment.
            let u = (poses.p1 - poses.p2).normalize() * 7.0;
            m.f_e = [Vector3::new(-u.x, -u.y, 0.0), Vector3::new(u.x, u.y, 0.0)];
            let state = f.ctrl.initial_state();
            let chord = grasp_chord(cfg, &poses).unwrap();
            let geom = grasp_geometry(&poses, &chord, &poses.pt);
            let f_e6 = internal_wrench_reading(cfg, &state.grasp_bias, &m, &poses);
            let basis = internal_basis(&chord);
            let lambda_id = Vector3::new(5.0, 0.0, 0.0);
            let im = internal_measurement(&chord, &geom, basis.as_ref(), &f_e6, &lambda_id);
            let sqrt2 = core::f64::consts::SQRT_2;
            assert!((im.lambda_i - 7.0 * sqrt2).abs() < 1e-12, "{}", im.lambda_i);
            assert!((im.lambda_vec.x - im.lambda_i).abs() < 1e-12);
            assert!(im.lambda_vec.yz().norm() < 1e-12, "{}", im.lambda_vec);
            assert_eq!(im.lambda_id_used.x, 5.0);
            assert_eq!(basis.is_some(), im.columns == 3);
        }
    }
}
