//! Typed errors. Configuration is validated once ([`ConfigError`]); a control step can only
//! fail on bad input or a numerical breakdown ([`StepError`]), and a failed step leaves the
//! controller state untouched.

use core::fmt;

/// Which input of [`crate::Controller::step`] was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Joint angles `q`.
    JointAngles,
    /// Joint rates `q̇`.
    JointRates,
    /// Vision pose of end-effector 1 or 2 (index 0 or 1).
    EndEffectorPose(u8),
    /// Vision twist of end-effector 1 or 2.
    EndEffectorTwist(u8),
    /// Vision pose of the tip.
    TipPose,
    /// Vision twist of the tip.
    TipTwist,
    /// Wrist wrench of arm 1 or 2.
    WristWrench(u8),
    /// The reference (desired pose, twist, acceleration or forces).
    Reference,
    /// The constraint surface in the reference.
    Surface,
    /// The time step `dt`.
    TimeStep,
}

/// Why [`crate::Controller::begin_tare`] refused to start the tare phase (the state is
/// unchanged).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TareError {
    /// The configuration has no tare plan ([`crate::estimators::RlsConfig::tare`]) or does
    /// not identify the payload.
    NotConfigured,
    /// The start pose holds NaN or ±∞.
    NonFiniteStart,
}

impl fmt::Display for TareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TareError::NotConfigured => {
                write!(
                    f,
                    "no tare: the configuration has no tare plan or no identification"
                )
            }
            TareError::NonFiniteStart => write!(f, "the tare's start pose is not finite"),
        }
    }
}

impl core::error::Error for TareError {}

/// Why a control step was rejected. On any error the caller should apply its safe command
/// (see the crate README: hold the last torque for at most a few periods, then a gravity-only
/// or zero-torque brake), and may call `step` again with the next sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// An input holds NaN or ±∞.
    NonFinite(Input),
    /// `dt` is not in `(0, dt_max_s]`.
    InvalidTimeStep,
    /// A joint angle is outside the configured range (joint index 0–5).
    JointOutOfRange(u8),
    /// The two grasp points are closer than the configured minimum or their distance
    /// departs from the grasp's reference distance by more than the tolerance (m).
    GraspInconsistent {
        /// Measured distance between the grasp points, m.
        distance_m: f64,
    },
    /// The tip is farther from a grasp point than the configured tolerance allows (m).
    TipInconsistent {
        /// Measured tip-to-grasp-midpoint distance, m.
        distance_m: f64,
    },
    /// A wrist wrench exceeds the configured limit (arm index 0 or 1).
    WrenchTooLarge(u8),
    /// A rate exceeds its configured limit: joint rates, or a vision twist.
    RateTooLarge(Input),
    /// The surface is ill-defined at the tip (e.g. the tip at a disc's centre) or invalid.
    SurfaceUndefined,
    /// The singular value decomposition of an arm Jacobian did not converge.
    PseudoinverseFailed(u8),
    /// The law produced a non-finite value (numerical breakdown); nothing was committed.
    NonFiniteOutput,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::NonFinite(i) => write!(f, "non-finite value in input {i:?}"),
            StepError::InvalidTimeStep => {
                write!(f, "dt must be > 0 and <= the configured dt_max_s")
            }
            StepError::JointOutOfRange(j) => write!(f, "joint {j} is outside its configured range"),
            StepError::RateTooLarge(i) => write!(f, "{i:?} beyond its configured rate limit"),
            StepError::GraspInconsistent { distance_m } => {
                write!(
                    f,
                    "grasp points {distance_m} m apart: inconsistent with the grasp"
                )
            }
            StepError::TipInconsistent { distance_m } => {
                write!(
                    f,
                    "tip {distance_m} m from the grasp midpoint: inconsistent with the grasp"
                )
            }
            StepError::WrenchTooLarge(a) => {
                write!(f, "wrist wrench of arm {} beyond its limit", a + 1)
            }
            StepError::SurfaceUndefined => write!(f, "constraint surface undefined at the tip"),
            StepError::PseudoinverseFailed(a) => {
                write!(f, "SVD of the Jacobian of arm {} did not converge", a + 1)
            }
            StepError::NonFiniteOutput => write!(f, "the law produced a non-finite value"),
        }
    }
}

impl core::error::Error for StepError {}

/// Why a configuration was rejected by [`crate::ConfigBuilder::build`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// A parameter is NaN or ±∞ (its name).
    NonFinite(&'static str),
    /// A gain that must be positive is not (its name).
    NotPositive(&'static str),
    /// A gain that must be non-negative is negative (its name).
    Negative(&'static str),
    /// A lower bound exceeds its upper bound, or an initial estimate lies outside its bounds.
    Bounds(&'static str),
    /// A parameter is outside its admissible range (its name), e.g. a forgetting factor
    /// outside (0, 1].
    OutOfRange(&'static str),
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::NonFinite(n) => write!(f, "config `{n}` is not finite"),
            ConfigError::NotPositive(n) => write!(f, "config `{n}` must be > 0"),
            ConfigError::Negative(n) => write!(f, "config `{n}` must be >= 0"),
            ConfigError::Bounds(n) => {
                write!(f, "config `{n}`: bounds inverted or estimate outside them")
            }
            ConfigError::OutOfRange(n) => write!(f, "config `{n}` is outside its admissible range"),
        }
    }
}

impl core::error::Error for ConfigError {}
