//! Materials: the lecture's nine reflection coefficients plus what the Whitted tracer needs.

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

/// A 3D checker texture (POV-Ray's `checker` pattern): scales `ka` and `kd` by `color_a` where
/// `floor(x/s + ε) + floor(y/s + ε) + floor(z/s + ε)` is even, by `color_b` where it is odd.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    pub color_a: Rgb,
    pub color_b: Rgb,
    /// Cell edge length in world units (> 0).
    pub size: f32,
}

impl Checker {
    /// The ε of the parity test: a floor at y = 0 whose hit points round to −1e-9 must not
    /// alternate between cells (the scene format allows 0 < ε ≤ 1e-4; POV-Ray biases its
    /// checker the same way).
    pub const EPSILON: f32 = 1e-4;

    /// The colour factor at world point `p`.
    #[inline]
    pub fn factor(&self, p: Vec3A) -> Rgb {
        let cell = (p / self.size + Vec3A::splat(Self::EPSILON)).floor();
        // The parity of floor(x) + floor(y) + floor(z) is the xor of the three parities, exact
        // for every f32 (an f64 sum and `rem_euclid`, a libcall, rounded beyond 2^53).
        if odd(cell.x) ^ odd(cell.y) ^ odd(cell.z) {
            self.color_b
        } else {
            self.color_a
        }
    }
}

/// Whether the integral f32 `c` is odd: every f32 of magnitude ≥ 2^24 is an even integer, and
/// below that `c` converts to i32 exactly.
#[inline]
fn odd(c: f32) -> bool {
    c.abs() < 16_777_216.0 && (c as i32) & 1 != 0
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
    pub checker: Option<Checker>,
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
            checker: None,
            brdf: Brdf::Lecture,
        }
    }

    /// `(ka, kd)` at world point `p`, with the checker applied.
    #[inline]
    pub fn ambient_diffuse_at(&self, p: Vec3A) -> (Rgb, Rgb) {
        match &self.checker {
            Some(c) => {
                let f = c.factor(p);
                (self.ambient * f, self.diffuse * f)
            }
            None => (self.ambient, self.diffuse),
        }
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

    #[test]
    fn parity_of_integral_floats() {
        assert!(odd(1.0) && odd(-1.0) && odd(-3.0) && odd(16_777_215.0));
        assert!(!odd(0.0) && !odd(-0.0) && !odd(2.0) && !odd(-2.0) && !odd(16_777_216.0));
        assert!(!odd(1e30) && !odd(f32::MAX) && !odd(f32::INFINITY));
        // The sum's parity, where an f64 sum would round: 2^60 + 1 + 0 is odd.
        let c = Checker {
            color_a: Rgb::ZERO,
            color_b: Rgb::ONE,
            size: 1.0,
        };
        assert_eq!(c.factor(Vec3A::new(2f32.powi(60), 1.5, 0.5)), Rgb::ONE);
        assert_eq!(
            c.factor(Vec3A::new(-0.5, -1.5, 0.5)),
            Rgb::ONE,
            "-1 - 2 + 0 is odd"
        );
        assert_eq!(
            c.factor(Vec3A::new(-0.5, -0.5, 0.5)),
            Rgb::ZERO,
            "-1 - 1 + 0 is even"
        );
    }

    #[test]
    fn checker_parity_and_floor_bias() {
        let c = Checker {
            color_a: Rgb::X,
            color_b: Rgb::Y,
            size: 1.0,
        };
        assert_eq!(
            c.factor(Vec3A::new(0.5, 0.0, 0.5)),
            Rgb::X,
            "cell (0,0,0) is even"
        );
        assert_eq!(
            c.factor(Vec3A::new(1.5, 0.0, 0.5)),
            Rgb::Y,
            "cell (1,0,0) is odd"
        );
        assert_eq!(
            c.factor(Vec3A::new(-0.5, 0.0, 0.5)),
            Rgb::Y,
            "cell (−1,0,0) is odd"
        );
        // A floor point that rounds just below y = 0 stays in the y = 0 cell.
        assert_eq!(
            c.factor(Vec3A::new(0.5, -1e-7, 0.5)),
            Rgb::X,
            "ε keeps y≈0 in one cell"
        );
        let big = Checker {
            color_a: Rgb::X,
            color_b: Rgb::Y,
            size: 2.0,
        };
        assert_eq!(big.factor(Vec3A::new(1.9, 0.0, 0.0)), Rgb::X);
        assert_eq!(big.factor(Vec3A::new(2.1, 0.0, 0.0)), Rgb::Y);
    }

    #[test]
    fn checker_scales_ambient_and_diffuse_only() {
        let mut m = Material::local(Rgb::splat(0.1), Rgb::splat(0.8), Rgb::ONE, 10.0);
        m.checker = Some(Checker {
            color_a: Rgb::new(1.0, 0.5, 0.0),
            color_b: Rgb::ZERO,
            size: 1.0,
        });
        let (ka, kd) = m.ambient_diffuse_at(Vec3A::new(0.5, 0.0, 0.5));
        assert_eq!(ka, Rgb::new(0.1, 0.05, 0.0));
        assert_eq!(kd, Rgb::new(0.8, 0.4, 0.0));
        assert_eq!(m.blinn_exponent, 40.0, "β defaults to 4α");
    }
}
