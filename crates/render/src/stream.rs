//! The random numbers of one camera sample: a counter-based stream, hash `d` a function of
//! (pixel, sample index, `d`, seed) and nothing else (Salmon et al. 2011, "Parallel random
//! numbers: as easy as 1, 2, 3", with a SplitMix64 finaliser as the hash). One 64-bit hash
//! gives two numbers (its high and low halves, 24 bits of each) when they are drawn together,
//! so a path's bounce costs two hashes for its four numbers. No generator state
//! is shared or carried from sample to sample, so any thread may trace any sample, a tile
//! renders the same bits alone or in the frame, and samples `A..B` of a pixel are the same
//! numbers whether or not samples `0..A` were traced.

use crate::sampler::mix64;

/// Golden-ratio increment (SplitMix64's Weyl sequence) between the counters of hashes.
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

#[derive(Clone, Copy, Debug)]
pub struct SampleStream {
    key: u64,
    /// Hashes drawn so far (the counter of the last one).
    counter: u64,
}

/// The top 24 of 32 random bits as a number in [0, 1): every value an f32 below 1.
#[inline]
fn unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

impl SampleStream {
    /// The stream of sample `index` of pixel `(x, y)`.
    #[inline]
    pub fn new(x: u32, y: u32, index: u32, seed: u64) -> SampleStream {
        SampleStream::of_pixel(SampleStream::pixel_hash(x, y), index, seed)
    }

    /// The part of a stream's key that depends on the pixel `(x, y)` alone, which a pixel's
    /// loop hashes once for all its samples.
    #[inline]
    pub fn pixel_hash(x: u32, y: u32) -> u64 {
        // A constant apart from the pixel sampler's key, so the two never coincide.
        mix64(((u64::from(y) << 32) | u64::from(x)) ^ 0x5851_f42d_4c95_7f2d)
    }

    /// [`SampleStream::new`] from the pixel's [`SampleStream::pixel_hash`].
    #[inline]
    pub fn of_pixel(pixel: u64, index: u32, seed: u64) -> SampleStream {
        // The index spread by an odd constant (distinct indices, distinct words) and one more
        // hash: two per sample (the first shared by the pixel's samples).
        let index = u64::from(index).wrapping_mul(0xd6e8_feb8_6659_fd93);
        SampleStream {
            key: mix64(seed ^ pixel ^ index),
            counter: 0,
        }
    }

    /// The next hash of the stream.
    #[inline]
    fn next_hash(&mut self) -> u64 {
        self.counter += 1;
        mix64(self.key.wrapping_add(self.counter.wrapping_mul(GOLDEN)))
    }

    /// The next number, uniform in [0, 1) (24 random bits: every value an f32 below 1), from
    /// a hash of its own.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        unit((self.next_hash() >> 32) as u32)
    }

    /// The next `N` numbers, two from each hash (the last one's low half unused when `N` is
    /// odd).
    #[inline]
    pub fn next_array<const N: usize>(&mut self) -> [f32; N] {
        let mut out = [0.0; N];
        for pair in out.chunks_mut(2) {
            let z = self.next_hash();
            pair[0] = unit((z >> 32) as u32);
            if let Some(second) = pair.get_mut(1) {
                *second = unit(z as u32);
            }
        }
        out
    }

    /// Hashes drawn so far.
    pub fn hashes(&self) -> u64 {
        self.counter
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_depend_only_on_pixel_index_dimension_and_seed() {
        let mut a = SampleStream::new(5, 9, 3, 7);
        let first: [f32; 8] = a.next_array();
        let mut b = SampleStream::new(5, 9, 3, 7);
        assert_eq!(b.next_array::<8>(), first, "same key, same numbers");
        assert_eq!(b.hashes(), 4, "two numbers per hash");
        let mut c = SampleStream::new(5, 9, 3, 7);
        assert_eq!(c.next_f32(), first[0], "a lone number is a pair's first");
        assert_eq!(c.next_array::<3>(), [first[2], first[3], first[4]]);
        assert_eq!(c.hashes(), 3);
        for (x, y, i, s) in [
            (6, 9, 3, 7),
            (5, 10, 3, 7),
            (5, 9, 4, 7),
            (5, 9, 3, 8),
            (9, 5, 3, 7),
        ] {
            let other: [f32; 8] = SampleStream::new(x, y, i, s).next_array();
            assert_ne!(other, first, "({x}, {y}) sample {i} seed {s}");
        }
        assert!(first.iter().all(|u| (0.0..1.0).contains(u)));
    }

    /// Mean 1/2 and variance 1/12 over many keys and both halves of a hash, and no
    /// correlation between neighbouring sample indices' first numbers nor between the halves.
    #[test]
    fn uniform_moments_and_no_correlation_between_samples() {
        let mut sum = 0.0f64;
        let mut sum2 = 0.0f64;
        let mut cross = 0.0f64;
        let mut halves = 0.0f64;
        let n = 200_000u32;
        for k in 0..n {
            let mut s = SampleStream::new(k % 640, k / 640, k % 7, 1);
            let [u, low] = s.next_array().map(f64::from);
            let w = f64::from(SampleStream::new(k % 640, k / 640, k % 7 + 1, 1).next_f32());
            sum += u + low;
            sum2 += u * u + low * low;
            cross += (u - 0.5) * (w - 0.5);
            halves += (u - 0.5) * (low - 0.5);
        }
        let n = f64::from(n);
        let mean = sum / (2.0 * n);
        let var = sum2 / (2.0 * n) - mean * mean;
        assert!((mean - 0.5).abs() < 3e-3, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "variance {var}");
        assert!((cross / n).abs() < 2e-3, "covariance {}", cross / n);
        assert!(
            (halves / n).abs() < 2e-3,
            "halves' covariance {}",
            halves / n
        );
    }
}
