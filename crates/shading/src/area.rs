//! Area lights' shapes: a sphere emitting outward and a one-sided parallelogram ("quad")
//! emitting toward `edge_u × edge_v`, each with constant radiance. From a shading point they
//! are sampled by solid angle (the sphere: uniform in the cone it subtends, pbrt-v4
//! `Sphere::Sample(ctx, u)`) or by area (the quad), each sample with its density per unit
//! solid angle, and a ray can hit them (they are visible to camera and secondary rays).

use crate::warp::Frame;
use illum_math::{Ray, Vec3A};
use std::f32::consts::TAU;

/// The emitting surface of an area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaShape {
    /// Emits from its outside; a point inside or on it receives nothing.
    Sphere { center: Vec3A, radius: f32 },
    /// The parallelogram `corner + a·edge_u + b·edge_v`, `a, b ∈ [0, 1]`, emitting toward
    /// `normal = (edge_u × edge_v)/area`; its back side is black.
    Quad {
        corner: Vec3A,
        edge_u: Vec3A,
        edge_v: Vec3A,
        normal: Vec3A,
        area: f32,
    },
}

/// An area light: its shape and its own number of light samples per shading point (`None`:
/// the render's `light_samples`). Its radiance is the light's `diffuse` (= `specular`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    pub shape: AreaShape,
    pub samples: Option<u32>,
}

/// A direction toward a point on the light, with its density per unit solid angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaSample {
    /// Unit direction from the shading point toward `point`.
    pub l: Vec3A,
    /// The sampled point on the light's emitting side.
    pub point: Vec3A,
    /// Density of `l` per unit solid angle.
    pub pdf: f32,
}

/// Where a ray meets an area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterHit {
    pub t: f32,
    /// The ray arrived on the emitting side (the sphere's outside, the quad's front).
    pub front: bool,
}

impl AreaShape {
    /// A sphere light; `None` unless the radius is finite and positive.
    pub fn sphere(center: Vec3A, radius: f32) -> Option<AreaShape> {
        (radius > 0.0 && radius.is_finite() && center.is_finite())
            .then_some(AreaShape::Sphere { center, radius })
    }

    /// A quad light; `None` when the edges span no area (zero or parallel) or are not finite.
    pub fn quad(corner: Vec3A, edge_u: Vec3A, edge_v: Vec3A) -> Option<AreaShape> {
        let w = edge_u.cross(edge_v);
        let area = w.length();
        if !(area > 0.0 && area.is_finite() && corner.is_finite()) {
            return None;
        }
        // Relative to the edges' lengths: nearly parallel edges are a sliver, not a quad.
        if area <= 1e-6 * edge_u.length() * edge_v.length() {
            return None;
        }
        Some(AreaShape::Quad {
            corner,
            edge_u,
            edge_v,
            normal: w / area,
            area,
        })
    }

    /// A direction from `p` toward the light for the numbers `u` in [0, 1)², or `None` when
    /// the light cannot reach `p` (inside the sphere, behind the quad's plane).
    #[inline]
    pub fn sample(&self, p: Vec3A, u: [f32; 2]) -> Option<AreaSample> {
        match *self {
            AreaShape::Sphere { center, radius } => {
                let to = center - p;
                let dc2 = to.length_squared();
                let r2 = radius * radius;
                if !(dc2 > r2) {
                    return None;
                }
                let dc = dc2.sqrt();
                let sin2_max = r2 / dc2;
                // 1 − cos θmax without cancellation, so a small light keeps its cone.
                let one_minus_cos_max = sin2_max / (1.0 + (1.0 - sin2_max).sqrt());
                let s = u[0] * one_minus_cos_max;
                let cos = 1.0 - s;
                let sin2 = s * (2.0 - s);
                let (sin_phi, cos_phi) = (TAU * u[1]).sin_cos();
                let sin = sin2.sqrt();
                let l =
                    Frame::about(to / dc).to_world(Vec3A::new(sin * cos_phi, sin * sin_phi, cos));
                // The near intersection of the ray p + t·l with the sphere.
                let t = dc * (cos - (sin2_max - sin2).max(0.0).sqrt());
                Some(AreaSample {
                    l,
                    point: p + l * t,
                    pdf: 1.0 / (TAU * one_minus_cos_max),
                })
            }
            AreaShape::Quad {
                corner,
                edge_u,
                edge_v,
                normal,
                area,
            } => {
                let point = corner + edge_u * u[0] + edge_v * u[1];
                let to = point - p;
                let d2 = to.length_squared();
                let d = d2.sqrt();
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                let l = to / d;
                let cos_light = -l.dot(normal);
                if !(cos_light > 0.0) {
                    return None;
                }
                // Area density 1/A carried to solid angle by d²/cos (pbrt-v4 §6.5.1).
                Some(AreaSample {
                    l,
                    point,
                    pdf: d2 / (area * cos_light),
                })
            }
        }
    }

    /// The density per unit solid angle with which [`AreaShape::sample`] from `p` returns the
    /// direction `dir` of a ray from `p` that hit the light's front at distance `t`.
    #[inline]
    pub fn pdf_hit(&self, p: Vec3A, dir: Vec3A, t: f32) -> f32 {
        match *self {
            AreaShape::Sphere { center, radius } => {
                let dc2 = (center - p).length_squared();
                let r2 = radius * radius;
                if !(dc2 > r2) {
                    return 0.0;
                }
                let sin2_max = r2 / dc2;
                1.0 / (TAU * (sin2_max / (1.0 + (1.0 - sin2_max).sqrt())))
            }
            AreaShape::Quad { normal, area, .. } => {
                let cos_light = -dir.dot(normal);
                if cos_light > 0.0 {
                    t * t / (area * cos_light)
                } else {
                    0.0
                }
            }
        }
    }

    /// The nearest hit of `ray` with the light in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<EmitterHit> {
        match *self {
            AreaShape::Sphere { center, radius } => {
                let f = ray.origin - center;
                let b = ray.dir.dot(f);
                // The discriminant as (r − |f⊥|)(r + |f⊥|), f⊥ the part of f across the ray:
                // no cancellation of b² against |f|² − r² (pbrt-v4 §6.8.4).
                let perp = (f - b * ray.dir).length();
                let disc = (radius - perp) * (radius + perp);
                if !(disc >= 0.0) {
                    return None;
                }
                let sq = disc.sqrt();
                let c = f.length_squared() - radius * radius;
                let q = if b > 0.0 { -b - sq } else { -b + sq };
                let (mut t0, mut t1) = (q, if q != 0.0 { c / q } else { q });
                if t0 > t1 {
                    std::mem::swap(&mut t0, &mut t1);
                }
                // Outside (c > 0) the near root enters: the emitting side.
                let (t, front) = if t0 > 0.0 {
                    (t0, c > 0.0)
                } else if t1 > 0.0 {
                    (t1, false)
                } else {
                    return None;
                };
                (t < t_max).then_some(EmitterHit { t, front })
            }
            AreaShape::Quad {
                corner,
                edge_u,
                edge_v,
                normal,
                area,
            } => {
                let denom = ray.dir.dot(normal);
                if denom == 0.0 {
                    return None;
                }
                let t = (corner - ray.origin).dot(normal) / denom;
                if !(t > 0.0 && t < t_max) {
                    return None;
                }
                let rel = ray.origin + ray.dir * t - corner;
                // rel = a·edge_u + b·edge_v: a = n·(rel × edge_v)/A, b = n·(edge_u × rel)/A.
                let a = normal.dot(rel.cross(edge_v)) / area;
                let b = normal.dot(edge_u.cross(rel)) / area;
                ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then_some(EmitterHit {
                    t,
                    front: denom < 0.0,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn quad() -> AreaShape {
        AreaShape::quad(
            Vec3A::new(-1.0, 2.0, -0.5),
            Vec3A::X * 2.0,
            Vec3A::new(0.0, 0.0, 1.5),
        )
        .unwrap()
    }

    #[test]
    fn degenerate_shapes_are_refused() {
        assert!(AreaShape::sphere(Vec3A::ZERO, 0.0).is_none());
        assert!(AreaShape::sphere(Vec3A::ZERO, -1.0).is_none());
        assert!(AreaShape::quad(Vec3A::ZERO, Vec3A::X, Vec3A::X * 3.0).is_none());
        assert!(AreaShape::quad(Vec3A::ZERO, Vec3A::ZERO, Vec3A::Y).is_none());
        let AreaShape::Quad { normal, area, .. } = quad() else {
            unreachable!()
        };
        // (2, 0, 0) × (0, 0, 1.5) = (0, −3, 0): it emits downward from y = 2.
        assert_eq!((normal, area), (-Vec3A::Y, 3.0));
    }

    /// The sphere sampled from outside: every sample lies on the sphere, inside the cone, with
    /// the cone's density 1/(2π(1 − cos θmax)); the density integrates to 1 over the cone.
    #[test]
    fn sphere_samples_lie_on_the_sphere_with_the_cone_density() {
        let center = Vec3A::new(0.3, 4.0, -0.2);
        let s = AreaShape::sphere(center, 1.0).unwrap();
        let p = Vec3A::ZERO;
        let d = f64::from((center - p).length());
        let omc = 1.0 - (1.0 - 1.0 / (d * d)).sqrt();
        for i in 0..64 {
            for j in 0..8 {
                let u = [(i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 8.0];
                let x = s.sample(p, u).unwrap();
                assert!(
                    ((x.point - center).length() - 1.0).abs() < 1e-5,
                    "on the sphere"
                );
                assert!(((x.point - p).normalize() - x.l).length() < 1e-5);
                let want = 1.0 / (2.0 * PI * omc);
                assert!(
                    (f64::from(x.pdf) / want - 1.0).abs() < 1e-5,
                    "{} vs {want}",
                    x.pdf
                );
                let hit = s
                    .intersect(&Ray::new(p, x.l).unwrap(), f32::INFINITY)
                    .unwrap();
                assert!(hit.front, "a sample is on the emitting side");
                assert!((hit.t - (x.point - p).length()).abs() < 1e-4);
                assert_eq!(s.pdf_hit(p, x.l, hit.t), x.pdf);
            }
        }
        assert!(s.sample(center, [0.5, 0.5]).is_none(), "inside: no light");
    }

    /// Lambert's rectangle: the irradiance form factor of the quad at a point equals the
    /// polygon formula `1/(2π) Σ γ_i (n·(v_i × v_{i+1})/|v_i × v_{i+1}|)` (Lambert 1760),
    /// and the area-sampled estimate of ∫cos dω/π matches it.
    #[test]
    fn quad_sampling_estimates_the_polygon_form_factor() {
        let q = quad();
        let AreaShape::Quad {
            corner,
            edge_u,
            edge_v,
            ..
        } = q
        else {
            unreachable!()
        };
        let n = Vec3A::Y;
        for p in [Vec3A::ZERO, Vec3A::new(1.5, 0.5, 0.2)] {
            let corners = [
                corner,
                corner + edge_u,
                corner + edge_u + edge_v,
                corner + edge_v,
            ];
            let mut ff = 0.0f64;
            for k in 0..4 {
                let a = (corners[k] - p).as_dvec3().normalize();
                let b = (corners[(k + 1) % 4] - p).as_dvec3().normalize();
                let c = a.cross(b);
                let gamma = a.dot(b).clamp(-1.0, 1.0).acos();
                ff += gamma * n.as_dvec3().dot(c / c.length());
            }
            let ff = (ff / (2.0 * PI)).abs();
            let m = 256;
            let mut est = 0.0f64;
            for i in 0..m {
                for j in 0..m {
                    let u = [(i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32];
                    let s = q.sample(p, u).unwrap();
                    est += f64::from(s.l.dot(n).max(0.0) / s.pdf) / PI;
                }
            }
            let est = est / f64::from(m * m);
            println!("quad form factor at {p}: polygon {ff:.6}, sampled {est:.6}");
            assert!((est / ff - 1.0).abs() < 1e-3, "{est} vs {ff}");
        }
    }

    #[test]
    fn quad_is_one_sided_and_bounded() {
        let q = quad();
        let down = Ray::new(Vec3A::new(0.0, 5.0, 0.0), -Vec3A::Y).unwrap();
        let h = q.intersect(&down, f32::INFINITY).unwrap();
        assert_eq!((h.t, h.front), (3.0, false), "from above: the back");
        let up = Ray::new(Vec3A::ZERO, Vec3A::Y).unwrap();
        assert!(
            q.intersect(&up, f32::INFINITY).unwrap().front,
            "from below: the front"
        );
        assert!(q.intersect(&up, 1.5).is_none(), "beyond t_max");
        let off = Ray::new(Vec3A::new(1.5, 0.0, 0.0), Vec3A::Y).unwrap();
        assert!(
            q.intersect(&off, f32::INFINITY).is_none(),
            "outside the edges"
        );
        assert!(
            q.sample(Vec3A::new(0.0, 3.0, 0.0), [0.5, 0.5]).is_none(),
            "behind it"
        );
    }
}
