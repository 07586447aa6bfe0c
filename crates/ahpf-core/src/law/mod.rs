//! The adaptive hybrid position/force law (paper eqs. 20–49), its extensions and its
//! non-adaptive twin.
//!
//! One [`Controller`] holds a validated [`Config`]; all mutable data lives in [`State`].
//! [`Controller::step`] validates its inputs, computes everything into locals and commits the
//! new state only when the whole step succeeded, so a rejected input leaves every estimate
//! and integrator unchanged. It returns the command together with the step's [`Diagnostics`].
//!
//! One pure function per equation, in the submodules: [`integrals`] (eqs. 21–24),
//! [`reference`](mod@reference) (eqs. 25–29), [`torque`] (eq. 44), [`adaptation`] (eqs. 45–49),
//! [`internal`] (the internal-wrench basis, eqs. 12–13 extended), [`contact_state`] (contact
//! detection and gating).

pub mod adaptation;
mod commit;
pub mod contact_state;
pub mod integrals;
pub mod internal;
pub mod reference;
mod sense;
mod stages;
mod state;
mod step;
pub mod tare;
pub mod torque;
mod validate;

use nalgebra::{RealField, SVector, Vector2, Vector3, Vector6};

use crate::config::Config;
use crate::error::StepError;
use crate::estimators::{ComEstimator, RlsEstimator, VisionFilter};
use crate::types::{Command, Measurement, Reference};

pub use adaptation::AtBound;
use state::Previous;
pub use state::{BoundTimes, Diagnostics, Estimates, State};
pub use tare::{TarePhase, TareStatus};
/// reported 1σ is within this fraction of its value (10 %); until then the initial guess is.
pub const JOD_CENTRE_MAX_REL_STD: f64 = 0.1;

/// AHPF or CHPF (per [`Config`]'s scheme) behind one interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<T: RealField + Copy> {
    config: Config<T>,
}

#[inline]
pub(crate) fn xy<T: RealField + Copy>(v: &Vector3<T>) -> Vector2<T> {
    Vector2::new(v.x, v.y)
}

#[inline]
pub(crate) fn finite<T: RealField + Copy, const N: usize>(v: &SVector<T, N>) -> bool {
    // Over the plain array: nalgebra's strided iterator costs several times more here.
    let [a] = &v.data.0;
    // No short-circuit: the test vectorises.
    crate::all_finite(a)
}

#[inline]
pub(crate) fn split<T: RealField + Copy>(v: &Vector6<T>) -> [Vector3<T>; 2] {
    [
        v.fixed_rows::<3>(0).into_owned(),
        v.fixed_rows::<3>(3).into_owned(),
    ]
}

#[inline]
pub(crate) fn join<T: RealField + Copy>(a: &Vector3<T>, b: &Vector3<T>) -> Vector6<T> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

impl<T: RealField + Copy> Controller<T> {
    /// A controller for a validated configuration.
    pub fn new(config: Config<T>) -> Self {
        Self { config }
    }

    /// The configuration.
    pub fn config(&self) -> &Config<T> {
        &self.config
    }

    /// The diagnostics before any step (what a log shows at t = 0): the identified mass and
    /// inertia at their initial guesses, every signal zero, nothing in contact. A step's own
    /// come back in [`Command::diagnostics`]; the state does not keep them.
    pub fn initial_diagnostics(&self) -> Diagnostics<T> {
        let i = &self.config.initial;
        let z3 = Vector3::zeros();
        Diagnostics {
            com_eq19: Vector2::zeros(),
            com_rls: Vector2::zeros(),
            com_used: Vector2::zeros(),
            mass_rls_kg: i.inertial.mass_kg,
            inertia_rls_kgm2: i.inertial.inertia_kgm2,
            mass_contact_kg: i.inertial.mass_kg,
            lambda_t_hat: T::zero(),
            lambda_i: T::zero(),
            lambda_i_vec: z3,
            penetration_m: T::zero(),
            in_contact: false,
            force_terms_active: false,
            dl_ft: T::zero(),
            dl_fi: T::zero(),
            dl_fi_vec: z3,
            s: Vector6::zeros(),
            qd_r: Vector6::zeros(),
            xd_t_hat: z3,
            rt_jt: z3,
            at_bound: AtBound::default(),
            tare: tare::TareStatus::none(),
        }
    }

    /// The state at t = 0: every estimate at its configured initial value.
    pub fn initial_state(&self) -> State<T> {
        let i = &self.config.initial;
        let z3 = Vector3::zeros();
        State {
            est: state::Buffered::new(Estimates {
                theta_k: i.theta_k,
                theta_d: i.theta_d,
                theta_jod: i.theta_jod,
                theta_ft: i.theta_ft,
                theta_fi: i.theta_fi,
            }),
            com: ComEstimator::new(i.com_f_hat),
            rls: state::Buffered::new(RlsEstimator::new(&self.config.rls, &i.inertial)),
            vision: state::Buffered::new(VisionFilter::default()),
            wrench_delay: Default::default(),
            wrench_fusion: Default::default(),
            grasp_bias: crate::estimators::GraspBiasEstimator::new(
                &i.theta_d,
                &i.theta_k,
                &self
                    .config
                    .grasp_bias
                    .unwrap_or_else(crate::estimators::GraspBiasConfig::standard),
                self.config.rls.bias_frame,
            ),
            pending_fusion: None,
            step_trig: None,
            dl_ft: T::zero(),
            dl_fi: z3,
            in_contact: false,
            approach_m: T::zero(),
            prev: None,
            tare: None,
            bound_time_s: BoundTimes::zero(),
            steps: 0,
        }
    }

    /// One control period (eqs. 15, 19–49) with the internal-wrench reference
    /// `(λ_Id, 0, 0)`: squeeze `r.lambda_id`, no internal moment, no shear.
    ///
    /// `dt` is the time since the previous *successful* call, s (it scales the integrators and
    /// divides the finite differences of eq. 28). Returns the saturated joint torques and the
    /// step's diagnostics, or an error that leaves `state` unchanged.
    pub fn step(
        &self,
        state: &mut State<T>,
        m_raw: &Measurement<T>,
        r: &Reference<T>,
        dt: T,
    ) -> Result<Command<T>, StepError> {
        let z = T::zero();
        self.step_with_internal(state, m_raw, r, &Vector3::new(r.lambda_id, z, z), dt)
    }

    /// [`Self::step`] with any internal-wrench reference `λ_Id = (squeeze, moment, shear)`, N
    /// (components as [`internal::InternalBasis::components`] measures them). With the paper's
    /// squeeze-only law only the first component is used.
    pub fn step_with_internal(
        &self,
        state: &mut State<T>,
        m_raw: &Measurement<T>,
        r: &Reference<T>,
        lambda_id: &Vector3<T>,
        dt: T,
    ) -> Result<Command<T>, StepError> {
        // The RLS and the adaptive estimates are written into their spares
        // (`state::Buffered`) and committed only by a successful step, so an error leaves
        // `state` as it was without saving anything first.
        let out = self.run_step(state, m_raw, r, lambda_id, dt);
        if out.is_err() {
            // The step's scratch is empty between steps.
            state.pending_fusion = None;
            state.step_trig = None;
        }
        out
    }
}
