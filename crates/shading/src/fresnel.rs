//! Dielectric Fresnel reflectance (unpolarised light: the mean of the s and p reflectances of
//! the Fresnel equations; Born & Wolf §1.5; pbrt-v4 `FrDielectric`).

/// Fraction of light reflected at a smooth dielectric boundary.
///
/// `cos_i` is the cosine between the incident direction (reversed) and the normal on the
/// incident side; negative means the light arrives from the inside, and `eta` is then inverted.
/// `eta = η_transmitted / η_incident` for `cos_i ≥ 0`. Returns 1 under total internal reflection.
pub fn dielectric(cos_i: f32, eta: f32) -> f32 {
    let mut cos_i = cos_i.clamp(-1.0, 1.0);
    let mut eta = eta;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parallel * r_parallel + r_perp * r_perp)
}

#[cfg(test)]
mod tests {
    use super::dielectric;

    fn close(got: f32, want: f64, what: &str) {
        assert!(
            (f64::from(got) - want).abs() < 1e-6,
            "{what}: {got} vs {want}"
        );
    }

    #[test]
    fn reference_values() {
        // docs/robustness.md case 16 (Mitsuba test_fresnel.py; hyperphysics).
        close(dielectric(1.0, 1.5), 0.04, "F(0°, 1.5)");
        close(dielectric(0.0, 1.5), 1.0, "F(90°, 1.5)");
        close(
            dielectric(45f32.to_radians().cos(), 1.5),
            0.0502399,
            "F(45°, 1.5)",
        );
        close(
            dielectric(45f32.to_radians().cos(), 1.0 / 1.5),
            1.0,
            "F(45°, 1/1.5): TIR",
        );
        close(
            dielectric(10f32.to_radians().cos(), 1.0 / 1.5),
            0.0400830,
            "F(10°, 1/1.5)",
        );
        // From the inside: cos_i < 0 inverts eta.
        close(
            dielectric(-(10f32.to_radians().cos()), 1.5),
            0.0400830,
            "inside, 10°",
        );
    }

    #[test]
    fn total_internal_reflection_beyond_critical_angle() {
        let critical = (1.0f64 / 1.5).asin();
        assert!((critical.to_degrees() - 41.8103).abs() < 1e-4);
        let below = (critical - 1e-3).cos() as f32;
        let above = (critical + 1e-3).cos() as f32;
        assert!(dielectric(below, 1.0 / 1.5) < 1.0);
        assert_eq!(dielectric(above, 1.0 / 1.5), 1.0);
    }
}
