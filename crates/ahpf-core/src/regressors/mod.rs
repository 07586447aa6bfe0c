//! Closed-form regressors of the planar dual-arm AHPF (paper eqs. 35–40;
//! `docs/regressors.md`).
//!
//! - [`arm_dynamics_regressor`]: `Y_d θ_d = M q̈_r + C(q, q̇) q̇_r + g(q)` for one 3R arm in the
//!   vertical plane (eq. 35), `p = 9` lumped parameters.
//! - [`lambda_map`]: `J_Dᵀ v = Λ(q_D, v) ϑ`, `ϑ = (1, l₁₁, …, l₂₃)`, the bilinear lumping used
//!   by [`object_regressor`] (eq. 38), [`contact_regressor`] (eq. 39) and
//!   [`internal_regressor`] (eq. 40).
//!
//! Units: angles rad, rates rad/s, accelerations rad/s², lengths m, `g` m/s², torques N·m.
//! Everything is closed form, allocation-free and panic-free.

mod arm;
mod lambda;

pub use arm::*;
pub use lambda::*;
