//! The simulator's pseudo-random generator: xoshiro256++ (Blackman & Vigna) seeded through
//! SplitMix64 (the reference seeding of its authors), with Box–Muller normals. It is
//! implemented here (a few lines) so the sensor-noise streams and the Monte-Carlo draws
//! ([`crate::montecarlo`]) cannot change under a dependency upgrade: a seed printed today
//! replays the same run after any `cargo update`.

/// One SplitMix64 output: the `k`-th (from 0) value of the sequence started at `seed`.
pub(crate) fn splitmix64(seed: u64, k: u64) -> u64 {
    let mut x = seed.wrapping_add(k.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// xoshiro256++ (Blackman & Vigna), seeded with SplitMix64.
#[derive(Clone, Debug)]
pub(crate) struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng {
            s: core::array::from_fn(|k| splitmix64(seed, k as u64)),
            spare: None,
        }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1]: never 0, so the logarithm below is finite.
    pub(crate) fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box–Muller; the second value of each pair is kept for the next call).
    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform_open0();
        let u2 = self.uniform_open0();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = core::f64::consts::TAU * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }

    /// `x + σ·N(0, 1)`; exactly `x` when `σ = 0` (no draw is made then).
    pub(crate) fn noisy(&mut self, x: f64, sigma: f64) -> f64 {
        if sigma == 0.0 {
            x
        } else {
            x + sigma * self.normal()
        }
    }
}

impl Rng {
    /// Uniform in `[lo, hi)` (`lo` when `lo == hi`).
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        lo + (hi - lo) * u
    }

    /// Uniform integer in `lo..=hi` (`lo` when `hi <= lo`).
    pub(crate) fn integer(&mut self, lo: u64, hi: u64) -> u64 {
        if hi <= lo {
            return lo;
        }
        // The modulo bias is below span/2⁶⁴: irrelevant for the small spans drawn here.
        let span = (hi - lo).wrapping_add(1);
        lo + if span == 0 {
            self.next_u64()
        } else {
            self.next_u64() % span
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seeding the sensors used before this module (SplitMix64 stepped in a closure):
    /// `splitmix64(seed, k)` must give the same state, so noise streams are unchanged.
    #[test]
    fn seeding_equals_the_stepped_splitmix64_sequence() {
        for seed in [0u64, 1, 42, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let mut z = seed;
            let mut next = || {
                z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut x = z;
                x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                x ^ (x >> 31)
            };
            let old = [next(), next(), next(), next()];
            assert_eq!(Rng::new(seed).s, old, "seed {seed}");
        }
        // SplitMix64's published first output for seed 0.
        assert_eq!(splitmix64(0, 0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn uniform_and_integer_stay_in_range() {
        let mut g = Rng::new(3);
        let mut seen = [false; 4];
        for _ in 0..1000 {
            let u = g.uniform(2.0, 5.0);
            assert!((2.0..5.0).contains(&u), "{u}");
            seen[g.integer(0, 3) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(g.integer(7, 7), 7);
        assert_eq!(g.uniform(1.5, 1.5), 1.5);
        let _ = g.integer(0, u64::MAX);
    }
}
