//! Materials: the lecture's nine reflection coefficients plus what the Whitted tracer needs.

use crate::texture::{MaterialTextures, Texture};
use illum_math::{Rgb, Vec3A};

/// How a material's local-model coefficients are read as a BRDF.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Brdf {
    /// The local model's diffuse + specular terms, exactly.
    #[default]
    Lecture,
    /// Lambert + energy-conserving modified Phong / normalised Blinn-Phong.
    Physical,
}

impl Brdf {
    pub const ALL: [Brdf; 2] = [Brdf::Lecture, Brdf::Physical];

    pub fn name(self) -> &'static str {
        match self {
            Brdf::Lecture => "lecture",
            Brdf::Physical => "physical",
        }
    }

    pub fn from_name(name: &str) -> Option<Brdf> {
        Brdf::ALL.into_iter().find(|b| b.name() == name)
    }
}

/// A surface's response to light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// ka: ambient reflection coefficient per channel.
    pub ambient: Rgb,
    /// kd: diffuse reflection coefficient per channel.
    pub diffuse: Rgb,
    /// ks: specular reflection coefficient per channel.
    pub specular: Rgb,
    /// α: the Phong exponent of `max(v·r, 0)^α`.
    pub shininess: f32,
    /// β: the Blinn-Phong exponent of `max(n·h, 0)^β` (4·α unless given: with h halfway,
    /// the angle between n and h is about half the angle between v and r, so β ≈ 4α gives a
    /// highlight of similar size; Akenine-Möller et al., Real-Time Rendering, 4th ed. §9.8).
    pub blinn_exponent: f32,
    /// kr: mirror reflection weight of the Whitted tracer.
    pub reflect: Rgb,
    /// kt: transmission weight (refraction, and shadow-ray filtering).
    pub transmit: Rgb,
    /// Index of refraction of the material's inside (the outside is taken as 1).
    pub ior: f32,
    /// When true, `reflect` and `transmit` are scaled by the dielectric Fresnel reflectance F
    /// and 1 − F.
    pub fresnel: bool,
    /// Shade back faces with the normal flipped toward the viewer (default). When false, a
    /// back face is shaded with its outward normal, so lights on the far side do not light it.
    pub two_sided: bool,
    /// Textures multiplying `ambient`, `diffuse` and `specular` (the checker is one kind).
    pub textures: MaterialTextures,
    /// How the path tracer reads `kd`, `ks` and the exponents as a BRDF (the local and
    /// Whitted integrators evaluate the lecture's formulas whatever this says).
    pub brdf: Brdf,
}

impl Material {
    /// A material with only the local-model coefficients set.
    pub fn local(ambient: Rgb, diffuse: Rgb, specular: Rgb, shininess: f32) -> Material {
        Material {
            ambient,
            diffuse,
            specular,
            shininess,
            blinn_exponent: 4.0 * shininess,
            reflect: Rgb::ZERO,
            transmit: Rgb::ZERO,
            ior: 1.0,
            fresnel: false,
            two_sided: true,
            textures: MaterialTextures::default(),
            brdf: Brdf::Lecture,
        }
    }

    /// Scales `ka` and `kd` by `checker` (the scene's `checker` key).
    pub fn set_checker(&mut self, checker: crate::texture::Checker) {
        self.textures.ambient = Some(Texture::Checker(checker));
        self.textures.diffuse = Some(Texture::Checker(checker));
    }

    /// The material at world point `p` with its checker textures applied, or `None` when it
    /// has image textures (the integrator looks those up by their coordinates).
    #[inline]
    pub fn procedural_at(&self, p: Vec3A) -> Option<Material> {
        let t = self.textures;
        let image = |t: Option<Texture>| matches!(t, Some(Texture::Image { .. }));
        if image(t.ambient) || image(t.diffuse) || image(t.specular) {
            return None;
        }
        let mut m = *self;
        let apply = |k: &mut Rgb, t: Option<Texture>| match t {
            Some(Texture::Checker(c)) => {
                *k *= c.factor(p);
                true
            }
            Some(Texture::Image { .. }) => false,
            None => true,
        };
        (apply(&mut m.ambient, t.ambient)
            & apply(&mut m.diffuse, t.diffuse)
            & apply(&mut m.specular, t.specular))
        .then_some(m)
    }

    pub fn reflects(&self) -> bool {
        self.reflect.max_element() > 0.0
    }

    pub fn transmits(&self) -> bool {
        self.transmit.max_element() > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Checker;

    #[test]
    fn checker_scales_ambient_and_diffuse_only() {
        let mut m = Material::local(Rgb::splat(0.1), Rgb::splat(0.8), Rgb::ONE, 10.0);
        m.set_checker(Checker {
            color_a: Rgb::new(1.0, 0.5, 0.0),
            color_b: Rgb::ZERO,
            size: 1.0,
        });
        let at = m.procedural_at(Vec3A::new(0.5, 0.0, 0.5)).unwrap();
        assert_eq!(at.ambient, Rgb::new(0.1, 0.05, 0.0));
        assert_eq!(at.diffuse, Rgb::new(0.8, 0.4, 0.0));
        assert_eq!(at.specular, Rgb::ONE);
        assert_eq!(m.blinn_exponent, 40.0, "β defaults to 4α");
    }
}
