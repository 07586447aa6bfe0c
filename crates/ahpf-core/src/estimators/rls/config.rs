//! The RLS identification's settings, their typical values and their one-time validation.

use nalgebra::RealField;

use crate::error::ConfigError;

/// In which axes a wrist F/T bias is constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum BiasFrame {
    /// Constant in world axes (the simulator's `ft_bias`).
    World,
    /// Constant in the wrist frame, which turns with the object (rigid grasp): a real
    /// sensor's offset, reported in world axes after the controller's rotation.
    Wrist,
}

/// Configuration of the RLS identification.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RlsConfig<T> {
    /// Directional forgetting factor per sample `μ`, in (0, 1] (typical 0.99999: a memory of
    /// 100 s at 1 kHz along each excited direction; the payload is constant, so a long
    /// memory averages noise; 1 disables forgetting).
    pub forgetting: T,
    /// Low-pass time constant applied to both sides of the regression, s (typical 0.05: it
    /// keeps the differentiated-velocity noise in the regressor, which biases least squares
    /// towards zero (errors in variables), at 0.01 m/s² for 0.5 mm/s vision noise at 1 kHz).
    pub filter_tau_s: T,
    /// Initial covariance (diagonal) of the four payload parameters, in squared parameter
    /// units (typical 100).
    pub initial_covariance: T,
    /// Upper bound on the covariance trace: no forgetting above it (typical 1e4; must exceed
    /// `initial_covariance`).
    pub max_covariance_trace: T,
    /// After a (re)start of the filters (first sample, contact made or lost) the rows only
    /// prime the filters for this long before they update the fit, s (typical 0.25, five
    /// filter time constants): a start-up sample (e.g. a wrench not yet settled) otherwise
    /// stays in a long-memory fit for good.
    pub settle_s: T,
    /// In which axes the wrist biases are constant (typical [`BiasFrame::World`], the
    /// simulator's model).
    pub bias_frame: BiasFrame,
    /// Prior standard deviation of each wrist force-bias component, N (typical 2 for
    /// untared sensors, see [`RlsConfig::untared`]; the default 1e-3 assumes tared sensors,
    /// because a contact-force estimate that does not subtract [`RlsEstimator::bias_wrenches`](super::RlsEstimator::bias_wrenches)
    /// is better served by a mass that absorbs a vertical bias).
    pub bias_force_prior_n: T,
    /// Prior standard deviation of each wrist torque bias, N·m (typical 0.2 untared; default
    /// 1e-4, tared).
    pub bias_torque_prior_nm: T,
    /// Assumed white-noise standard deviation of a force row (both wrists together) at the
    /// sample rate, N (typical 0.7 = √2 · 0.5 N). Sets the weight of force against moment
    /// rows and of the data against the prior; the scale is then estimated online.
    pub force_noise_n: T,
    /// Assumed white-noise standard deviation of the moment row, N·m (typical 0.25: two
    /// 0.05 N·m torques plus 0.5 N on the paper grasp's 0.34 m tip→grasp lever arms).
    pub moment_noise_nm: T,
    /// A row whose prior predictive variance `hᵀPh` is below this many noise variances
    /// carries no new information and is skipped (no fit, no forgetting); dimensionless
    /// (typical 1e-9; must be below `1 − forgetting` for the fit to keep learning).
    pub excitation_min: T,
    /// Block length of the batch-means residual-variance estimate, s (typical 0.5, ten
    /// filter time constants; the part of the long-run variance a block of that length
    /// misses, 10 %, is divided out).
    pub scale_block_s: T,
}

impl<T: RealField + Copy> RlsConfig<T> {
    /// The settings every preset starts from (typical values in each field's doc).
    pub fn standard() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            forgetting: c(0.99999),
            filter_tau_s: c(0.05),
            initial_covariance: c(100.0),
            max_covariance_trace: c(1.0e4),
            settle_s: c(0.25),
            bias_frame: BiasFrame::World,
            bias_force_prior_n: c(1.0e-3),
            bias_torque_prior_nm: c(1.0e-4),
            force_noise_n: c(0.7),
            moment_noise_nm: c(0.25),
            excitation_min: c(1.0e-9),
            scale_block_s: c(0.5),
        }
    }

    /// [`Self::standard`] with the biases as real unknowns: prior 1σ 2 N per force component
    /// and 0.2 N·m per torque, for untared sensors. Use it together with a contact-force
    /// estimate built on [`RlsEstimator::unbiased`](super::RlsEstimator::unbiased) wrenches: the mass alone is then no longer
    /// the weight the sensors see.
    pub fn untared() -> Self {
        Self {
            bias_force_prior_n: T::from_subset(&2.0),
            bias_torque_prior_nm: T::from_subset(&0.2),
            ..Self::standard()
        }
    }

    /// Checks every field (called once by [`crate::ConfigBuilder::build`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let r = self;
        let pos = |v: T| v.is_finite() && v > T::zero();
        if !pos(r.filter_tau_s) {
            return Err(ConfigError::NotPositive("rls.filter_tau_s"));
        }
        if !(r.forgetting.is_finite() && r.forgetting > T::zero() && r.forgetting <= T::one()) {
            return Err(ConfigError::OutOfRange("rls.forgetting"));
        }
        if !(r.settle_s.is_finite() && r.settle_s >= T::zero()) {
            return Err(ConfigError::OutOfRange("rls.settle_s"));
        }
        if !pos(r.initial_covariance) {
            return Err(ConfigError::NotPositive("rls.initial_covariance"));
        }
        if !(r.max_covariance_trace.is_finite() && r.max_covariance_trace > r.initial_covariance) {
            return Err(ConfigError::OutOfRange("rls.max_covariance_trace"));
        }
        if !pos(r.bias_force_prior_n) {
            return Err(ConfigError::NotPositive("rls.bias_force_prior_n"));
        }
        if !pos(r.bias_torque_prior_nm) {
            return Err(ConfigError::NotPositive("rls.bias_torque_prior_nm"));
        }
        if !pos(r.force_noise_n) {
            return Err(ConfigError::NotPositive("rls.force_noise_n"));
        }
        if !pos(r.moment_noise_nm) {
            return Err(ConfigError::NotPositive("rls.moment_noise_nm"));
        }
        if !(r.excitation_min.is_finite()
            && r.excitation_min >= T::zero()
            && r.excitation_min < T::one())
        {
            return Err(ConfigError::OutOfRange("rls.excitation_min"));
        }
        if !pos(r.scale_block_s) {
            return Err(ConfigError::NotPositive("rls.scale_block_s"));
        }
        Ok(())
    }
}
