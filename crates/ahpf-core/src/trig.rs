//! `sin_cos` for the control cycle: a Cody–Waite-reduced minimax routine for `f32` and for
//! `f64`, the scalar type's own for any other `RealField`.
//!
//! Why: `libm`'s `sincosf` (what `f32::sin_cos` is in a `no_std` build) evaluates its
//! polynomials in `f64`, which a single-precision FPU such as the Cortex-M4F's runs in
//! software, about 2 150 instructions a call (`mcu/README.md`); and a general `sincos` (glibc's
//! on the host, `libm`'s on an MCU) spends most of its ~110 instructions (x86_64) on range
//! reduction for arguments this robot never produces. Both routines here reduce by π/4 in
//! three parts (Cody & Waite 1980; Cephes' `DP1..DP3`, the products with the octant index
//! exact for `|x| ≤` [`F32_FAST_MAX_RAD`] resp. [`F64_FAST_MAX_RAD`]) and evaluate Cephes'
//! minimax polynomials on `[−π/4, π/4]` (Moshier, *Methods and Programs for Mathematical
//! Functions*, 1989: `sinf`/`cosf` for `f32`, `sin`/`cos` for `f64`), never leaving their own
//! precision. Errors against the exact sine and cosine are below [`F32_MAX_ABS_ERROR`] and
//! [`F64_MAX_ABS_ERROR`] over the fast range (tested on dense sweeps and random arguments);
//! the result of a small argument is exact to rounding (`sin x = x`). Outside that range, and
//! for non-finite input, they fall back to the scalar type's `sin_cos`. Link angles and
//! headings of this robot stay within a few π.

use core::any::Any;

use nalgebra::RealField;

/// Largest `|x|` (rad) the `f32` routine reduces itself; beyond it `f32::sin_cos` is used.
pub const F32_FAST_MAX_RAD: f32 = 512.0;

/// Bound on the absolute error of the `f32` routine against the exact sine and cosine (of the
/// `f32` argument), for `|x| ≤` [`F32_FAST_MAX_RAD`]: one unit in the last place at 1 (the
/// sweep's worst is 7.6e-8, 0.64 ulp).
pub const F32_MAX_ABS_ERROR: f64 = 1.2e-7;

/// Largest `|x|` (rad) the `f64` routine reduces itself; beyond it `f64::sin_cos` is used.
pub const F64_FAST_MAX_RAD: f64 = 512.0;

/// Bound on the absolute error of the `f64` routine against the exact sine and cosine, for
/// `|x| ≤` [`F64_FAST_MAX_RAD`]: about 0.7 ulp at 1 (1.56e-16 measured against 120-bit
/// arithmetic on 10⁵ random arguments in ±12 rad; the tests check it against the host's
/// `sin_cos`, itself within 0.5 ulp, at this bound plus 0.5 ulp).
pub const F64_MAX_ABS_ERROR: f64 = 1.7e-16;

// The f64 routines' constants: Cephes' published decimals (`sin.c`); each rounds to the f64 it
// names. π/4 = DP1 + DP2 + DP3; DP1 and DP2 have 23 and 21 significant bits, so j·DP1 and j·DP2
// are exact for j < 2³⁰.
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
mod f64_consts {
    pub(super) const DP1: f64 = 7.853_981_256_484_985_351_56e-1;
    pub(super) const DP2: f64 = 3.774_894_707_930_798_176_68e-8;
    pub(super) const DP3: f64 = 2.695_151_429_079_059_526_45e-15;
    pub(super) const FOUR_OVER_PI: f64 = 1.273_239_544_735_162_686_15;
    /// The sine's minimax polynomial in `r²`, highest power first.
    pub(super) const S: [f64; 6] = [
        1.589_623_015_765_465_680_60e-10,
        -2.505_074_776_285_780_728_66e-8,
        2.755_731_362_138_572_452_13e-6,
        -1.984_126_982_958_953_859_96e-4,
        8.333_333_333_322_118_588_78e-3,
        -1.666_666_666_666_663_072_95e-1,
    ];
    /// The cosine's.
    pub(super) const C: [f64; 6] = [
        -1.135_853_652_138_768_173_00e-11,
        2.087_570_084_197_473_167_78e-9,
        -2.755_731_417_929_673_881_12e-7,
        2.480_158_728_885_170_453_48e-5,
        -1.388_888_888_887_305_641_16e-3,
        4.166_666_666_666_659_292_18e-2,
    ];
}

/// `(sin x, cos x)`: [`sin_cos_f32`] when `T` is `f32`, [`sin_cos_f64`] when `T` is `f64`,
/// else `T::sin_cos`.
#[inline]
pub fn sin_cos<T: RealField + Copy>(x: T) -> (T, T) {
    // `T: 'static` (nalgebra's `Scalar`), so these are type tests the compiler folds away.
    if let Some(xf) = (&x as &dyn Any).downcast_ref::<f32>() {
        let sc = sin_cos_f32(*xf);
        if let Some(out) = (&sc as &dyn Any).downcast_ref::<(T, T)>() {
            return *out;
        }
    }
    if let Some(xd) = (&x as &dyn Any).downcast_ref::<f64>() {
        let sc = sin_cos_f64(*xd);
        if let Some(out) = (&sc as &dyn Any).downcast_ref::<(T, T)>() {
            return *out;
        }
    }
    x.sin_cos()
}

/// [`sin_cos`] of `N` angles: [`sin_cos_f64_lanes`] when `T` is `f64`, else [`sin_cos`] lane
/// by lane.
#[inline]
pub fn sin_cos_lanes<T: RealField + Copy, const N: usize>(x: &[T; N]) -> ([T; N], [T; N]) {
    if let Some(xd) = (x as &dyn Any).downcast_ref::<[f64; N]>() {
        let sc = sin_cos_f64_lanes(xd);
        if let Some(out) = (&sc as &dyn Any).downcast_ref::<([T; N], [T; N])>() {
            return *out;
        }
    }
    let mut s = *x;
    let mut c = *x;
    for ((s, c), v) in s.iter_mut().zip(c.iter_mut()).zip(x) {
        (*s, *c) = sin_cos(*v);
    }
    (s, c)
}

/// `(sin x, cos x)` in double precision, for the control cycle's angles (see the module
/// documentation): Cephes' `sin`/`cos` polynomials after a three-part reduction by π/4.
// The constants are in `f64_consts`.
#[inline]
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    use f64_consts::{C, DP1, DP2, DP3, FOUR_OVER_PI, S};
    let ax = x.abs();
    if !(ax <= F64_FAST_MAX_RAD) {
        return nalgebra::ComplexField::sin_cos(x);
    }
    // Octant index rounded up to even: r = |x| − jπ/4 ∈ [−π/4, π/4].
    let j = ((ax * FOUR_OVER_PI) as u32 + 1) & !1;
    let y = f64::from(j);
    let r = ((ax - y * DP1) - y * DP2) - y * DP3;
    let z = r * r;
    let horner = |c: &[f64; 6]| c.iter().fold(0.0, |acc, k| acc * z + k);
    let sp = r + r * z * horner(&S);
    let cp = 1.0 - 0.5 * z + z * z * horner(&C);
    by_octant(j, sp, cp, x < 0.0)
}

/// [`sin_cos_f64`] of `N` angles at once, lane by lane the same values bit for bit (tested),
/// written without branches so the compiler evaluates two lanes per SSE2 instruction: one
/// `(sin, cos)` pair of the six link angles costs about half of six scalar calls. Any lane
/// outside the fast range (or non-finite) sends every lane through [`sin_cos_f64`].
// The constants are `sin_cos_f64`'s (`f64_consts`).
#[inline]
pub fn sin_cos_f64_lanes<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    use f64_consts::{C, DP1, DP2, DP3, FOUR_OVER_PI, S};
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    // Bitwise, no early exit: one branch for all lanes.
    let in_range = x
        .iter()
        .fold(true, |ok, v| ok & (v.abs() <= F64_FAST_MAX_RAD));
    if !in_range {
        for ((s, c), v) in s.iter_mut().zip(c.iter_mut()).zip(x) {
            (*s, *c) = sin_cos_f64(*v);
        }
        return (s, c);
    }
    const MAGIC: f64 = 4_503_599_627_370_496.0;
    for ((s, c), v) in s.iter_mut().zip(c.iter_mut()).zip(x) {
        let ax = v.abs();
        // `sin_cos_f64`'s even octant index `j = 2⌊h + ½⌋`, `h = |x|·2/π` (halving is exact),
        // in floating point: `h + 2⁵² − 2⁵²` rounds `h` to the nearest integer, ties to even,
        // and a tie rounded down is moved up (the integer conversion costs several
        // instructions a lane in SIMD). `m < 2⁵¹`, so `m + 2⁵²` holds `m` in its low bits.
        let h = ax * (0.5 * FOUR_OVER_PI);
        let m = (h + MAGIC) - MAGIC;
        let m = m + if h - m == 0.5 { 1.0 } else { 0.0 };
        let y = m + m;
        let r = ((ax - y * DP1) - y * DP2) - y * DP3;
        let z = r * r;
        let horner = |k: &[f64; 6]| k.iter().fold(0.0, |acc, k| acc * z + k);
        let sp = r + r * z * horner(&S);
        let cp = 1.0 - 0.5 * z + z * z * horner(&C);
        // `by_octant` with masks: octant `k = j/2 mod 4` swaps sine and cosine when odd,
        // negates the sine for k ∈ {2, 3} (and again for x < 0), the cosine for k ∈ {1, 2}.
        let k = (m + MAGIC).to_bits();
        let swap = 0u64.wrapping_sub(k & 1);
        let (spb, cpb) = (sp.to_bits(), cp.to_bits());
        let d = (spb ^ cpb) & swap;
        let neg_s = ((k >> 1) ^ u64::from(*v < 0.0)) << 63;
        let neg_c = ((k ^ (k >> 1)) & 1) << 63;
        *s = f64::from_bits((spb ^ d) ^ neg_s);
        *c = f64::from_bits((cpb ^ d) ^ neg_c);
    }
    (s, c)
}

/// `(sin x, cos x)` in single precision only (see the module documentation).
// The constants are Cephes' published decimals; the compiler rounds them to f32.
#[allow(clippy::excessive_precision)]
#[inline]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let ax = x.abs();
    if !(ax <= F32_FAST_MAX_RAD) {
        return nalgebra::ComplexField::sin_cos(x);
    }
    // π/4 = DP1 + DP2 + DP3; DP1 has 8 significant bits, so j·DP1 is exact for j < 2¹⁶.
    const DP1: f32 = 0.785_156_25;
    const DP2: f32 = 2.418_756_484_985_351_562_5e-4;
    const DP3: f32 = 3.774_894_977_445_941_08e-8;
    const FOUR_OVER_PI: f32 = 1.273_239_544_735_162_7;
    // Octant index rounded up to even: r = |x| − jπ/4 ∈ [−π/4, π/4].
    let j = ((ax * FOUR_OVER_PI) as u32 + 1) & !1;
    let y = j as f32;
    let r = ((ax - y * DP1) - y * DP2) - y * DP3;
    let z = r * r;
    let sp = ((-1.951_529_589_1e-4 * z + 8.332_160_873_6e-3) * z - 1.666_665_461_1e-1) * z * r + r;
    let cp = ((2.443_315_711_809_948e-5 * z - 1.388_731_625_493_765e-3) * z
        + 4.166_664_568_298_827e-2)
        * z
        * z
        - 0.5 * z
        + 1.0;
    by_octant(j, sp, cp, x < 0.0)
}

/// `(sin, cos)` of `±(jπ/4 + r)` from `sp = sin r`, `cp = cos r` (`j` even; `negative` for
/// the lower sign): the octant's swap and signs, then the odd symmetry of the sine.
#[inline]
fn by_octant<T: core::ops::Neg<Output = T> + Copy>(j: u32, sp: T, cp: T, negative: bool) -> (T, T) {
    let (s, c) = match (j >> 1) & 3 {
        0 => (sp, cp),
        1 => (cp, -sp),
        2 => (-sp, -cp),
        _ => (-cp, sp),
    };
    (if negative { -s } else { s }, c)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;

    fn err(x: f32) -> (f64, f64) {
        let (s, c) = sin_cos_f32(x);
        let (se, ce) = (x as f64).sin_cos();
        ((s as f64 - se).abs(), (c as f64 - ce).abs())
    }

    #[test]
    fn f32_routine_within_bound_on_a_dense_sweep() {
        let n = 2_000_000;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let x = -F32_FAST_MAX_RAD + 2.0 * F32_FAST_MAX_RAD * (i as f32 / n as f32);
            let (es, ec) = err(x);
            worst = worst.max(es).max(ec);
        }
        assert!(worst <= F32_MAX_ABS_ERROR, "worst {worst:e}");
        // Not trivially loose: the routine is f32, so it is off by about an ulp somewhere.
        assert!(worst > 1e-9, "worst {worst:e}");
    }

    #[test]
    fn f32_routine_matches_libm_sincosf_closely_near_the_robot_angles() {
        // Within 2 ulp of libm's correctly rounded sincosf over ±4π (the angles in use).
        let n = 200_000;
        for i in 0..=n {
            let x =
                -4.0 * core::f32::consts::PI + 8.0 * core::f32::consts::PI * (i as f32 / n as f32);
            let (s, c) = sin_cos_f32(x);
            let (sl, cl) = x.sin_cos();
            assert!(
                (s - sl).abs() <= 2.0 * f32::EPSILON * sl.abs().max(0.25),
                "sin {x}"
            );
            assert!(
                (c - cl).abs() <= 2.0 * f32::EPSILON * cl.abs().max(0.25),
                "cos {x}"
            );
        }
    }

    #[test]
    fn small_arguments_and_edges() {
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        let t = 1e-5f32;
        assert_eq!(sin_cos_f32(t).0, t);
        assert_eq!(sin_cos_f32(-t).0, -t);
        assert!(sin_cos_f32(f32::NAN).0.is_nan());
        assert!(sin_cos_f32(f32::INFINITY).1.is_nan());
        // Beyond the fast range: libm's own.
        assert_eq!(
            sin_cos_f32(1.0e4),
            nalgebra::ComplexField::sin_cos(1.0e4f32)
        );
    }

    #[test]
    fn f64_routine_within_bound_on_a_dense_sweep() {
        // Against the host's sin_cos (within 0.5 ulp of exact): the routine's bound plus that.
        let tol = F64_MAX_ABS_ERROR + 0.5 * f64::EPSILON;
        let n = 2_000_000;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let x = -F64_FAST_MAX_RAD + 2.0 * F64_FAST_MAX_RAD * (i as f64 / n as f64);
            let (s, c) = sin_cos_f64(x);
            let (se, ce) = x.sin_cos();
            worst = worst.max((s - se).abs()).max((c - ce).abs());
        }
        assert!(worst <= tol, "worst {worst:e}");
        assert!(worst > 0.0, "identical to the host's everywhere?");
    }

    #[test]
    fn f64_small_arguments_and_edges() {
        assert_eq!(sin_cos_f64(0.0), (0.0, 1.0));
        for t in [1e-9f64, 1e-300, 1e-12] {
            assert_eq!(sin_cos_f64(t).0, t);
            assert_eq!(sin_cos_f64(-t).0, -t);
            assert_eq!(sin_cos_f64(t).1, t.cos());
        }
        assert!(sin_cos_f64(f64::NAN).0.is_nan());
        assert!(sin_cos_f64(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos_f64(1.0e4), 1.0e4f64.sin_cos());
        // Octant edges: exact zeros and signs where the host has them.
        let (s, c) = sin_cos_f64(core::f64::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() <= f64::EPSILON && c.abs() < 1e-16);
    }

    /// Lanes of [`sin_cos_f64_lanes`] equal [`sin_cos_f64`] bit for bit.
    fn lanes_match_scalar(x: &[f64; 6]) {
        let (s, c) = sin_cos_f64_lanes(x);
        for ((v, s), c) in x.iter().zip(s).zip(c) {
            let (se, ce) = sin_cos_f64(*v);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (se.to_bits(), ce.to_bits()),
                "x = {v:e}"
            );
        }
    }

    #[test]
    fn f64_lanes_equal_the_scalar_routine_bit_for_bit() {
        // Every octant and sign, zeros of both signs, tiny and edge arguments.
        let n = 200_000;
        for i in 0..n {
            let x = -20.0 + 40.0 * (i as f64 / n as f64);
            lanes_match_scalar(&[x, -x, x * 0.37, x * 7.1, x + 1e-9, x * 25.0]);
        }
        lanes_match_scalar(&[
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            F64_FAST_MAX_RAD,
            -F64_FAST_MAX_RAD,
        ]);
        // Arguments whose `|x|·4/π` rounds to an integer, and their neighbours: the octant
        // index's ties (an odd integer is where rounding to even and the truncation differ).
        for k in 0..=600u32 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_4;
            let (lo, hi) = (
                f64::from_bits(x.to_bits() - 1),
                f64::from_bits(x.to_bits() + 1),
            );
            lanes_match_scalar(&[x, -x, lo, hi, -lo, -hi]);
        }
        // Out of the fast range or non-finite in any lane: every lane as the scalar routine.
        let ([s0, s1, s2], [c0, c1, c2]) = sin_cos_f64_lanes(&[0.3, 1.0e4, f64::NAN]);
        assert_eq!((s0, c0), sin_cos_f64(0.3));
        assert_eq!((s1, c1), sin_cos_f64(1.0e4));
        assert!(s2.is_nan() && c2.is_nan());
        let ([s0, s1], [c0, c1]) = sin_cos_lanes(&[0.25f32, -3.0]);
        assert_eq!((s1, c1), sin_cos_f32(-3.0));
        assert_eq!((s0, c0), sin_cos_f32(0.25));
    }

    #[test]
    fn generic_dispatch() {
        let x = 0.731_f64;
        assert_eq!(sin_cos(x), sin_cos_f64(x));
        let xf = 0.731_f32;
        assert_eq!(sin_cos(xf), sin_cos_f32(xf));
    }

    proptest! {
        #[test]
        fn f32_routine_within_bound_random(x in -F32_FAST_MAX_RAD..=F32_FAST_MAX_RAD) {
            let (es, ec) = err(x);
            prop_assert!(es <= F32_MAX_ABS_ERROR && ec <= F32_MAX_ABS_ERROR, "{x}: {es:e} {ec:e}");
        }

        #[test]
        fn f64_routine_within_bound_random(x in -F64_FAST_MAX_RAD..=F64_FAST_MAX_RAD) {
            let (s, c) = sin_cos_f64(x);
            let (se, ce) = x.sin_cos();
            let tol = F64_MAX_ABS_ERROR + 0.5 * f64::EPSILON;
            prop_assert!((s - se).abs() <= tol && (c - ce).abs() <= tol, "{x}");
        }

        #[test]
        fn f64_lanes_equal_the_scalar_routine_random(
            x in prop::array::uniform6(-F64_FAST_MAX_RAD..=F64_FAST_MAX_RAD),
        ) {
            lanes_match_scalar(&x);
        }

        #[test]
        fn pythagoras(x in -100.0f32..100.0) {
            let (s, c) = sin_cos_f32(x);
            prop_assert!(((s * s + c * c) - 1.0).abs() <= 4.0 * f32::EPSILON);
        }
    }
}
