//! The gains of the law and their named sets (paper §5, and why each departure).

use nalgebra::RealField;

use crate::estimators::ComGains;
use crate::pinv::Damping;

/// The gains of the law (paper §5 values in the doc of each field).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Gains<T> {
    /// `K_p` (scalar × I₆), N·m·s/rad (paper: 20).
    pub k_p: T,
    /// `α`, 1/s (paper: 20).
    pub alpha: T,
    /// `γ`, 1/s: integral weight of the internal-force error in eq. 44 (paper: 15).
    pub gamma: T,
    /// `γ` of the contact-force error in eq. 44, 1/s (paper: the same 15). See
    /// [`Gains::consistent`] for why a separate value helps.
    pub gamma_t: T,
    /// `K` (scalar × I₃), N·s/m (paper: 30).
    pub k: T,
    /// `β`, m/(N·s²): contact-force integral into the reference velocity, eq. 25 (paper: 0.001).
    pub beta: T,
    /// `κ`, m/(N·s²): internal-force integral into `q̇_r`, eq. 26 (paper: 0.0001).
    pub kappa: T,
    /// `L_k`, kinematic adaptation (paper: 0.2).
    pub l_k: T,
    /// `L_d`, arm dynamics adaptation (paper: 3).
    pub l_d: T,
    /// `L_ft`, contact-force regressor adaptation (paper: 0.5).
    pub l_ft: T,
    /// `L_fI`, internal-force regressor adaptation (paper: 1.2).
    pub l_fi: T,
    /// `L_Jod`, object dynamics adaptation (paper: 10).
    pub l_jod: T,
    /// Leakage (σ-modification) of every adaptive estimate towards its initial value, 1/s
    /// (paper: 0, i.e. none; typical 0.1–1 for robustness against drift in the directions
    /// the closed chain cannot observe).
    pub sigma: T,
    /// Leakage of `θ̂_Jod` towards the identified payload, 1/s (paper: 0, none; `full-wrench`:
    /// 1). The centre is `(m̂ ϑ̂; Î ϑ̂)` with `m̂`, `Î` from the wrist-wrench RLS and `ϑ̂` the
    /// lumped lengths of the current `θ̂_k` — the value eq. 46 would converge to with exact
    /// lengths. Where `s` does not excite `θ̂_Jod` (most of its 14 directions) the estimate then
    /// rests at that physically meaningful point instead of wandering to a projection bound
    /// (σ-modification with a prior centre, Ioannou & Kokotović 1983). Used only when the RLS
    /// runs.
    pub sigma_jod: T,
    /// Leakage of `θ̂_d` towards the joint-torque fit's identified arm parameters, 1/s (paper:
    /// 0, none; typical 1). The centre is each arm's `θ_d` from
    /// [`GraspBiasEstimator::theta_d`](crate::estimators::GraspBiasEstimator::theta_d), a
    /// Bayesian least squares on each arm's own torque rows with the prior `θ̂_d(0)` (so the
    /// centre is `θ̂_d(0)` until its data arrive). Where the projected `s` does not restore
    /// `θ̂_d` (its coupling directions on a 600 s S1 soak: arm 2's `l₂X₃` reached its bound from
    /// the true values too, noise-free) it rests at that identification instead, as `θ̂_Jod` at
    /// the identified payload (σ-modification with a prior centre, Ioannou & Kokotović 1983).
    /// Used only when [`ConfigBuilder::grasp_bias`](super::ConfigBuilder::grasp_bias) runs.
    pub sigma_d: T,
    /// Damped pseudoinverse, eq. 27 (paper: λ_max = 0.1, ε = 0.05).
    pub damping: Damping<T>,
    /// COM estimator, eq. 19 (paper: φ = 1000, ν = 5).
    pub com: ComGains<T>,
}

impl<T: RealField + Copy> Gains<T> {
    /// The paper's gains (§5).
    pub fn paper() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            k_p: c(20.0),
            alpha: c(20.0),
            gamma: c(15.0),
            gamma_t: c(15.0),
            k: c(30.0),
            beta: c(0.001),
            kappa: c(0.0001),
            l_k: c(0.2),
            l_d: c(3.0),
            l_ft: c(0.5),
            l_fi: c(1.2),
            l_jod: c(10.0),
            sigma: c(0.0),
            sigma_jod: c(0.0),
            sigma_d: c(0.0),
            damping: Damping {
                lambda_max: c(0.1),
                epsilon: c(0.05),
            },
            com: ComGains {
                phi: c(1000.0),
                nu: c(5.0),
            },
        }
    }

    /// The paper's gains with the force loops' integral action made faster, which the paper's
    /// own values are too slow for at this plant (`docs/system.md`: the contact force still
    /// closing a 3.6 N gap at 5 s in S2): `γ` (internal force), `β`, `κ` ×10. The contact
    /// integral's torque weight `γ_t` stays at the paper's 15: at 150 it pushes with
    /// `γ_t Δλ_Ft` ≈ 150 N at steady contact (see [`Gains::consistent`]), saturates the joints
    /// under a 2 N F/T bias and follows a retracting surface with a 5 N over-push.
    pub fn tuned() -> Self {
        let ten = T::from_subset(&10.0);
        let p = Self::paper();
        Self {
            gamma: p.gamma * ten,
            beta: p.beta * ten,
            kappa: p.kappa * ten,
            ..p
        }
    }
}

impl<T: RealField + Copy> Gains<T> {
    /// The paper's gains made consistent at the contact equilibrium: `γ_t = 0` and `β` ×10.
    ///
    /// With the paper's values the two contact integrals disagree at steady contact: eq. 25
    /// settles where `α x̃_n = β Δλ_Ft` (the tip 0.5 mm inside the surface needs
    /// `Δλ_Ft = 10 N·s`), while eq. 44 then pushes with `γ Δλ_Ft = 150 N` for a 15 N contact.
    /// `s` cannot vanish, `K_p s` absorbs the excess, and the adaptation integrates it for
    /// ever: parameter drift in the directions the closed chain cannot observe, seen as
    /// 11 N/N·m RMS of uncontrolled internal wrench in S2 and S3. With `γ_t = 0` the contact
    /// integral acts through the reference velocity only (admittance-like), `β` ×10 keeps it as
    /// fast, and combined with [`Sliding::ChainProjected`](super::Sliding::ChainProjected) the internal wrench drops to about
    /// 1.5 (`docs/system.md` expected about 1).
    pub fn consistent() -> Self {
        let p = Self::paper();
        Self {
            gamma_t: T::zero(),
            beta: p.beta * T::from_subset(&10.0),
            ..p
        }
    }
}

impl<T: RealField + Copy> Gains<T> {
    /// The gains of [`Preset::FullWrench`](super::Preset::FullWrench): [`Gains::tuned`] (internal-force integral `γ`, `κ`
    /// ×10) with
    ///
    /// - `β` ×30 (0.03): with the position error projected on the tangent the contact
    ///   equilibrium no longer depends on `β`, so it sets only the force loop's speed: with
    ///   `K_t` = 30 kN/m the admittance path `λ̈ ≈ K_tβΔλ_t` closes at `√(K_tβ)` ≈ 30 rad/s
    ///   (17 at 10 kN/m, 55 at 100 kN/m), fast enough to follow S3's turning normal;
    /// - `L_k` ×25 (5): the paper's 0.2 leaves the link lengths unconverged on S2/S3's slow
    ///   (0.1 Hz) paths, and the wrong `Ĵ_D` shows as 0.25 mm of tangential error;
    /// - `σ_Jod` = 1/s: `θ̂_Jod` rests at the identified payload where `s` does not excite it;
    /// - `σ_d` = 1/s: `θ̂_d` rests at the joint-torque fit's identified arm parameters where
    ///   the projected `s` does not restore it (the same rate and reason as `σ_Jod`). On a
    ///   600 s S1 soak it takes the time at a bound from 192 s (244 s noise-free) to 0, and
    ///   the 10 s scenarios' squeeze error from 0.0125 / 0.0036 / 0.0039 N to 0.0014 / 0.0004 /
    ///   0.0014 N on exact sensors, tip and contact figures unchanged (README, "Reliability").
    ///
    /// `γ_t` stays at the paper's 15 (50 already rings at the contact mode, 150 diverges).
    pub fn full_wrench() -> Self {
        let c = |v: f64| T::from_subset(&v);
        Self {
            beta: c(0.03),
            l_k: c(5.0),
            sigma_jod: c(1.0),
            sigma_d: c(1.0),
            ..Self::tuned()
        }
    }
}
