//! Warps from the unit square to directions, each with its density (per unit solid angle), and
//! the orthonormal frame that carries a direction drawn about +z to one drawn about any axis.
//! The formulas are pbrt-v4's (sampling.h: `SampleCosineHemisphere`, `SampleUniformSphere`)
//! and the cosine-power lobe of Lafortune & Willems (1994) / Walter's Phong sampling note.

use illum_math::Vec3A;
use std::f32::consts::{FRAC_1_PI, PI, TAU};

/// A right-handed orthonormal basis `(t, b, n)` about the unit vector `n`, without a branch
/// on a "least aligned axis" (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub t: Vec3A,
    pub b: Vec3A,
    pub n: Vec3A,
}

impl Frame {
    #[inline]
    pub fn about(n: Vec3A) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        Frame {
            t: Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
            b: Vec3A::new(b, sign + n.y * n.y * a, -n.y),
            n,
        }
    }

    /// The world direction of the local direction `(x, y, z)` (z along `n`).
    #[inline]
    pub fn to_world(&self, local: Vec3A) -> Vec3A {
        self.t * local.x + self.b * local.y + self.n * local.z
    }
}

/// `(cos φ, sin φ)` of `φ = 2π·u`.
#[inline]
fn unit_circle(u: f32) -> (f32, f32) {
    let (s, c) = (TAU * u).sin_cos();
    (c, s)
}

/// A direction about +z with density `cos θ / π` (Malley's method: a uniform point on the
/// unit disk lifted to the hemisphere).
#[inline]
pub fn cosine_hemisphere(u1: f32, u2: f32) -> Vec3A {
    let r = u1.sqrt();
    let (c, s) = unit_circle(u2);
    Vec3A::new(r * c, r * s, (1.0 - u1).max(0.0).sqrt())
}

/// Density of [`cosine_hemisphere`] at a direction of `cos θ = cos_theta` about +z.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// A direction uniform on the unit sphere, density `1/(4π)`.
#[inline]
pub fn uniform_sphere(u1: f32, u2: f32) -> Vec3A {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (c, s) = unit_circle(u2);
    Vec3A::new(r * c, r * s, z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// A direction about +z with density `(e + 1)/(2π)·cos^e θ` on the hemisphere: `cos θ =
/// u1^(1/(e+1))`, the inverse of its cumulative distribution in `cos θ`.
#[inline]
pub fn cosine_power(u1: f32, u2: f32, exponent: f32) -> Vec3A {
    let cos_theta = u1.powf(1.0 / (exponent + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (c, s) = unit_circle(u2);
    Vec3A::new(sin_theta * c, sin_theta * s, cos_theta)
}

/// Density of [`cosine_power`] at `cos θ = cos_theta` (0 below the horizon).
#[inline]
pub fn cosine_power_pdf(cos_theta: f32, exponent: f32) -> f32 {
    if cos_theta > 0.0 {
        (exponent + 1.0) * (0.5 * FRAC_1_PI) * cos_theta.powf(exponent)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A midpoint rule over the sphere in (cos θ, φ), which has constant Jacobian.
    pub(crate) fn integrate_sphere(n: usize, mut f: impl FnMut(Vec3A) -> f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            let z = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..2 * n {
                let phi = std::f64::consts::TAU * (j as f64 + 0.5) / (2 * n) as f64;
                let w = Vec3A::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                sum += f(w);
            }
        }
        sum * 4.0 * std::f64::consts::PI / (2 * n * n) as f64
    }

    #[test]
    fn frames_are_orthonormal_and_right_handed() {
        for n in [
            Vec3A::Z,
            -Vec3A::Z,
            Vec3A::X,
            Vec3A::new(0.3, -0.4, 0.866_025_4).normalize(),
            Vec3A::new(1e-8, 0.0, -1.0).normalize(),
        ] {
            let f = Frame::about(n);
            for (a, b) in [(f.t, f.b), (f.b, f.n), (f.n, f.t)] {
                assert!(a.dot(b).abs() < 1e-6, "orthogonal about {n}");
            }
            for v in [f.t, f.b] {
                assert!((v.length() - 1.0).abs() < 1e-6);
            }
            assert!((f.t.cross(f.b) - n).length() < 1e-5, "t × b = n about {n}");
            assert!((f.to_world(Vec3A::Z) - n).length() < 1e-7);
        }
    }

    #[test]
    fn densities_integrate_to_one() {
        let n = 800;
        let cos = integrate_sphere(n, |w| f64::from(cosine_hemisphere_pdf(w.z)));
        assert!((cos - 1.0).abs() < 1e-4, "cosine hemisphere: {cos}");
        for e in [0.0, 1.0, 10.0, 30.0] {
            let p = integrate_sphere(n, |w| f64::from(cosine_power_pdf(w.z, e)));
            assert!((p - 1.0).abs() < 2e-3, "cosine power {e}: {p}");
        }
        let s = integrate_sphere(n, |_| f64::from(UNIFORM_SPHERE_PDF));
        assert!((s - 1.0).abs() < 1e-6, "uniform sphere: {s}");
    }

    /// The warps' mean of `cos θ` matches their densities' closed forms: E[cos θ] = 2/3 for
    /// the cosine hemisphere, (e+1)/(e+2) for the cosine-power lobe, 0 for the sphere.
    #[test]
    fn warped_moments_match_the_densities() {
        let m = 256;
        let grid = |mut f: Box<dyn FnMut(f32, f32) -> Vec3A>| {
            let mut sum = 0.0f64;
            for i in 0..m {
                for j in 0..m {
                    let u1 = (i as f32 + 0.5) / m as f32;
                    let u2 = (j as f32 + 0.5) / m as f32;
                    let w = f(u1, u2);
                    assert!((w.length() - 1.0).abs() < 1e-5, "unit direction");
                    sum += f64::from(w.z);
                }
            }
            sum / (m * m) as f64
        };
        let c = grid(Box::new(cosine_hemisphere));
        assert!(
            (c - 2.0 / 3.0).abs() < 1e-4,
            "cosine hemisphere E[cos] = {c}"
        );
        for e in [1.0f32, 20.0] {
            let p = grid(Box::new(move |a, b| cosine_power(a, b, e)));
            let want = f64::from(e + 1.0) / f64::from(e + 2.0);
            assert!((p - want).abs() < 1e-4, "cosine power {e}: {p} vs {want}");
        }
        let s = grid(Box::new(uniform_sphere));
        assert!(s.abs() < 1e-4, "uniform sphere E[z] = {s}");
    }
}
