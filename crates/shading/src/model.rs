//! The local reflection models, per light and per RGB channel:
//!
//! `I = ka·La + att·(kd·Ld·max(l·n, 0) + ks·Ls·S)`, with the specular lobe
//! - Phong (1975): `S = max(v·r, 0)^α`, `r = 2(l·n)n − l`;
//! - Blinn-Phong (Blinn 1977): `S = max(n·h, 0)^β`, `h = (l + v)/|l + v|`;
//!
//! and `S = 0` wherever `l·n ≤ 0` (a light behind the surface has no highlight). All vectors
//! unit, `l` toward the light, `v` toward the viewer (the reverse of the incoming ray).

use crate::light::Light;
use crate::material::Material;
use illum_math::{Rgb, Vec3A};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ReflectionModel {
    Phong,
    Blinn,
}

impl ReflectionModel {
    pub fn name(self) -> &'static str {
        match self {
            ReflectionModel::Phong => "phong",
            ReflectionModel::Blinn => "blinn",
        }
    }

    /// The specular lobe S of the model for unit `n`, `l`, `v`.
    #[inline]
    pub fn specular_lobe(self, n: Vec3A, l: Vec3A, v: Vec3A, m: &Material) -> f32 {
        let l_dot_n = l.dot(n);
        if !(l_dot_n > 0.0) {
            return 0.0;
        }
        match self {
            ReflectionModel::Phong => {
                let r = 2.0 * l_dot_n * n - l;
                phong_power(v.dot(r).max(0.0), m.shininess)
            }
            ReflectionModel::Blinn => {
                // l + v → 0 (light exactly opposite the viewer) has no halfway vector: glam's
                // normalize would give NaN there (docs/robustness.md case 14). The lobe is 0.
                match (l + v).try_normalize() {
                    Some(h) => phong_power(n.dot(h).max(0.0), m.blinn_exponent),
                    None => 0.0,
                }
            }
        }
    }

    /// The attenuated, unshadowed part of one light: `kd·Ld·max(l·n,0) + ks·Ls·S` (before `att`).
    /// `kd` comes in separately because a texture may have scaled it.
    #[inline]
    pub fn direct(self, kd: Rgb, m: &Material, light: &Light, n: Vec3A, l: Vec3A, v: Vec3A) -> Rgb {
        let l_dot_n = l.dot(n);
        if !(l_dot_n > 0.0) {
            return Rgb::ZERO;
        }
        let mut out = kd * light.diffuse * l_dot_n;
        if m.specular != Rgb::ZERO {
            out += m.specular * light.specular * self.specular_lobe(n, l, v, m);
        }
        out
    }
}

/// `x^e` for `x ≥ 0`, without the `powf` call where its value is known: `pow(+0, e) = +0`
/// for every `e > 0` (C99 F.9.4.4), and half the directions about a lobe give `x = +0`. Only
/// `+0`: `pow(−0, e)` is `−0` for an odd integer `e`.
///
/// The other known value is an underflow to `+0`: away from the highlight of a sharp lobe
/// (`(v·r)^200` is below f32's smallest subnormal, 2^-149, for `v·r < 0.595`) glibc's `powf`
/// leaves its fast path to raise the underflow (`__math_uflowf`), which in a Whitted render
/// cost two thirds as much again as the `powf` calls themselves (`perf`). For a normal
/// `x = 2^k·(1 + f)` in (0, 1), `log2 x ≤ k + f/ln 2` (from `ln(1 + f) ≤ f`), so when
/// `e·(k + 1.4428·f) < −160` the exact power is below 2^-160, ten binades under the
/// smallest subnormal, and `powf`'s correctly rounded-from-double result is `+0`
/// (`phong_power_is_powf_bit_for_bit` checks both shortcuts against `powf`).
#[inline]
fn phong_power(x: f32, e: f32) -> f32 {
    let bits = x.to_bits();
    if bits == 0 && e > 0.0 {
        return 0.0;
    }
    if (0x0080_0000..0x3f80_0000).contains(&bits) {
        let k = ((bits >> 23) as i32 - 127) as f32;
        let f = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000) - 1.0;
        if e * (k + 1.4428 * f) < -160.0 {
            return 0.0;
        }
    }
    x.powf(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::LightKind;

    fn mat(alpha: f32) -> Material {
        Material::local(
            Rgb::splat(0.1),
            Rgb::new(0.8, 0.4, 0.2),
            Rgb::splat(0.5),
            alpha,
        )
    }

    fn white_light() -> Light {
        Light {
            kind: LightKind::Directional {
                direction: -Vec3A::Y,
            },
            ambient: Rgb::splat(0.2),
            diffuse: Rgb::ONE,
            specular: Rgb::ONE,
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows: true,
        }
    }

    /// The shortcut returns `powf`'s bits, signed zeros included (`pow(−0, 3) = −0`).
    #[test]
    fn phong_power_is_powf_bit_for_bit() {
        for x in [
            0.0f32,
            -0.0,
            f32::MIN_POSITIVE / 4.0,
            1e-30,
            0.5,
            0.999_999,
            1.0,
        ] {
            for e in [0.0f32, 0.5, 1.0, 2.0, 3.0, 60.0, 200.0, 1e-3] {
                assert_eq!(
                    phong_power(x, e).to_bits(),
                    x.powf(e).to_bits(),
                    "{x:e}^{e}"
                );
            }
        }
        assert_eq!((-0.0f32).powf(3.0).to_bits(), (-0.0f32).to_bits());
        // The underflow shortcut: every 997th f32 in [0, 1] against exponents about its
        // threshold (where x^e crosses 2^-160 and the subnormals) and the special ones.
        let exponents = [
            1e-3f32,
            1.0,
            2.0,
            10.0,
            60.0,
            149.0,
            150.0,
            160.0,
            199.0,
            200.0,
            201.0,
            1000.0,
            1e6,
            f32::INFINITY,
            f32::NAN,
        ];
        let mut shortcuts = 0;
        for bits in (0..=1.0f32.to_bits()).step_by(997) {
            let x = f32::from_bits(bits);
            for e in exponents {
                let p = x.powf(e);
                assert_eq!(phong_power(x, e).to_bits(), p.to_bits(), "{x:e}^{e}");
                shortcuts += usize::from(p == 0.0);
            }
        }
        assert!(
            shortcuts > 100_000,
            "the underflow cases were reached: {shortcuts}"
        );
    }

    #[test]
    fn phong_by_hand() {
        // n = +y, l at 45° in the xy plane, v at 30° on the other side.
        let n = Vec3A::Y;
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let l = Vec3A::new(s, s, 0.0);
        let v = Vec3A::new(-0.5, 3f32.sqrt() / 2.0, 0.0);
        let m = mat(10.0);
        // r = 2(l·n)n − l = (−s, s, 0); v·r = 0.5·s + (√3/2)·s = 0.9659258
        let vr: f64 = 0.5 * 0.5f64.sqrt() + 0.75f64.sqrt() * 0.5f64.sqrt();
        let expect = 0.5 * vr.powi(10);
        let got = ReflectionModel::Phong.specular_lobe(n, l, v, &m) * 0.5;
        assert!((f64::from(got) - expect).abs() < 1e-6, "{got} vs {expect}");
        let direct = ReflectionModel::Phong.direct(m.diffuse, &m, &white_light(), n, l, v);
        let diffuse = [0.8, 0.4, 0.2].map(|k| k * 0.5f64.sqrt());
        for c in 0..3 {
            assert!(
                (f64::from(direct[c]) - (diffuse[c] + expect)).abs() < 1e-6,
                "channel {c}"
            );
        }
    }

    #[test]
    fn blinn_by_hand() {
        let n = Vec3A::Y;
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let l = Vec3A::new(s, s, 0.0);
        let v = Vec3A::new(-0.5, 3f32.sqrt() / 2.0, 0.0);
        let m = mat(10.0); // β = 40
        // h bisects 45° and 120° from +x: it sits at 82.5°, so n·h = sin(82.5°).
        let expect = 82.5f64.to_radians().sin().powi(40);
        let got = ReflectionModel::Blinn.specular_lobe(n, l, v, &m);
        assert!((f64::from(got) - expect).abs() < 1e-5, "{got} vs {expect}");
    }

    #[test]
    fn light_behind_the_surface_gives_nothing() {
        let m = mat(10.0);
        let n = Vec3A::Y;
        let l = Vec3A::new(0.6, -0.8, 0.0);
        let v = Vec3A::new(-0.6, 0.8, 0.0); // the mirror direction of l would be a highlight
        for model in [ReflectionModel::Phong, ReflectionModel::Blinn] {
            assert_eq!(model.specular_lobe(n, l, v, &m), 0.0, "{model:?}: l·n < 0");
            assert_eq!(
                model.direct(m.diffuse, &m, &white_light(), n, l, v),
                Rgb::ZERO
            );
            let grazing = Vec3A::X;
            assert_eq!(
                model.direct(m.diffuse, &m, &white_light(), n, grazing, v),
                Rgb::ZERO,
                "l·n = 0"
            );
        }
    }

    #[test]
    fn halfway_vector_of_opposite_l_and_v_is_finite() {
        let m = mat(10.0);
        let l = Vec3A::new(0.0, 0.6, 0.8);
        for v in [-l, (-l + Vec3A::splat(1e-7)).normalize()] {
            let s = ReflectionModel::Blinn.specular_lobe(Vec3A::Y, l, v, &m);
            assert!(s.is_finite(), "finite lobe for l = −v");
            assert!(s.abs() < 1e-6, "and zero: {s}");
        }
    }
}
