//! Helpers shared by rtl_model's integration tests.

/// A seeded xorshift stall pattern: `bit(p)` is true with probability p / 256.
pub struct Pattern(pub u64);

impl Pattern {
    pub fn bit(&mut self, per_256: u64) -> bool {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % 256 < per_256
    }
}
