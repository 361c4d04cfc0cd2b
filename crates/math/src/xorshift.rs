//! Marsaglia's xorshift64 (shifts 13, 7, 17: "Xorshift RNGs", J. Stat. Software 8(14), 2003):
//! one deterministic sequence for the workspace's randomized tests, so each test names only its
//! seed and what it draws. Never used for rendering: a render's numbers come from the
//! counter-based hashes of `illum_render::stream`, which depend only on pixel, sample and seed.

/// The generator's state (never 0: a zero state stays zero).
#[derive(Clone, Debug)]
pub struct XorShift64(u64);

impl XorShift64 {
    /// A generator from a non-zero `seed` (0 is replaced by 1).
    pub fn new(seed: u64) -> XorShift64 {
        XorShift64(seed.max(1))
    }

    /// The next state, which is also the output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// The next state's top 24 bits as a number in [0, 1), every value an f32 can hold exactly.
    #[inline]
    pub fn unit_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first states from one seed, computed by hand in Python with 64-bit masking.
    #[test]
    fn sequence_is_marsaglias_13_7_17() {
        let mut r = XorShift64::new(0x2545_f491_4f6c_dd1d);
        assert_eq!(r.next_u64(), 0x7f6c_280b_eaa8_e3e7);
        assert_eq!(r.next_u64(), 0xe471_1987_1cf9_abe0);
        assert_eq!(r.next_u64(), 0x3517_4a41_58b8_a0b7);
        let u = XorShift64::new(0x2545_f491_4f6c_dd1d).unit_f32();
        assert_eq!(u, (0x7f6c_280b_eaa8_e3e7u64 >> 40) as f32 / 16_777_216.0);
        assert_eq!(XorShift64::new(0).next_u64(), XorShift64::new(1).next_u64());
    }
}
