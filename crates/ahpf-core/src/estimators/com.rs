//! The paper's COM estimator (eq. 19, "virtual link" after its ref. 22).
//!
//! `X̂_et = X̂_o + R f̂`, `e = X_et − X̂_et`, `f̂̇ = φ Rᵀ e − ν f̂`,
//! `x̂_o = ⅓(x_e1 + x_e2 + x_t − Σ R_i f̂_i)`, with `f̂_i` the COM→point vectors in the
//! object frame and `R` the object's rotation.
//!
//! **Its fixed point is the centroid of the three points**, whatever the mass distribution:
//! `Σ e_i ≡ 0`, so at rest `Σ f̂_i = 0` and `x̂_o` is the centroid (`docs/system.md`). It gives
//! a consistent object frame for `J_o` and `𝓡`, not the mass centre; for that use
//! [`super::RlsEstimator`].
//!
//! Discretisation: backward Euler, which is unconditionally stable (the forward one needs
//! `(φ + ν)·dt < 2`, i.e. the paper's φ = 1000 only just works at 1 kHz). The mean of the
//! rotated vectors `g_i = R f̂_i` decays at rate ν, their spread converges at rate φ + ν,
//! to `f̂_i = φ/(φ+ν) Rᵀ(x_i − centroid)`.

use nalgebra::{Matrix2, RealField, Vector2};

use crate::grasp::rot2;

/// Gains of eq. 19.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ComGains<T> {
    /// Correction gain `φ`, 1/s (paper: 1000).
    pub phi: T,
    /// Leakage `ν`, 1/s (paper: 5).
    pub nu: T,
}

/// State of eq. 19: the three estimated COM→point vectors `f̂_i` (object frame, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComEstimator<T: RealField + Copy> {
    /// `f̂₁, f̂₂, f̂_t`: COM→grasp 1, grasp 2, tip, in the object frame, m.
    pub f_hat: [Vector2<T>; 3],
}

impl<T: RealField + Copy> ComEstimator<T> {
    /// Starts from the given vectors; `[0; 3]` starts the COM at the centroid (f̂(0) = 0).
    pub fn new(f_hat: [Vector2<T>; 3]) -> Self {
        Self { f_hat }
    }

    /// COM estimate `x̂_o` (eq. 19, last line) for the points `x` (grasp 1, grasp 2, tip;
    /// world, m) and object angle `theta_o` (rad).
    pub fn com(&self, x: &[Vector2<T>; 3], theta_o: T) -> Vector2<T> {
        self.com_rotated(x, &rot2(theta_o))
    }

    /// [`Self::com`] with the object's rotation `R(θ_o)` given (computed once per step).
    pub fn com_rotated(&self, x: &[Vector2<T>; 3], r: &Matrix2<T>) -> Vector2<T> {
        let third = T::one() / T::from_subset(&3.0);
        let mut acc = Vector2::zeros();
        for (xi, fi) in x.iter().zip(self.f_hat.iter()) {
            acc += xi - r * fi;
        }
        acc * third
    }

    /// One backward-Euler step of eq. 19 over `dt` s; returns the updated `x̂_o`.
    pub fn update(
        &mut self,
        gains: &ComGains<T>,
        x: &[Vector2<T>; 3],
        theta_o: T,
        dt: T,
    ) -> Vector2<T> {
        *self = self.updated(gains, x, theta_o, dt);
        self.com(x, theta_o)
    }

    /// The state after one step, without mutating `self`.
    pub fn updated(&self, gains: &ComGains<T>, x: &[Vector2<T>; 3], theta_o: T, dt: T) -> Self {
        self.updated_rotated(gains, x, &rot2(theta_o), dt)
    }

    /// [`Self::updated`] with the object's rotation `R(θ_o)` given (computed once per step).
    pub fn updated_rotated(
        &self,
        gains: &ComGains<T>,
        x: &[Vector2<T>; 3],
        r: &Matrix2<T>,
        dt: T,
    ) -> Self {
        let third = T::one() / T::from_subset(&3.0);
        let centroid = (x[0] + x[1] + x[2]) * third;
        let g = self.f_hat.map(|f| r * f);
        let mean = (g[0] + g[1] + g[2]) * third;
        // Mean mode: ṁ = −ν m. Spread: δ̇_i = φ(x_i − c) − (φ + ν) δ_i.
        let mean_new = mean / (T::one() + dt * gains.nu);
        let k = T::one() / (T::one() + dt * (gains.phi + gains.nu));
        let mut f_hat = self.f_hat;
        for ((f, gi), xi) in f_hat.iter_mut().zip(g.iter()).zip(x.iter()) {
            let delta = gi - mean;
            let delta_new = (delta + (xi - centroid) * (dt * gains.phi)) * k;
            *f = r.transpose() * (mean_new + delta_new);
        }
        Self { f_hat }
    }
}
