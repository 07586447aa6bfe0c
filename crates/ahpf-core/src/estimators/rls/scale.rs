//! The residual scale of the RLS: batch means of the normalised a-posteriori residuals
//! (module doc of [`super`], "Uncertainty").

use nalgebra::{RealField, Vector3};

use super::{RLS_PARAMS, RlsConfig, RlsEstimator};

/// Batch-means state of the residual scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Scale<T: RealField + Copy> {
    /// Sum of each row's normalised residuals in the current block.
    pub(super) sums: Vector3<T>,
    /// Rows counted in the current block (per slot).
    pub(super) counts: Vector3<T>,
    /// Time in the current block, s.
    pub(super) block_s: T,
    /// Long-run variance in noise units (1: the assumed noise levels are right).
    pub(super) var: T,
    /// Running mean of the unbiased log block variances.
    pub(super) log_var: T,
    /// Blocks averaged so far (0: `var` is the start value 1).
    pub(super) blocks: T,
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
pub(super) fn min_scale<T: RealField + Copy>() -> T {
    T::from_subset(&MIN_SCALE).max(T::default_epsilon() * T::from_subset(&1.0e4))
}

impl<T: RealField + Copy> RlsEstimator<T> {
    /// Batch means of the normalised residuals (module doc).
    pub(super) fn scale_update(
        &mut self,
        cfg: &RlsConfig<T>,
        resid: &Vector3<T>,
        used: &Vector3<T>,
        dt: T,
    ) {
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
            // `θ + p (w (m₀ − θ_i)/d)` and `P − (p pᵀ)(w/d)`, entry by entry over the plain
            // arrays (nalgebra's outer product, its symmetrising average and iterator
            // tests cost ~75 instructions per f64 cycle amortised; callgrind, paper preset).
            // Entry `(r, c)` subtracts `(p_r p_c) k`, the same product as `(c, r)`, so `P`
            // stays exactly symmetric and the average `(P + Pᵀ)/2` returned `P` bit for bit.
            let (tk, k) = (w * (m0 - th) / denom, w / denom);
            let [pc] = &pcol.data.0;
            let mut theta = self.theta;
            for (t, p) in theta.iter_mut().zip(pc) {
                *t += *p * tk;
            }
            let mut cov = self.cov;
            for (col, pj) in cov.data.0.iter_mut().zip(pc) {
                for (x, pi) in col.iter_mut().zip(pc) {
                    *x -= *pi * *pj * k;
                }
            }
            if crate::all_finite(theta.as_slice()) && crate::all_finite(cov.as_slice()) {
                self.theta = theta;
                self.cov = cov;
                self.cov_abs_bound = super::max_abs(self.cov.as_slice());
            }
        }
    }
}
