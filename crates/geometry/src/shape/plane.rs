//! The infinite plane `n·p = offset`, from any of the lecture's three descriptions.

use crate::hit::{HitGeometry, ShapeHit};
use illum_math::float::gamma;
use illum_math::{Ray, Vec2, Vec3A};
use std::fmt;

/// A plane with a unit normal. All three constructors normalise in f64 and round once, so the
/// same geometric plane written three ways gives the same bits (and the same image).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vec3A,
    /// Signed distance of the plane from the origin along `normal`: points satisfy `normal·p = offset`.
    pub offset: f32,
}

/// Why a plane description was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlaneError {
    /// The normal (or `[a, b, c]`) has zero length.
    ZeroNormal,
    /// The three points lie on one line: their cross product vanishes.
    CollinearPoints,
    /// A coordinate is NaN or infinite.
    NonFinite,
}

impl fmt::Display for PlaneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PlaneError::ZeroNormal => "the plane normal has zero length",
            PlaneError::CollinearPoints => "the three points are collinear, so they span no plane",
            PlaneError::NonFinite => "a plane coordinate is not a finite number",
        })
    }
}

impl std::error::Error for PlaneError {}

fn from_f64(n: [f64; 3], offset: f64) -> Result<Plane, PlaneError> {
    if !n.iter().chain([&offset]).all(|x| x.is_finite()) {
        return Err(PlaneError::NonFinite);
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len == 0.0 || !len.is_finite() {
        return Err(PlaneError::ZeroNormal);
    }
    let normal = Vec3A::new(
        (n[0] / len) as f32,
        (n[1] / len) as f32,
        (n[2] / len) as f32,
    );
    Ok(Plane {
        normal,
        offset: (offset / len) as f32,
    })
}

fn f64s(v: Vec3A) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

impl Plane {
    /// The points `p` with `n·p = offset`, `n` as written (any length), normalised afterwards.
    pub fn from_normal_offset(n: Vec3A, offset: f32) -> Result<Plane, PlaneError> {
        from_f64(f64s(n), f64::from(offset))
    }

    /// `ax + by + cz + d = 0`: normal `[a, b, c]` (the lecture's plane equation).
    pub fn from_equation(a: f32, b: f32, c: f32, d: f32) -> Result<Plane, PlaneError> {
        from_f64([f64::from(a), f64::from(b), f64::from(c)], -f64::from(d))
    }

    /// Three non-collinear points, normal `n = (p2 − p0) × (p1 − p0)` exactly as the lecture
    /// defines it. In a right-handed frame that normal points to the side from which
    /// `p0 → p1 → p2` runs **clockwise** (e.g. p0 = origin, p1 = +x, p2 = +z gives +y).
    pub fn from_points(p0: Vec3A, p1: Vec3A, p2: Vec3A) -> Result<Plane, PlaneError> {
        let (a, b, c) = (f64s(p0), f64s(p1), f64s(p2));
        if !a.iter().chain(&b).chain(&c).all(|x| x.is_finite()) {
            return Err(PlaneError::NonFinite);
        }
        let u = [c[0] - a[0], c[1] - a[1], c[2] - a[2]]; // p2 − p0
        let v = [b[0] - a[0], b[1] - a[1], b[2] - a[2]]; // p1 − p0
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        if n == [0.0; 3] {
            return Err(PlaneError::CollinearPoints);
        }
        let offset = n[0] * a[0] + n[1] * a[1] + n[2] * a[2];
        from_f64(n, offset)
    }

    /// Hit with `0 < t < t_max`. Written as a conjunction of strict comparisons so that the NaN
    /// of a ray lying in the plane (0/0) and the ±∞ of a parallel ray are rejected by
    /// construction (docs/robustness.md case 11).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let denom = self.normal.dot(ray.dir);
        let t = (self.offset - self.normal.dot(ray.origin)) / denom;
        (t > 0.0 && t < t_max).then_some(ShapeHit::new(t, Vec2::ZERO))
    }

    pub fn surface(&self, ray: &Ray, hit: ShapeHit) -> HitGeometry {
        let n = self.normal;
        let raw = ray.at(hit.t);
        // Project back onto the plane: removes the error of t along the ray; for an axis-aligned
        // plane the normal component becomes exact.
        let point = raw - n * (n.dot(raw) - self.offset);
        // What remains is the rounding of n·p − offset, along n (tangential error is harmless).
        let point_error = n.abs() * (gamma(5) * (n.abs().dot(point.abs()) + self.offset.abs()));
        HitGeometry {
            point,
            point_error,
            geom_normal: n,
            shading_normal: n,
            // No material reads a plane's coordinates from the hit: textures map planes from
            // the hit point (`uv::PlanarMap`), and the basis would cost a division per hit.
            uv: Vec2::ZERO,
            refine_fallback: false,
        }
    }
}

/// Branchless orthonormal basis around a unit vector (Duff, Burgess, Christensen, Hery,
/// Kensler, Liani, Villemin, "Building an Orthonormal Basis, Revisited", JCGT 2017).
pub fn orthonormal_basis(n: Vec3A) -> (Vec3A, Vec3A) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3A::new(b, sign + n.y * n.y * a, -n.y),
    )
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // Duff et al.'s published vectors, quoted digit for digit
mod tests {
    use super::*;

    #[test]
    fn three_forms_give_identical_planes() {
        let a = Plane::from_normal_offset(Vec3A::new(0.0, 2.0, 0.0), 0.0).unwrap();
        let b = Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap();
        let c = Plane::from_points(Vec3A::ZERO, Vec3A::X, Vec3A::Z).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c, "(p2−p0)×(p1−p0) with p1 = +x, p2 = +z is +y");

        // A tilted plane n = (1,2,3), n·p = 6 through (1,1,1), (6,0,0), (0,3,0), (0,0,2).
        let a = Plane::from_normal_offset(Vec3A::new(1.0, 2.0, 3.0), 6.0).unwrap();
        let b = Plane::from_equation(1.0, 2.0, 3.0, -6.0).unwrap();
        let c = Plane::from_points(
            Vec3A::new(6.0, 0.0, 0.0),
            Vec3A::new(0.0, 0.0, 2.0),
            Vec3A::new(0.0, 3.0, 0.0),
        )
        .unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
    }

    #[test]
    fn offset_is_as_written_then_normalised() {
        let p = Plane::from_normal_offset(Vec3A::new(0.0, 0.0, 2.0), 4.0).unwrap();
        assert_eq!(p.normal, Vec3A::Z);
        assert_eq!(p.offset, 2.0, "2z = 4 is the plane z = 2");
    }

    #[test]
    fn rejects_degenerate_descriptions() {
        assert_eq!(
            Plane::from_normal_offset(Vec3A::ZERO, 1.0),
            Err(PlaneError::ZeroNormal)
        );
        assert_eq!(
            Plane::from_equation(0.0, 0.0, 0.0, 1.0),
            Err(PlaneError::ZeroNormal)
        );
        let col = Plane::from_points(Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0);
        assert_eq!(col, Err(PlaneError::CollinearPoints));
        let nan = Plane::from_equation(f32::NAN, 1.0, 0.0, 0.0);
        assert_eq!(nan, Err(PlaneError::NonFinite));
    }

    #[test]
    fn case_11_rays_parallel_to_or_inside_a_plane() {
        let plane = Plane::from_equation(0.0, 1.0, 0.0, -1.0).unwrap();
        let in_plane = Ray::new(Vec3A::new(0.0, 1.0, 0.0), Vec3A::new(1.0, 0.0, 0.3)).unwrap();
        assert!(
            plane.intersect(&in_plane, f32::INFINITY).is_none(),
            "case 11: origin on the plane, parallel (t = NaN) is a miss"
        );
        let above = Ray::new(Vec3A::new(0.0, 2.0, 0.0), Vec3A::X).unwrap();
        assert!(
            plane.intersect(&above, f32::INFINITY).is_none(),
            "case 11: parallel above (t = −inf) is a miss"
        );
        let below = Ray::new(Vec3A::new(0.0, 0.0, 0.0), Vec3A::Z).unwrap();
        assert!(
            plane.intersect(&below, f32::INFINITY).is_none(),
            "case 11: parallel below (t = +inf) is a miss"
        );
        // d·n = ±1e-30 (a denormal-level slope): finite or no hit, never NaN.
        for dy in [1e-30f32, -1e-30, 1e-38, -1e-45] {
            let r = Ray {
                origin: Vec3A::new(0.0, 2.0, 0.0),
                dir: Vec3A::new(1.0, dy, 0.0),
            };
            if let Some(h) = plane.intersect(&r, f32::INFINITY) {
                assert!(
                    h.t.is_finite(),
                    "case 11: d·n = {dy:e} gives finite t or a miss, never NaN/inf"
                );
            }
        }
    }

    #[test]
    fn axis_plane_hit_is_exactly_on_the_plane() {
        let p = Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap();
        let r = Ray::new(Vec3A::new(0.1, 1.7, -3.0), Vec3A::new(0.37, -1.0, 0.81)).unwrap();
        let hit = p.intersect(&r, f32::INFINITY).unwrap();
        let g = p.surface(&r, hit);
        assert_eq!(g.point.y, 0.0);
        assert_eq!(g.geom_normal, Vec3A::Y);
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            Vec3A::Z,
            -Vec3A::Z,
            Vec3A::new(0.00038527316, 0.00038460016, -0.99999988079),
        ] {
            let n = n.normalize();
            let (s, t) = orthonormal_basis(n);
            assert!(s.dot(t).abs() < 1e-6 && s.dot(n).abs() < 1e-6 && t.dot(n).abs() < 1e-6);
            assert!((s.length() - 1.0).abs() < 1e-6 && (t.length() - 1.0).abs() < 1e-6);
        }
    }
}
