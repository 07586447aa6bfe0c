//! Singularity-robust Gaussian-damped pseudoinverse (paper eq. 27, after Ren et al.).
//!
//! `J† = Σ σ_i/(σ_i² + λ_i²) v_i u_iᵀ` with `λ_i = λ_max·exp(−(σ_i/ε)²)`, where `v_i` are the
//! right (input) and `u_i` the left (output) singular vectors (the paper swaps the names).
//! Far from singularity the damping underflows and `J†` is the plain inverse; near it the
//! damping bounds `‖J†‖` by `1/(2λ)`, continuously.
//!
//! Since `J_D` is block diagonal, the law applies this per arm to a 3×3 block.

use nalgebra::{Matrix3, RealField, SVD, Vector3};

/// Damping parameters of eq. 27.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Damping<T> {
    /// Largest damping factor `λ_max` (paper: 0.1; same unit as the singular values).
    pub lambda_max: T,
    /// Size of the singular region `ε` (paper: 0.05).
    pub epsilon: T,
}

/// Why the pseudoinverse could not be formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PinvError {
    /// The matrix holds NaN or ±∞.
    NonFinite,
    /// The SVD did not converge within its iteration bound.
    NoConvergence,
}

/// Maximum SVD sweeps; the 3×3 SVD converges in a handful.
const SVD_MAX_ITER: usize = 64;

/// Damping factor `λ(σ) = λ_max exp(−(σ/ε)²)` (eq. 27).
#[inline]
pub fn damping_factor<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> T {
    let x = sigma / d.epsilon;
    d.lambda_max * (-(x * x)).exp()
}

/// Maximum Newton steps for the smallest root of the characteristic polynomial of `JᵀJ`; from
/// `μ = 0` the iteration is monotone and quadratically convergent, typically 4–8 steps.
const NEWTON_MAX_ITER: usize = 64;

/// Cofactor matrix `C` of `m` (`C_rc = (−1)^{r+c} M_rc`, so `adj m = Cᵀ`, `m Cᵀ = det(m) I`,
/// and `(m a) × (m b) = C (a × b)`).
#[inline]
fn cofactors<T: RealField + Copy>(m: &Matrix3<T>) -> Matrix3<T> {
    let (r0, r1, r2) = rows(m);
    let (c0, c1, c2) = (r1.cross(&r2), r2.cross(&r0), r0.cross(&r1));
    Matrix3::new(
        c0.x, c0.y, c0.z, //
        c1.x, c1.y, c1.z, //
        c2.x, c2.y, c2.z,
    )
}

/// The rows of `m` as column vectors.
#[inline]
fn rows<T: RealField + Copy>(m: &Matrix3<T>) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
    (
        Vector3::new(m.m11, m.m12, m.m13),
        Vector3::new(m.m21, m.m22, m.m23),
        Vector3::new(m.m31, m.m32, m.m33),
    )
}

/// `det m` from its cofactors (expansion along the first row).
#[inline]
fn det_from<T: RealField + Copy>(m: &Matrix3<T>, cof: &Matrix3<T>) -> T {
    m.m11 * cof.m11 + m.m12 * cof.m12 + m.m13 * cof.m13
}

/// `λ(σ)² ≤ ε_mach σ²`: damping changes `σ/(σ² + λ²)` from `1/σ` by less than one rounding.
///
/// Decided without `exp` when σ is far from the threshold ([`clearly_undamped`]); the answer
/// is always that of the exact test below.
#[inline]
fn undamped<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> bool {
    clearly_undamped(sigma, d) || undamped_exact(sigma, d).0
}

/// The exact test of [`undamped`] and the damping `λ(σ)` it computed.
#[inline]
fn undamped_exact<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> (bool, T) {
    let lam = damping_factor(sigma, d);
    (
        sigma > T::zero()
            && lam * lam <= <T as approx::AbsDiffEq>::default_epsilon() * sigma * sigma,
        lam,
    )
}

/// A sufficient condition for [`undamped_exact`], without `exp`: with `y = 2(σ/ε)²`,
/// `L = (1 + y/1024)^1024 ≤ e^y` (ten squarings), so `4 λ_max² ≤ ε_mach σ² L` implies
/// `λ(σ)² = λ_max² e^{−y} ≤ ε_mach σ²/4`, which the rounded exact test (a few roundings,
/// relative) then passes too. Non-finite or non-positive values fail it (the exact test
/// decides them).
#[inline]
pub(crate) fn clearly_undamped<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> bool {
    let x = sigma / d.epsilon;
    let mut l = T::one() + (x * x) * T::from_subset(&(2.0 / 1024.0));
    for _ in 0..10 {
        l *= l;
    }
    let four = T::from_subset(&4.0);
    sigma > T::zero()
        && d.lambda_max * d.lambda_max * four
            <= <T as approx::AbsDiffEq>::default_epsilon() * (sigma * sigma) * l
}

/// Gaussian-damped pseudoinverse of a 3×3 Jacobian block (eq. 27), without an SVD.
///
/// With `J = Σ σᵢ uᵢ vᵢᵀ` (σ₁ ≥ σ₂ ≥ σ₃ ≥ 0), eq. 27 is `J† = Σ wᵢ vᵢ uᵢᵀ`, `w(σ) = σ/(σ² + λ(σ)²)`.
/// Call a singular value *undamped* when `λ(σ)² ≤ ε_mach σ²` (then `w(σ) = 1/σ` to rounding;
/// with the paper's `λ_max = 0.1`, `ε = 0.05` that is σ ≳ 0.22 in f64, σ ≳ 0.14 in f32).
///
/// 1. `σ₃² = μ₃` is the smallest root of `det(μI − JᵀJ) = μ³ − c₂μ² + c₁μ − c₀` with
///    `c₂ = ‖J‖_F²`, `c₁ = ‖cof J‖_F²`, `c₀ = det(J)²`, all formed from `J` (not from `JᵀJ`,
///    so small σ₃ keep their relative accuracy). Newton from `μ = 0` increases monotonically
///    to `μ₃` (the cubic is concave on `[0, μ₃]`), every iterate a lower bound; its first
///    iterate is `det²/‖cof J‖_F²`. If σ₃ is undamped, `J† = J⁻¹ = (cof J)ᵀ/det J`.
/// 2. Otherwise `σ₂² = μ₂` follows from `μ₁ + μ₂ = c₂ − μ₃`, `μ₁μ₂ = c₁ − μ₃(μ₁ + μ₂)`. If σ₂
///    is damped too, the SVD form [`damped_pinv3_svd`] is used (two damped directions: never on
///    a 3R arm away from a double singularity).
/// 3. Else only σ₃ is damped (a rank-one correction): `v₃` is the null vector of
///    `JᵀJ − μ₃I` (the largest cross product of two of its rows); `cof(J) v₃ = ±σ₁σ₂ u₃`
///    gives `u₃' = cof(J)v₃/‖·‖` with `J v₃ = σ̃₃ u₃'`, `σ̃₃ = sign(det J)·σ₃`, with no division
///    by σ₃ (so `J` may be exactly singular). With `t = √((σ₁² + σ₂²)/2)` the matrix
///    `B = J + (t − σ̃₃) u₃' v₃ᵀ` has singular values σ₁, σ₂, t (well conditioned) and
///    `B⁻¹ = Σ_{i≤2} vᵢuᵢᵀ/σᵢ + v₃u₃'ᵀ/t`, so `J† = B⁻¹ + (w(σ̃₃) − 1/t) v₃u₃'ᵀ` (`w` is odd).
///
/// Any non-finite or degenerate intermediate (nearly rank ≤ 1, overflow, no Newton
/// convergence) falls back to the SVD form. `tests/pinv.rs` checks the result against an independent SVD
/// to 1e-12 (f64) inside and outside the damped region.
///
/// # Errors
/// [`PinvError::NonFinite`] for NaN/∞ input; otherwise as [`damped_pinv3_svd`] when it falls
/// back.
pub fn damped_pinv3<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Result<Matrix3<T>, PinvError> {
    damped_pinv3_warm(j, d, T::zero()).map(|(p, _)| p)
}

/// [`damped_pinv3`] with Newton warm-started from `mu_hint`, a guess of `σ₃²` (typically the
/// value this returned for the previous control step's Jacobian; `0`: no guess), and the
/// next step's hint: the `σ₃²` found, a lower bound of it where the inverse was taken
/// without Newton (σ₃ clearly undamped), `0` where the SVD form ran.
///
/// Any hint is safe: it is used only where it provably lies on the side of `μ₃` Newton
/// converges from. On `[0, c₂/3]` the cubic `p` of step 1 is concave, and where also
/// `p'(h) > 0`, `h` lies left of the larger critical point, so `p(h) < 0` means `h < μ₃` (a
/// lower bound, like every Newton iterate from 0), and `p(h) > 0` means `μ₃ < h` below the
/// smaller critical point, where the tangent at `h` lies above `p` and so meets zero left of
/// `μ₃`: one Newton step from the right gives a lower bound. From a lower bound Newton
/// increases monotonically to `μ₃` as from 0. With the previous step's `μ₃` (the Jacobian
/// moves little in one period) it converges in two steps instead of about five. The result
/// equals [`damped_pinv3`]'s to rounding (`tests/pinv.rs`); it is not always bit-identical,
/// since Newton's last iterate can differ by an ulp.
///
/// # Errors
/// As [`damped_pinv3`].
pub fn damped_pinv3_warm<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
    mu_hint: T,
) -> Result<(Matrix3<T>, T), PinvError> {
    // No finiteness test here: a non-finite `J` makes `‖J‖_F²` non-finite, so the SVD-free
    // path returns `None` and the SVD form reports `NonFinite`.
    match no_svd(j, d, mu_hint) {
        Some(r) => Ok(r),
        None => svd_fallback(j, d),
    }
}

/// [`damped_pinv3_svd`] where [`damped_pinv3_warm`] falls back to it (rare: out of line).
#[cold]
#[inline(never)]
fn svd_fallback<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Result<(Matrix3<T>, T), PinvError> {
    damped_pinv3_svd(j, d).map(|p| (p, T::zero()))
}

/// Steps 1–3 of [`damped_pinv3`] alone: `Some(J†)` from the inverse or the rank-one
/// correction, `None` where [`damped_pinv3`] falls back to the SVD form (σ₂ damped too, rank
/// ≤ 1, a non-finite input or intermediate). Exposed so tests can see which path ran.
#[inline]
pub fn damped_pinv3_no_svd<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Option<Matrix3<T>> {
    no_svd(j, d, T::zero()).map(|(p, _)| p)
}

/// [`damped_pinv3_no_svd`] warm-started as [`damped_pinv3_warm`], with the `μ₃` found.
#[inline]
fn no_svd<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
    mu_hint: T,
) -> Option<(Matrix3<T>, T)> {
    let zero = T::zero();
    let two = T::one() + T::one();
    let three = two + T::one();
    let cof = cofactors(j);
    let det = det_from(j, &cof);
    let c2 = j.norm_squared();
    let c1 = cof.norm_squared();
    let c0 = det * det;
    let eps = <T as approx::AbsDiffEq>::default_epsilon();
    // Rounding leaves each cofactor an absolute error of a few ε·‖J‖_F², so `c₁` (and the
    // bounds below) are only trusted when ‖cof J‖_F ≳ √ε‖J‖_F², i.e. σ₂/σ₁ ≳ ε^{1/4}; below
    // that J is nearly rank one and σ₂ is damped anyway (σ₂ ≲ 1e-4σ₁ in f64, 0.02σ₁ in f32).
    if !(c2.is_finite() && c1.is_finite() && c0.is_finite() && c1 > eps.sqrt() * c2 * c2) {
        return None;
    }
    let inverse = |mu: T| {
        let inv = cof.transpose() / det;
        crate::all_finite(inv.as_slice()).then_some((inv, mu))
    };
    // Step 1: Newton on p(μ) = ((μ − c₂)μ + c₁)μ − c₀ from 0; first iterate c₀/c₁.
    // The first iterate is a lower bound of μ₃ and the undamped test is monotone in σ, so
    // when it is *clearly* undamped σ₃ is too: the inverse, without Newton. Its exact
    // test (an `exp`) is left to σ₃ itself below: where only that test would have passed
    // here, it passes at σ₃ ≥ √(c₀/c₁) too and the result is the same inverse, so the
    // damped common case pays one `exp` instead of two.
    let mut mu = c0 / c1;
    if clearly_undamped(mu.sqrt(), d) {
        return inverse(mu);
    }
    // Warm start ([`damped_pinv3_warm`]): a better lower bound than the first iterate.
    let h = mu_hint;
    if h > mu && h < c2 / three {
        let p = ((h - c2) * h + c1) * h - c0;
        let dp = (three * h - two * c2) * h + c1;
        if dp > zero {
            if p <= zero {
                mu = h;
            } else {
                let from_right = h - p / dp;
                if from_right > mu {
                    mu = from_right;
                }
            }
        }
    }
    let mut converged = false;
    for _ in 0..NEWTON_MAX_ITER {
        let p = ((mu - c2) * mu + c1) * mu - c0;
        let dp = (three * mu - two * c2) * mu + c1;
        if !(p < zero && dp > zero) {
            converged = true;
            break;
        }
        let next = mu - p / dp;
        if !(next > mu) || next - mu <= eps * next {
            mu = if next > mu { next } else { mu };
            converged = true;
            break;
        }
        mu = next;
    }
    if !converged {
        return None;
    }
    let s3 = mu.sqrt();
    // σ₃ damped is the common case here: the exact test's λ(σ₃) is the one step 3 needs.
    let (s3_undamped, lam) = undamped_exact(s3, d);
    if s3_undamped {
        return inverse(mu);
    }
    // Step 2: σ₂ must be undamped.
    let sum12 = c2 - mu;
    let prod12 = c1 - mu * sum12;
    let disc = sum12 * sum12 - (two + two) * prod12;
    let mu1 = (sum12 + if disc > zero { disc.sqrt() } else { zero }) / two;
    if !(mu1 > zero) || !undamped((prod12 / mu1).sqrt(), d) {
        return None;
    }
    // Step 3: v₃ from JᵀJ − μ₃I, u₃' from cof(J) v₃.
    let a = j.transpose() * j - Matrix3::from_diagonal_element(mu);
    let (r0, r1, r2) = rows(&a);
    let mut v = r0.cross(&r1);
    let mut best = v.norm_squared();
    for c in [r0.cross(&r2), r1.cross(&r2)] {
        let n = c.norm_squared();
        if n > best {
            v = c;
            best = n;
        }
    }
    if !(best > zero && best.is_finite()) {
        return None;
    }
    let v = v / best.sqrt();
    let w = cof * v;
    let nw = w.norm();
    if !(nw > zero && nw.is_finite()) {
        return None;
    }
    let u = w / nw;
    let sig = if det < zero { -s3 } else { s3 };
    let t = (sum12 / two).sqrt();
    let b = j + u * v.transpose() * (t - sig);
    let cofb = cofactors(&b);
    let detb = det_from(&b, &cofb);
    let gain = sig / (s3 * s3 + lam * lam);
    let out = cofb.transpose() / detb + v * u.transpose() * (gain - T::one() / t);
    crate::all_finite(out.as_slice()).then_some((out, mu))
}

/// Eq. 27 evaluated through the SVD unconditionally (reference path, also used by tests).
pub fn damped_pinv3_svd<T: RealField + Copy>(
    j: &Matrix3<T>,
    d: &Damping<T>,
) -> Result<Matrix3<T>, PinvError> {
    if !crate::all_finite(j.as_slice()) {
        return Err(PinvError::NonFinite);
    }
    let svd = SVD::try_new(
        *j,
        true,
        true,
        <T as approx::AbsDiffEq>::default_epsilon(),
        SVD_MAX_ITER,
    )
    .ok_or(PinvError::NoConvergence)?;
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(PinvError::NoConvergence);
    };
    let mut out = Matrix3::zeros();
    for (i, &sigma) in svd.singular_values.iter().enumerate() {
        let lam = damping_factor(sigma, d);
        let denom = sigma * sigma + lam * lam;
        if denom > T::zero() {
            let w = sigma / denom;
            // v_i u_iᵀ: row i of Vᵀ transposed times column i of U transposed.
            out += v_t.row(i).transpose() * u.column(i).transpose() * w;
        }
    }
    if crate::all_finite(out.as_slice()) {
        Ok(out)
    } else {
        Err(PinvError::NonFinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check<T: RealField + Copy>(sigma: T, d: &Damping<T>) -> Result<(), TestCaseError> {
        if clearly_undamped(sigma, d) {
            prop_assert!(undamped_exact(sigma, d).0);
        }
        prop_assert_eq!(undamped(sigma, d), undamped_exact(sigma, d).0);
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        // The exp-free shortcut never says "undamped" where the exact test would not, so the
        // decision (and the pseudoinverse) is unchanged.
        #[test]
        fn shortcut_implies_exact_test(
            ratio in 0.0f64..20.0, lambda_max in 1e-3f64..10.0, epsilon in 1e-3f64..1.0
        ) {
            let sigma = ratio * epsilon;
            check(sigma, &Damping { lambda_max, epsilon })?;
            check(sigma as f32, &Damping { lambda_max: lambda_max as f32, epsilon: epsilon as f32 })?;
        }
    }

    /// Where only the exact test (not the shortcut) finds the first Newton iterate
    /// undamped, σ₃ ≥ that iterate is undamped too: the result is still the plain inverse
    /// `(cof J)ᵀ / det J`, bit for bit, now reached after Newton on σ₃ itself.
    #[test]
    fn first_iterate_in_the_exact_only_band_still_gives_the_inverse() {
        let d = Damping {
            lambda_max: 0.1,
            epsilon: 0.05,
        };
        let (c, s) = (0.6f64, 0.8f64);
        let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let rot2 = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c);
        let mut band = 0;
        for k in 0..40 {
            let sigma = 0.205 + 0.0003 * f64::from(k);
            let j = rot * Matrix3::from_diagonal(&Vector3::new(10.0, 8.0, sigma)) * rot2;
            let cof = cofactors(&j);
            let det = det_from(&j, &cof);
            let first = (det * det / cof.norm_squared()).sqrt();
            if undamped_exact(first, &d).0 && !clearly_undamped(first, &d) {
                band += 1;
                assert_eq!(damped_pinv3_no_svd(&j, &d), Some(cof.transpose() / det));
            }
        }
        assert!(band > 3, "{band} matrices in the band");
    }

    #[test]
    fn shortcut_fires_away_from_the_threshold_only() {
        let d = Damping {
            lambda_max: 0.1,
            epsilon: 0.05,
        };
        // The exact threshold is near σ = 0.207 (f64); the shortcut takes σ ≥ 0.214 ...
        assert!(clearly_undamped(0.214, &d));
        assert!(undamped_exact(0.21, &d).0 && !clearly_undamped(0.21, &d));
        // ... and never a damped one, nor NaN or a negative σ.
        assert!(!clearly_undamped(0.2, &d) && !undamped_exact(0.2, &d).0);
        assert!(!clearly_undamped(f64::NAN, &d) && !clearly_undamped(-1.0, &d));
        assert!(clearly_undamped(f64::INFINITY, &d));
    }
}
