//! Wrist-wrench identification of the object's mass, COM and inertia, and of the wrist F/T
//! biases (beyond the paper; `docs/law.md#estimators`, `crates/ahpf-core/RLS.md`).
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
//! `max_covariance_trace`, so the covariance stays bounded by the prior (up to the small
//! overshoots [`RlsEstimator::covariance`] describes: forgetting along `h` forgets the
//! prior's information there too).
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

use nalgebra::{RealField, SMatrix, SVector, Vector2, Vector3, Vector4, Vector6};

use crate::all_finite;

mod config;
mod report;
mod row;
mod rows;
mod scale;
pub mod tare;

pub use config::{BiasFrame, RlsConfig};
pub use report::{InertialEstimate, RlsStdDevs};
use row::max_abs;
pub use rows::RlsSample;
use rows::sample_rows;
use scale::Scale;
pub use tare::{TareOffset, TarePlan};

/// Number of identified parameters: `(m, m c_x, m c_y, I_P)` then the two wrists' biases
/// `(b_x, b_y, τ)`.
pub const RLS_PARAMS: usize = 10;

/// The parameter vector `(m, m c_x, m c_y, I_P, b₁ₓ, b₁ᵧ, τ_b1, b₂ₓ, b₂ᵧ, τ_b2)` (kg, kg·m,
/// kg·m, kg·m², N, N, N·m, N, N, N·m).
pub type RlsTheta<T> = SVector<T, RLS_PARAMS>;

type Cov<T> = SMatrix<T, RLS_PARAMS, RLS_PARAMS>;
type Rows<T> = SMatrix<T, 3, RLS_PARAMS>;

/// State of the RLS identification. Equality compares the identification state, not the
/// reporting bounds set by [`RlsEstimator::projected`].
#[derive(Clone, Copy, Debug)]
pub struct RlsEstimator<T: RealField + Copy> {
    theta: RlsTheta<T>,
    cov: Cov<T>,
    /// An upper bound on `max |P_ij|` (up to rounding), so that a row whose update cannot
    /// overflow is applied to `P` in place (see [`Self::rls_row`]). Derived state: not
    /// compared by `==`.
    cov_abs_bound: T,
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
            cov_abs_bound: max_abs(prior_var.as_slice()),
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
    /// [`Self::residual_scale`], in squared parameter units. It stays at or below the prior
    /// along every axis up to small overshoots: one sample's forgetting, and the prior's
    /// re-weighting after a fall of the scale along a direction whose prior information was
    /// partly forgotten (1.6e-5 relative in `tests/rls_tare.rs`'s 60 s static hold).
    /// [`Self::std_devs`] widens it further for the few-block uncertainty of the scale.
    pub fn covariance(&self) -> SMatrix<T, RLS_PARAMS, RLS_PARAMS> {
        self.cov * self.scale.var.max(T::zero())
    }

    /// [`Self::covariance`] with the residual scale floored at 1: never more confident than
    /// the assumed noise (with exact sensors the scale goes to 0 and the covariance with it,
    /// leaving only the model's mismatch, which it does not describe). What
    /// [`crate::estimators::GraspBiasEstimator::fuse_with`] weights the RLS by.
    pub fn covariance_at_least_assumed(&self) -> SMatrix<T, RLS_PARAMS, RLS_PARAMS> {
        self.cov * self.scale.var.max(T::one())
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

    /// The state after one sample, without mutating `self` ([`Self::update`] on a copy).
    pub fn updated(&self, cfg: &RlsConfig<T>, s: &RlsSample<T>, gravity: T, dt: T) -> Self {
        let mut next = *self;
        next.update(cfg, s, gravity, dt);
        next
    }

    /// One sample, in place: the row filters, the RLS rows with directional forgetting and
    /// the residual scale (module doc). Never fails: a sample whose rows overflow restarts
    /// the filters, a row whose update would not be finite is skipped.
    pub fn update(&mut self, cfg: &RlsConfig<T>, s: &RlsSample<T>, gravity: T, dt: T) {
        let cur = *self;
        cur.update_into(self, cfg, s, gravity, dt);
    }

    /// [`Self::update`] out of place: `next` becomes the state after the sample `s`, every
    /// field written from `self`'s (what `next` held before is never read). The law's step
    /// updates its spare RLS this way (`law::State`), so that a failed step leaves the
    /// committed one untouched without saving a copy of it first: the covariance `P` is
    /// written by the first row applied (read from `self`, written to `next`, as cheap as in
    /// place) and copied only when no row is applied; the row filters are updated from
    /// `self`'s into `next`'s. The result is [`Self::update`]'s, bit for bit.
    pub fn update_into(
        &self,
        next: &mut Self,
        cfg: &RlsConfig<T>,
        s: &RlsSample<T>,
        gravity: T,
        dt: T,
    ) {
        // The prior sample: the first sample only records itself.
        let Some(p) = self.prev.as_ref() else {
            *next = *self;
            next.bias_frame = cfg.bias_frame;
            next.prev = Some(*s);
            return;
        };
        // Every field but `P`, the row filters and the previous sample (written below).
        let Self {
            theta,
            cov: _,
            cov_abs_bound,
            prior_mean,
            prior_var,
            prev: _,
            h_filt: _,
            y_filt,
            filter_mode,
            since_restart_s,
            scale,
            acc_filt,
            acc_ms,
            bias_frame: _,
            bounds,
        } = *self;
        next.theta = theta;
        next.cov_abs_bound = cov_abs_bound;
        next.prior_mean = prior_mean;
        next.prior_var = prior_var;
        next.y_filt = y_filt;
        next.filter_mode = filter_mode;
        next.since_restart_s = since_restart_s;
        next.scale = scale;
        next.acc_filt = acc_filt;
        next.acc_ms = acc_ms;
        next.bias_frame = cfg.bias_frame;
        next.bounds = bounds;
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
        let (rows, ys) = sample_rows(cfg, p, s, &acc, omega, alpha, gravity, dt);
        // Field by field into the slot (`Some(*s)` whole was a `memcpy` call).
        match &mut next.prev {
            Some(q) => {
                q.x_t = s.x_t;
                q.xd_t = s.xd_t;
                q.p_e = s.p_e;
                q.f_e = s.f_e;
                q.normal = s.normal;
            }
            None => next.prev = Some(*s),
        }
        let contact = s.normal.is_some();
        // Same first-order low-pass on both sides, restarted when the row set changes.
        // A sample whose rows overflow (wild rates or a tiny dt) restarts the filters instead
        // of leaving a non-finite state. One test, of the filters after the update: a
        // non-finite row makes its filtered row non-finite too (`f + (r − f)k` with
        // `k = dt/(τ + dt) > 0` is `±∞` or NaN for `r = ±∞`, NaN; a restart copies `r`), so
        // testing the rows first as well (30 more elements) decided nothing more.
        // The filtered rows are summed as they are formed, two lanes (pairs of entries), so
        // the finiteness test costs one vector addition per pair instead of a second pass:
        // a finite sum proves every entry finite, and only a non-finite one (also a finite
        // overflow) is decided entry by entry (`crate::parts_finite`'s rule).
        // (3 × 10 entries: whole pairs.) A restart (rare) tests entry by entry.
        let filt_sum = if filter_mode == Some(contact) {
            let mut lanes = [T::zero(); 2];
            let k = dt / (cfg.filter_tau_s + dt);
            let pairs = next
                .h_filt
                .as_mut_slice()
                .chunks_exact_mut(2)
                .zip(self.h_filt.as_slice().chunks_exact(2))
                .zip(rows.as_slice().chunks_exact(2));
            for ((n, f), r) in pairs {
                for (((n, f), r), acc) in n.iter_mut().zip(f).zip(r).zip(lanes.iter_mut()) {
                    *n = *f + (*r - *f) * k;
                    *acc += *n;
                }
            }
            next.y_filt += (ys - next.y_filt) * k;
            next.since_restart_s += dt;
            Some(lanes[0] + lanes[1] + next.y_filt.sum())
        } else {
            next.h_filt = rows;
            next.y_filt = ys;
            next.filter_mode = Some(contact);
            next.since_restart_s = T::zero();
            None
        };
        let filt_finite = filt_sum.is_some_and(|v| v.is_finite())
            || (all_finite(next.h_filt.as_slice()) && all_finite(next.y_filt.as_slice()));
        if !filt_finite {
            next.restart_filters();
            next.cov = self.cov;
            return;
        }
        if next.since_restart_s < cfg.settle_s {
            next.cov = self.cov;
            return;
        }
        let yf = next.y_filt;
        let n_rows = if contact { 2 } else { 3 };
        let mut resid = Vector3::zeros();
        let mut used = Vector3::zeros();
        // `P` is read from `self` until a row is applied, then updated in place in `next`.
        let mut from = Some(&self.cov);
        for (i, y) in [yf.x, yf.y, yf.z].into_iter().enumerate().take(n_rows) {
            let hr = next.h_filt.row(i).transpose();
            // The a-posteriori residual, in noise units.
            let (post, applied) = next.rls_row(cfg, &hr, y, from);
            if applied {
                from = None;
            }
            if let (Some(e), Some(u)) = (resid.get_mut(i), used.get_mut(i)) {
                *e = post;
                *u = T::one();
            }
        }
        if let Some(cov) = from {
            next.cov = *cov;
        }
        next.scale_update(cfg, &resid, &used, dt);
    }

    /// Empties the row filters: the next sample starts them again.
    fn restart_filters(&mut self) {
        self.h_filt = Rows::zeros();
        self.y_filt = Vector3::zeros();
        self.filter_mode = None;
        self.since_restart_s = T::zero();
    }
}

#[cfg(test)]
mod tests;
