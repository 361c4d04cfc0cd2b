//! The viewer's camera: an orbit about a target point (the scene's `look_at`), moved by the
//! mouse as in most model viewers (Blender, three.js `OrbitControls`): drag to orbit, shift-drag
//! to pan in the image plane, wheel to dolly toward the target.

use illum_math::Vec3A;
use illum_render::Camera;

/// Radians per pixel of mouse motion while orbiting.
const ORBIT_PER_PIXEL: f32 = 0.008;
/// Pitch stays this far (radians) from straight up or down, so `forward × up` never vanishes.
const PITCH_LIMIT: f32 = 1.5;
/// Dolly factor per wheel step: `distance · e^(0.1·steps)`.
const ZOOM_PER_STEP: f32 = 0.1;

/// Where the camera is: `eye = target + distance · (cos p cos y · a + sin p · up + cos p sin y · b)`
/// with `a`, `b` two fixed axes perpendicular to the scene's `up`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3A,
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
    /// The scene's up direction (unit).
    pub up: Vec3A,
}

/// Two unit axes completing `up` to a right-handed frame (`a × up = b`… any fixed choice works,
/// as long as it is the same for the inverse in [`Orbit::new`]).
fn axes(up: Vec3A) -> (Vec3A, Vec3A) {
    let helper = if up.x.abs() < 0.9 { Vec3A::X } else { Vec3A::Z };
    let a = (helper - up * helper.dot(up)).normalize();
    let b = a.cross(up);
    (a, b)
}

impl Orbit {
    /// The orbit that puts the eye at `eye` looking at `target`; `None` when the two coincide or
    /// `up` is zero.
    pub fn new(eye: Vec3A, target: Vec3A, up: Vec3A) -> Option<Orbit> {
        let up = up.try_normalize()?;
        let offset = eye - target;
        let distance = offset.length();
        if !(distance > 1e-6) || !distance.is_finite() {
            return None;
        }
        let dir = offset / distance;
        let (a, b) = axes(up);
        let pitch = dir.dot(up).clamp(-1.0, 1.0).asin();
        let yaw = dir.dot(b).atan2(dir.dot(a));
        Some(Orbit {
            target,
            distance,
            yaw,
            pitch,
            up,
        })
    }

    pub fn eye(&self) -> Vec3A {
        let (a, b) = axes(self.up);
        let (sp, cp) = self.pitch.sin_cos();
        let (sy, cy) = self.yaw.sin_cos();
        self.target + self.distance * (cp * cy * a + sp * self.up + cp * sy * b)
    }

    /// Drag by `(dx, dy)` pixels: right turns the camera about `up`, down lifts it. Values
    /// that are not finite (a page's message could hold any) are ignored, here and below.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        self.yaw -= dx * ORBIT_PER_PIXEL;
        self.pitch = (self.pitch + dy * ORBIT_PER_PIXEL).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Shift-drag by `(dx, dy)` pixels of an image `height` pixels tall seen through
    /// `half_height` (tan of half the field of view): the target moves with the mouse, so the
    /// point under it stays under it at the target's depth.
    pub fn pan(&mut self, dx: f32, dy: f32, height: u32, half_height: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let (dx, dy) = (dx.clamp(-1e4, 1e4), dy.clamp(-1e4, 1e4));
        let cam = self.frame();
        let per_pixel = 2.0 * half_height * self.distance / height.max(1) as f32;
        self.target += (-dx * cam.1 + dy * cam.2) * per_pixel;
    }

    /// Wheel by `steps` (positive away from the target).
    pub fn zoom(&mut self, steps: f32) {
        if !steps.is_finite() {
            return;
        }
        self.distance =
            (self.distance * (ZOOM_PER_STEP * steps.clamp(-50.0, 50.0)).exp()).clamp(1e-3, 1e6);
    }

    /// (forward, right, up) of the camera on this orbit.
    fn frame(&self) -> (Vec3A, Vec3A, Vec3A) {
        let forward = (self.target - self.eye()).normalize();
        let right = forward.cross(self.up).normalize();
        (forward, right, right.cross(forward))
    }

    /// `base` (its projection and whatever else it carries) moved onto this orbit. The frame
    /// is [`Camera::new`]'s from (eye, target, up), so a scene file given these three values
    /// (what "save" writes) renders the same rays, bit for bit.
    pub fn camera(&self, base: &Camera) -> Camera {
        let mut c = *base;
        if let Ok(f) = Camera::new(self.eye(), self.target, self.up, base.projection) {
            c.eye = f.eye;
            c.forward = f.forward;
            c.right = f.right;
            c.up = f.up;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_render::Projection;

    fn close(a: Vec3A, b: Vec3A) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn an_orbit_reproduces_the_eye_it_was_built_from() {
        for up in [Vec3A::Y, Vec3A::Z, Vec3A::new(1.0, 1.0, 0.0).normalize()] {
            let eye = Vec3A::new(0.3, 2.2, 7.5);
            let target = Vec3A::new(0.0, 0.7, 0.0);
            let o = Orbit::new(eye, target, up).unwrap();
            assert!(close(o.eye(), eye), "{up}: {} != {eye}", o.eye());
            assert!((o.distance - (eye - target).length()).abs() < 1e-5);
        }
        assert!(Orbit::new(Vec3A::ONE, Vec3A::ONE, Vec3A::Y).is_none());
    }

    #[test]
    fn orbiting_keeps_the_distance_and_turns_about_up() {
        // Eye on +z looking at the origin, up +y: a drag right of π/2 / ORBIT_PER_PIXEL pixels
        // turns the eye a quarter turn about +y.
        let mut o = Orbit::new(Vec3A::new(0.0, 0.0, 5.0), Vec3A::ZERO, Vec3A::Y).unwrap();
        let quarter = std::f32::consts::FRAC_PI_2 / ORBIT_PER_PIXEL;
        o.orbit(quarter, 0.0);
        let e = o.eye();
        assert!((e.length() - 5.0).abs() < 1e-4);
        assert!(e.y.abs() < 1e-4 && (e.x.abs() - 5.0).abs() < 1e-3, "{e}");
        // Pitch is clamped short of the pole.
        o.orbit(0.0, 1e6);
        assert_eq!(o.pitch, PITCH_LIMIT);
        let base = Camera::new(
            Vec3A::new(0.0, 0.0, 5.0),
            Vec3A::ZERO,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 60.0 },
        )
        .unwrap();
        let c = o.camera(&base);
        assert!(c.forward.is_finite() && c.right.is_finite() && c.up.is_finite());
        assert!((c.forward.dot(c.right)).abs() < 1e-5 && (c.up.length() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn the_unmoved_orbit_gives_the_scene_camera() {
        let eye = Vec3A::new(0.0, 2.2, 7.5);
        let look = Vec3A::new(0.0, 0.7, 0.0);
        let base = Camera::new(
            eye,
            look,
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 38.0 },
        )
        .unwrap();
        let c = Orbit::new(eye, look, Vec3A::Y).unwrap().camera(&base);
        assert!(close(c.eye, base.eye) && close(c.forward, base.forward));
        assert!(close(c.right, base.right) && close(c.up, base.up));
    }

    #[test]
    fn panning_moves_the_target_by_a_pixel_at_its_depth_and_zoom_scales_distance() {
        let mut o = Orbit::new(Vec3A::new(0.0, 0.0, 4.0), Vec3A::ZERO, Vec3A::Y).unwrap();
        // 100 px right on a 200-px-tall image with half_height 1 at distance 4: the view is
        // 8 units tall, so 100 px is 4 units; the target moves left (the scene follows the mouse).
        o.pan(100.0, 0.0, 200, 1.0);
        assert!(close(o.target, Vec3A::new(-4.0, 0.0, 0.0)), "{}", o.target);
        o.zoom(10.0);
        assert!((o.distance - 4.0 * 1f32.exp()).abs() < 1e-4);
        // Values a page could send that are not numbers leave the camera where it is.
        let before = o;
        o.zoom(f32::NAN);
        o.orbit(f32::INFINITY, 0.0);
        o.pan(f32::NAN, 1.0, 200, 1.0);
        assert_eq!(o, before);
    }
}
