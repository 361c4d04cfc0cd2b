//! Rays with a validity invariant.

use glam::Vec3A;

/// A ray `origin + t·dir`, `t` in world units.
///
/// Invariant (checked by [`Ray::new`]): the origin is finite and `dir` is a finite unit vector.
/// obvhs's `Ray::new` lets a zero direction through (docs/obvhs.md pitfall 7); every ray
/// illum traces is built here, so no traversal ever sees one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3A,
    pub dir: Vec3A,
}

impl Ray {
    /// Builds a ray, normalising `dir`. `None` when the origin is not finite or `dir` is zero,
    /// too small or too large to normalise, or not finite.
    #[inline]
    pub fn new(origin: Vec3A, dir: Vec3A) -> Option<Ray> {
        if !origin.is_finite() {
            return None;
        }
        // |d|² over- or underflows (or turns subnormal and loses its precision) outside about
        // 1e±19: rescale by the largest component first so the result is unit to an ulp.
        let len2 = dir.length_squared();
        let dir = if (1e-30..=1e30).contains(&len2) {
            // `try_normalize` without its test: for |d|² in this range (glam's `length_recip`
            // squares `d` as `length_squared` does) 1/|d| lies in [1e-15, 1e15], finite and
            // positive, so the test always passes and the product is its result, bit for bit.
            dir * dir.length_recip()
        } else {
            let m = dir.abs().max_element();
            if !(m > 0.0 && m.is_finite()) {
                return None;
            }
            (dir / m).try_normalize()?
        };
        // `+ Vec3A::ZERO` turns −0.0 components into +0.0: obvhs's CWBVH misses with −0.0
        // (docs/obvhs.md pitfall 1). IEEE: −0 + +0 = +0 in round-to-nearest.
        Some(Ray {
            origin,
            dir: dir + Vec3A::ZERO,
        })
    }

    /// The point at parameter `t`.
    /// The ray from `origin` toward the point `origin + to`, with the distance `|to|`: one
    /// square root and one division, where `to.length()` followed by [`Ray::new`] takes two of
    /// each (the shadow-ray path, one per light per shaded point). `to / |to|` is unit to
    /// within 2 ulps, as a normalisation is. Outside the range where that quotient is
    /// accurate, the same as `Ray::new(origin, to)` and `to.length()`.
    #[inline]
    pub fn toward(origin: Vec3A, to: Vec3A) -> Option<(Ray, f32)> {
        if !origin.is_finite() {
            return None;
        }
        let len2 = to.length_squared();
        if (1e-30..=1e30).contains(&len2) {
            let dist = len2.sqrt();
            let dir = to / dist;
            return Some((
                Ray {
                    origin,
                    dir: dir + Vec3A::ZERO,
                },
                dist,
            ));
        }
        Some((Ray::new(origin, to)?, to.length()))
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + self.dir * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/robustness.md case 22 and docs/obvhs.md pitfall 7.
    #[test]
    fn rejects_degenerate_rays() {
        assert!(
            Ray::new(Vec3A::ZERO, Vec3A::ZERO).is_none(),
            "zero direction"
        );
        assert!(
            Ray::new(Vec3A::ZERO, Vec3A::new(-0.0, 0.0, -0.0)).is_none(),
            "a −0 vector is zero too"
        );
        assert!(
            Ray::new(Vec3A::ZERO, Vec3A::new(f32::NAN, 0.0, 1.0)).is_none(),
            "NaN direction"
        );
        assert!(
            Ray::new(Vec3A::new(f32::INFINITY, 0.0, 0.0), Vec3A::X).is_none(),
            "inf origin"
        );
        assert!(
            Ray::new(Vec3A::ZERO, Vec3A::new(f32::INFINITY, 0.0, 0.0)).is_none(),
            "inf dir"
        );
    }

    #[test]
    fn toward_gives_a_unit_direction_and_the_distance() {
        let o = Vec3A::new(1.0, 2.0, 3.0);
        let (r, d) = Ray::toward(o, Vec3A::new(3.0, -4.0, 0.0)).unwrap();
        assert_eq!(d, 5.0);
        assert_eq!(r.dir, Vec3A::new(0.6, -0.8, 0.0));
        assert_eq!(r.origin, o);
        let (r, _) = Ray::toward(o, Vec3A::new(-0.0, 2.0, -0.0)).unwrap();
        assert!(
            r.dir.x.is_sign_positive() && r.dir.z.is_sign_positive(),
            "no −0"
        );
        for to in [Vec3A::new(1e-20, 0.0, 0.0), Vec3A::new(3e38, -3e38, 1.0)] {
            let (r, d) = Ray::toward(o, to).unwrap();
            assert!((r.dir.length() - 1.0).abs() < 1e-6, "{to}");
            assert_eq!(d, to.length());
        }
        assert!(Ray::toward(o, Vec3A::ZERO).is_none());
        assert!(Ray::toward(Vec3A::INFINITY, Vec3A::X).is_none());
        assert!(Ray::toward(o, Vec3A::new(f32::NAN, 0.0, 1.0)).is_none());
    }

    #[test]
    fn tiny_and_huge_directions_become_unit() {
        for d in [
            Vec3A::new(9.9237377e-23, 0.0, 0.0),
            Vec3A::new(1e-40, 1e-41, 0.0),
            Vec3A::new(3e38, -3e38, 1.0),
        ] {
            let r = Ray::new(Vec3A::ZERO, d).expect("finite non-zero direction");
            assert!(
                (r.dir.length() - 1.0).abs() < 1e-6,
                "{d} → {} is unit",
                r.dir
            );
        }
    }

    /// docs/robustness.md case 22 and docs/obvhs.md pitfall 1.
    #[test]
    fn normalises_and_clears_negative_zero() {
        let r = Ray::new(Vec3A::ZERO, Vec3A::new(-0.0, -0.0, -2.0)).unwrap();
        assert_eq!(r.dir, Vec3A::new(0.0, 0.0, -1.0));
        assert!(
            r.dir.x.is_sign_positive() && r.dir.y.is_sign_positive(),
            "−0.0 removed"
        );
        assert!((r.dir.length() - 1.0).abs() < 1e-7);
    }
}
