//! Helpers shared by the integration tests (`mod common;`).
#![allow(dead_code)]

use nalgebra::Vector3;

/// A small deterministic generator (xorshift64*, Vigna 2016) for the random states. Not
/// proptest: as a dev-dependency it turns on `num-traits/std`, which swaps libm's `f32`
/// functions for the host libc's in every test of this crate, and the closed-loop test must
/// run the same math as the embedded builds (`tests/closed_loop.rs`).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    pub fn v3(&mut self, lim: [f64; 3]) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-lim[0], lim[0]),
            self.uniform(-lim[1], lim[1]),
            self.uniform(-lim[2], lim[2]),
        )
    }
}

impl Rng {
    /// A standard normal sample (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.next().max(1e-300);
        let v = self.next();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}
