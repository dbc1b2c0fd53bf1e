//! Seeded noise for the unit tests (test builds only): a xorshift generator with uniform and
//! Gaussian (Box–Muller) draws, so that every noise test of the crate uses the same source.

/// A xorshift64 generator; the state must not be 0.
pub(crate) struct Rng(pub u64);

impl Rng {
    /// A generator from any seed (mixed, and never the zero state).
    pub fn seeded(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform on (0, 1).
    pub fn uniform(&mut self) -> f64 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        ((*s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}
