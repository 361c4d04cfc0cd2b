//! Textures a material coefficient is multiplied by: the 3D checker (POV-Ray's `checker`) and
//! image textures, mip-mapped (Williams 1983) and filtered bilinearly within and linearly
//! between levels, the level chosen by the footprint of a ray differential (pbrt-v4 §10.4,
//! its `Trilinear` filter: width = the largest texture-space extent of the footprint).

use illum_math::{Rgb, Vec2, Vec3A};

/// Index of an image in the world's texture table.
pub type TextureId = u32;

/// What a lookup outside `[0, 1]²` reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The image tiles the plane (the default, as in MTL and pbrt).
    #[default]
    Repeat,
    /// The edge texels extend outward.
    Clamp,
}

/// How an image is read over a footprint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    /// Trilinear mip-mapping sized by the ray differential (the default).
    #[default]
    Mipmap,
    /// Bilinear in the full-resolution image whatever the footprint (aliases where texels
    /// are smaller than pixels; for comparisons).
    Bilinear,
}

/// One texture a coefficient is multiplied by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Texture {
    Checker(Checker),
    /// Image `id` of the world's table; `max` is its largest value per channel (the effect
    /// plan's bounds read it without the table).
    Image {
        id: TextureId,
        max: Rgb,
    },
}

impl Texture {
    /// The largest factor per channel.
    pub fn max(&self) -> Rgb {
        match self {
            Texture::Checker(c) => c.color_a.max(c.color_b),
            Texture::Image { max, .. } => *max,
        }
    }

    /// The largest factor magnitude per channel.
    pub fn max_abs(&self) -> Rgb {
        match self {
            Texture::Checker(c) => c.color_a.abs().max(c.color_b.abs()),
            Texture::Image { max, .. } => max.abs(),
        }
    }
}

/// The textures of a material's `ka`, `kd` and `ks` (none: the coefficient as written).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    pub ambient: Option<Texture>,
    pub diffuse: Option<Texture>,
    pub specular: Option<Texture>,
}

impl MaterialTextures {
    pub fn is_empty(&self) -> bool {
        self.ambient.is_none() && self.diffuse.is_none() && self.specular.is_none()
    }

    /// `k` times the texture's largest factor (`k` itself without one), in magnitude.
    pub fn bound(k: Rgb, t: Option<Texture>) -> Rgb {
        match t {
            Some(t) => k.abs() * t.max_abs(),
            None => k,
        }
    }
}

/// A 3D checker texture (POV-Ray's `checker` pattern): scales `ka` and `kd` by `color_a` where
/// `floor(x/s + ε) + floor(y/s + ε) + floor(z/s + ε)` is even, by `color_b` where it is odd.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    pub color_a: Rgb,
    pub color_b: Rgb,
    /// Cell edge length in world units (> 0).
    pub size: f32,
}

impl Checker {
    /// The ε of the parity test: a floor at y = 0 whose hit points round to −1e-9 must not
    /// alternate between cells (the scene format allows 0 < ε ≤ 1e-4; POV-Ray biases its
    /// checker the same way).
    pub const EPSILON: f32 = 1e-4;

    /// The colour factor at world point `p`.
    #[inline]
    pub fn factor(&self, p: Vec3A) -> Rgb {
        let cell = (p / self.size + Vec3A::splat(Self::EPSILON)).floor();
        // The parity of floor(x) + floor(y) + floor(z) is the xor of the three parities, exact
        // for every f32 (an f64 sum and `rem_euclid`, a libcall, rounded beyond 2^53).
        if odd(cell.x) ^ odd(cell.y) ^ odd(cell.z) {
            self.color_b
        } else {
            self.color_a
        }
    }
}

/// Whether the integral f32 `c` is odd: every f32 of magnitude ≥ 2^24 is an even integer, and
/// below that `c` converts to i32 exactly.
#[inline]
fn odd(c: f32) -> bool {
    c.abs() < 16_777_216.0 && (c as i32) & 1 != 0
}

/// One level of a mip pyramid: linear RGB texels, row 0 at the top of the image.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    width: u32,
    height: u32,
    texels: Vec<[f32; 3]>,
}

impl Level {
    /// Texel index of column (or row) `c` of `n`, wrapped. `bilinear`'s columns come from
    /// `reduce`, within `[-n, 2n]`: there the remainder is at most one period added or taken
    /// away, without the 64-bit division of `rem_euclid` (two per texel fetched).
    #[inline]
    fn wrap_index(c: i64, n: u32, wrap: Wrap) -> usize {
        let n = i64::from(n);
        (match wrap {
            Wrap::Repeat if c >= -n && c < 2 * n => {
                if c < 0 {
                    c + n
                } else if c >= n {
                    c - n
                } else {
                    c
                }
            }
            Wrap::Repeat => c.rem_euclid(n),
            Wrap::Clamp => c.clamp(0, n - 1),
        }) as usize
    }

    /// Bilinear interpolation between the four texel centres around `(u, v)` (`v` up).
    #[inline]
    fn bilinear(&self, uv: Vec2, wrap: Wrap) -> Rgb {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        let (x, y) = if x.is_finite() && y.is_finite() {
            // Far outside the image the coordinate loses its fraction; repeat needs only it,
            // and clamp only its side, so both are taken into a range where i64 and f32 are
            // exact.
            (reduce(x, self.width, wrap), reduce(y, self.height, wrap))
        } else {
            (0.0, 0.0)
        };
        let (x0, y0) = (floor_reduced(x), floor_reduced(y));
        let (fx, fy) = (x - x0, y - y0);
        let (ix, iy) = (x0 as i64, y0 as i64);
        let (c0, c1) = (
            Self::wrap_index(ix, self.width, wrap),
            Self::wrap_index(ix + 1, self.width, wrap),
        );
        let w = self.width as usize;
        let (r0, r1) = (
            Self::wrap_index(iy, self.height, wrap) * w,
            Self::wrap_index(iy + 1, self.height, wrap) * w,
        );
        let t = |i: usize| Rgb::from(self.texels[i]);
        let top = t(r0 + c0) * (1.0 - fx) + t(r0 + c1) * fx;
        let bottom = t(r1 + c0) * (1.0 - fx) + t(r1 + c1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The next level: each texel the mean of the (up to) 2×2 it covers.
    fn half(&self) -> Level {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            for x in 0..w {
                let xs = [2 * x, (2 * x + 1).min(self.width - 1)];
                let ys = [2 * y, (2 * y + 1).min(self.height - 1)];
                let mut sum = Rgb::ZERO;
                for &yy in &ys {
                    for &xx in &xs {
                        sum += Rgb::from(self.texels[(yy * self.width + xx) as usize]);
                    }
                }
                texels.push((sum * 0.25).to_array());
            }
        }
        Level {
            width: w,
            height: h,
            texels,
        }
    }
}

/// `x.floor()` for the finite coordinates `reduce` returns (`|x| < 2^33`), without the libm
/// call that `floor` is on the x86-64 baseline (no SSE4.1 `roundss`): truncation, one down
/// where it rounded up. Exact: a float of magnitude below 2^63 converts to `i64` and back by
/// dropping its fraction; zeros keep their sign, as `floor` does.
#[inline]
fn floor_reduced(x: f32) -> f32 {
    if x == 0.0 || !(x.abs() < 8.0e9) {
        return x.floor();
    }
    let t = x as i64 as f32;
    if t > x { t - 1.0 } else { t }
}

/// `c` moved by whole periods of `n` into `[-n, 2n)` (repeat), or clamped to `[-1, n]`.
#[inline]
fn reduce(c: f32, n: u32, wrap: Wrap) -> f32 {
    let n = n as f32;
    match wrap {
        Wrap::Repeat if !(c >= -n && c < 2.0 * n) => c.rem_euclid(n),
        Wrap::Clamp => c.clamp(-1.0, n),
        Wrap::Repeat => c,
    }
}

/// A loaded image texture: its mip pyramid, linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    levels: Vec<Level>,
    pub wrap: Wrap,
    pub filter: Filter,
    max: Rgb,
}

impl ImageTexture {
    /// The texture of a `width × height` image (rows top to bottom, linear RGB), with its
    /// pyramid down to 1×1. `None` for an empty image, a texel count that does not match, or
    /// a value that is not finite.
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 3]>, wrap: Wrap) -> Option<ImageTexture> {
        if width == 0
            || height == 0
            || texels.len() as u64 != u64::from(width) * u64::from(height)
            || !texels.iter().flatten().all(|c| c.is_finite())
        {
            return None;
        }
        let max = texels
            .iter()
            .fold(Rgb::splat(f32::NEG_INFINITY), |m, t| m.max(Rgb::from(*t)));
        let mut levels = vec![Level {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = last.half();
            levels.push(next);
        }
        Some(ImageTexture {
            levels,
            wrap,
            filter: Filter::Mipmap,
            max,
        })
    }

    /// Bytes the pyramid holds (about 4/3 of the image's).
    pub fn heap_bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| std::mem::size_of_val(l.texels.as_slice()))
            .sum()
    }

    /// Bytes of the pyramid of a `width × height` image, before it is built (the memory
    /// limit refuses a texture by its header).
    pub fn bytes_for(width: u32, height: u32) -> u64 {
        let (mut w, mut h, mut sum) = (u64::from(width), u64::from(height), 0u64);
        loop {
            sum = sum.saturating_add(w.saturating_mul(h).saturating_mul(12));
            if w <= 1 && h <= 1 {
                return sum;
            }
            (w, h) = ((w / 2).max(1), (h / 2).max(1));
        }
    }

    pub fn size(&self) -> (u32, u32) {
        (self.levels[0].width, self.levels[0].height)
    }

    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The largest value per channel.
    pub fn max(&self) -> Rgb {
        self.max
    }

    /// Bilinear lookup in level 0 alone (no filtering of the footprint).
    #[inline]
    pub fn bilinear(&self, uv: Vec2) -> Rgb {
        self.levels[0].bilinear(uv, self.wrap)
    }

    /// The filtered value at `uv` over a footprint whose edges span `duv = (∂uv/∂x, ∂uv/∂y)`:
    /// the level whose texels are as wide as the footprint's largest texture-space extent,
    /// interpolated between the two nearest levels (pbrt-v4 `MIPMap::Filter`, trilinear).
    /// Without a footprint, bilinear in level 0.
    #[inline]
    pub fn lookup(&self, uv: Vec2, duv: Option<(Vec2, Vec2)>) -> Rgb {
        let (Some((dx, dy)), Filter::Mipmap) = (duv, self.filter) else {
            return self.bilinear(uv);
        };
        let (w, h) = (self.levels[0].width as f32, self.levels[0].height as f32);
        let width = (dx.x.abs() * w)
            .max(dx.y.abs() * h)
            .max(dy.x.abs() * w)
            .max(dy.y.abs() * h);
        if !(width > 1.0) {
            // Finer than a texel (or no extent, or NaN): level 0.
            return self.bilinear(uv);
        }
        let top = (self.levels.len() - 1) as f32;
        let level = width.log2().min(top);
        let lo = level.floor();
        let f = level - lo;
        let a = self.levels[lo as usize].bilinear(uv, self.wrap);
        if f == 0.0 {
            return a;
        }
        let b = self.levels[lo as usize + 1].bilinear(uv, self.wrap);
        a * (1.0 - f) + b * f
    }
}

/// The sRGB transfer function decoded (IEC 61966-2-1): an 8-bit colour value to linear.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    /// `floor_reduced` is `floor` bit for bit and the fast `wrap_index` is `rem_euclid`, over
    /// the ranges `bilinear` gives them and beyond.
    #[test]
    fn floor_and_wrap_shortcuts_equal_std() {
        let mut rng = illum_math::xorshift::XorShift64::new(0x9e37_79b9_7f4a_7c15);
        let specials = [
            0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-30, -1e-30, 8388607.5, -8388608.5,
        ];
        let random = (0..2_000_000).map(|k| {
            let x = rng.next_u64();
            let u = (x >> 40) as f32 / (1u64 << 24) as f32;
            let scale = [3.0, 4096.0, 1.0e7, 3.0e9, 1.0e12][k % 5];
            (u - 0.3) * scale
        });
        for v in specials.into_iter().chain(random) {
            assert_eq!(
                super::floor_reduced(v).to_bits(),
                v.floor().to_bits(),
                "{v:e}"
            );
        }
        for n in [1u32, 2, 3, 7, 64, 1000, 4096] {
            let n64 = i64::from(n);
            for c in -3 * n64..4 * n64 {
                assert_eq!(
                    super::Level::wrap_index(c, n, super::Wrap::Repeat),
                    c.rem_euclid(n64) as usize,
                    "{c} of {n}"
                );
            }
        }
    }

    use super::*;

    #[test]
    fn parity_of_integral_floats() {
        assert!(odd(1.0) && odd(-1.0) && odd(-3.0) && odd(16_777_215.0));
        assert!(!odd(0.0) && !odd(-0.0) && !odd(2.0) && !odd(-2.0) && !odd(16_777_216.0));
        assert!(!odd(1e30) && !odd(f32::MAX) && !odd(f32::INFINITY));
        // The sum's parity, where an f64 sum would round: 2^60 + 1 + 0 is odd.
        let c = Checker {
            color_a: Rgb::ZERO,
            color_b: Rgb::ONE,
            size: 1.0,
        };
        assert_eq!(c.factor(Vec3A::new(2f32.powi(60), 1.5, 0.5)), Rgb::ONE);
        assert_eq!(
            c.factor(Vec3A::new(-0.5, -1.5, 0.5)),
            Rgb::ONE,
            "-1 - 2 + 0 is odd"
        );
        assert_eq!(
            c.factor(Vec3A::new(-0.5, -0.5, 0.5)),
            Rgb::ZERO,
            "-1 - 1 + 0 is even"
        );
    }

    #[test]
    fn checker_parity_and_floor_bias() {
        let c = Checker {
            color_a: Rgb::X,
            color_b: Rgb::Y,
            size: 1.0,
        };
        assert_eq!(
            c.factor(Vec3A::new(0.5, 0.0, 0.5)),
            Rgb::X,
            "cell (0,0,0) is even"
        );
        assert_eq!(
            c.factor(Vec3A::new(1.5, 0.0, 0.5)),
            Rgb::Y,
            "cell (1,0,0) is odd"
        );
        assert_eq!(
            c.factor(Vec3A::new(-0.5, 0.0, 0.5)),
            Rgb::Y,
            "cell (−1,0,0) is odd"
        );
        // A floor point that rounds just below y = 0 stays in the y = 0 cell.
        assert_eq!(
            c.factor(Vec3A::new(0.5, -1e-7, 0.5)),
            Rgb::X,
            "ε keeps y≈0 in one cell"
        );
        let big = Checker {
            color_a: Rgb::X,
            color_b: Rgb::Y,
            size: 2.0,
        };
        assert_eq!(big.factor(Vec3A::new(1.9, 0.0, 0.0)), Rgb::X);
        assert_eq!(big.factor(Vec3A::new(2.1, 0.0, 0.0)), Rgb::Y);
    }

    fn grid(w: u32, h: u32) -> ImageTexture {
        let texels = (0..w * h).map(|i| [i as f32, 0.0, 1.0]).collect();
        ImageTexture::new(w, h, texels, Wrap::Repeat).unwrap()
    }

    #[test]
    fn texel_centres_read_exactly_with_v_up_and_wrap() {
        let t = grid(4, 4);
        // Texel (x = 1, row 0 = the top): u = 1.5/4, v = 1 − 0.5/4.
        assert_eq!(t.bilinear(Vec2::new(1.5 / 4.0, 1.0 - 0.5 / 4.0)).x, 1.0);
        // Row 3 (the bottom), x = 2: index 14.
        assert_eq!(t.bilinear(Vec2::new(2.5 / 4.0, 0.5 / 4.0)).x, 14.0);
        // Repeat: one period to the left is the same texel.
        assert_eq!(t.bilinear(Vec2::new(2.5 / 4.0 - 1.0, 0.5 / 4.0)).x, 14.0);
        // Halfway between texels 0 and 1 of the top row.
        assert_eq!(t.bilinear(Vec2::new(1.0 / 4.0, 1.0 - 0.5 / 4.0)).x, 0.5);
        // Between texel 3 and (wrapped) texel 0 of the top row, at the right edge.
        assert_eq!(t.bilinear(Vec2::new(1.0, 1.0 - 0.5 / 4.0)).x, 1.5);
        let mut c = t.clone();
        c.wrap = Wrap::Clamp;
        assert_eq!(c.bilinear(Vec2::new(1.0, 1.0 - 0.5 / 4.0)).x, 3.0);
        assert_eq!(c.bilinear(Vec2::new(-7.0, 1e9)).x, 0.0);
        assert!(t.bilinear(Vec2::new(1e30, -1e30)).is_finite());
    }

    #[test]
    fn pyramid_levels_are_box_means_and_the_footprint_picks_them() {
        let t = grid(4, 2);
        assert_eq!(t.levels(), 3);
        // Level 1 is 2×1: texel 0 = mean of 0, 1, 4, 5 = 2.5; level 2 (1×1) the mean, 3.5.
        assert_eq!(t.levels[1].texels, vec![[2.5, 0.0, 1.0], [4.5, 0.0, 1.0]]);
        assert_eq!(t.levels[2].texels, vec![[3.5, 0.0, 1.0]]);
        let uv = Vec2::new(0.3, 0.6);
        assert_eq!(t.lookup(uv, None), t.bilinear(uv));
        // A footprint of two texels → level 1 exactly; of eight (beyond the top) → level 2.
        let two = Some((Vec2::new(0.5, 0.0), Vec2::ZERO));
        assert_eq!(t.lookup(uv, two), t.levels[1].bilinear(uv, Wrap::Repeat));
        let eight = Some((Vec2::new(2.0, 0.0), Vec2::ZERO));
        assert_eq!(t.lookup(uv, eight).x, 3.5);
        let mut b = t.clone();
        b.filter = Filter::Bilinear;
        assert_eq!(
            b.lookup(uv, eight),
            t.bilinear(uv),
            "bilinear ignores the footprint"
        );
        // √8 texels: halfway (in log2) between levels 1 and 2.
        let mid = Some((Vec2::new(8f32.sqrt() / 4.0, 0.0), Vec2::ZERO));
        let want = (t.levels[1].bilinear(uv, Wrap::Repeat) + Rgb::new(3.5, 0.0, 1.0)) * 0.5;
        assert!((t.lookup(uv, mid) - want).abs().max_element() < 1e-5);
        assert_eq!(t.heap_bytes() as u64, ImageTexture::bytes_for(4, 2));
        assert_eq!(ImageTexture::bytes_for(4, 2), (8 + 2 + 1) * 12);
        assert_eq!(t.max(), Rgb::new(7.0, 0.0, 1.0));
    }

    #[test]
    fn rejects_images_that_do_not_fit() {
        assert!(ImageTexture::new(0, 1, vec![], Wrap::Repeat).is_none());
        assert!(ImageTexture::new(2, 1, vec![[0.0; 3]], Wrap::Repeat).is_none());
        assert!(ImageTexture::new(1, 1, vec![[f32::NAN, 0.0, 0.0]], Wrap::Repeat).is_none());
    }

    #[test]
    fn srgb_decode_endpoints_and_midpoint() {
        assert_eq!(srgb_to_linear(0), 0.0);
        assert_eq!(srgb_to_linear(255), 1.0);
        // 10/255 is on the linear segment.
        assert_eq!(srgb_to_linear(10), 10.0 / 255.0 / 12.92);
        assert!((srgb_to_linear(188) - 0.5029).abs() < 1e-4);
    }
}
