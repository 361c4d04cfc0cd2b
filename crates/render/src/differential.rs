//! Ray differentials (Igehy 1999; pbrt-v4 §10.1): two offset rays one pixel to the right and
//! one pixel down from a camera ray, carried through mirror and glass bounces, whose crossings
//! of a hit's tangent plane give the pixel's footprint there; texture lookups choose their
//! mip level from it.
//!
//! The offset rays are reflected and refracted about the hit's normal itself, as if the
//! surface were flat around the hit (pbrt-v4 adds the normal's change ∂n/∂x; without it the
//! footprint after a curved mirror is too small, so such a reflection is filtered less, never
//! blurred more). After a diffuse or glossy bounce the path tracer drops them: the texture is
//! then read at its finest level, its aliasing averaged away by the integral.

use crate::camera::{Camera, Projection};
use illum_math::Vec3A;
use illum_math::vector::{reflect, refract};

/// The two offset rays of a ray (unit directions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayDifferential {
    pub rx_origin: Vec3A,
    pub rx_dir: Vec3A,
    pub ry_origin: Vec3A,
    pub ry_dir: Vec3A,
}

/// The offset rays of the camera ray through film position `(x, y)` (pixels, `y` down): the
/// rays through `(x + s, y)` and `(x, y + s)` of the pinhole (or orthographic) camera, from
/// the camera's public frame, the mapping `Camera::ray` uses. `s` is the spacing of the
/// pixel's samples, `1/√spp` (pbrt-v4 `ScaleDifferentials`): each sample filters its share.
pub fn camera_differential(
    camera: &Camera,
    (x, y): (f32, f32),
    (width, height): (u32, u32),
    s: f32,
) -> Option<RayDifferential> {
    let hh = camera.half_height();
    let aspect = width as f32 / height as f32;
    let film = |x: f32, y: f32| {
        let sx = (2.0 * x / width as f32 - 1.0) * hh * aspect;
        let sy = (1.0 - 2.0 * y / height as f32) * hh;
        sx * camera.right + sy * camera.up
    };
    let ((rx_origin, rx_dir), (ry_origin, ry_dir)) = match camera.projection {
        Projection::Perspective { .. } => {
            let dir = |o: Vec3A| (camera.forward + o).try_normalize();
            (
                (camera.eye, dir(film(x + s, y))?),
                (camera.eye, dir(film(x, y + s))?),
            )
        }
        Projection::Orthographic { .. } => (
            (camera.eye + film(x + s, y), camera.forward),
            (camera.eye + film(x, y + s), camera.forward),
        ),
    };
    let d = RayDifferential {
        rx_origin,
        rx_dir,
        ry_origin,
        ry_dir,
    };
    d.is_finite().then_some(d)
}

impl RayDifferential {
    fn is_finite(&self) -> bool {
        self.rx_origin.is_finite()
            && self.rx_dir.is_finite()
            && self.ry_origin.is_finite()
            && self.ry_dir.is_finite()
    }

    /// Where the two offset rays cross the plane through `p` with normal `n` (pbrt-v4
    /// `SurfaceInteraction::ComputeDifferentials`); `None` when one runs parallel to it.
    #[inline]
    pub fn footprint(&self, p: Vec3A, n: Vec3A) -> Option<(Vec3A, Vec3A)> {
        let d = n.dot(p);
        let cross = |o: Vec3A, dir: Vec3A| {
            let t = (d - n.dot(o)) / n.dot(dir);
            let q = o + t * dir;
            q.is_finite().then_some(q)
        };
        Some((
            cross(self.rx_origin, self.rx_dir)?,
            cross(self.ry_origin, self.ry_dir)?,
        ))
    }

    /// The offset rays after a mirror reflection at `p` about `n`: they leave from their
    /// crossings of the tangent plane, reflected about the same normal.
    pub fn reflected(&self, p: Vec3A, n: Vec3A) -> Option<RayDifferential> {
        let (px, py) = self.footprint(p, n)?;
        Some(RayDifferential {
            rx_origin: px,
            rx_dir: reflect(self.rx_dir, n),
            ry_origin: py,
            ry_dir: reflect(self.ry_dir, n),
        })
    }

    /// The offset rays after refraction at `p` through `n` (facing the incoming rays) with
    /// relative index `eta`; `None` when an offset ray would be totally reflected.
    pub fn refracted(&self, p: Vec3A, n: Vec3A, eta: f32) -> Option<RayDifferential> {
        let (px, py) = self.footprint(p, n)?;
        Some(RayDifferential {
            rx_origin: px,
            rx_dir: refract(self.rx_dir, n, eta)?,
            ry_origin: py,
            ry_dir: refract(self.ry_dir, n, eta)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_offsets_are_the_neighbouring_pixels_rays() {
        let cam = Camera::new(
            Vec3A::new(0.0, 1.0, 5.0),
            Vec3A::ZERO,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 40.0 },
        )
        .unwrap();
        let d = camera_differential(&cam, (10.5, 7.5), (32, 24), 1.0).unwrap();
        let rx = cam.ray(11.5, 7.5, 32, 24).unwrap();
        let ry = cam.ray(10.5, 8.5, 32, 24).unwrap();
        assert!((d.rx_dir - rx.dir).length() < 1e-6);
        assert!((d.ry_dir - ry.dir).length() < 1e-6);
        assert_eq!(d.rx_origin, rx.origin);
    }

    #[test]
    fn footprint_on_a_plane_facing_the_camera_is_one_pixel() {
        // Orthographic, view height 2 over 20 rows: a pixel is 0.1 wide on any plane facing it.
        let cam = Camera::new(
            Vec3A::new(0.0, 0.0, 3.0),
            Vec3A::ZERO,
            Vec3A::Y,
            Projection::Orthographic { view_height: 2.0 },
        )
        .unwrap();
        let d = camera_differential(&cam, (10.0, 10.0), (20, 20), 1.0).unwrap();
        let (px, py) = d.footprint(Vec3A::ZERO, Vec3A::Z).unwrap();
        assert!((px - Vec3A::new(0.1, 0.0, 0.0)).length() < 1e-6, "{px}");
        assert!((py - Vec3A::new(0.0, -0.1, 0.0)).length() < 1e-6, "{py}");
        // Through a mirror at z = 0 the offset rays come back parallel: the footprint on a
        // plane at z = 1 is the same size.
        let r = d.reflected(Vec3A::ZERO, Vec3A::Z).unwrap();
        let (qx, _) = r.footprint(Vec3A::new(0.0, 0.0, 1.0), Vec3A::Z).unwrap();
        assert!((qx - Vec3A::new(0.1, 0.0, 1.0)).length() < 1e-6, "{qx}");
        // A matched interface (η = 1) does not bend them.
        let t = d.refracted(Vec3A::ZERO, Vec3A::Z, 1.0).unwrap();
        assert!((t.rx_dir - d.rx_dir).length() < 1e-6);
        assert_eq!(
            d.footprint(Vec3A::ZERO, Vec3A::X),
            None,
            "parallel to the plane"
        );
    }
}
