//! Helpers of the integrators' unit tests.

/// Deterministic pseudo-random numbers (xorshift64*) for the bit-for-bit comparisons.
pub(super) struct Rng(pub(super) u64);

impl Rng {
    pub(super) fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        u as f64 / (1u64 << 53) as f64
    }

    /// Values of mixed signs and magnitudes, with some exact zeros of either sign.
    pub(super) fn value(&mut self) -> f64 {
        let (r, scale) = (self.next(), 10f64.powi((self.next() * 12.0) as i32 - 6));
        match (self.next() * 20.0) as u32 {
            0 => 0.0,
            1 => -0.0,
            _ => (2.0 * r - 1.0) * scale,
        }
    }
}

pub(super) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
