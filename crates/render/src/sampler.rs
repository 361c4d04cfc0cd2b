//! Pixel sampling: stratified jittered samples from a counter-based hash, so every pixel's
//! samples depend only on (pixel, seed) — never on the thread that renders it.

/// A 64-bit finaliser (Stafford's "Mix13" variant of SplitMix64; Steele, Lea, Flood 2014):
/// cheap, stateless and well distributed, which is all a per-pixel seed needs.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A small per-pixel generator (SplitMix64 stream).
#[derive(Clone, Copy, Debug)]
pub struct PixelRng(u64);

impl PixelRng {
    pub fn new(x: u32, y: u32, seed: u64) -> PixelRng {
        PixelRng(mix64(seed ^ mix64((u64::from(y) << 32) | u64::from(x))))
    }

    /// Skips `n` numbers: the generator is then where `n` calls of [`PixelRng::next_f32`]
    /// would have left it (a SplitMix64 state is a counter), so samples `A..` of a pixel get
    /// the offsets they get in a render of all its samples.
    #[inline]
    pub fn skip(&mut self, n: u64) {
        self.0 = self.0.wrapping_add(n.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        (mix64(self.0) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

/// The stratification grid for `spp` samples: `nx × ny = spp` with `nx` the largest divisor of
/// `spp` not above `√spp` (4 → 2×2, 8 → 2×4, 7 → 1×7).
pub fn strata(spp: u32) -> (u32, u32) {
    let mut nx = (spp as f64).sqrt() as u32;
    while nx > 1 && !spp.is_multiple_of(nx) {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, spp / nx)
}

/// Offset within the pixel of sample `i` of `spp`, in [0,1)². With one sample: the centre.
#[inline]
pub fn sample_offset(i: u32, spp: u32, rng: &mut PixelRng) -> (f32, f32) {
    grid_offset(i, strata(spp), rng)
}

/// [`sample_offset`] on the grid `(nx, ny)` of [`strata`], which a pixel's loop computes once
/// (it takes a square root and divisions).
#[inline]
pub fn grid_offset(i: u32, (nx, ny): (u32, u32), rng: &mut PixelRng) -> (f32, f32) {
    if nx * ny <= 1 {
        return (0.5, 0.5);
    }
    let (sx, sy) = (i % nx, i / nx);
    let jx = rng.next_f32();
    let jy = rng.next_f32();
    ((sx as f32 + jx) / nx as f32, (sy as f32 + jy) / ny as f32)
}

/// Element `i` of a pseudo-random permutation of `0..n` chosen by `p`, computed alone, in O(1)
/// expected time (Kensler 2013, "Correlated Multi-Jittered Sampling", `permute`): a bijection
/// on the next power of two, cycle-walked until it lands below `n`.
#[inline]
pub fn permute(mut i: u32, n: u32, p: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let mut w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            return (i + p) % n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_permutation_that_depends_on_its_key() {
        for n in [1u32, 2, 3, 7, 16, 33, 64] {
            for p in [0u32, 1, 0xdead_beef] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = permute(i, n, p);
                    assert!(j < n && !seen[j as usize], "n {n} p {p}: {i} → {j}");
                    seen[j as usize] = true;
                }
            }
        }
        let a: Vec<u32> = (0..16).map(|i| permute(i, 16, 1)).collect();
        let b: Vec<u32> = (0..16).map(|i| permute(i, 16, 2)).collect();
        assert_ne!(a, b);
        assert_ne!(a, (0..16).collect::<Vec<_>>(), "not the identity");
    }

    #[test]
    fn strata_cover_spp_exactly() {
        for spp in 1..=64 {
            let (nx, ny) = strata(spp);
            assert_eq!(nx * ny, spp, "spp {spp}");
            assert!(nx <= ny);
        }
        assert_eq!(strata(16), (4, 4));
        assert_eq!(strata(8), (2, 4));
    }

    #[test]
    fn one_sample_per_stratum_and_deterministic() {
        let mut a = PixelRng::new(3, 7, 0);
        let mut b = PixelRng::new(3, 7, 0);
        let mut seen = [false; 16];
        for i in 0..16 {
            let (x, y) = sample_offset(i, 16, &mut a);
            assert_eq!(
                (x, y),
                sample_offset(i, 16, &mut b),
                "same pixel, same seed, same samples"
            );
            assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
            seen[(y * 4.0) as usize * 4 + (x * 4.0) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s), "every stratum sampled once");
        let mut skipped = PixelRng::new(3, 7, 0);
        skipped.skip(10);
        let mut walked = PixelRng::new(3, 7, 0);
        for i in 0..5 {
            sample_offset(i, 16, &mut walked);
        }
        assert_eq!(
            sample_offset(5, 16, &mut skipped),
            sample_offset(5, 16, &mut walked),
            "skipping 2·5 numbers reaches sample 5"
        );
        let mut c = PixelRng::new(3, 7, 1);
        assert_ne!(
            c.next_f32(),
            PixelRng::new(3, 7, 0).next_f32(),
            "the seed changes samples"
        );
    }
}
