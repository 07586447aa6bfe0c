//! What the law carries from one step to the next ([`State`]) and what it reports
//! ([`Estimates`], [`Diagnostics`], [`BoundTimes`]).

use nalgebra::{Matrix3, RealField, SVector, Vector2, Vector3, Vector6};

use crate::estimators::{ComEstimator, RlsEstimator, VisionFilter};

use super::adaptation::AtBound;

/// Every adaptive estimate, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates<T: RealField + Copy> {
    /// `θ̂_k`: link lengths `(l₁₁, l₁₂, l₁₃, l₂₁, l₂₂, l₂₃)`, m (eq. 49).
    pub theta_k: Vector6<T>,
    /// `θ̂_d` per arm (eq. 45), `docs/regressors.md`.
    pub theta_d: [SVector<T, 9>; 2],
    /// `θ̂_Jod = (m̂_o ϑ; Î_o ϑ)` (eq. 46).
    pub theta_jod: SVector<T, 14>,
    /// `θ̂_ft` (eq. 47).
    pub theta_ft: SVector<T, 7>,
    /// `θ̂_fI` (eq. 48).
    pub theta_fi: SVector<T, 7>,
}

/// Signals of one successful step, for logging and analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics<T: RealField + Copy> {
    /// COM estimate of eq. 19 `x̂_o`, world, m.
    pub com_eq19: Vector2<T>,
    /// COM identified by the wrist-wrench RLS, world, m.
    pub com_rls: Vector2<T>,
    /// The object model's reference point as used (eq. 19 or the RLS COM), world, m.
    pub com_used: Vector2<T>,
    /// Object mass identified by the RLS, kg.
    pub mass_rls_kg: T,
    /// Object inertia about its COM identified by the RLS, kg·m².
    pub inertia_rls_kgm2: T,
    /// Mass used by the contact estimator, kg.
    pub mass_contact_kg: T,
    /// Estimated contact force `λ̂_t` (eq. 15, signed), N; 0 in free space.
    pub lambda_t_hat: T,
    /// Measured squeeze force `λ_I = 𝓕F_e` (eq. 13), N.
    pub lambda_i: T,
    /// Measured internal-wrench components (squeeze, moment, shear) `E_mᵀF_e`, N
    /// ([`InternalBasis`](super::internal::InternalBasis); with the paper's squeeze-only law the length scale is 1 m).
    pub lambda_i_vec: Vector3<T>,
    /// Vision penetration of the tip into the known surface, m (negative outside; 0 in free
    /// space).
    pub penetration_m: T,
    /// Whether the contact detector considered the tip in contact.
    pub in_contact: bool,
    /// Whether the contact-force terms of eqs. 44 and 47 acted this step.
    pub force_terms_active: bool,
    /// Integral of the contact-force error `Δλ_Ft`, N·s (eq. 23).
    pub dl_ft: T,
    /// Integral of the squeeze-force error `Δλ_FI`, N·s (eq. 24).
    pub dl_fi: T,
    /// The internal-force integrals, one per controlled direction, N·s.
    pub dl_fi_vec: Vector3<T>,
    /// Sliding variable `s` (eq. 29) as used, rad/s.
    pub s: Vector6<T>,
    /// Reference joint rates `q̇_r` (eq. 26), rad/s.
    pub qd_r: Vector6<T>,
    /// Tip velocity estimate `ẋ̂_t` (eq. 17).
    pub xd_t_hat: Vector3<T>,
    /// `R_t J_tᵀ` as used in eq. 25 (zero in free space).
    pub rt_jt: Vector3<T>,
    /// Which estimates the projection held at a bound this step.
    pub at_bound: AtBound,
    /// Whether this step ran the tare maneuver, and the time it has left, s.
    pub tare: super::TareStatus<T>,
}

/// Values carried from one step to the next for the numerical derivatives in eq. 28.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Previous<T: RealField + Copy> {
    pub(crate) jd_pinv: [Matrix3<T>; 2],
    /// `σ₃²` of each arm's pseudoinverse (`0`: none), Newton's warm start
    /// ([`crate::pinv::damped_pinv3_warm`]).
    pub(crate) pinv_mu3: [T; 2],
    pub(crate) rt_jt: Vector3<T>,
    pub(crate) projector: Matrix3<T>,
}

/// Accumulated time each estimate spent at a projection bound, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundTimes<T> {
    /// `θ̂_k`.
    pub theta_k: T,
    /// `θ̂_d` per arm.
    pub theta_d: [T; 2],
    /// `θ̂_Jod`.
    pub theta_jod: T,
    /// `θ̂_ft`.
    pub theta_ft: T,
    /// `θ̂_fI`.
    pub theta_fi: T,
    /// Identified mass.
    pub mass: T,
    /// Identified COM.
    pub com: T,
    /// Any of the above (the union, not the sum).
    pub any: T,
}

impl<T: RealField + Copy> BoundTimes<T> {
    /// All zero.
    pub fn zero() -> Self {
        let z = T::zero();
        Self {
            theta_k: z,
            theta_d: [z, z],
            theta_jod: z,
            theta_ft: z,
            theta_fi: z,
            mass: z,
            com: z,
            any: z,
        }
    }

    /// Per estimate, the time since `earlier` (the same accumulator read at an earlier step).
    pub fn since(&self, earlier: &Self) -> Self {
        Self {
            theta_k: self.theta_k - earlier.theta_k,
            theta_d: [
                self.theta_d[0] - earlier.theta_d[0],
                self.theta_d[1] - earlier.theta_d[1],
            ],
            theta_jod: self.theta_jod - earlier.theta_jod,
            theta_ft: self.theta_ft - earlier.theta_ft,
            theta_fi: self.theta_fi - earlier.theta_fi,
            mass: self.mass - earlier.mass,
            com: self.com - earlier.com,
            any: self.any - earlier.any,
        }
    }

    /// `dt` added to the time of every estimate `at` reports at a bound, in place: a test
    /// and a branch per estimate, usually not taken (the returned copy of selects it replaced
    /// cost 80 instructions per f64 cycle; callgrind, paper preset).
    pub(crate) fn add(&mut self, at: &AtBound, dt: T) {
        let add = |t: &mut T, b: bool| {
            if b {
                *t += dt;
            }
        };
        add(&mut self.theta_k, at.theta_k);
        let [d0, d1] = &mut self.theta_d;
        add(d0, at.theta_d[0]);
        add(d1, at.theta_d[1]);
        add(&mut self.theta_jod, at.theta_jod);
        add(&mut self.theta_ft, at.theta_ft);
        add(&mut self.theta_fi, at.theta_fi);
        add(&mut self.mass, at.mass);
        add(&mut self.com, at.com);
        add(&mut self.any, at.any());
    }
}

/// A committed value and a spare that a step writes in full; the step's success commits the
/// spare by flipping an index. A failed step leaves the committed value as it was without
/// saving a copy of it first (a 0.4 KB copy per step for the estimates, 1.5 KB for the RLS).
/// Equality and `Debug` see only the committed value.
#[derive(Clone, Copy)]
pub(crate) struct Buffered<X> {
    bufs: [X; 2],
    /// `true`: `bufs[1]` is the committed value.
    second: bool,
}

impl<X: Copy> Buffered<X> {
    /// `x` committed (and as the spare).
    pub(crate) fn new(x: X) -> Self {
        Self {
            bufs: [x, x],
            second: false,
        }
    }

    /// The committed value.
    #[inline(always)]
    pub(crate) fn get(&self) -> &X {
        let [a, b] = &self.bufs;
        if self.second { b } else { a }
    }

    /// The spare (what the step in progress wrote).
    #[inline(always)]
    pub(crate) fn spare(&self) -> &X {
        let [a, b] = &self.bufs;
        if self.second { a } else { b }
    }

    /// The committed value and the spare, to be written in full.
    #[inline(always)]
    pub(crate) fn split(&mut self) -> (&X, &mut X) {
        let [a, b] = &mut self.bufs;
        if self.second { (b, a) } else { (a, b) }
    }

    /// The spare becomes the committed value.
    #[inline(always)]
    pub(crate) fn commit(&mut self) {
        self.second = !self.second;
    }
}

impl<X: Copy + PartialEq> PartialEq for Buffered<X> {
    fn eq(&self, o: &Self) -> bool {
        self.get() == o.get()
    }
}

impl<X: Copy + core::fmt::Debug> core::fmt::Debug for Buffered<X> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.get().fmt(f)
    }
}

/// The controller's mutable state: estimates, estimator states, force integrals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T: RealField + Copy> {
    /// The adaptive estimates; a step adapts into the spare (`adaptation::adapt_into`) and
    /// commits it on success.
    pub(crate) est: Buffered<Estimates<T>>,
    pub(crate) com: ComEstimator<T>,
    /// The RLS identification; a step updates the spare (`RlsEstimator::update_into`) and
    /// commits it on success.
    pub(crate) rls: Buffered<RlsEstimator<T>>,
    /// The vision pose filter; a step filters into the spare and commits it on success.
    pub(crate) vision: Buffered<VisionFilter<T>>,
    pub(crate) wrench_delay: crate::estimators::latency::WrenchDelay<T>,
    pub(crate) wrench_fusion: crate::estimators::WrenchFusion<T>,
    pub(crate) grasp_bias: crate::estimators::GraspBiasEstimator<T>,
    /// Scratch of the step in progress, read by the commits after it succeeded: the wrench
    /// fusion's next state as the preprocessing computed it, and the law's link
    /// trigonometry (each would otherwise be computed again).
    pub(crate) pending_fusion: Option<crate::estimators::WrenchFusion<T>>,
    pub(crate) step_trig: Option<crate::kinematics::DualTrig<T>>,
    pub(crate) dl_ft: T,
    pub(crate) dl_fi: Vector3<T>,
    pub(crate) in_contact: bool,
    pub(crate) approach_m: T,
    pub(crate) prev: Option<Previous<T>>,
    /// The tare phase in progress ([`super::tare`]).
    pub(crate) tare: Option<super::TarePhase<T>>,
    pub(crate) bound_time_s: BoundTimes<T>,
    pub(crate) steps: u64,
}

impl<T: RealField + Copy> State<T> {
    /// Every adaptive estimate.
    pub fn estimates(&self) -> &Estimates<T> {
        self.est.get()
    }
    /// The joint-torque identification of the grasp-line F/T bias (at its prior unless
    /// [`crate::Config::grasp_bias`] is on).
    pub fn grasp_bias(&self) -> &crate::estimators::GraspBiasEstimator<T> {
        &self.grasp_bias
    }
    /// The eq. 19 estimator state.
    pub fn com_estimator(&self) -> &ComEstimator<T> {
        &self.com
    }
    /// The vision pose filter state (filtered poses).
    pub fn vision_filter(&self) -> &VisionFilter<T> {
        self.vision.get()
    }
    /// The RLS identification state.
    pub fn rls(&self) -> &RlsEstimator<T> {
        self.rls.get()
    }
    /// Time each estimate has spent at a projection bound since the start, s.
    pub fn bound_times_s(&self) -> &BoundTimes<T> {
        &self.bound_time_s
    }
    /// The tare phase in progress, if any ([`super::Controller::begin_tare`]).
    pub fn tare(&self) -> Option<&super::TarePhase<T>> {
        self.tare.as_ref()
    }
    /// Successful steps so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
