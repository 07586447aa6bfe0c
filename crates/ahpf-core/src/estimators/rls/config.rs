//! The RLS identification's settings, their typical values and their one-time validation.

use nalgebra::RealField;

use crate::error::ConfigError;

use super::tare::TarePlan;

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
    /// Delay of the wrist-wrench samples relative to the vision twist samples, s (typical 0:
    /// both instantaneous at the sample time). The accelerations are velocity differences,
    /// centred half a period back; the wrench is taken there too, as the mean of the two
    /// samples for 0 and by linear interpolation towards the newer sample for a delay `δ`
    /// (weight `½ + δ/dt` on it, at most 1: delays above half a period are not compensated).
    /// A wrench that is the mean over the last integration step `h` (the simulator's) is
    /// delayed by `h/2`; an F/T sensor's anti-aliasing filter delays by its group delay. An
    /// uncompensated `δ` under the tare's 5–6 Hz biases the mass by about `−(ω δ)²/2` and a
    /// sampling mismatch of the same order (measured: −0.033 % at `δ = 0.5 ms`).
    pub wrench_delay_s: T,
    /// Decorrelate the moment row from the force rows (generalised least squares, Aitken
    /// 1935): the moment about the tip carries the lever-arm moment `Σ rᵢ × nᵢ` of the wrist
    /// force noise, correlated with the force rows' noise `Σ nᵢ`; subtracting its regression
    /// on them leaves the moment about the grasp midpoint in free space (variance
    /// `torque_noise_nm² + σ_w² |r₁ − r₂|²/2`, `σ_w = force_noise_n/√2` per wrist, about a
    /// quarter of the tip moment's on the paper grasp) and its tangential analogue in contact.
    /// `false` (typical for [`Self::standard`]): the rows are treated as independent with
    /// `moment_noise_nm`.
    pub decorrelate_moment: bool,
    /// With a surface present, the tip is taken as free (all three rows used) while the
    /// surface is farther than this from the measured tip, m; `None` (typical for
    /// [`Self::standard`]): contact rows whenever a surface is present, so the normal component
    /// of `B − m g⃗` is never seen in S2/S3, even before the tip reaches the surface. It must
    /// exceed the vision position noise by a wide margin (typical 0.002 for 0.1 mm).
    pub free_space_clearance_m: Option<T>,
    /// Excitation gate on the regressor's accelerations (`None`, typical for
    /// [`Self::standard`]: off). The accelerations are differentiated vision velocities, so at
    /// rest the regressor still carries their noise, and least squares fits the payload to
    /// it (errors in variables: a static hold drives the mass towards zero). With
    /// `Some(κ)` the linear (angular) acceleration enters the rows only while its filtered
    /// mean square over `scale_block_s` exceeds `κ²` times the filtered noise variance of
    /// `vision_velocity_noise`; otherwise the rows are the static ones (typical κ = 3). A row
    /// that loses its dynamic part also loses what it told about the mass apart from the
    /// biases: while the motion is below the noise, nothing is fitted along those directions.
    pub excitation_snr: Option<T>,
    /// Standard deviation of the vision twist noise per component, m/s and rad/s (typical
    /// 5e-4, the README's); only used by `excitation_snr`.
    pub vision_velocity_noise: T,
    /// Assumed white-noise standard deviation of the two wrist torques together, N·m (typical
    /// 0.07 = √2 · 0.05); only used with `decorrelate_moment`.
    pub torque_noise_nm: T,
    /// A row whose prior predictive variance `hᵀPh` is below this many noise variances
    /// carries no new information and is skipped (no fit, no forgetting); dimensionless
    /// (typical 1e-9; must be below `1 − forgetting` for the fit to keep learning).
    pub excitation_min: T,
    /// Block length of the batch-means residual-variance estimate, s (typical 0.5, ten
    /// filter time constants; the part of the long-run variance a block of that length
    /// misses, 10 %, is divided out).
    pub scale_block_s: T,
    /// The tare maneuver the application runs before the task so the biases become
    /// identifiable ([`TarePlan`]; `None`: no tare, the default of [`Self::standard`]). The
    /// estimator itself does not read it: it only travels with the settings it was chosen for.
    pub tare: Option<TarePlan<T>>,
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
            wrench_delay_s: c(0.0),
            decorrelate_moment: false,
            excitation_snr: None,
            vision_velocity_noise: c(5.0e-4),
            free_space_clearance_m: None,
            torque_noise_nm: c(0.07),
            excitation_min: c(1.0e-9),
            scale_block_s: c(0.5),
            tare: None,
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

    /// [`Self::untared`] for a controller that runs the tare maneuver before the task (the
    /// default law's settings): the biases are real unknowns (2 N, 0.2 N·m prior),
    /// [`TarePlan::standard`] makes them identifiable, the moment row is decorrelated from the
    /// force rows (`decorrelate_moment`), free-space rows are used while the tip is 2 mm clear
    /// of a surface, the accelerations are gated by their noise (`excitation_snr` 3), the row
    /// filter is 10 ms (the tare's 6.1 Hz excitation passes with |H| = 0.94, where the 50 ms
    /// filter's 0.46 would make the low-frequency noise scale overstate the error 2.2×; the
    /// tare's 9–13 m/s² dwarf the 0.05 m/s² of filtered differentiated-velocity noise) and
    /// the scale blocks are 0.2 s (twenty filter time constants; more blocks, a steadier scale).
    pub fn tared_by_maneuver() -> Self {
        Self {
            filter_tau_s: T::from_subset(&0.01),
            scale_block_s: T::from_subset(&0.2),
            decorrelate_moment: true,
            excitation_snr: Some(T::from_subset(&3.0)),
            free_space_clearance_m: Some(T::from_subset(&0.002)),
            tare: Some(TarePlan::standard()),
            ..Self::untared()
        }
    }

    /// The surface normal the RLS sample should carry ([`super::RlsSample::normal`]): `None`
    /// (free space, three rows) without a surface or, with `free_space_clearance_m`, while the
    /// measured tip is farther than that from it (`penetration_m` below minus the clearance).
    pub fn contact_normal(
        &self,
        normal: Option<nalgebra::Vector2<T>>,
        penetration_m: T,
    ) -> Option<nalgebra::Vector2<T>> {
        match self.free_space_clearance_m {
            Some(c) if !(penetration_m > -c) => None,
            _ => normal,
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
        if !pos(r.torque_noise_nm) {
            return Err(ConfigError::NotPositive("rls.torque_noise_nm"));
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
        if !(r.wrench_delay_s.is_finite() && r.wrench_delay_s >= T::zero()) {
            return Err(ConfigError::OutOfRange("rls.wrench_delay_s"));
        }
        if let Some(k) = r.excitation_snr
            && !pos(k)
        {
            return Err(ConfigError::NotPositive("rls.excitation_snr"));
        }
        if !pos(r.vision_velocity_noise) {
            return Err(ConfigError::NotPositive("rls.vision_velocity_noise"));
        }
        if let Some(c) = r.free_space_clearance_m
            && !pos(c)
        {
            return Err(ConfigError::NotPositive("rls.free_space_clearance_m"));
        }
        if let Some(t) = &r.tare {
            t.validate()?;
        }
        Ok(())
    }
}
