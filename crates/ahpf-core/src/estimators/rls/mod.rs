//! Wrist-wrench identification of the object's mass, COM and inertia, and of the wrist F/T
//! biases (beyond the paper; `ahpf-planar.md` §4, `crates/ahpf-core/RLS.md`).
//!
//! # Model
//!
//! Eq. 19 cannot locate a mass centre (see [`super::com`]). The object's Newton–Euler
//! equations about a reference point `P` (here the measured tip) are linear in
//! `θ_p = (m, m c_x, m c_y, I_P)`, with `c` the tip→COM vector in the object frame and `I_P`
//! the inertia about the tip. Each wrist sensor reads the true wrench plus a constant bias
//! `β_i = (b_i, τ_i)` (force N, torque N·m), so with `f_i` the **measured** wrenches:
//!
//! - force: `f₁ + f₂ + F_t = m (a_P − g⃗) + (α S − ω² I) R (m c) + M b₁ + M b₂`,
//! - moment about the tip: `τ₁ + τ₂ + r₁×f₁ + r₂×f₂ =`
//!   `I_P α + (R m c) × (a_P − g⃗) + τ_b1 + τ_b2 + r₁×(M b₁) + r₂×(M b₂)`,
//!
//! where `r_i` is tip→grasp `i` (world), `ω`, `α` the object's rate and angular acceleration,
//! `S v = (−v_y, v_x)` and `M` says in which axes the bias is constant
//! ([`BiasFrame`]): `M = I` for a bias fixed in world axes (the simulator's model), or
//! `M = R(θ)` for a bias fixed in the wrist (object) frame, as a real wrist sensor's offset is.
//! The full parameter vector is `θ = (θ_p, b₁ₓ, b₁ᵧ, τ_b1, b₂ₓ, b₂ᵧ, τ_b2)` (10 entries), still
//! linear. The tip force `F_t` is unknown, but a frictionless contact pushes along the known
//! normal with no moment about the tip, so when a surface is present only the tangential force
//! row and the moment row are used: both stay exact in contact. In free space all three rows
//! are used.
//!
//! # What the biases leave identifiable
//!
//! Write `d = r₁ − r₂` and `B = b₁ + b₂`. Then `Σ r_i × M b_i = r₂ × M B + d × M b₁`, and for
//! any body-fixed `u` (`r_i = R u_i`) and world-fixed `b`,
//! `(R u) × b = cos θ (u × b) − sin θ (u · b)`. Hence:
//!
//! 1. `τ_b1` and `τ_b2` enter only as their sum: the difference is never identifiable (it
//!    stays at its prior, zero; it also never matters, since nothing downstream uses it).
//! 2. World-fixed biases (`M = I`). Statically (`a = α = ω = 0`) the force rows give
//!    `B_x` and `m g − B_y`; the moment row gives
//!    `τ_b1 + τ_b2 + cos θ (g m c_x + Σ u_i × b_i) − sin θ (g m c_y + Σ u_i · b_i)`.
//!    A vertical world bias is an extra weight and a world bias pair is an extra mass
//!    moment: **no set of static poses separates `m` from `B_y`, nor `m c` from `b₁`** (the
//!    difference `b₁ − b₂` acts exactly like a COM shift `d × b₁ / (m g)`). Only the
//!    dynamic terms separate them: `m` through `a_P` (force rows), `m c` through
//!    `(α S − ω²) R` (force rows) and `(R m c) × a_P` (moment row). With a white F/T force
//!    noise σ_f per sample (both wrists: `√2·σ_f`) at rate `1/dt` over `T` s of vertical
//!    acceleration with RMS `a_rms`, the mass is known at best to
//!    `σ_m ≈ √2 σ_f / (a_rms √(T/dt))` (Cramér–Rao for this regression): with the README's
//!    0.5 N at 1 kHz, S1's circle (`a_rms ≈ 0.45 m/s²` per axis) gives about 1.1 % of 1 kg
//!    after 10 s, and 0.5 % needs `a_rms √T ≳ 4.5 m/s²·√s`.
//! 3. Wrist-fixed biases (`M = R(θ)`): `Σ r_i × R b_i = Σ u_i × b_i` is a constant and merges
//!    with `τ_b1 + τ_b2`; only `B` and that constant are identifiable (the individual wrist
//!    forces are not, and are not needed). Here static poses suffice: at headings `θ_a ≠ θ_b`
//!    the force rows read `−m g⃗ + R(θ_a) B` and `−m g⃗ + R(θ_b) B`, whose difference
//!    `(R(θ_a) − R(θ_b)) B` has singular values `2 |sin((θ_a − θ_b)/2)|`: `B`, then `m`,
//!    follow; the moment `C + g (R m c)_x` at three headings gives `C` and `m c`.
//!
//! **Tare maneuver.** So the controller can make everything identifiable before the task,
//! [`TarePlan`] (module [`tare`]) shakes the tip along x and y and in heading at three
//! distinct frequencies for a few seconds; the application runs it before the task (the
//! `ahpf-sim` runner does when [`RlsConfig::tare`] is set). With the README's noise it brings
//! the mass to ~0.07 % and the COM to ~0.2 mm (1σ) with world-fixed biases (`RLS.md`). For
//! wrist-fixed biases static holds at three headings 0.5 rad apart would also do.
//!
//! **Settings.** [`RlsConfig::standard`] (the paper preset's) assumes tared sensors (bias
//! priors 1e-3 N, 1e-4 N·m): a contact-force estimate without a tare is better served by a
//! mass that absorbs a vertical bias. [`RlsConfig::untared`] (2 N, 0.2 N·m) makes the biases
//! real unknowns. [`RlsConfig::tared_by_maneuver`] (the default law's) adds the tare and the
//! options below that it needs: the decorrelated moment row, free-space rows while the tip is
//! clear of a surface ([`RlsConfig::contact_normal`]) and the excitation gate.
//!
//! **Decorrelated moment row** ([`RlsConfig::decorrelate_moment`]): the tip moment's noise
//! contains `Σ rᵢ × nᵢ`, correlated with the force rows' `Σ nᵢ`; the row used is the tip
//! moment minus its noise regression on the force rows, i.e. the moment about the grasp
//! midpoint `M − r̄ × F` in free space (`r̄ = (r₁ + r₂)/2`, residual variance
//! `σ_τ² + σ_w² |r₁ − r₂|²/2`) and `M − (r̄ × t) F_t` in contact (variance
//! `σ_τ² + σ_w² (|r₁|² + |r₂|² − 2 (r̄ × t)²)`), with `σ_w² = force_noise_n²/2` per wrist
//! and `σ_τ = torque_noise_nm`: generalised least squares (Aitken 1935) for independent
//! wrist noises, the same linear combination applied to the regressor and the measurement.
//!
//! **Excitation gate** ([`RlsConfig::excitation_snr`]): the differentiated accelerations
//! enter the rows only while their filtered mean square exceeds `κ²` times their filtered
//! noise variance; below it the rows are the static ones (no errors-in-variables fit at rest).
//!
//! # Signals
//!
//! Accelerations come from differentiated vision velocities `(v_k − v_{k−1})/dt`, which are
//! second-order accurate at the middle of the sample interval; every other signal (angle,
//! rate, wrenches, positions) is therefore taken at that midpoint too, as the mean of the two
//! samples. (Pairing the difference with the newest sample instead biases the fit by O(dt):
//! 0.17 mm of COM and 0.4 % of inertia at 1 kHz with exact data.)
//!
//! In contact each sample's wrench is projected on its own tangent before anything else, so
//! the unknown normal force cancels exactly even when the normal turns; the projected rows,
//! not the world rows, are then filtered. (Filtering world rows and projecting the filtered
//! force on the current tangent leaks the lagged normal force into the tangential row: with
//! a 15 N force on a normal swinging ±0.5 rad at 0.7 Hz that biased the COM by 0.11 m.)
//!
//! The regressor rows and the measured wrenches pass through the same first-order low-pass
//! (time constant `filter_tau_s`) so the filter's lag does not bias the fit; it restarts from
//! the raw rows whenever the set of rows changes (contact made or lost). The filter is what
//! keeps the differentiated-velocity noise in the regressor small (errors in variables): at
//! 0.5 mm/s velocity noise and 1 kHz the raw acceleration noise is 0.7 m/s², after a 10 ms
//! filter 0.046 m/s² (which still biased the mass of S1's motion low by 1 %, half its
//! reported σ, and left the 2σ band covering it on only 87 % of seeded trials), after the
//! default 50 ms filter 0.01 m/s².
//!
//! # Estimator
//!
//! Bayesian recursive least squares, one scalar row at a time (no matrix inverse), each row
//! divided by its assumed noise level (`force_noise_n`, `moment_noise_nm`), from the prior
//! `N(θ₀, P₀)` (the guess and zero biases; `P₀ = diag(initial_covariance ×4,
//! bias_force_prior_n², bias_force_prior_n², bias_torque_prior_nm², …)`), with **directional
//! forgetting** (Bittanti, Bolzern & Campi, "Convergence and exponential convergence of
//! identification algorithms with directional forgetting factor", Automatica 26(5), 1990;
//! the idea of Kulhavý & Zarrop, "On a general concept of forgetting", Int. J. Control
//! 58(4), 1993): with `r = hᵀPh` (the row's prior predictive variance in noise units) and
//! `ε = μ − (1 − μ)/r`, the information matrix becomes `P⁻¹ + ε h hᵀ`, i.e.
//!
//! `K = P h / (1 + ε r)`, `θ ← θ + K (y − hᵀθ)`, `P ← P − ε (P h)(P h)ᵀ / (1 + ε r)`
//!
//! (`1 + ε r = μ(1 + r) > 0` always). Information is forgotten only along the incoming
//! row `h`, so directions the motion does not excite keep their information (no windup, no
//! drift of unexcited parameters). Excitation awareness: a row with `r < excitation_min`
//! carries no new information and is skipped altogether, and forgetting (`ε < 1`) is only
//! applied while every variance is below its prior and the trace below
//! `max_covariance_trace`, so the covariance stays bounded by the prior.
//!
//! # Uncertainty
//!
//! The filtered rows have correlated noise, so the plain residual variance understates the
//! error; what sets the covariance of a least-squares fit with slowly varying regressors is
//! the noise's long-run variance (its spectral density at zero frequency). It is estimated
//! online by batch means (Flegal & Jones, "Batch means and spectral variance estimators in
//! Markov chain Monte Carlo", Ann. Statist. 38(2), 2010): the normalised a-posteriori
//! residuals are summed over blocks of `scale_block_s`, `σ²_LR ≈ (Σ e)²/n` per block and
//! row (a `σ²_LR χ²₁` variable), and the logs are averaged over the rows and the last 100
//! blocks with the `χ²₁` log-bias `ψ(1/2) + ln 2` removed. Per-row logs stay unbiased although
//! the rows' noises are strongly correlated (the moment row carries the force noise on its
//! lever arms: correlation ≈ 0.85 for the paper grasp); the geometric mean follows the
//! many-decade drop of exact sensors within a few blocks, where an arithmetic mean would
//! stay on the start-up transient. Before the first block the scale
//! is 1 (the assumed noise). The reported covariance is `σ²_LR · P · ν/(ν − 2)` after `ν`
//! blocks (the Student-t widening for a scale known from few blocks); physical quantities
//! (COM, inertia about the COM, the contact force) get theirs by the delta method.
//!
//! The prior keeps its physical meaning whatever the noise: in assumed-noise units the
//! information is `σ²_LR P₀⁻¹ + Σ h hᵀ`, so every change of the scale re-weights the prior
//! (one Sherman–Morrison pseudo-measurement `θ_i = θ₀_i` per parameter). With exact sensors
//! the scale falls to its floor (10⁻⁶) and the prior no longer pulls weakly excited
//! parameters; with noisy ones it regularises exactly the directions the motion leaves
//! unexcited.

use nalgebra::{Matrix2, RealField, SMatrix, SVector, Vector2, Vector3, Vector4, Vector6};

use crate::grasp::{cross2, perp, rot2, wrap_angle as wrap};

mod config;
pub mod tare;

pub use config::{BiasFrame, RlsConfig};
pub use tare::{TareOffset, TarePlan};

/// Number of identified parameters: `(m, m c_x, m c_y, I_P)` then the two wrists' biases
/// `(b_x, b_y, τ)`.
pub const RLS_PARAMS: usize = 10;

/// The parameter vector `(m, m c_x, m c_y, I_P, b₁ₓ, b₁ᵧ, τ_b1, b₂ₓ, b₂ᵧ, τ_b2)` (kg, kg·m,
/// kg·m, kg·m², N, N, N·m, N, N, N·m).
pub type RlsTheta<T> = SVector<T, RLS_PARAMS>;

type Cov<T> = SMatrix<T, RLS_PARAMS, RLS_PARAMS>;
type Rows<T> = SMatrix<T, 3, RLS_PARAMS>;

/// What the RLS has identified, in physical form.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct InertialEstimate<T: RealField + Copy> {
    /// Object mass `m̂_o`, kg.
    pub mass_kg: T,
    /// Tip→COM vector in the object frame, m.
    pub tip_to_com_obj: Vector2<T>,
    /// Inertia about the COM `Î_o`, kg·m².
    pub inertia_kgm2: T,
}

/// One-standard-deviation uncertainties of the estimate: the covariance `P` scaled by the
/// online long-run residual variance, propagated to physical quantities by the delta method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsStdDevs<T: RealField + Copy> {
    /// Mass, kg.
    pub mass_kg: T,
    /// Tip→COM vector, object frame, m (per component).
    pub tip_to_com_obj_m: Vector2<T>,
    /// Inertia about the COM, kg·m².
    pub inertia_kgm2: T,
    /// Each wrist's bias `(b_x N, b_y N, τ N·m)`, in the axes of [`BiasFrame`] (object axes
    /// for `Wrist`).
    pub bias: [Vector3<T>; 2],
    /// Every raw parameter, in the units of [`RlsTheta`].
    pub theta: RlsTheta<T>,
}

/// One sample of the signals the RLS needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsSample<T: RealField + Copy> {
    /// Tip position (m) and object angle (rad): the tip pose from vision.
    pub x_t: Vector3<T>,
    /// Tip twist from vision (m/s, rad/s).
    pub xd_t: Vector3<T>,
    /// Grasp positions, m.
    pub p_e: [Vector2<T>; 2],
    /// Wrist wrenches on the object as measured (bias included) (N, N·m).
    pub f_e: [Vector3<T>; 2],
    /// Unit surface normal at the tip when a surface is present (then only the tangential and
    /// moment rows are used).
    pub normal: Option<Vector2<T>>,
}

/// Batch-means state of the residual scale.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Scale<T: RealField + Copy> {
    /// Sum of each row's normalised residuals in the current block.
    sums: Vector3<T>,
    /// Rows counted in the current block (per slot).
    counts: Vector3<T>,
    /// Time in the current block, s.
    block_s: T,
    /// Long-run variance in noise units (1: the assumed noise levels are right).
    var: T,
    /// Running mean of the unbiased log block variances.
    log_var: T,
    /// Blocks averaged so far (0: `var` is the start value 1).
    blocks: T,
}

/// Blocks the residual scale averages over.
const SCALE_MEMORY_BLOCKS: f64 = 100.0;

/// `E ln χ²₁ = ψ(1/2) + ln 2 = −γ − ln 2`.
const LOG_CHI2_1: f64 = -1.270_362_845_461_478;

/// Floor of the residual scale (noise at 1/1000 of the assumed level): exact sensors then
/// weigh the prior 10⁶ times less than noisy ones, without overflowing `P`. In f32 the floor
/// is raised to `10⁴ ε` (about 1.2e-3): unidentifiable directions then hold `P ≈ P₀/s²`, and
/// a larger spread between those and the identified ones would drown the latter in rounding.
const MIN_SCALE: f64 = 1.0e-6;

/// The floor for the scalar type `T`: `max(MIN_SCALE, 10⁴ ε)`.
fn min_scale<T: RealField + Copy>() -> T {
    T::from_subset(&MIN_SCALE).max(T::default_epsilon() * T::from_subset(&1.0e4))
}

/// State of the RLS identification. Equality compares the identification state, not the
/// reporting bounds set by [`RlsEstimator::projected`].
#[derive(Clone, Copy, Debug)]
pub struct RlsEstimator<T: RealField + Copy> {
    theta: RlsTheta<T>,
    cov: Cov<T>,
    /// The prior mean `θ₀` and variances (`P₀`'s diagonal, the covariance bound).
    prior_mean: RlsTheta<T>,
    prior_var: RlsTheta<T>,
    /// The previous sample: the other end of the differencing interval.
    prev: Option<RlsSample<T>>,
    /// Filtered rows (normalised by the noise levels): the three world rows in free space,
    /// or the tangential and moment rows (third row unused) in contact.
    h_filt: Rows<T>,
    y_filt: Vector3<T>,
    /// Which row set the filter holds (`Some(true)`: contact rows), `None` before the first.
    filter_mode: Option<bool>,
    /// Time since the filters last restarted, s.
    since_restart_s: T,
    scale: Scale<T>,
    /// Excitation gate state: the filtered acceleration `(a_x, a_y, α)` and the running mean
    /// squares of its linear and angular parts (see [`RlsConfig::excitation_snr`]).
    acc_filt: Vector3<T>,
    acc_ms: Vector2<T>,
    bias_frame: BiasFrame,
    /// Bounds `(m_lo, m_hi, max_c)` the reported payload is projected onto.
    bounds: Option<(T, T, T)>,
}

impl<T: RealField + Copy> PartialEq for RlsEstimator<T> {
    fn eq(&self, o: &Self) -> bool {
        self.theta == o.theta
            && self.cov == o.cov
            && self.prior_mean == o.prior_mean
            && self.prior_var == o.prior_var
            && self.prev == o.prev
            && self.h_filt == o.h_filt
            && self.y_filt == o.y_filt
            && self.filter_mode == o.filter_mode
            && self.since_restart_s == o.since_restart_s
            && self.scale == o.scale
            && self.acc_filt == o.acc_filt
            && self.acc_ms == o.acc_ms
            && self.bias_frame == o.bias_frame
    }
}

impl<T: RealField + Copy> RlsEstimator<T> {
    /// Starts from a guess of the mass (kg), tip→COM vector (object frame, m) and inertia
    /// about the COM (kg·m²), and zero biases.
    pub fn new(cfg: &RlsConfig<T>, guess: &InertialEstimate<T>) -> Self {
        let m = guess.mass_kg;
        let c = guess.tip_to_com_obj;
        let z = T::zero();
        let theta = RlsTheta::from_column_slice(&[
            m,
            m * c.x,
            m * c.y,
            guess.inertia_kgm2 + m * c.norm_squared(),
            z,
            z,
            z,
            z,
            z,
            z,
        ]);
        let p = cfg.initial_covariance;
        let bf = cfg.bias_force_prior_n * cfg.bias_force_prior_n;
        let bt = cfg.bias_torque_prior_nm * cfg.bias_torque_prior_nm;
        let prior_var = RlsTheta::from_column_slice(&[p, p, p, p, bf, bf, bt, bf, bf, bt]);
        Self {
            theta,
            cov: Cov::from_diagonal(&prior_var),
            prior_mean: theta,
            prior_var,
            prev: None,
            h_filt: Rows::zeros(),
            y_filt: Vector3::zeros(),
            filter_mode: None,
            since_restart_s: z,
            scale: Scale {
                sums: Vector3::zeros(),
                counts: Vector3::zeros(),
                block_s: z,
                var: T::one(),
                log_var: z,
                blocks: z,
            },
            acc_filt: Vector3::zeros(),
            acc_ms: Vector2::zeros(),
            bias_frame: cfg.bias_frame,
            bounds: None,
        }
    }

    /// The raw parameter vector `(m, m c_x, m c_y, I_P, b₁ₓ, b₁ᵧ, τ_b1, b₂ₓ, b₂ᵧ, τ_b2)`.
    pub fn theta(&self) -> &RlsTheta<T> {
        &self.theta
    }

    /// The covariance of [`Self::theta`]: the recursion's `P` (assumed-noise units) times
    /// [`Self::residual_scale`], in squared parameter units. It never exceeds the prior along
    /// any axis (by more than one sample's forgetting). [`Self::std_devs`] widens it further
    /// for the few-block uncertainty of the scale.
    pub fn covariance(&self) -> SMatrix<T, RLS_PARAMS, RLS_PARAMS> {
        self.cov * self.scale.var.max(T::zero())
    }

    /// The online long-run residual variance in units of the assumed noise variances
    /// (dimensionless; 1 when `force_noise_n`/`moment_noise_nm` are right).
    pub fn residual_scale(&self) -> T {
        self.scale.var
    }

    fn payload(&self) -> Vector4<T> {
        self.theta.fixed_rows::<4>(0).into_owned()
    }

    fn biases(&self) -> Vector6<T> {
        self.theta.fixed_rows::<6>(4).into_owned()
    }

    /// The current estimate in physical form. If the identified mass is not positive the
    /// COM is reported at the tip.
    pub fn estimate(&self) -> InertialEstimate<T> {
        let th = self.payload_reported();
        let m = th.x;
        let mc = Vector2::new(th.y, th.z);
        let c = if m > T::zero() {
            mc / m
        } else {
            Vector2::zeros()
        };
        InertialEstimate {
            mass_kg: m,
            tip_to_com_obj: c,
            inertia_kgm2: th.w - m * c.norm_squared(),
        }
    }

    /// The bias axes' rotation at the last sample: identity for world-fixed biases, `R(θ)`
    /// for wrist-fixed ones.
    fn bias_rotation(&self) -> Matrix2<T> {
        match (self.bias_frame, self.prev) {
            (BiasFrame::Wrist, Some(p)) => rot2(p.x_t.z),
            _ => Matrix2::identity(),
        }
    }

    /// The estimated bias of each wrist sensor `(N, N, N·m)`, in world axes at the last
    /// sample's heading: subtract it from the measured wrenches.
    pub fn bias_wrenches(&self) -> [Vector3<T>; 2] {
        let b = self.biases();
        let rm = self.bias_rotation();
        let f1 = rm * Vector2::new(b.x, b.y);
        let f2 = rm * Vector2::new(b.w, b.a);
        [Vector3::new(f1.x, f1.y, b.z), Vector3::new(f2.x, f2.y, b.b)]
    }

    /// The measured wrenches with the estimated biases removed (N, N·m).
    pub fn unbiased(&self, f_e: &[Vector3<T>; 2]) -> [Vector3<T>; 2] {
        let [b1, b2] = self.bias_wrenches();
        let [f1, f2] = *f_e;
        [f1 - b1, f2 - b2]
    }

    /// The reported covariance `σ²_LR P` of `θ`, widened by `ν/(ν − 2)` for the `ν` blocks
    /// behind `σ²_LR` (the variance of a Student t with ν degrees of freedom; ×3 below four
    /// blocks): a scale estimated from few blocks would otherwise understate the error.
    fn reported_cov(&self) -> Cov<T> {
        let nu = self.scale.blocks;
        let two = T::from_subset(&2.0);
        let three = T::from_subset(&3.0);
        let widen = if nu > T::from_subset(&4.0) {
            nu / (nu - two)
        } else if nu > T::zero() {
            three
        } else {
            T::one()
        };
        self.cov * (self.scale.var.max(T::zero()) * widen)
    }

    /// One standard deviation of `gᵀθ` under the reported covariance.
    fn std_along(&self, g: &RlsTheta<T>) -> T {
        g.dot(&(self.reported_cov() * g)).max(T::zero()).sqrt()
    }

    /// One-standard-deviation uncertainty of every estimate (see [`RlsStdDevs`]). With a
    /// mass at or below 1 g the COM and inertia uncertainties are computed at 1 g (huge).
    pub fn std_devs(&self) -> RlsStdDevs<T> {
        let pc = self.reported_cov();
        let diag = pc.diagonal().map(|v| v.max(T::zero()).sqrt());
        let th = self.payload_reported();
        let m = th.x.max(T::from_subset(&1.0e-3));
        let (mcx, mcy) = (th.y, th.z);
        let z = T::zero();
        let grad = |g: [T; 4]| {
            let mut v = RlsTheta::zeros();
            v.fixed_rows_mut::<4>(0).copy_from_slice(&g);
            v
        };
        let m2 = m * m;
        let gx = grad([-mcx / m2, T::one() / m, z, z]);
        let gy = grad([-mcy / m2, z, T::one() / m, z]);
        let two = T::from_subset(&2.0);
        let gi = grad([
            (mcx * mcx + mcy * mcy) / m2,
            -two * mcx / m,
            -two * mcy / m,
            T::one(),
        ]);
        let b = diag.fixed_rows::<6>(4).into_owned();
        RlsStdDevs {
            mass_kg: diag.fixed_rows::<1>(0).x,
            tip_to_com_obj_m: Vector2::new(self.std_along(&gx), self.std_along(&gy)),
            inertia_kgm2: self.std_along(&gi),
            bias: [Vector3::new(b.x, b.y, b.z), Vector3::new(b.w, b.a, b.b)],
            theta: diag,
        }
    }

    /// One standard deviation (N) of the bias-corrected contact-force estimate
    /// `λ̂_t = −n·(f₁ + f₂ − b̂₁ − b̂₂ + m̂ g⃗)` due to the uncertainty of `m̂` and of the
    /// force biases (their correlation included), for the unit normal `n` and gravity `g`
    /// (m/s², typical 9.81). The wrench noise of the sample itself is not included.
    pub fn contact_force_std(&self, normal: &Vector2<T>, gravity: T) -> T {
        let tn = self.bias_rotation().transpose() * normal;
        let z = T::zero();
        let g = RlsTheta::from_column_slice(&[
            gravity * normal.y,
            z,
            z,
            z,
            tn.x,
            tn.y,
            z,
            tn.x,
            tn.y,
            z,
        ]);
        self.std_along(&g)
    }

    /// One standard deviation (N) of one sample of the bias-corrected contact-force estimate:
    /// [`Self::contact_force_std`] and the sample's own wrist-force noise along the normal,
    /// `force_noise_n` (both wrists) times the online residual scale. The error bound to put
    /// on a raw `λ̂_t`; a filtered `λ̂_t` keeps the first part and loses most of the second.
    pub fn contact_force_sample_std(
        &self,
        cfg: &RlsConfig<T>,
        normal: &Vector2<T>,
        gravity: T,
    ) -> T {
        let e = self.contact_force_std(normal, gravity);
        let n2 = normal.norm_squared();
        let w = cfg.force_noise_n * cfg.force_noise_n * n2 * self.scale.var.max(T::zero());
        (e * e + w).sqrt()
    }

    /// The estimator with its reported payload projected onto `m ∈ [m_lo, m_hi]` (kg) and a
    /// tip→COM distance of at most `max_c_m` (m); the first-moment entries are rescaled to
    /// keep the identified COM direction. Only what [`Self::estimate`] and
    /// [`Self::com_world`] report is projected: the fit's own `θ` ([`Self::theta`]) is
    /// kept, since moving it without its covariance would make the next innovations fight
    /// the projection (with ten parameters the first samples' posterior mean is often far
    /// outside the bounds for a few milliseconds). Biases and covariance are unchanged.
    pub fn projected(&self, m_lo: T, m_hi: T, max_c_m: T) -> Self {
        let mut next = *self;
        next.bounds = Some((m_lo, m_hi, max_c_m));
        next
    }

    /// The payload `(m, m c_x, m c_y, I_P)` as reported: projected onto the bounds of the
    /// last [`Self::projected`] call, if any.
    fn payload_reported(&self) -> Vector4<T> {
        let th = self.payload();
        let Some((m_lo, m_hi, max_c_m)) = self.bounds else {
            return th;
        };
        let m = th.x.max(m_lo).min(m_hi);
        let mc = Vector2::new(th.y, th.z);
        let c_norm = mc.norm() / m;
        let mc = if c_norm > max_c_m {
            mc * (max_c_m / c_norm)
        } else {
            mc
        };
        Vector4::new(m, mc.x, mc.y, th.w)
    }

    /// Estimated COM in world coordinates, m, for tip pose `x_t`.
    pub fn com_world(&self, x_t: &Vector3<T>) -> Vector2<T> {
        let e = self.estimate();
        Vector2::new(x_t.x, x_t.y) + rot2(x_t.z) * e.tip_to_com_obj
    }

    /// The state after one sample, without mutating `self` (the caller commits it).
    pub fn updated(&self, cfg: &RlsConfig<T>, s: &RlsSample<T>, gravity: T, dt: T) -> Self {
        let mut next = *self;
        next.prev = Some(*s);
        next.bias_frame = cfg.bias_frame;
        let Some(p) = self.prev else {
            return next;
        };
        let half = T::from_subset(&0.5);
        // Everything at the middle of the interval [t − dt, t].
        let acc = (s.xd_t - p.xd_t) / dt;
        let omega = (s.xd_t.z + p.xd_t.z) * half;
        let (acc, alpha) = match cfg.excitation_snr {
            Some(snr) => {
                let (gl, ga) = next.excitation_gate(cfg, snr, &acc, dt);
                (acc * gl, acc.z * ga)
            }
            None => (acc, acc.z),
        };
        let theta = s.x_t.z - wrap(s.x_t.z - p.x_t.z) * half;
        let a = Vector2::new(acc.x, acc.y + gravity); // a_P − g⃗
        let z = T::zero();
        let one = T::one();
        let two = T::from_subset(&2.0);
        let w2 = omega * omega;
        // Force rows: [a, (αS − ω²I) R, 0], with R = R(θ) = [[c, −s], [s, c]] expanded.
        let (sn, cs) = theta.sin_cos();
        let b00 = -w2 * cs - alpha * sn;
        let b01 = w2 * sn - alpha * cs;
        let b10 = alpha * cs - w2 * sn;
        let b11 = -alpha * sn - w2 * cs;
        // Moment row: [0, (Rᵀ(a_y, −a_x))ᵀ, α].
        let mrow = rot2(theta).transpose() * Vector2::new(a.y, -a.x);
        // Bias columns: M b_i in the force rows, r_i × (M b_i) + τ_i in the moment row.
        let rm = match cfg.bias_frame {
            BiasFrame::World => Matrix2::identity(),
            BiasFrame::Wrist => rot2(theta),
        };
        let lever = |i: usize| -> Vector2<T> {
            let (pp, sp) = match i {
                0 => (p.p_e[0], s.p_e[0]),
                _ => (p.p_e[1], s.p_e[1]),
            };
            let r = (pp + sp - Vector2::new(p.x_t.x + s.x_t.x, p.x_t.y + s.x_t.y)) * half;
            // r × (M b) = (−r_y, r_x) · (M b).
            rm.transpose() * Vector2::new(-r.y, r.x)
        };
        let (l1, l2) = (lever(0), lever(1));
        #[rustfmt::skip]
        let h = Rows::<T>::from_row_slice(&[
            a.x, b00, b01, z, rm.m11, rm.m12, z, rm.m11, rm.m12, z,
            a.y, b10, b11, z, rm.m21, rm.m22, z, rm.m21, rm.m22, z,
            z, mrow.x, mrow.y, alpha, l1.x, l1.y, one, l2.x, l2.y, one,
        ]);
        let (yp, yc) = (measured(&p), measured(s));
        // The wrench at the interval's middle: the mean of its two ends for instantaneous
        // samples, weighted towards the newer one for samples delayed by `wrench_delay_s`.
        let delay = cfg.wrench_delay_s;
        let wn = (half + delay / dt).min(one);
        let mid = |a: T, b: T| {
            if delay > z {
                a * (one - wn) + b * wn
            } else {
                (a + b) * half
            }
        };
        let moment = mid(yp.z, yc.z);
        let contact = s.normal.is_some();
        let (sf, sm) = (cfg.force_noise_n, cfg.moment_noise_nm);
        // Decorrelated moment row (GLS): the moment about the tip carries the lever-arm moment
        // of the wrist force noise, correlated with the force rows; removing its regression on
        // them leaves the moment about the grasp midpoint (free space) or its tangential
        // analogue (contact), with the residual variance below.
        let tip_sum = Vector2::new(p.x_t.x + s.x_t.x, p.x_t.y + s.x_t.y);
        let [p1p, p2p] = p.p_e;
        let [p1c, p2c] = s.p_e;
        let (r1, r2) = ((p1p + p1c - tip_sum) * half, (p2p + p2c - tip_sum) * half);
        let rbar = (r1 + r2) * half;
        let sw2 = sf * sf * half;
        let st2 = cfg.torque_noise_nm * cfg.torque_noise_nm;
        let (rows, ys) = match s.normal {
            Some(n) => {
                // Each sample's force on its own tangent: the normal force cancels exactly.
                let tc = perp(&n);
                let tp = p.normal.map_or(tc, |np| perp(&np));
                let y_t = mid(
                    tp.dot(&Vector2::new(yp.x, yp.y)),
                    tc.dot(&Vector2::new(yc.x, yc.y)),
                );
                let tm = (tp + tc) * half;
                let h_t = h.row(0) * tm.x + h.row(1) * tm.y;
                let (h_m, y_m, s_m) = if cfg.decorrelate_moment {
                    let beta = cross2(&rbar, &tm);
                    let var =
                        st2 + sw2 * (r1.norm_squared() + r2.norm_squared() - beta * beta * two);
                    (h.row(2) - h_t * beta, moment - y_t * beta, var.sqrt())
                } else {
                    (h.row(2).into_owned(), moment, sm)
                };
                let mut rows = Rows::<T>::zeros();
                rows.set_row(0, &(h_t / sf));
                rows.set_row(1, &(h_m / s_m));
                (rows, Vector3::new(y_t / sf, y_m / s_m, z))
            }
            None => {
                let (fx, fy) = (mid(yp.x, yc.x), mid(yp.y, yc.y));
                let (h_m, y_m, s_m) = if cfg.decorrelate_moment {
                    let var = st2 + sw2 * (r1 - r2).norm_squared() * half;
                    (
                        h.row(2) - h.row(1) * rbar.x + h.row(0) * rbar.y,
                        moment - (rbar.x * fy - rbar.y * fx),
                        var.sqrt(),
                    )
                } else {
                    (h.row(2).into_owned(), moment, sm)
                };
                let mut rows = h / sf;
                rows.set_row(2, &(h_m / s_m));
                (rows, Vector3::new(fx / sf, fy / sf, y_m / s_m))
            }
        };
        // Same first-order low-pass on both sides, restarted when the row set changes.
        // A sample whose rows overflow (wild rates or a tiny dt) restarts the filters instead
        // of leaving a non-finite state.
        let finite = |m: &Rows<T>, v: &Vector3<T>| {
            m.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite())
        };
        if !finite(&rows, &ys) {
            next.restart_filters();
            return next;
        }
        if next.filter_mode == Some(contact) {
            let k = dt / (cfg.filter_tau_s + dt);
            next.h_filt += (rows - next.h_filt) * k;
            next.y_filt += (ys - next.y_filt) * k;
            next.since_restart_s += dt;
        } else {
            next.h_filt = rows;
            next.y_filt = ys;
            next.filter_mode = Some(contact);
            next.since_restart_s = z;
        }
        if !finite(&next.h_filt, &next.y_filt) {
            next.restart_filters();
            return next;
        }
        if next.since_restart_s < cfg.settle_s {
            return next;
        }
        let hf = next.h_filt;
        let yf = next.y_filt;
        let n_rows = if contact { 2 } else { 3 };
        let mut resid = Vector3::zeros();
        let mut used = Vector3::zeros();
        for (i, (e, u)) in resid
            .iter_mut()
            .zip(used.iter_mut())
            .enumerate()
            .take(n_rows)
        {
            let (hr, y) = match i {
                0 => (hf.row(0).transpose(), yf.x),
                1 => (hf.row(1).transpose(), yf.y),
                _ => (hf.row(2).transpose(), yf.z),
            };
            next.rls_row(cfg, &hr, y);
            // A-posteriori residual, in noise units.
            *e = y - hr.dot(&next.theta);
            *u = one;
        }
        next.scale_update(cfg, &resid, &used, dt);
        next
    }

    /// The excitation gate (see [`RlsConfig::excitation_snr`]): updates the filtered
    /// acceleration and its running mean squares, and returns the factors (1 or 0) for the
    /// linear and the angular acceleration in the regressor.
    fn excitation_gate(&mut self, cfg: &RlsConfig<T>, snr: T, acc: &Vector3<T>, dt: T) -> (T, T) {
        let one = T::one();
        let two = T::from_subset(&2.0);
        let k = dt / (cfg.filter_tau_s + dt);
        self.acc_filt += (acc - self.acc_filt) * k;
        let f = self.acc_filt;
        if !f.iter().all(|v| v.is_finite()) {
            self.acc_filt = Vector3::zeros();
            self.acc_ms = Vector2::zeros();
            return (T::zero(), T::zero());
        }
        let kw = dt / (cfg.scale_block_s + dt);
        let sq = Vector2::new(f.x * f.x + f.y * f.y, f.z * f.z);
        self.acc_ms += (sq - self.acc_ms) * kw;
        // Variance of the differenced white velocity noise σ_v after the filter:
        // 2 σ_v² k² / ((2 − k) dt²) per component.
        let sv = cfg.vision_velocity_noise;
        let floor = two * sv * sv * k * k / ((two - k) * dt * dt);
        let thr = snr * snr * floor;
        let on = |ms: T, comps: T| if ms > thr * comps { one } else { T::zero() };
        (on(self.acc_ms.x, two), on(self.acc_ms.y, one))
    }

    /// Empties the row filters: the next sample starts them again.
    fn restart_filters(&mut self) {
        self.h_filt = Rows::zeros();
        self.y_filt = Vector3::zeros();
        self.filter_mode = None;
        self.since_restart_s = T::zero();
    }

    /// One scalar update with directional forgetting (module doc).
    fn rls_row(&mut self, cfg: &RlsConfig<T>, h: &RlsTheta<T>, y: T) {
        let ph = self.cov * h;
        let r = h.dot(&ph);
        if !(r.is_finite() && r > cfg.excitation_min && r > T::zero()) {
            return;
        }
        let mu = cfg.forgetting;
        let s2 = self.scale.var;
        let within_prior = self
            .cov
            .diagonal()
            .iter()
            .zip(self.prior_var.iter())
            .all(|(p, p0)| *p * s2 <= *p0)
            && self.cov.trace() * s2 <= cfg.max_covariance_trace;
        let eps = if within_prior && mu < T::one() {
            mu - (T::one() - mu) / r
        } else {
            T::one()
        };
        let denom = T::one() + eps * r;
        if !(denom > T::zero()) {
            return;
        }
        let err = y - h.dot(&self.theta);
        let theta = self.theta + ph * (err / denom);
        let cov = self.cov - ph * ph.transpose() * (eps / denom);
        // Keep the covariance symmetric against rounding.
        let cov = (cov + cov.transpose()) * T::from_subset(&0.5);
        if theta.iter().all(|v| v.is_finite()) && cov.iter().all(|v| v.is_finite()) {
            self.theta = theta;
            self.cov = cov;
        }
    }

    /// Batch means of the normalised residuals (module doc).
    fn scale_update(&mut self, cfg: &RlsConfig<T>, resid: &Vector3<T>, used: &Vector3<T>, dt: T) {
        let sc = &mut self.scale;
        sc.sums += resid;
        sc.counts += used;
        sc.block_s += dt;
        if sc.block_s < cfg.scale_block_s {
            return;
        }
        // Each row's block variance is σ²_LR χ²₁; the rows' noises are strongly correlated
        // (the lever-arm moment of the force noise), so each row's log is unbiased on its
        // own (E ln χ²₁ = ψ(1/2) + ln 2) and the logs are averaged.
        // A block of n samples of the filter's AR(1) noise (ρ = τ/(τ + dt)) holds the
        // fraction 1 − 2ρ(1 − ρⁿ)/(n(1 − ρ²)) of its long-run variance: divided out.
        let min = min_scale::<T>();
        let rho = cfg.filter_tau_s / (cfg.filter_tau_s + dt);
        let mut total = T::zero();
        let mut slots = T::zero();
        for (s, n) in sc.sums.iter().zip(sc.counts.iter()) {
            if *n > T::zero() {
                let two = T::from_subset(&2.0);
                let kept = T::one()
                    - two * rho * (T::one() - rho.powf(*n)) / (*n * (T::one() - rho * rho));
                let kept = kept.max(T::from_subset(&0.1));
                total += (*s * *s / (*n * kept)).max(min).ln() - T::from_subset(&LOG_CHI2_1);
                slots += T::one();
            }
        }
        let old = sc.var;
        if slots > T::zero() && total.is_finite() {
            let lv = total / slots;
            let cap = T::from_subset(&SCALE_MEMORY_BLOCKS);
            sc.blocks = (sc.blocks + T::one()).min(cap);
            sc.log_var += (lv - sc.log_var) / sc.blocks;
            sc.var = sc.log_var.exp().max(min);
        }
        sc.sums = Vector3::zeros();
        sc.counts = Vector3::zeros();
        sc.block_s = T::zero();
        let new = self.scale.var;
        self.reweight_prior(new - old);
    }

    /// The prior's weight follows the residual scale: in assumed-noise units the information
    /// is `s² P₀⁻¹ + Σ h hᵀ`, so a change `δ = s²_new − s²_old` adds `δ P₀⁻¹`, applied as one
    /// pseudo-measurement `θ_i = θ₀_i` of weight `δ / P₀_ii` per parameter (Sherman–Morrison;
    /// `1 + w P_ii > 0` because `P ≤ P₀ / s²_old`). Without it, exact sensors would leave the
    /// weakly excited parameters pulled towards the prior by the assumed noise.
    fn reweight_prior(&mut self, delta: T) {
        if delta == T::zero() || !delta.is_finite() {
            return;
        }
        let small = T::from_subset(&1.0e-6);
        for i in 0..RLS_PARAMS {
            let (Some(p0), Some(m0), Some(th)) = (
                self.prior_var.get(i).copied(),
                self.prior_mean.get(i).copied(),
                self.theta.get(i).copied(),
            ) else {
                continue;
            };
            let w = delta / p0;
            let pcol = self.cov.column(i).into_owned();
            let Some(pii) = pcol.get(i).copied() else {
                continue;
            };
            let denom = T::one() + w * pii;
            if !(denom > small) {
                continue;
            }
            let theta = self.theta + pcol * (w * (m0 - th) / denom);
            let cov = self.cov - pcol * pcol.transpose() * (w / denom);
            let cov = (cov + cov.transpose()) * T::from_subset(&0.5);
            if theta.iter().all(|v| v.is_finite()) && cov.iter().all(|v| v.is_finite()) {
                self.theta = theta;
                self.cov = cov;
            }
        }
    }
}

/// The measured side of one sample: `(f₁ + f₂, τ₁ + τ₂ + r₁×f₁ + r₂×f₂)`, with `r_i` the
/// tip→grasp vectors (N, N, N·m).
fn measured<T: RealField + Copy>(s: &RlsSample<T>) -> Vector3<T> {
    let [f1, f2] = s.f_e;
    let p_t = Vector2::new(s.x_t.x, s.x_t.y);
    let moment = f1.z
        + f2.z
        + cross2(&(s.p_e[0] - p_t), &Vector2::new(f1.x, f1.y))
        + cross2(&(s.p_e[1] - p_t), &Vector2::new(f2.x, f2.y));
    Vector3::new(f1.x + f2.x, f1.y + f2.y, moment)
}
