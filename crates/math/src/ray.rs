//! Rays with a validity invariant.

use glam::Vec3A;

/// A ray `origin + t·dir`, `t` in world units.
///
/// Invariant (checked by [`Ray::new`]): the origin is finite and `dir` is a finite unit vector.
/// obvhs's `Ray::new` lets a zero direction through (robustness.md §1.7, hard case 22); every ray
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
        // `+ Vec3A::ZERO` turns −0.0 components into +0.0: obvhs's CWBVH misses with −0.0
        // (obvhs.md pitfall 1). IEEE: −0 + +0 = +0 in round-to-nearest.
        let dir = dir.try_normalize()? + Vec3A::ZERO;
        Some(Ray { origin, dir })
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + self.dir * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_degenerate_rays() {
        assert!(
            Ray::new(Vec3A::ZERO, Vec3A::ZERO).is_none(),
            "zero direction"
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
