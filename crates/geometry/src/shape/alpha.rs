//! Alpha cut-out masks (MTL `map_d`): one bit a texel, set where the surface is solid
//! (alpha ≥ 0.5). The accelerator's primitive test reads it at the hit's interpolated texture
//! coordinate, so a masked-out hit is skipped by closest-hit and shadow rays alike — the
//! "alpha test" of pbrt-v4 (§6.1.4 `alpha` textures) and Mitsuba's `mask`.

use illum_math::Vec2;

/// A `width × height` bit mask, rows top to bottom like the image it came from; `v` is up
/// (OBJ's convention, as the colour textures read it).
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaMask {
    width: u32,
    height: u32,
    /// The edge texels extend outward (else the mask repeats).
    clamp: bool,
    /// Row-major, bit `i % 64` of word `i / 64` for texel `i`: 1 = solid.
    bits: Vec<u64>,
}

impl AlphaMask {
    /// From one alpha value a texel (row-major, top row first); a texel is solid where its
    /// alpha is ≥ 0.5 (NaN counts as clear). `None` for an empty image or a length mismatch.
    pub fn new(width: u32, height: u32, alpha: &[f32], clamp: bool) -> Option<AlphaMask> {
        let n = width as usize * height as usize;
        if n == 0 || alpha.len() != n {
            return None;
        }
        let mut bits = vec![0u64; n.div_ceil(64)];
        for (i, &a) in alpha.iter().enumerate() {
            if a >= 0.5 {
                bits[i / 64] |= 1 << (i % 64);
            }
        }
        Some(AlphaMask {
            width,
            height,
            clamp,
            bits,
        })
    }

    /// Bytes a `width × height` mask holds.
    pub fn bytes_for(width: u32, height: u32) -> u64 {
        (u64::from(width) * u64::from(height)).div_ceil(64) * 8
    }

    pub fn heap_bytes(&self) -> usize {
        std::mem::size_of_val(self.bits.as_slice())
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Texel index along an axis of `n` texels for the coordinate `c·n` (nearest texel: the
    /// one whose square holds the point). Non-finite coordinates read texel 0.
    #[inline]
    fn index(&self, x: f64, n: u32) -> usize {
        let n = i64::from(n);
        // `as` saturates far outside the image; repeat and clamp are exact on the result.
        let i = if x.is_finite() { x.floor() as i64 } else { 0 };
        (if self.clamp {
            i.clamp(0, n - 1)
        } else {
            i.rem_euclid(n)
        }) as usize
    }

    /// True where the surface is solid at texture coordinate `uv` (nearest texel, no
    /// filtering: a cut-out edge is a texel edge, the same for every ray).
    #[inline]
    pub fn solid(&self, uv: Vec2) -> bool {
        // f64: `u·width` keeps its fraction far outside [0, 1], where repeat needs it.
        let x = self.index(f64::from(uv.x) * f64::from(self.width), self.width);
        let y = self.index(
            (1.0 - f64::from(uv.y)) * f64::from(self.height),
            self.height,
        );
        let i = y * self.width as usize + x;
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_orientation_and_wrap() {
        // 3×2, top row: clear solid clear; bottom row: solid solid clear.
        let a = [0.0, 0.5, 0.49, 1.0, 0.75, f32::NAN];
        let m = AlphaMask::new(3, 2, &a, false).unwrap();
        let at = |u: f32, v: f32| m.solid(Vec2::new(u, v));
        // Texel centres: column (i + 0.5)/3, the top row at v = 0.75.
        assert!(!at(0.5 / 3.0, 0.75));
        assert!(at(1.5 / 3.0, 0.75), "alpha 0.5 is solid");
        assert!(!at(2.5 / 3.0, 0.75), "alpha 0.49 is clear");
        assert!(at(0.5 / 3.0, 0.25) && at(1.5 / 3.0, 0.25));
        assert!(!at(2.5 / 3.0, 0.25), "NaN is clear");
        // Repeat: one period to the left and below.
        assert!(at(1.5 / 3.0 - 1.0, 0.75 - 1.0));
        assert!(at(1.5 / 3.0 + 7.0, 0.25 + 3.0));
        let c = AlphaMask::new(3, 2, &a, true).unwrap();
        // Clamp: far right reads the right column, far below the bottom row.
        assert!(!c.solid(Vec2::new(5.0, 0.75)));
        assert!(c.solid(Vec2::new(0.5, -9.0)));
        assert!(
            !c.solid(Vec2::new(f32::NAN, 0.75)),
            "NaN reads texel column 0"
        );
        assert_eq!(AlphaMask::new(0, 2, &[], false), None);
        assert_eq!(AlphaMask::new(2, 2, &a, false), None);
        assert_eq!(AlphaMask::bytes_for(3, 2), 8);
        assert_eq!(AlphaMask::bytes_for(65, 1), 16);
    }
}
