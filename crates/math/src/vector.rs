//! Guarded vector operations: nothing here returns NaN or a zero direction for finite input.

use glam::Vec3A;

/// `v / |v|`, or `fallback` when `v` is zero, not finite, or so large or small that the
/// normalisation underflows (glam's `normalize` gives NaN for zero and silently (0,0,0) for
/// (1e20,1e20,0): docs/robustness.md case 15). The fallback is the caller's statement of intent.
#[inline]
pub fn normalize_or(v: Vec3A, fallback: Vec3A) -> Vec3A {
    match v.try_normalize() {
        Some(n) => n,
        None => {
            // Rescale huge or tiny but finite vectors before giving up.
            let m = v.abs().max_element();
            if m.is_finite() && m > 0.0 {
                (v / m).try_normalize().unwrap_or(fallback)
            } else {
                fallback
            }
        }
    }
}

/// Mirror reflection of direction `d` about unit normal `n`: `d − 2(d·n)n` (Whitted 1980).
/// Works for either side of `n`.
#[inline]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    d - 2.0 * d.dot(n) * n
}

/// Mirror reflection about the shading normal `n_s` that never points below the geometric
/// surface `n_g` (both facing the incoming `d`). An interpolated mesh normal can tilt the
/// mirror direction under the true surface at silhouettes (docs/robustness.md case 13,
/// "back-facing interpolated normals"); such a ray would leave from below the surface and hit the mesh's inside.
/// Policy: then reflect about the geometric normal instead, which always leaves the surface
/// (`r·n_g = −d·n_g ≥ 0`). pbrt-v4 zeroes the BSDF in this configuration; a mirror keeps its
/// energy here, which matters for a Whitted tracer with no other paths. Identical to
/// [`reflect`] whenever `n_s = n_g` (analytic shapes).
#[inline]
pub fn reflect_above(d: Vec3A, n_s: Vec3A, n_g: Vec3A) -> Vec3A {
    let r = reflect(d, n_s);
    if r.dot(n_g) > 0.0 { r } else { reflect(d, n_g) }
}

/// Refraction of unit direction `d` through unit normal `n` that faces against `d`
/// (`d·n < 0`), with relative index `eta = η_incident / η_transmitted`. Snell's law in vector
/// form (Heckbert 1989; pbrt-v4 `Refract`). `None` under total internal reflection — never a
/// zero vector (glam's `refract` returns `Vec3A::ZERO` there, docs/robustness.md case 16).
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = (-d.dot(n)).clamp(-1.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    (eta * d + (eta * cos_i - cos_t) * n).try_normalize()
}

/// Returns `n` flipped, if needed, to lie in the hemisphere of `toward`.
#[inline]
pub fn face_forward(n: Vec3A, toward: Vec3A) -> Vec3A {
    if n.dot(toward) < 0.0 { -n } else { n }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/robustness.md case 15: glam's `normalize` gives NaN, (inf, NaN, NaN) and (0, 0, 0)
    /// on the first three.
    #[test]
    fn normalize_or_handles_degenerate_inputs() {
        let fb = Vec3A::Z;
        assert_eq!(normalize_or(Vec3A::ZERO, fb), fb, "zero vector → fallback");
        let tiny = normalize_or(Vec3A::new(1e-23, 0.0, 0.0), fb);
        assert!(
            (tiny - Vec3A::X).length() < 1e-6,
            "tiny vector rescaled: {tiny}"
        );
        let huge = normalize_or(Vec3A::new(1e20, 1e20, 0.0), fb);
        let expect = Vec3A::new(1.0, 1.0, 0.0).normalize();
        assert!(
            (huge - expect).length() < 1e-6,
            "huge vector rescaled: {huge}"
        );
        assert_eq!(
            normalize_or(Vec3A::new(f32::NAN, 0.0, 0.0), fb),
            fb,
            "NaN → fallback"
        );
        assert_eq!(
            normalize_or(Vec3A::new(f32::INFINITY, 0.0, 0.0), fb),
            fb,
            "∞ → fallback"
        );
    }

    /// docs/robustness.md case 16 (with `fresnel::tests::reference_values` in illum-shading).
    #[test]
    fn snell_law_holds_over_twenty_angles() {
        let n = Vec3A::Y;
        for i in 0..20 {
            let theta_i = (i as f64) * (89.0f64 / 19.0).to_radians();
            let d = Vec3A::new(theta_i.sin() as f32, -(theta_i.cos() as f32), 0.0);
            let t = refract(d, n, 1.0 / 1.5).expect("air to glass never reflects totally");
            let sin_i = f64::from(d.x);
            let sin_t = f64::from(t.x);
            assert!(
                (sin_i - 1.5 * sin_t).abs() < 1e-5,
                "Snell: sinθi = {sin_i}, 1.5·sinθt = {} at θi = {:.2}°",
                1.5 * sin_t,
                theta_i.to_degrees()
            );
            assert!((t.length() - 1.0).abs() < 1e-6, "unit refracted direction");
        }
    }

    /// docs/robustness.md case 16: TIR is `None`, never glam's zero vector.
    #[test]
    fn total_internal_reflection_beyond_critical_angle() {
        let critical = (1.0f64 / 1.5).asin().to_degrees();
        assert!(
            (critical - 41.8103).abs() < 1e-4,
            "critical angle {critical}"
        );
        let n = Vec3A::Y;
        let at = |deg: f64| {
            let th = deg.to_radians();
            Vec3A::new(th.sin() as f32, -(th.cos() as f32), 0.0)
        };
        assert!(
            refract(at(41.7), n, 1.5).is_some(),
            "just inside the critical angle"
        );
        assert!(refract(at(41.9), n, 1.5).is_none(), "TIR just beyond it");
        assert!(refract(at(89.9), n, 1.5).is_none(), "TIR at grazing");
    }

    #[test]
    fn reflection_preserves_angle() {
        let d = Vec3A::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(d, Vec3A::Y);
        assert!((r - Vec3A::new(1.0, 1.0, 0.0).normalize()).length() < 1e-7);
        assert_eq!(reflect(d, -Vec3A::Y), r, "either side of the normal");
    }

    #[test]
    fn reflect_above_keeps_the_mirror_ray_above_the_geometric_surface() {
        let d = Vec3A::new(1.0, -0.1, 0.0).normalize();
        // Equal normals: exactly `reflect`.
        assert_eq!(reflect_above(d, Vec3A::Y, Vec3A::Y), reflect(d, Vec3A::Y));
        // A shading normal tilted 5° along the grazing ray's travel (still facing it) sends the
        // plain mirror ray below y = 0.
        let a = 5f32.to_radians();
        let ns = Vec3A::new(a.sin(), a.cos(), 0.0);
        assert!(d.dot(ns) < 0.0, "the shading normal faces the ray");
        assert!(reflect(d, ns).y < 0.0, "the plain mirror ray points below");
        let r = reflect_above(d, ns, Vec3A::Y);
        assert_eq!(
            r,
            reflect(d, Vec3A::Y),
            "falls back to the geometric mirror"
        );
        assert!(r.y > 0.0 && (r.length() - 1.0).abs() < 1e-6);
        // A moderate tilt that stays above keeps the shading mirror.
        let ns = Vec3A::new(-0.05, 1.0, 0.0).normalize();
        let d = Vec3A::new(1.0, -1.0, 0.0).normalize();
        assert_eq!(reflect_above(d, ns, Vec3A::Y), reflect(d, ns));
    }
}
