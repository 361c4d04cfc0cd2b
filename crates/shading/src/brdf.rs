//! The BRDFs a path tracer reads a material's `kd`, `ks` and exponent as, with point and
//! directional lights of radiant intensity `π·Ld` for the diffuse lobe and `π·Ls` for the
//! specular one (so Lambert's `kd/π` under `π·Ld` gives the lecture's `kd·Ld·(n·l)`).
//!
//! - [`Brdf::Lecture`]: `f = kd/π + ks·S(l, v)/(π·(n·l))`, S the Phong or Blinn lobe of
//!   [`ReflectionModel`]: its direct term *is* the local model's diffuse + specular part. Not
//!   reciprocal and not energy-conserving, but `f·(n·l)` is bounded, which is what a
//!   unidirectional estimator needs.
//! - [`Brdf::Physical`]: Lambert plus the modified Phong lobe `ks·(α+2)/(2π)·cos^α` of
//!   Lafortune & Willems (1994), reciprocal with albedo ≤ kd + ks, or normalised Blinn-Phong
//!   `ks·(β+8)/(8π)·(n·h)^β` (Akenine-Möller et al., Real-Time Rendering §9.8: the usual
//!   approximation, a few per cent above ks at low β and not exact at grazing angles).
//!
//! Sampling picks the diffuse lobe (cosine-weighted) or the specular one (cosine-power about
//! the mirror direction for Phong, the half vector for Blinn) by the ratio of their albedos,
//! so every sample's weight `f·cos/pdf` is bounded: a constant `2·ks/(α+1)` for the lecture's
//! Phong lobe, `8·ks·(v·h)/(β+1)` for its Blinn lobe.

use crate::light::Light;
pub use crate::material::Brdf;
use crate::material::Material;
use crate::model::ReflectionModel;
use crate::warp::{self, Frame};
use illum_math::{Rgb, Vec3A};
use std::f32::consts::{FRAC_1_PI, FRAC_1_SQRT_2};

/// Rec. 709 luminance: how lobes and delta branches are weighed against each other.
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The specular lobe's albedo at normal incidence (`v = n`) per unit `ks`: what the lobe
/// reflects of a uniform environment, and the largest it reflects from any direction for the
/// Phong lobes (whose cut by the horizon only removes energy).
///
/// - lecture Phong: `∫ cos^α/π dω = 2/(α+1)`;
/// - lecture Blinn: `∫ cos^β(θ/2)/π dω = 8/(β+2)·(1 − 2^(−(β+2)/2))`;
/// - modified Phong: `(α+2)/(2π)·∫ cos^α·cos dω = 1`;
/// - normalised Blinn: `(β+8)·[2(1 − s^(β+4))/(β+4) − (1 − s^(β+2))/(β+2)]`, `s = 1/√2`.
pub fn specular_albedo(brdf: Brdf, model: ReflectionModel, m: &Material) -> f32 {
    let s = FRAC_1_SQRT_2;
    match (brdf, model) {
        (Brdf::Lecture, ReflectionModel::Phong) => 2.0 / (m.shininess + 1.0),
        (Brdf::Lecture, ReflectionModel::Blinn) => {
            let b = m.blinn_exponent;
            8.0 / (b + 2.0) * (1.0 - s.powf(b + 2.0))
        }
        (Brdf::Physical, ReflectionModel::Phong) => 1.0,
        (Brdf::Physical, ReflectionModel::Blinn) => {
            let b = m.blinn_exponent;
            (b + 8.0)
                * (2.0 * (1.0 - s.powf(b + 4.0)) / (b + 4.0) - (1.0 - s.powf(b + 2.0)) / (b + 2.0))
        }
    }
}

/// A material's albedo at normal incidence under its BRDF: `kd + ks·`[`specular_albedo`] per
/// channel (the largest factors of their textures applied to `kd` and `ks`).
pub fn albedo(model: ReflectionModel, m: &Material) -> Rgb {
    let kd = match &m.textures.diffuse {
        Some(t) => m.diffuse * t.max(),
        None => m.diffuse,
    };
    let ks = match &m.textures.specular {
        Some(t) => m.specular * t.max(),
        None => m.specular,
    };
    kd + ks * specular_albedo(m.brdf, model, m)
}

/// The most a material can reflect of the light it receives, per channel: its [`albedo`]
/// plus the delta branches, `kr + kt` (with Fresnel `kr·F + kt·(1 − F)`, at most the larger
/// of the two). Above 1 in a channel the material creates energy under the path tracer.
pub fn reflectance_bound(model: ReflectionModel, m: &Material) -> Rgb {
    let delta = if m.fresnel {
        m.reflect.max(m.transmit)
    } else {
        m.reflect + m.transmit
    };
    albedo(model, m) + delta
}

/// One sampled direction and its weight `f·cos/pdf` (the pdf including the lobe choice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scatter {
    pub dir: Vec3A,
    pub weight: Rgb,
}

/// A material's diffuse and specular lobes at one surface point, ready to evaluate and sample.
/// All vectors unit: `n` the shading normal on the viewer's side, `v` toward the viewer, `l`
/// toward the light (or the next vertex).
#[derive(Clone, Copy, Debug)]
pub struct Lobes<'a> {
    m: &'a Material,
    /// kd at the point (its texture applied).
    kd: Rgb,
    model: ReflectionModel,
    /// The lobes' albedo luminances (the specular one at normal incidence).
    w_diffuse: f32,
    w_specular: f32,
    /// Probability of sampling the diffuse lobe (the specular one otherwise).
    p_diffuse: f32,
}

impl<'a> Lobes<'a> {
    pub fn new(m: &'a Material, kd: Rgb, model: ReflectionModel) -> Lobes<'a> {
        let w_diffuse = luminance(kd).max(0.0);
        let w_specular = if m.specular == Rgb::ZERO {
            0.0
        } else {
            (luminance(m.specular) * specular_albedo(m.brdf, model, m)).max(0.0)
        };
        let total = w_diffuse + w_specular;
        // Without a specular lobe the quotient is exactly 1: no division for it.
        let p_diffuse = if !(total > 0.0) {
            0.0
        } else if w_specular == 0.0 {
            1.0
        } else {
            w_diffuse / total
        };
        Lobes {
            m,
            kd,
            model,
            w_diffuse,
            w_specular,
            p_diffuse,
        }
    }

    /// Neither lobe reflects anything (`kd = ks = 0`).
    #[inline]
    pub fn is_black(&self) -> bool {
        self.kd == Rgb::ZERO && self.m.specular == Rgb::ZERO
    }

    /// The sum of the lobes' albedo luminances: how a path weighs them against delta lobes.
    #[inline]
    pub fn weight(&self) -> f32 {
        self.w_diffuse + self.w_specular
    }

    /// `π·f_s·(n·l)/ks`: the specular lobe times the cosine, in the lecture's units (S itself
    /// for the lecture BRDF). 0 when `l·n ≤ 0`.
    #[inline]
    fn specular_cos(&self, n: Vec3A, l: Vec3A, v: Vec3A) -> f32 {
        let s = self.model.specular_lobe(n, l, v, self.m);
        match (self.m.brdf, self.model) {
            (Brdf::Lecture, _) => s,
            (Brdf::Physical, ReflectionModel::Phong) => {
                0.5 * (self.m.shininess + 2.0) * s * l.dot(n)
            }
            (Brdf::Physical, ReflectionModel::Blinn) => {
                0.125 * (self.m.blinn_exponent + 8.0) * s * l.dot(n)
            }
        }
    }

    /// The unshadowed, unattenuated light `light` reflects toward `v`: `π·f·(n·l)` with `Ld`
    /// for the diffuse lobe and `Ls` for the specular one. For the lecture BRDF this is
    /// [`ReflectionModel::direct`] itself, so a path's first bounce is the local model bit
    /// for bit.
    #[inline]
    pub fn direct(&self, light: &Light, n: Vec3A, l: Vec3A, v: Vec3A) -> Rgb {
        match self.m.brdf {
            Brdf::Lecture => self.model.direct(self.kd, self.m, light, n, l, v),
            Brdf::Physical => {
                let l_dot_n = l.dot(n);
                if !(l_dot_n > 0.0) {
                    return Rgb::ZERO;
                }
                let mut out = self.kd * light.diffuse * l_dot_n;
                if self.m.specular != Rgb::ZERO {
                    out += self.m.specular * light.specular * self.specular_cos(n, l, v);
                }
                out
            }
        }
    }

    /// `f(l, v)·(n·l)`: what unit radiance arriving from `l` contributes toward `v`.
    #[inline]
    pub fn f_cos(&self, n: Vec3A, l: Vec3A, v: Vec3A) -> Rgb {
        (self.diffuse_f_cos(n, l) + self.specular_f_cos(n, l, v)) * FRAC_1_PI
    }

    /// π times the diffuse lobe's `f·cos`.
    #[inline]
    fn diffuse_f_cos(&self, n: Vec3A, l: Vec3A) -> Rgb {
        self.kd * l.dot(n).max(0.0)
    }

    /// π times the specular lobe's `f·cos`.
    #[inline]
    fn specular_f_cos(&self, n: Vec3A, l: Vec3A, v: Vec3A) -> Rgb {
        if self.m.specular == Rgb::ZERO {
            Rgb::ZERO
        } else {
            self.m.specular * self.specular_cos(n, l, v)
        }
    }

    /// Density of the specular lobe's sampling at `l`.
    fn specular_pdf(&self, n: Vec3A, l: Vec3A, v: Vec3A) -> f32 {
        match self.model {
            ReflectionModel::Phong => {
                let r = 2.0 * v.dot(n) * n - v;
                warp::cosine_power_pdf(l.dot(r), self.m.shininess)
            }
            ReflectionModel::Blinn => {
                let Some(h) = (l + v).try_normalize() else {
                    return 0.0;
                };
                let v_dot_h = v.dot(h);
                if !(v_dot_h > 0.0) {
                    return 0.0;
                }
                warp::cosine_power_pdf(h.dot(n), self.m.blinn_exponent) / (4.0 * v_dot_h)
            }
        }
    }

    /// Density per unit solid angle with which [`Lobes::sample`] returns `l` (the mixture of
    /// the two lobes by their choice probabilities).
    pub fn pdf(&self, n: Vec3A, l: Vec3A, v: Vec3A) -> f32 {
        if !(v.dot(n) > 0.0) || !(l.dot(n) > 0.0) || self.is_black() {
            return 0.0;
        }
        let p_s = 1.0 - self.p_diffuse;
        let mut pdf = self.p_diffuse * warp::cosine_hemisphere_pdf(l.dot(n));
        if p_s > 0.0 {
            pdf += p_s * self.specular_pdf(n, l, v);
        }
        pdf
    }

    /// Samples a direction from the lobes: `u[0]` chooses the lobe, `u[1..]` the direction.
    /// `None` where the sample carries nothing: the viewer below the surface, a direction
    /// below it (a zero sample, not redrawn, so the estimate stays unbiased), or black lobes.
    #[inline]
    pub fn sample(&self, n: Vec3A, v: Vec3A, u: [f32; 3]) -> Option<Scatter> {
        let v_dot_n = v.dot(n);
        if !(v_dot_n > 0.0) || self.is_black() {
            return None;
        }
        if u[0] < self.p_diffuse {
            let dir = Frame::about(n).to_world(warp::cosine_hemisphere(u[1], u[2]));
            if !(dir.dot(n) > 0.0) {
                return None;
            }
            // kd/π·cos over cos/π; the division by a probability of exactly 1 (no specular
            // lobe) is skipped, `kd / 1` being `kd`.
            let weight = if self.p_diffuse == 1.0 {
                self.kd
            } else {
                self.kd / self.p_diffuse
            };
            return Some(Scatter { dir, weight });
        }
        let p_s = 1.0 - self.p_diffuse;
        let ks = self.m.specular;
        let (dir, weight) = match self.model {
            ReflectionModel::Phong => {
                // Cosine-power about the mirror direction: f_s·cos/pdf is the constant
                // 2ks/(α+1) for the lecture lobe, ks(α+2)/(α+1)·(n·l) for the modified one.
                let alpha = self.m.shininess;
                let r = 2.0 * v_dot_n * n - v;
                let dir = Frame::about(r).to_world(warp::cosine_power(u[1], u[2], alpha));
                let cos = dir.dot(n);
                if !(cos > 0.0) {
                    return None;
                }
                let w = match self.m.brdf {
                    Brdf::Lecture => 2.0 / (alpha + 1.0),
                    Brdf::Physical => (alpha + 2.0) / (alpha + 1.0) * cos,
                };
                (dir, ks * w)
            }
            ReflectionModel::Blinn => {
                // The half vector with density (β+1)/(2π)·(n·h)^β; l's density is that over
                // 4(v·h), so f_s·cos/pdf = 8ks(v·h)/(β+1) for the lecture lobe.
                let beta = self.m.blinn_exponent;
                let h = Frame::about(n).to_world(warp::cosine_power(u[1], u[2], beta));
                let v_dot_h = v.dot(h);
                if !(v_dot_h > 0.0) {
                    return None;
                }
                let dir = 2.0 * v_dot_h * h - v;
                let cos = dir.dot(n);
                if !(cos > 0.0) {
                    return None;
                }
                let w = match self.m.brdf {
                    Brdf::Lecture => 8.0 * v_dot_h / (beta + 1.0),
                    Brdf::Physical => (beta + 8.0) * cos * v_dot_h / (beta + 1.0),
                };
                (dir, ks * w)
            }
        };
        Some(Scatter {
            dir,
            weight: weight / p_s,
        })
    }
}

#[cfg(test)]
mod tests;
