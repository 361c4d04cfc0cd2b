//! Affine transforms for placing shapes: `p ↦ M·p + b`, with the inverse transpose for normals.
//!
//! A tangent `a` maps to `M·a`; a normal must stay perpendicular to every transformed tangent,
//! so it maps to `M⁻ᵀ·n` (Foley, van Dam et al., *Computer Graphics* §5.6; pbrt-v4 §3.10.3).
//! Equivalently `(M·a) × (M·b) = det(M)·M⁻ᵀ·(a × b)`: a transform with `det M < 0` (a mirror)
//! turns a cross-product normal to the other side, which [`crate::Shape::transformed`]
//! compensates by reversing the vertex or control-point order.

use illum_math::{Mat3A, Vec3A};
use std::fmt;

/// `p ↦ linear·p + translation`, invertible and finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    linear: Mat3A,
    translation: Vec3A,
    /// `linear⁻¹`, kept so that normals cost one multiply.
    inverse_linear: Mat3A,
}

/// Why a transform or a transformed shape was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransformError {
    /// `det M = 0` (or not finite): the transform flattens space.
    Singular,
    /// A matrix or translation entry is NaN or infinite.
    NonFinite,
    /// The shape is defined by a centre and radii (spheres, tori), which only a similarity —
    /// rotation, reflection, one uniform scale, translation — maps to a shape of the same kind.
    NotSimilarity,
    /// The transformed shape is degenerate (e.g. a triangle that lost its area to rounding).
    Degenerate,
}

impl fmt::Display for TransformError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TransformError::Singular => "the transform matrix is singular",
            TransformError::NonFinite => "a transform entry is not a finite number",
            TransformError::NotSimilarity => {
                "spheres and tori accept only similarity transforms (rotation, reflection, uniform scale, translation)"
            }
            TransformError::Degenerate => "the transformed shape is degenerate",
        })
    }
}

impl std::error::Error for TransformError {}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        linear: Mat3A::IDENTITY,
        translation: Vec3A::ZERO,
        inverse_linear: Mat3A::IDENTITY,
    };

    /// Rejects non-finite entries and singular matrices.
    pub fn new(linear: Mat3A, translation: Vec3A) -> Result<Transform, TransformError> {
        let cols = [linear.x_axis, linear.y_axis, linear.z_axis, translation];
        if !cols.iter().all(|c| c.is_finite()) {
            return Err(TransformError::NonFinite);
        }
        // Decide singularity in f64 so that tiny but valid scales survive.
        let det = linear
            .x_axis
            .as_dvec3()
            .dot(linear.y_axis.as_dvec3().cross(linear.z_axis.as_dvec3()));
        if det == 0.0 || !det.is_finite() {
            return Err(TransformError::Singular);
        }
        let inverse_linear = linear.inverse();
        if !(inverse_linear.x_axis.is_finite()
            && inverse_linear.y_axis.is_finite()
            && inverse_linear.z_axis.is_finite())
        {
            return Err(TransformError::Singular);
        }
        Ok(Transform {
            linear,
            translation,
            inverse_linear,
        })
    }

    pub fn translation(offset: Vec3A) -> Transform {
        Transform {
            translation: offset,
            ..Transform::IDENTITY
        }
    }

    /// Uniform scale about the origin; `Err` for 0 or non-finite factors.
    pub fn uniform_scale(factor: f32) -> Result<Transform, TransformError> {
        Transform::new(
            Mat3A::from_diagonal(illum_math::Vec3::splat(factor)),
            Vec3A::ZERO,
        )
    }

    pub fn linear(&self) -> Mat3A {
        self.linear
    }

    pub fn offset(&self) -> Vec3A {
        self.translation
    }

    /// `other` first, then `self`.
    pub fn then_after(&self, other: &Transform) -> Result<Transform, TransformError> {
        Transform::new(
            self.linear * other.linear,
            self.linear * other.translation + self.translation,
        )
    }

    #[inline]
    pub fn point(&self, p: Vec3A) -> Vec3A {
        self.linear * p + self.translation
    }

    /// Directions and tangents: no translation.
    #[inline]
    pub fn vector(&self, v: Vec3A) -> Vec3A {
        self.linear * v
    }

    /// Normals: `M⁻ᵀ·n`, not normalised (callers normalise once, after any other work).
    #[inline]
    pub fn normal(&self, n: Vec3A) -> Vec3A {
        self.inverse_linear.transpose() * n
    }

    /// `det M` in f64.
    pub fn determinant(&self) -> f64 {
        let m = &self.linear;
        m.x_axis
            .as_dvec3()
            .dot(m.y_axis.as_dvec3().cross(m.z_axis.as_dvec3()))
    }

    /// `Some(s)` when `M = s·Q` with `Q` orthogonal (a similarity), judged in f64 with a relative
    /// tolerance of 1e-5 on `MᵀM = s²·I`: the columns must be mutually orthogonal and of equal
    /// length. Rounded rotation matrices from a scene file pass; a shear or a non-uniform scale
    /// does not.
    pub fn similarity_scale(&self) -> Option<f32> {
        let c = [
            self.linear.x_axis.as_dvec3(),
            self.linear.y_axis.as_dvec3(),
            self.linear.z_axis.as_dvec3(),
        ];
        let l2 = [
            c[0].length_squared(),
            c[1].length_squared(),
            c[2].length_squared(),
        ];
        let s2 = (l2[0] + l2[1] + l2[2]) / 3.0;
        let tol = 1e-5 * s2;
        let equal = l2.iter().all(|&l| (l - s2).abs() <= tol);
        let orthogonal = c[0].dot(c[1]).abs() <= tol
            && c[1].dot(c[2]).abs() <= tol
            && c[0].dot(c[2]).abs() <= tol;
        (equal && orthogonal).then(|| s2.sqrt() as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_use_the_inverse_transpose() {
        // Non-uniform scale applied to the plane x − y = 0: tangent (1,1,0), normal (1,−1,0).
        let t = Transform::new(
            Mat3A::from_diagonal(illum_math::Vec3::new(2.0, 1.0, 1.0)),
            Vec3A::ZERO,
        )
        .unwrap();
        let tangent = t.vector(Vec3A::new(1.0, 1.0, 0.0));
        let n = t.normal(Vec3A::new(1.0, -1.0, 0.0));
        assert!(
            tangent.dot(n).abs() < 1e-6,
            "transformed normal ⟂ transformed tangent: {}",
            tangent.dot(n)
        );
        // The naive M·n is not perpendicular.
        assert!(tangent.dot(t.vector(Vec3A::new(1.0, -1.0, 0.0))).abs() > 1.0);
    }

    #[test]
    fn similarity_detection() {
        let rot = Mat3A::from_rotation_y(0.7) * Mat3A::from_rotation_x(-1.1);
        let t = Transform::new(rot * 3.0, Vec3A::new(1.0, 2.0, 3.0)).unwrap();
        let s = t
            .similarity_scale()
            .expect("rotation · uniform scale is a similarity");
        assert!((s - 3.0).abs() < 1e-5, "scale {s}");
        let mirror = Transform::new(
            Mat3A::from_diagonal(illum_math::Vec3::new(-2.0, 2.0, 2.0)),
            Vec3A::ZERO,
        )
        .unwrap();
        assert_eq!(
            mirror.similarity_scale(),
            Some(2.0),
            "a reflection is a similarity"
        );
        assert!(mirror.determinant() < 0.0);
        let shear = Transform::new(
            Mat3A::from_cols(Vec3A::X, Vec3A::new(0.5, 1.0, 0.0), Vec3A::Z),
            Vec3A::ZERO,
        )
        .unwrap();
        assert_eq!(shear.similarity_scale(), None, "shear is not a similarity");
    }

    #[test]
    fn rejects_singular_and_non_finite() {
        let flat = Mat3A::from_cols(Vec3A::X, Vec3A::X, Vec3A::Z);
        assert_eq!(
            Transform::new(flat, Vec3A::ZERO),
            Err(TransformError::Singular)
        );
        assert_eq!(
            Transform::new(Mat3A::IDENTITY, Vec3A::splat(f32::NAN)),
            Err(TransformError::NonFinite)
        );
        assert!(Transform::uniform_scale(0.0).is_err());
    }

    #[test]
    fn composition_applies_right_to_left() {
        let a = Transform::translation(Vec3A::X);
        let b = Transform::uniform_scale(2.0).unwrap();
        let ab = a.then_after(&b).unwrap();
        assert_eq!(ab.point(Vec3A::ONE), a.point(b.point(Vec3A::ONE)));
    }
}
