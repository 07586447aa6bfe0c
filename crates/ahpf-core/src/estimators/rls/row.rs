//! One scalar row of the RLS ([`super`]'s module doc, "Estimator"): the directional-forgetting
//! update of `θ` and `P`, in place when it cannot overflow.

use nalgebra::RealField;

use super::{Cov, RlsConfig, RlsEstimator, RlsTheta};
use crate::all_finite;

impl<T: RealField + Copy> RlsEstimator<T> {
    /// One scalar update with directional forgetting (module doc); returns the a-posteriori
    /// residual `y − hᵀθ` (the a-priori one when the row is skipped) and whether the row was
    /// applied. `from`: the `P` to update, written to `self.cov` (`None`: `self.cov` itself,
    /// in place); a skipped row leaves `self.cov` unwritten.
    ///
    /// `P` is kept exactly symmetric (it starts diagonal and every update is a symmetric
    /// rank-one term), so `P h` and the update are formed over the plain arrays, without
    /// the symmetrising average `(P + Pᵀ)/2` (which returns `P` itself, bit for bit).
    // Not inlined: inlined twice into `update` it cost 147 more instructions per f64 cycle
    // (31 in f32; callgrind, paper preset), from register pressure in the caller.
    #[inline(never)]
    pub(super) fn rls_row(
        &mut self,
        cfg: &RlsConfig<T>,
        h: &RlsTheta<T>,
        y: T,
        from: Option<&Cov<T>>,
    ) -> (T, bool) {
        let err = y - dot(h, &self.theta);
        let src = from.unwrap_or(&self.cov);
        let ph = src * h;
        let r = dot(h, &ph);
        if !(r.is_finite() && r > cfg.excitation_min && r > T::zero()) {
            return (err, false);
        }
        let mu = cfg.forgetting;
        let s2 = self.scale.var;
        let [pv] = &self.prior_var.data.0;
        // Every variance within its prior, and the trace within its bound: one pass over the
        // diagonal, bitwise (no early exit) so it has no branches. `trace` sums in the order
        // nalgebra's `trace()` does.
        let (within, trace) = src.data.0.iter().enumerate().zip(pv).fold(
            (true, T::zero()),
            |(ok, tr), ((i, col), p0)| match col.get(i) {
                Some(p) => (ok & (*p * s2 <= *p0), tr + *p),
                None => (false, tr),
            },
        );
        let within_prior = within & (trace * s2 <= cfg.max_covariance_trace);
        let eps = if within_prior && mu < T::one() {
            mu - (T::one() - mu) / r
        } else {
            T::one()
        };
        let denom = T::one() + eps * r;
        if !(denom > T::zero()) {
            return (err, false);
        }
        let theta = self.theta + ph * (err / denom);
        if !all_finite(theta.as_slice()) {
            return (err, false);
        }
        // `y − hᵀθ_new = err (1 − r/denom) = err (1 − (1 − ε) r)/denom`, the last form exact
        // for ε = 1 (no cancellation against the a-priori error).
        let post = err * (T::one() - (T::one() - eps) * r) / denom;
        let k = eps / denom;
        // The rank-one term `k (P h)(P h)ᵀ` as `g sᵀ` with `g = √|k| P h` and `s = ±g` (the
        // sign of `k`): one multiply per entry, and entry `(i, j)` is `g_i s_j`, `(j, i)` is
        // `g_j s_i`, the same product up to an exact sign, so `P` stays exactly symmetric.
        let root = k.abs().sqrt();
        let g = ph * root;
        let s = if k < T::zero() { -g } else { g };
        let ([gs], [ss]) = (&g.data.0, &s.data.0);
        // `|P_ij − g_i s_j| ≤ max|P| + max|g|² ≤ max|P| + gᵀg`: when that stays below
        // `IN_PLACE_LIMIT` the update cannot overflow and is applied in place (no copy of `P`,
        // no finiteness test of its 100 entries); otherwise it is formed out of place and
        // committed only if finite. The two paths compute the same entries, bit for bit. (A
        // finite `θ` after the update implies a finite `P h`.) `gᵀg` (a sum of non-negative
        // terms, so never below the largest) is a vector dot product; `max|g_i|` was a
        // scalar select chain, 40 instructions more per row (f64, callgrind).
        let grow = dot(&g, &g);
        let limit = T::from_subset(&IN_PLACE_LIMIT);
        if grow.is_finite() && self.cov_abs_bound + grow <= limit {
            match from {
                None => {
                    for (col, sj) in self.cov.data.0.iter_mut().zip(ss) {
                        for (c, gi) in col.iter_mut().zip(gs) {
                            *c -= *gi * *sj;
                        }
                    }
                }
                Some(src) => {
                    let out = self.cov.data.0.iter_mut().zip(&src.data.0);
                    for ((o, col), sj) in out.zip(ss) {
                        for ((o, c), gi) in o.iter_mut().zip(col).zip(gs) {
                            *o = *c - *gi * *sj;
                        }
                    }
                }
            }
            self.cov_abs_bound += grow;
            self.theta = theta;
            return (post, true);
        }
        let mut cov = Cov::<T>::zeros();
        for ((out, col), sj) in cov.data.0.iter_mut().zip(&src.data.0).zip(ss) {
            for ((o, c), gi) in out.iter_mut().zip(col).zip(gs) {
                *o = *c - *gi * *sj;
            }
        }
        if all_finite(cov.as_slice()) {
            self.theta = theta;
            self.cov = cov;
            self.cov_abs_bound = max_abs(self.cov.as_slice());
            (post, true)
        } else {
            (err, false)
        }
    }
}

/// Below this bound on `max |P_ij|` after a row (assumed-noise units; a physical `P` is
/// of order its prior, 1e-6 to 1e2) a row update cannot overflow in `f32` (3.4e38) nor `f64`
/// and runs in place ([`RlsEstimator::rls_row`]).
const IN_PLACE_LIMIT: f64 = 1.0e30;

/// `hᵀv` summed in the order nalgebra's `dot` sums a 10-vector (eight lanes `i` and `i + 4`
/// paired, then the last two in turn), but from the first products rather than from zeros:
/// the same value (up to the sign of a zero result) with nine fewer additions, which the
/// compiler must keep in nalgebra's form (`0 + x` is not `x` for `x = −0`).
#[inline]
pub(super) fn dot<T: RealField + Copy>(h: &RlsTheta<T>, v: &RlsTheta<T>) -> T {
    let ([a], [b]) = (&h.data.0, &v.data.0);
    let p = |i: usize| match (a.get(i), b.get(i)) {
        (Some(x), Some(y)) => *x * *y,
        _ => T::zero(),
    };
    (p(0) + p(4)) + (p(1) + p(5)) + (p(2) + p(6)) + (p(3) + p(7)) + p(8) + p(9)
}

// `dot` is written out for the ten parameters.
const _: () = assert!(super::RLS_PARAMS == 10);

/// `max |v_i|` (0 for an empty slice; a NaN entry is ignored by `max`, so callers test
/// finiteness separately).
#[inline]
pub(super) fn max_abs<T: RealField + Copy>(v: &[T]) -> T {
    // A select, not `max` (its NaN rule costs several instructions per element); a NaN
    // compares false and is skipped, as `max` would skip it.
    v.iter().fold(T::zero(), |m, x| {
        let a = x.abs();
        if a > m { a } else { m }
    })
}
