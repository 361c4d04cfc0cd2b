//! The `[camera]` table: a perspective or orthographic camera looking from `eye` at `look_at`,
//! a pinhole or (with `aperture_radius > 0`) a thin lens focused at `focus_distance`.

use crate::toml_reader::{Result, Table};
use illum_math::Vec3A;
use illum_render::camera::CameraError;
use illum_render::{Camera, Projection};

pub const CAMERA_KEYS: &[&str] = &[
    "kind",
    "eye",
    "look_at",
    "up",
    "fov_y",
    "view_height",
    "aperture_radius",
    "focus_distance",
];

pub fn camera(t: &Table<'_, '_>) -> Result<Camera> {
    t.check_keys(CAMERA_KEYS)?;
    let ortho = t.or("kind", false, |v| {
        Ok(v.choice(&["perspective", "orthographic"])? == "orthographic")
    })?;
    let eye = t.req("eye", |v| v.vec3())?;
    let look_at = t.req("look_at", |v| v.vec3())?;
    let up = t.or("up", Vec3A::Y, |v| v.direction())?;
    let (wrong, right) = if ortho {
        ("fov_y", "an orthographic")
    } else {
        ("view_height", "a perspective")
    };
    if let Some(v) = t.get(wrong) {
        return Err(v.error(format!("`{wrong}` does not apply to {right} camera")));
    }
    let projection = if ortho {
        Projection::Orthographic {
            view_height: t.or("view_height", 2.0, |v| v.positive())?,
        }
    } else {
        Projection::Perspective {
            fov_y_deg: t.or("fov_y", 60.0, |v| {
                let x = v.f32()?;
                if x > 0.0 && x < 180.0 {
                    Ok(x)
                } else {
                    Err(v.error(format!(
                        "must lie strictly between 0 and 180 degrees, found {x}"
                    )))
                }
            })?,
        }
    };
    let aperture = t.or("aperture_radius", 0.0, |v| v.non_negative())?;
    let focus = t.opt("focus_distance", |v| v.positive())?;
    if aperture > 0.0 && focus.is_none() {
        return Err(t.error_at(
            "aperture_radius",
            "aperture_radius > 0 needs `focus_distance` (the distance along the view direction \
             that stays sharp, > 0)",
        ));
    }
    Camera::new(eye, look_at, up, projection)
        .and_then(|c| c.with_lens(aperture, focus))
        .map_err(|e| {
            let key = match e {
                CameraError::NoViewDirection => "look_at",
                CameraError::UpParallelToView => "up",
                CameraError::BadExtent if ortho => "view_height",
                CameraError::BadExtent => "fov_y",
                CameraError::BadAperture => "aperture_radius",
                CameraError::BadFocus => "focus_distance",
            };
            t.error_at(key, e.to_string())
        })
}
