//! Cameras: perspective and orthographic, in a right-handed world.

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
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraError {
    /// `look_at` equals `eye`.
    NoViewDirection,
    /// `up` is zero or parallel to the view direction.
    UpParallelToView,
    /// Field of view outside (0°, 180°) or view height not positive.
    BadExtent,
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
        })
    }

    /// Half the image-plane height: `tan(fov_y/2)` (perspective) or `view_height/2`.
    pub fn half_height(&self) -> f32 {
        self.half_height
    }

    /// The ray through film position `(x, y)` in pixels (`x` right, `y` down, pixel `(c, r)`
    /// covering `[c, c+1) × [r, r+1)`), for a `width × height` image.
    #[inline]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Option<Ray> {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * x / width as f32 - 1.0) * self.half_height * aspect;
        let sy = (1.0 - 2.0 * y / height as f32) * self.half_height;
        match self.projection {
            Projection::Perspective { .. } => {
                Ray::new(self.eye, self.forward + sx * self.right + sy * self.up)
            }
            Projection::Orthographic { .. } => {
                Ray::new(self.eye + sx * self.right + sy * self.up, self.forward)
            }
        }
    }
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
    }
}
