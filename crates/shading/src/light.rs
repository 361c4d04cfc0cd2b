//! Lights: the lecture's light model, nine coefficients per light (La, Ld, Ls per channel),
//! and area lights (`crate::area`) whose radiance is their `Ld` = `Ls`.

use crate::area::AreaLight;
use illum_math::float::{non_negative_finite, positive_finite};
use illum_math::{Rgb, Vec3A};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A point light at `position`; distance attenuation applies.
    Point { position: Vec3A },
    /// A light at infinity; `direction` is the unit direction the light *travels*. No attenuation.
    Directional { direction: Vec3A },
    /// A sphere or quad of constant radiance (`diffuse` = `specular`, W/(m²·sr)), sampled over
    /// its solid angle; no attenuation (its solid angle falls off by itself).
    Area(AreaLight),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// La: ambient intensity (never attenuated, never shadowed).
    pub ambient: Rgb,
    /// Ld: diffuse intensity (an area light's radiance).
    pub diffuse: Rgb,
    /// Ls: specular intensity.
    pub specular: Rgb,
    /// `[a, b, c]` of `att = 1/(a + b·d + c·d²)` (OpenGL's `GL_*_ATTENUATION`, the lecture's
    /// distance term). `[1, 0, 0]` means no attenuation.
    pub attenuation: [f32; 3],
    pub cast_shadows: bool,
}

/// How a light arrives at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incidence {
    /// Unit vector from the point toward the light.
    pub l: Vec3A,
    /// Distance to the light (`f32::INFINITY` for a directional light).
    pub distance: f32,
    /// The attenuation factor `att` (1 for a directional light).
    pub attenuation: f32,
}

impl Light {
    /// True when the attenuation is the identity `[1, 0, 0]` (the effect plan skips it).
    pub fn is_unattenuated(&self) -> bool {
        self.attenuation == [1.0, 0.0, 0.0]
            || matches!(
                self.kind,
                LightKind::Directional { .. } | LightKind::Area(_)
            )
    }

    /// `att = 1/(a + b·d + c·d²)`.
    #[inline]
    pub fn attenuation_at(&self, d: f32) -> f32 {
        let [a, b, c] = self.attenuation;
        1.0 / (a + d * (b + c * d))
    }

    /// The light as seen from `p`, or `None` when it cannot light `p`: a point light at `p`
    /// itself (no direction) or an attenuation that is not a finite positive number there
    /// (e.g. `[0, 0, 1]` at d → 0). `None` for an area light, which has no one direction
    /// (it is sampled, `crate::area`).
    #[inline]
    pub fn incidence(&self, p: Vec3A) -> Option<Incidence> {
        match self.kind {
            LightKind::Area(_) => None,
            LightKind::Directional { direction } => Some(Incidence {
                l: -direction,
                distance: f32::INFINITY,
                attenuation: 1.0,
            }),
            LightKind::Point { position } => {
                let to = position - p;
                let distance = to.length();
                if !positive_finite(distance) {
                    return None;
                }
                // Unit to within 2 ulps; normalising again would cost a second square root
                // and division per shaded point for nothing.
                let l = to / distance;
                let attenuation = if self.attenuation == [1.0, 0.0, 0.0] {
                    1.0
                } else {
                    self.attenuation_at(distance)
                };
                non_negative_finite(attenuation).then_some(Incidence {
                    l,
                    distance,
                    attenuation,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(att: [f32; 3]) -> Light {
        Light {
            kind: LightKind::Point {
                position: Vec3A::new(0.0, 4.0, 0.0),
            },
            ambient: Rgb::ZERO,
            diffuse: Rgb::ONE,
            specular: Rgb::ONE,
            attenuation: att,
            cast_shadows: true,
        }
    }

    #[test]
    fn attenuation_is_the_quadratic_form() {
        let l = point([1.0, 0.5, 0.25]);
        let inc = l.incidence(Vec3A::ZERO).unwrap();
        assert_eq!(inc.distance, 4.0);
        assert_eq!(inc.l, Vec3A::Y);
        // 1/(1 + 0.5·4 + 0.25·16) = 1/7
        assert!(
            (inc.attenuation - 1.0 / 7.0).abs() < 1e-7,
            "{}",
            inc.attenuation
        );
        assert_eq!(
            point([1.0, 0.0, 0.0])
                .incidence(Vec3A::ZERO)
                .unwrap()
                .attenuation,
            1.0
        );
    }

    #[test]
    fn degenerate_positions_light_nothing() {
        let l = point([0.0, 0.0, 1.0]);
        assert!(
            l.incidence(Vec3A::new(0.0, 4.0, 0.0)).is_none(),
            "light at the point"
        );
        // At d = 1e-20, c·d² = 1e-40 and 1/(c·d²) overflows f32: no light, never infinite.
        let near = Vec3A::new(0.0, 4.0, 1e-20);
        assert_eq!(
            l.incidence(near),
            None,
            "an infinite attenuation lights nothing"
        );
        let inc = l.incidence(Vec3A::new(0.0, 4.0, 0.5)).unwrap();
        assert_eq!(inc.attenuation, 4.0, "1/(c·d²) at d = 0.5");
    }

    #[test]
    fn directional_light_points_against_its_travel() {
        let l = Light {
            kind: LightKind::Directional {
                direction: -Vec3A::Y,
            },
            ..point([1.0, 0.0, 0.0])
        };
        let inc = l.incidence(Vec3A::new(100.0, 3.0, -7.0)).unwrap();
        assert_eq!(
            (inc.l, inc.distance, inc.attenuation),
            (Vec3A::Y, f32::INFINITY, 1.0)
        );
    }
}
