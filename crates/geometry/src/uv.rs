//! Texture coordinates `(u, v)` of a surface point, with `v` up (OBJ's convention: `v = 0` is
//! the bottom row of an image), and of points beside it on its tangent plane (the footprint
//! of a ray differential, pbrt-v4 §10.1).
//!
//! - Mesh faces with coordinates (OBJ `vt`): barycentric interpolation of the corners'.
//! - Spheres: `u` the azimuth about +y (0 toward +x, increasing toward +z), `v` from 0 at the
//!   south pole to 1 at the north pole ([`crate::Sphere::uv_at`] upside down).
//! - Parametric surfaces (sphere, torus, Bézier patch): their own normalised `(u, v)`.
//! - Planes, triangles and mesh faces without coordinates: the [`PlanarMap`], coordinates in
//!   the orthonormal basis of the surface normal (Duff et al. 2017, as the plane's own
//!   `SurfaceHit::uv`) measured from `origin` in units of `scale`.

use crate::hit::SurfaceHit;
use crate::shape::{Shape, Sphere, Triangle, orthonormal_basis};
use illum_math::{Vec2, Vec3A};

/// The planar mapping of an object without its own coordinates (the `uv_origin`, `uv_scale`
/// object keys): `u = s·(p − origin) / scale.x`, `v = t·(p − origin) / scale.y`, `(s, t)` the
/// orthonormal basis of the surface normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarMap {
    pub origin: Vec3A,
    /// World units per texture repeat along `s` and `t` (both > 0).
    pub scale: Vec2,
}

impl Default for PlanarMap {
    fn default() -> PlanarMap {
        PlanarMap {
            origin: Vec3A::ZERO,
            scale: Vec2::ONE,
        }
    }
}

impl PlanarMap {
    #[inline]
    fn at(&self, normal: Vec3A, p: Vec3A) -> Vec2 {
        let (s, t) = orthonormal_basis(normal);
        let d = p - self.origin;
        Vec2::new(s.dot(d), t.dot(d)) / self.scale
    }
}

/// Texture coordinates of `hit` on `shape` (the primitive it names), and of the points `px`,
/// `py` on the hit's tangent plane when given (`None` in their place where the shape has no
/// closed form off the surface: parametric surfaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvFootprint {
    pub uv: Vec2,
    /// `(∂(u,v)/∂x, ∂(u,v)/∂y)`: the change of the coordinates from the hit to `px` and `py`.
    pub duv: Option<(Vec2, Vec2)>,
}

/// The coordinates at `hit` and, for `offsets = Some((px, py))`, their differences at those
/// two nearby points of the tangent plane.
pub fn texture_uv(
    shape: &Shape,
    hit: &SurfaceHit,
    map: &PlanarMap,
    offsets: Option<(Vec3A, Vec3A)>,
) -> UvFootprint {
    let p = hit.point;
    match shape {
        Shape::Sphere(s) => {
            let at = |q: Vec3A| {
                let n = (q - s.center).try_normalize().unwrap_or(hit.geom_normal);
                let polar = Sphere::uv_at(n);
                Vec2::new(polar.x, 1.0 - polar.y)
            };
            let uv = at(p);
            let duv = offsets.map(|(px, py)| {
                // The azimuth wraps at u = 0/1: the nearer of the two differences.
                let wrap = |d: Vec2| Vec2::new(d.x - d.x.round(), d.y);
                (wrap(at(px) - uv), wrap(at(py) - uv))
            });
            UvFootprint { uv, duv }
        }
        Shape::Parametric(_) => UvFootprint {
            uv: hit.uv,
            duv: None,
        },
        Shape::Plane(plane) => linear(|q| map.at(plane.normal, q), p, offsets),
        Shape::Triangle(tri) => linear(|q| map.at(tri.geometric_normal(), q), p, offsets),
        Shape::Mesh(mesh) => {
            let face = hit.sub as usize;
            match (mesh.corner_uvs(face), mesh.triangle(face)) {
                (Some(c), Some(tri)) => {
                    // At the hit the intersection's own barycentrics; off it their
                    // extension over the triangle's plane (the map is affine there).
                    let blend = |b1: f32, b2: f32| c[0] * (1.0 - b1 - b2) + c[1] * b1 + c[2] * b2;
                    let uv = blend(hit.uv.x, hit.uv.y);
                    let duv = offsets.map(|(px, py)| {
                        let b = |q: Vec3A| {
                            let (b1, b2) = barycentric(&tri, q);
                            blend(b1, b2)
                        };
                        let base = b(p);
                        (b(px) - base, b(py) - base)
                    });
                    UvFootprint { uv, duv }
                }
                (None, Some(tri)) => linear(|q| map.at(tri.geometric_normal(), q), p, offsets),
                _ => UvFootprint {
                    uv: Vec2::ZERO,
                    duv: None,
                },
            }
        }
    }
}

#[inline]
fn linear(at: impl Fn(Vec3A) -> Vec2, p: Vec3A, offsets: Option<(Vec3A, Vec3A)>) -> UvFootprint {
    let uv = at(p);
    UvFootprint {
        uv,
        duv: offsets.map(|(px, py)| (at(px) - uv, at(py) - uv)),
    }
}

/// Barycentrics `(b1, b2)` of the projection of `q` onto the plane of `tri` (least squares
/// in the edge basis; exact for points of the plane).
fn barycentric(tri: &Triangle, q: Vec3A) -> (f32, f32) {
    let e1 = tri.p1 - tri.p0;
    let e2 = tri.p2 - tri.p0;
    let d = q - tri.p0;
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let den = d11 * d22 - d12 * d12;
    if !(den.abs() > 0.0) {
        return (0.0, 0.0);
    }
    ((d22 * d1 - d12 * d2) / den, (d11 * d2 - d12 * d1) / den)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Plane, TriangleMesh};
    use std::sync::Arc;

    fn hit_at(point: Vec3A, normal: Vec3A, uv: Vec2, sub: u32) -> SurfaceHit {
        SurfaceHit {
            t: 1.0,
            point,
            point_error: Vec3A::ZERO,
            geom_normal: normal,
            shading_normal: normal,
            front_face: true,
            uv,
            prim: 0,
            sub,
            material: 0,
            refine_fallback: false,
        }
    }

    #[test]
    fn mesh_coordinates_interpolate_and_extend_over_the_face_plane() {
        // A quad from (0,0) to (2,1) in z = 0 with coordinates (0,0)..(1,1): u = x/2, v = y.
        let positions = vec![
            Vec3A::ZERO,
            Vec3A::new(2.0, 0.0, 0.0),
            Vec3A::new(2.0, 1.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        ];
        let tris = vec![[0, 1, 2], [0, 2, 3]];
        let mesh = TriangleMesh::new(positions, tris.clone(), vec![], vec![], vec![])
            .unwrap()
            .with_uvs(vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y], tris)
            .unwrap();
        let shape = Shape::Mesh(Arc::new(mesh));
        // Face 1 = (p0, p2, p3); the point (0.5, 0.75) has b1 = 0.25 (toward p2), b2 = 0.5.
        let h = hit_at(
            Vec3A::new(0.5, 0.75, 0.0),
            Vec3A::Z,
            Vec2::new(0.25, 0.5),
            1,
        );
        let px = Vec3A::new(0.7, 0.75, 0.0);
        let py = Vec3A::new(0.5, 0.95, 0.0);
        let f = texture_uv(&shape, &h, &PlanarMap::default(), Some((px, py)));
        assert_eq!(f.uv, Vec2::new(0.25, 0.75));
        let (dx, dy) = f.duv.unwrap();
        assert!(
            (dx - Vec2::new(0.1, 0.0)).abs().max_element() < 1e-6,
            "{dx}"
        );
        assert!(
            (dy - Vec2::new(0.0, 0.2)).abs().max_element() < 1e-6,
            "{dy}"
        );
    }

    #[test]
    fn planar_map_scales_from_its_origin() {
        let plane = Plane::from_normal_offset(Vec3A::Y, 0.0).unwrap();
        let (s, t) = orthonormal_basis(Vec3A::Y);
        let map = PlanarMap {
            origin: Vec3A::new(1.0, 0.0, 1.0),
            scale: Vec2::new(2.0, 4.0),
        };
        let p = Vec3A::new(3.0, 0.0, -2.0);
        let f = texture_uv(
            &Shape::Plane(plane),
            &hit_at(p, Vec3A::Y, Vec2::ZERO, 0),
            &map,
            None,
        );
        let d = p - map.origin;
        assert_eq!(f.uv, Vec2::new(s.dot(d) / 2.0, t.dot(d) / 4.0));
        assert_eq!(f.duv, None);
    }

    #[test]
    fn sphere_v_is_up_and_u_differences_do_not_jump_at_the_seam() {
        let s = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
        let shape = Shape::Sphere(s);
        let top = texture_uv(
            &shape,
            &hit_at(Vec3A::Y, Vec3A::Y, Vec2::ZERO, 0),
            &PlanarMap::default(),
            None,
        );
        assert_eq!(top.uv.y, 1.0, "north pole at the top of the image");
        // Just on either side of u = 0 (toward +x, z = ±0.01).
        let p = Vec3A::new(1.0, 0.0, -0.01).normalize();
        let px = Vec3A::new(1.0, 0.0, 0.01);
        let f = texture_uv(
            &shape,
            &hit_at(p, p, Vec2::ZERO, 0),
            &PlanarMap::default(),
            Some((px, px)),
        );
        let (dx, _) = f.duv.unwrap();
        assert!(dx.x > 0.0 && dx.x < 0.01, "{dx}");
    }
}
