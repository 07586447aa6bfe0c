//! Controller configuration, kept apart from the mutable [`crate::State`] and validated once
//! by [`ConfigBuilder::build`], so that [`crate::Controller::step`] only fails on bad input.
//!
//! Defaults are the paper's (§5): gains, the initial estimates 0.8× the plant's values, and
//! the damping of eq. 27. Where a paper value is unusable at 1 kHz the tuned preset says why.

use nalgebra::RealField;

use crate::estimators::RlsConfig;
use crate::kinematics::DualArm;

mod bounds;
mod builder;
mod gains;
mod options;
mod paper;

pub use bounds::{Bounds, InitialEstimates, Limits, ParamBounds};
pub use builder::ConfigBuilder;
pub use gains::Gains;
pub use options::{
    ContactDetection, ContactHysteresis, ContactMass, InternalControl, ObjectFrame, PositionError,
    Preset, Scheme, Sliding,
};
pub use paper::paper_system;

/// A validated controller configuration. Build it with [`ConfigBuilder`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Config<T: RealField + Copy> {
    pub(crate) scheme: Scheme,
    pub(crate) gains: Gains<T>,
    pub(crate) arm: DualArm<T>,
    pub(crate) gravity: T,
    pub(crate) initial: InitialEstimates<T>,
    pub(crate) bounds: ParamBounds<T>,
    pub(crate) limits: Limits<T>,
    pub(crate) contact_mass: ContactMass,
    pub(crate) sliding: Sliding,
    pub(crate) rls: RlsConfig<T>,
    pub(crate) vision_filter_tau_s: Option<T>,
    pub(crate) vision_heading_tau_s: Option<T>,
    pub(crate) wrench_fusion_tau_s: Option<T>,
    pub(crate) grasp_bias: Option<crate::estimators::GraspBiasConfig<T>>,
    pub(crate) vision_latency_s: T,
    pub(crate) internal: InternalControl<T>,
    pub(crate) position_error: PositionError,
    pub(crate) detection: ContactDetection<T>,
    pub(crate) object_frame: ObjectFrame,
}

impl<T: RealField + Copy> Config<T> {
    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }
    /// The gains.
    pub fn gains(&self) -> &Gains<T> {
        &self.gains
    }
    /// The arm bases.
    pub fn arm(&self) -> &DualArm<T> {
        &self.arm
    }
    /// The initial estimates.
    pub fn initial(&self) -> &InitialEstimates<T> {
        &self.initial
    }
    /// The projection bounds.
    pub fn bounds(&self) -> &ParamBounds<T> {
        &self.bounds
    }
    /// The input limits.
    pub fn limits(&self) -> &Limits<T> {
        &self.limits
    }
    /// Gravity, m/s².
    pub fn gravity(&self) -> T {
        self.gravity
    }
    /// The sliding-variable variant.
    pub fn sliding(&self) -> Sliding {
        self.sliding
    }
    /// The contact-estimator mass source.
    pub fn contact_mass(&self) -> ContactMass {
        self.contact_mass
    }
    /// The RLS settings.
    pub fn rls(&self) -> &RlsConfig<T> {
        &self.rls
    }
    /// Time constant of the vision pose filter, s (`None`: poses used raw).
    pub fn vision_filter_tau_s(&self) -> Option<T> {
        self.vision_filter_tau_s
    }
    /// Time constant of the encoder-aided headings' vision correction, s (`None`: the vision
    /// headings, filtered as the positions) ([`crate::estimators::vision`]).
    pub fn vision_heading_tau_s(&self) -> Option<T> {
        self.vision_heading_tau_s
    }
    /// Time constant of the F/T–joint-torque wrench fusion, s (`None`: the F/T wrenches as
    /// read) ([`crate::estimators::wrench`]).
    pub fn wrench_fusion_tau_s(&self) -> Option<T> {
        self.wrench_fusion_tau_s
    }
    /// The joint-torque identification of the F/T bias along the grasp line
    /// ([`crate::estimators::grasp_bias`]; `None`: off).
    pub fn grasp_bias(&self) -> Option<&crate::estimators::GraspBiasConfig<T>> {
        self.grasp_bias.as_ref()
    }
    /// The vision latency the poses are predicted over, s (0: none).
    pub fn vision_latency_s(&self) -> T {
        self.vision_latency_s
    }
    /// Which internal directions are controlled.
    pub fn internal(&self) -> InternalControl<T> {
        self.internal
    }
    /// Which part of the position error acts in contact.
    pub fn position_error(&self) -> PositionError {
        self.position_error
    }
    /// Contact detection and gating.
    pub fn detection(&self) -> ContactDetection<T> {
        self.detection
    }
    /// The object model's reference point.
    pub fn object_frame(&self) -> ObjectFrame {
        self.object_frame
    }
    /// Whether the wrist-wrench RLS runs: in AHPF always, in CHPF when something uses it.
    pub fn runs_rls(&self) -> bool {
        self.scheme == Scheme::Ahpf
            || self.contact_mass == ContactMass::Identified
            || self.object_frame == ObjectFrame::Identified
    }
}

/// The largest vision latency a configuration accepts, s: 10 periods at 1 kHz, what the
/// identification's wrench ring aligns ([`crate::estimators::latency::MAX_LATENCY_STEPS`]);
/// beyond it a first-order pose prediction is no longer a small correction at these speeds.
pub const MAX_VISION_LATENCY_S: f64 = 0.01;

/// The encoder-aided headings' time constant of [`Preset::FullWrench`], s
/// ([`ConfigBuilder::encoder_aided_headings`]).
pub const ENCODER_AIDED_HEADING_TAU_S: f64 = 0.5;

/// The F/T–joint-torque wrench fusion's typical time constant, s
/// ([`ConfigBuilder::wrench_fusion`]; opt-in).
pub const WRENCH_FUSION_TAU_S: f64 = 0.01;
