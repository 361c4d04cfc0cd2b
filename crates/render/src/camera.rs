//! Cameras: perspective and orthographic, in a right-handed world, as a pinhole or through a
//! thin lens.

use illum_math::{Ray, Vec3A};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Full vertical field of view in degrees, `0 < fov_y < 180`.
    Perspective { fov_y_deg: f32 },
    /// Height of the view in world units.
    Orthographic { view_height: f32 },
}

/// A camera frame: `forward = normalize(look_at − eye)`, `right = normalize(forward × up)`,
/// `true_up = right × forward`. A camera looking down −z with up +y sees +x on the right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3A,
    pub forward: Vec3A,
    pub right: Vec3A,
    pub up: Vec3A,
    pub projection: Projection,
    /// Half the image-plane height: `tan(fov_y/2)` at unit distance, or `view_height/2`.
    half_height: f32,
    /// `None`: a pinhole, everything in focus.
    lens: Option<Lens>,
}

/// A thin lens (Cook, Porter & Carpenter 1984; pbrt-v4 §5.2.3): a camera ray starts on the disk
/// of `aperture_radius` about the pinhole ray's origin, in the camera's right/up plane, and
/// passes through the point where the pinhole ray meets the plane of focus, `focus_distance`
/// in front of the camera along `forward`. Points on that plane stay sharp; a point at depth
/// `z` spreads into a disk of radius `aperture_radius·|1/focus_distance − 1/z|` on the image
/// plane at unit distance (the circle of confusion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    pub aperture_radius: f32,
    pub focus_distance: f32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraError {
    /// `look_at` equals `eye`.
    NoViewDirection,
    /// `up` is zero or parallel to the view direction.
    UpParallelToView,
    /// Field of view outside (0°, 180°) or view height not positive.
    BadExtent,
    /// Aperture radius negative or not finite.
    BadAperture,
    /// An aperture without a finite positive focus distance.
    BadFocus,
}

impl fmt::Display for CameraError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CameraError::NoViewDirection => {
                "look_at equals eye, so the camera has no view direction"
            }
            CameraError::UpParallelToView => "up is zero or parallel to the view direction",
            CameraError::BadExtent => {
                "fov_y must lie strictly between 0 and 180 degrees, view_height must be positive"
            }
            CameraError::BadAperture => "aperture_radius must be a finite number ≥ 0",
            CameraError::BadFocus => {
                "aperture_radius > 0 needs focus_distance, a finite number > 0 (the distance \
                 along the view direction that stays sharp)"
            }
        })
    }
}

impl std::error::Error for CameraError {}

impl Camera {
    pub fn new(
        eye: Vec3A,
        look_at: Vec3A,
        up: Vec3A,
        projection: Projection,
    ) -> Result<Camera, CameraError> {
        let forward = (look_at - eye)
            .try_normalize()
            .ok_or(CameraError::NoViewDirection)?;
        let right = forward
            .cross(up)
            .try_normalize()
            .ok_or(CameraError::UpParallelToView)?;
        let true_up = right.cross(forward);
        let half_height = match projection {
            Projection::Perspective { fov_y_deg } if fov_y_deg > 0.0 && fov_y_deg < 180.0 => {
                (fov_y_deg.to_radians() * 0.5).tan()
            }
            Projection::Orthographic { view_height }
                if view_height > 0.0 && view_height.is_finite() =>
            {
                view_height * 0.5
            }
            _ => return Err(CameraError::BadExtent),
        };
        Ok(Camera {
            eye,
            forward,
            right,
            up: true_up,
            projection,
            half_height,
            lens: None,
        })
    }

    /// This camera through a thin lens of `aperture_radius` focused at `focus_distance`; an
    /// aperture of 0 is the pinhole (`focus_distance` is then not used).
    pub fn with_lens(
        self,
        aperture_radius: f32,
        focus_distance: Option<f32>,
    ) -> Result<Camera, CameraError> {
        if !(aperture_radius >= 0.0 && aperture_radius.is_finite()) {
            return Err(CameraError::BadAperture);
        }
        if aperture_radius == 0.0 {
            return Ok(Camera { lens: None, ..self });
        }
        match focus_distance {
            Some(f) if f > 0.0 && f.is_finite() => Ok(Camera {
                lens: Some(Lens {
                    aperture_radius,
                    focus_distance: f,
                }),
                ..self
            }),
            _ => Err(CameraError::BadFocus),
        }
    }

    /// The thin lens, or `None` for a pinhole.
    pub fn lens(&self) -> Option<Lens> {
        self.lens
    }

    /// Half the image-plane height: `tan(fov_y/2)` (perspective) or `view_height/2`.
    pub fn half_height(&self) -> f32 {
        self.half_height
    }

    /// The image-plane offsets `(sx, sy)` of film position `(x, y)`: along `right` and `up` at
    /// unit distance (perspective) or in world units (orthographic).
    #[inline]
    fn film_offsets(&self, x: f32, y: f32, width: u32, height: u32) -> (f32, f32) {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * x / width as f32 - 1.0) * self.half_height * aspect;
        let sy = (1.0 - 2.0 * y / height as f32) * self.half_height;
        (sx, sy)
    }

    /// The pinhole ray through film position `(x, y)` in pixels (`x` right, `y` down, pixel
    /// `(c, r)` covering `[c, c+1) × [r, r+1)`), for a `width × height` image. The lens, if
    /// any, is not used: [`Camera::lens_ray`] takes it.
    #[inline]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Option<Ray> {
        let (sx, sy) = self.film_offsets(x, y, width, height);
        match self.projection {
            Projection::Perspective { .. } => {
                Ray::new(self.eye, self.forward + sx * self.right + sy * self.up)
            }
            Projection::Orthographic { .. } => {
                Ray::new(self.eye + sx * self.right + sy * self.up, self.forward)
            }
        }
    }

    /// The ray through film position `(x, y)` from the lens point that `u` in [0, 1)² maps
    /// to (concentric disk mapping); the pinhole ray when the camera has no lens.
    #[inline]
    pub fn lens_ray(&self, x: f32, y: f32, width: u32, height: u32, u: [f32; 2]) -> Option<Ray> {
        let Some(lens) = self.lens else {
            return self.ray(x, y, width, height);
        };
        let (sx, sy) = self.film_offsets(x, y, width, height);
        // The pinhole ray's origin and direction; the direction's `forward` component is 1, so
        // it meets the plane of focus at parameter `focus_distance` in both projections.
        let (origin, dir) = match self.projection {
            Projection::Perspective { .. } => {
                (self.eye, self.forward + sx * self.right + sy * self.up)
            }
            Projection::Orthographic { .. } => {
                (self.eye + sx * self.right + sy * self.up, self.forward)
            }
        };
        let focus = origin + lens.focus_distance * dir;
        let (dx, dy) = concentric_disk(u);
        let start = origin + lens.aperture_radius * (dx * self.right + dy * self.up);
        Ray::new(start, focus - start)
    }
}

/// The point of the unit disk that `u` in [0, 1)² maps to by Shirley & Chiu's (1997)
/// concentric mapping: area-preserving, and strata of the square stay compact on the disk.
#[inline]
fn concentric_disk([u1, u2]: [f32; 2]) -> (f32, f32) {
    let (a, b) = (2.0 * u1 - 1.0, 2.0 * u2 - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, theta) = if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (
            b,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b),
        )
    };
    let (sin, cos) = theta.sin_cos();
    (r * cos, r * sin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_handed_frame() {
        let cam = Camera::new(
            Vec3A::ZERO,
            -Vec3A::Z,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 90.0 },
        )
        .unwrap();
        assert_eq!(
            cam.right,
            Vec3A::X,
            "looking down −z with +y up, +x is on the right"
        );
        assert_eq!(cam.up, Vec3A::Y);
        // The centre of the rightmost column looks right; fov 90° spans ±1 vertically.
        let r = cam.ray(3.5, 2.0, 4, 4).unwrap();
        assert!(r.dir.x > 0.0 && r.dir.y.abs() < 1e-7);
        let top = cam.ray(2.0, 0.0, 4, 4).unwrap();
        assert!(
            (top.dir - Vec3A::new(0.0, 1.0, -1.0).normalize()).length() < 1e-6,
            "top edge at 45°"
        );
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let cam = Camera::new(
            Vec3A::new(0.0, 0.0, 5.0),
            Vec3A::ZERO,
            Vec3A::Y,
            Projection::Orthographic { view_height: 2.0 },
        )
        .unwrap();
        let a = cam.ray(0.5, 0.5, 2, 2).unwrap();
        let b = cam.ray(1.5, 1.5, 2, 2).unwrap();
        assert_eq!(a.dir, b.dir);
        assert_eq!(a.origin, Vec3A::new(-0.5, 0.5, 5.0));
        assert_eq!(b.origin, Vec3A::new(0.5, -0.5, 5.0));
    }

    #[test]
    fn degenerate_cameras_are_rejected() {
        let p = Projection::Perspective { fov_y_deg: 60.0 };
        assert_eq!(
            Camera::new(Vec3A::ONE, Vec3A::ONE, Vec3A::Y, p),
            Err(CameraError::NoViewDirection)
        );
        assert_eq!(
            Camera::new(Vec3A::ZERO, Vec3A::Y, Vec3A::Y, p),
            Err(CameraError::UpParallelToView)
        );
        let bad = Projection::Perspective { fov_y_deg: 180.0 };
        assert_eq!(
            Camera::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Y, bad),
            Err(CameraError::BadExtent)
        );
        let cam = Camera::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Y, p).unwrap();
        assert_eq!(
            cam.with_lens(-0.1, Some(1.0)),
            Err(CameraError::BadAperture)
        );
        assert_eq!(
            cam.with_lens(f32::NAN, Some(1.0)),
            Err(CameraError::BadAperture)
        );
        assert_eq!(cam.with_lens(0.1, None), Err(CameraError::BadFocus));
        assert_eq!(cam.with_lens(0.1, Some(0.0)), Err(CameraError::BadFocus));
        assert_eq!(
            cam.with_lens(0.0, None),
            Ok(cam),
            "aperture 0 is the pinhole"
        );
    }

    /// Every lens ray of a pixel meets the pinhole ray on the plane of focus, and starts within
    /// the aperture; the lens centre's ray is the pinhole ray's line.
    #[test]
    fn lens_rays_meet_on_the_plane_of_focus() {
        for projection in [
            Projection::Perspective { fov_y_deg: 50.0 },
            Projection::Orthographic { view_height: 3.0 },
        ] {
            let cam = Camera::new(Vec3A::new(1.0, 2.0, 5.0), Vec3A::ZERO, Vec3A::Y, projection)
                .unwrap()
                .with_lens(0.25, Some(4.0))
                .unwrap();
            let pin = cam.ray(10.3, 3.7, 16, 12).unwrap();
            let t = 4.0 / pin.dir.dot(cam.forward);
            let focus = pin.origin + t * pin.dir;
            for u in [[0.5, 0.5], [0.0, 0.0], [0.99, 0.1], [0.3, 0.8]] {
                let r = cam.lens_ray(10.3, 3.7, 16, 12, u).unwrap();
                let offset = r.origin - pin.origin;
                assert!(offset.dot(cam.forward).abs() < 1e-5, "on the lens plane");
                assert!(offset.length() <= 0.25 + 1e-6, "within the aperture");
                let s = (focus - r.origin).dot(cam.forward) / r.dir.dot(cam.forward);
                let miss = (r.origin + s * r.dir - focus).length();
                assert!(
                    miss < 1e-5,
                    "{projection:?} {u:?}: misses the focus by {miss}"
                );
            }
        }
    }

    #[test]
    fn concentric_mapping_corners_and_centre() {
        assert_eq!(concentric_disk([0.5, 0.5]), (0.0, 0.0));
        let (x, y) = concentric_disk([1.0, 0.5]);
        assert!(
            (x - 1.0).abs() < 1e-6 && y.abs() < 1e-6,
            "right edge → (1, 0)"
        );
        let (x, y) = concentric_disk([0.0, 0.0]);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!(
            (x + h).abs() < 1e-6 && (y + h).abs() < 1e-6,
            "corner → the 225° point"
        );
        let (x, y) = concentric_disk([0.5, 0.75]);
        assert!(
            x.abs() < 1e-6 && (y - 0.5).abs() < 1e-6,
            "radius is linear in the square"
        );
    }
}
