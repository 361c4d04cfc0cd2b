//! Mirror and glass: the delta lobes of a material, with the Whitted tracer's rules (Whitted
//! 1980; pbrt-v4 `DielectricBxDF` for the Fresnel split): mirror reflection weighted by `kr`,
//! refraction by Snell's law weighted by `kt`, both scaled by the dielectric Fresnel
//! reflectance `F` and `1 − F` when the material asks for it, and under total internal
//! reflection the transmitted share sent along the mirror direction.

use crate::fresnel;
use crate::material::Material;
use illum_math::vector::{reflect_above, refract};
use illum_math::{Rgb, Vec3A};

/// The two delta branches at one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delta {
    /// Mirror direction (about the shading normal, kept above the geometric surface); the
    /// incoming direction itself when neither branch is wanted.
    pub reflect_dir: Vec3A,
    /// Weight of the mirror branch (`kr`, times F with Fresnel; plus the transmitted share
    /// under total internal reflection).
    pub reflect: Rgb,
    /// Refracted direction, when light is transmitted (`kt > 0` and no total internal
    /// reflection).
    pub transmit_dir: Option<Vec3A>,
    /// Weight of the refracted branch (`kt`, times `1 − F` with Fresnel); zero without a
    /// refracted direction.
    pub transmit: Rgb,
    /// Total internal reflection happened (the transmitted share moved into `reflect`).
    pub total_internal_reflection: bool,
}

/// The delta lobes of `m` for a ray travelling along unit `dir` that hits a surface with unit
/// shading normal `n_in` and geometric normal `g_in`, both facing the incoming ray;
/// `entering` when the ray arrives on the side the shape's own normal points to. `reflect` and
/// `transmit` say whether each branch is wanted at all (an effect plan may switch one off).
pub fn delta_lobes(
    m: &Material,
    dir: Vec3A,
    n_in: Vec3A,
    g_in: Vec3A,
    entering: bool,
    reflect: bool,
    transmit: bool,
) -> Delta {
    let mut kr = if reflect { m.reflect } else { Rgb::ZERO };
    let mut kt = if transmit { m.transmit } else { Rgb::ZERO };
    if kr == Rgb::ZERO && kt == Rgb::ZERO {
        return Delta {
            reflect_dir: dir,
            reflect: kr,
            transmit_dir: None,
            transmit: kt,
            total_internal_reflection: false,
        };
    }
    let reflect_dir = reflect_above(dir, n_in, g_in);
    // Relative index η_incident / η_transmitted (the outside is vacuum, η = 1).
    let eta = if entering { 1.0 / m.ior } else { m.ior };
    let mut tir = false;
    let refracted = if kt == Rgb::ZERO {
        None
    } else if m.ior == 1.0 {
        // No bending and no total internal reflection at a matched interface.
        Some(dir)
    } else {
        let t = refract(dir, n_in, eta);
        tir = t.is_none();
        t
    };
    if m.fresnel {
        let f = fresnel::dielectric(-dir.dot(n_in), 1.0 / eta);
        kr *= f;
        kt *= 1.0 - f;
    }
    if tir {
        return Delta {
            reflect_dir,
            reflect: kr + kt,
            transmit_dir: None,
            transmit: Rgb::ZERO,
            total_internal_reflection: true,
        };
    }
    let transmit = if refracted.is_some() { kt } else { Rgb::ZERO };
    Delta {
        reflect_dir,
        reflect: kr,
        transmit_dir: refracted,
        transmit,
        total_internal_reflection: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass(fresnel: bool) -> Material {
        let mut m = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::ZERO, 1.0);
        m.reflect = Rgb::ONE;
        m.transmit = Rgb::ONE;
        m.ior = 1.5;
        m.fresnel = fresnel;
        m
    }

    #[test]
    fn fresnel_splits_the_branches_into_f_and_one_minus_f() {
        let d = Vec3A::new(0.0, -1.0, 0.0);
        let out = delta_lobes(&glass(true), d, Vec3A::Y, Vec3A::Y, true, true, true);
        assert!((out.reflect - Rgb::splat(0.04)).abs().max_element() < 1e-6);
        assert!((out.transmit - Rgb::splat(0.96)).abs().max_element() < 1e-6);
        assert_eq!(out.reflect_dir, Vec3A::Y);
        assert!(
            (out.transmit_dir.unwrap() - d).length() < 1e-6,
            "normal incidence"
        );
    }

    #[test]
    fn total_internal_reflection_moves_the_transmitted_share_to_the_mirror() {
        // Leaving glass at 60° (beyond the critical angle 41.8°).
        let th = 60f32.to_radians();
        let d = Vec3A::new(th.sin(), -th.cos(), 0.0);
        for fresnel in [false, true] {
            let out = delta_lobes(&glass(fresnel), d, Vec3A::Y, Vec3A::Y, false, true, true);
            assert!(out.total_internal_reflection);
            assert_eq!(out.transmit_dir, None);
            assert_eq!(out.transmit, Rgb::ZERO);
            // Without Fresnel kr + kt = 2; with it F = 1 and kt·(1 − F) = 0.
            let want = if fresnel { 1.0 } else { 2.0 };
            assert_eq!(out.reflect, Rgb::splat(want), "fresnel {fresnel}");
        }
    }

    #[test]
    fn switched_off_branches_carry_nothing() {
        let d = Vec3A::new(0.0, -1.0, 0.0);
        let out = delta_lobes(&glass(false), d, Vec3A::Y, Vec3A::Y, true, false, true);
        assert_eq!(out.reflect, Rgb::ZERO);
        assert_eq!(out.transmit, Rgb::ONE);
        let none = delta_lobes(&glass(false), d, Vec3A::Y, Vec3A::Y, true, false, false);
        assert_eq!((none.reflect, none.transmit), (Rgb::ZERO, Rgb::ZERO));
    }
}
