//! Stage 4: the forces. The contact-force estimate of eq. 15, the contact detector, the
//! force errors `Δλ_t`, `Δλ_I` and their integrals (eqs. 21–24).

use nalgebra::{RealField, Vector2, Vector3};

use crate::config::{Config, ContactMass};
use crate::estimators::{RlsEstimator, contact_force_estimate};
use crate::law::{State, contact_state, integrals};
use crate::types::{Measurement, Reference};

use super::grasp::InternalMeasurement;
use super::payload::Payload;
use super::sensing::SurfaceAtTip;

/// The force signals of this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::law) struct ForceErrors<T: RealField + Copy> {
    /// The contact-force estimate `λ̂_t` (eq. 15, signed), N; 0 in free space.
    pub lambda_t_hat: T,
    /// The contact detector's output.
    pub in_contact: bool,
    /// Whether the contact-force terms act this step.
    pub force_on: bool,
    /// `Δλ_t = λ_td − λ̂_t` (eq. 21), N; 0 in free space.
    pub dl_t: T,
    /// `Δλ_I = λ_Id − λ_I` per controlled direction (eq. 22), N.
    pub dl_i: Vector3<T>,
    /// `Δλ_Ft` (eq. 23) before anti-windup, N·s.
    pub dl_ft: T,
    /// `Δλ_FI` (eq. 24) before anti-windup, N·s.
    pub dl_fi: Vector3<T>,
}

/// Eqs. 15, 21–24 from the pre-step integrals and detector of `state`. With the identified
/// mass the identified F/T biases are removed too: only the combination `m̂ g⃗ − b̂₁ − b̂₂`
/// enters, which the RLS knows better than either part.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(in crate::law) fn force_errors<T: RealField + Copy>(
    cfg: &Config<T>,
    state: &State<T>,
    m: &Measurement<T>,
    r: &Reference<T>,
    rls_next: &RlsEstimator<T>,
    payload: &Payload<T>,
    surf: &SurfaceAtTip<T>,
    internal: &InternalMeasurement<T>,
    dt: T,
) -> ForceErrors<T> {
    let zero = T::zero();
    let lim = &cfg.limits;
    let f_contact = match cfg.contact_mass {
        ContactMass::Identified => rls_next.unbiased(&m.f_e),
        ContactMass::Adaptive | ContactMass::Fixed => m.f_e,
    };
    let lambda_t_hat = match surf.point {
        Some(sp) => contact_force_estimate(
            &sp.normal,
            &f_contact,
            payload.mass_contact,
            cfg.gravity,
            &Vector2::zeros(),
        ),
        None => zero,
    };
    let in_contact = contact_state::in_contact(
        &cfg.detection,
        state.in_contact,
        surf.point.as_ref(),
        lambda_t_hat,
        lim.contact_threshold_n,
    );
    let has_surface = surf.point.is_some();
    let force_on = contact_state::force_terms_active(&cfg.detection, has_surface, in_contact);
    let dl_t = if has_surface {
        r.lambda_td - lambda_t_hat
    } else {
        zero
    };
    let dl_i = internal.lambda_id_used - internal.lambda_i_meas;
    let g = &cfg.gains;
    let dl_ft = integrals::contact_integral(state.dl_ft, dl_t, dt, in_contact, g.beta, lim);
    let dl_fi = integrals::internal_integral(&state.dl_fi, &dl_i, dt, lim.max_force_integral_ns);
    ForceErrors {
        lambda_t_hat,
        in_contact,
        force_on,
        dl_t,
        dl_i,
        dl_ft,
        dl_fi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::stages::fixture::Fixture;
    use crate::law::stages::{grasp, payload};

    #[test]
    fn free_space_has_no_contact_force_and_integrates_the_internal_error() {
        let f = Fixture::paper();
        let cfg = f.ctrl.config();
        let state = f.ctrl.initial_state();
        let poses = f.poses();
        let p = payload::identified_payload(cfg, state.rls(), state.estimates(), &poses);
        let chord = grasp::grasp_chord(cfg, &poses).unwrap();
        let geom = grasp::grasp_geometry(&poses, &chord, &poses.pt);
        let f_e6 = grasp::internal_wrench_reading(cfg, &state.grasp_bias, &f.m, &poses);
        let lambda_id = Vector3::new(10.0, 0.0, 0.0);
        let im = grasp::internal_measurement(&chord, &geom, None, &f_e6, &lambda_id);
        let surf = SurfaceAtTip {
            point: None,
            n3: Vector3::zeros(),
        };
        let r = f.reference();
        let fe = force_errors(cfg, &state, &f.m, &r, state.rls(), &p, &surf, &im, 1e-3);
        assert_eq!(
            (fe.lambda_t_hat, fe.dl_t, fe.in_contact, fe.force_on),
            (0.0, 0.0, false, false)
        );
        assert_eq!(fe.dl_i.x, 10.0 - im.lambda_i);
        assert!((fe.dl_fi.x - fe.dl_i.x * 1e-3).abs() < 1e-15);
    }
}
