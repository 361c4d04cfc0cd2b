//! Robust ray spawning: secondary rays leave their surface by an offset derived from the hit
//! point's floating-point error bound, never by a fixed epsilon.
//!
//! Method: pbrt-v4 `OffsetRayOrigin` (ray.h): offset the origin along the geometric normal by
//! `|n|·p_error` (the error box projected on the normal), on the side the ray travels, then round
//! each component away from `p` so that the offset survives the addition. A fixed `1e-4` offset
//! re-hits the surface in 33–50 % of rays at |p| = 1e4 (docs/robustness.md, calibration B); this
//! does not.

use crate::float::positive_finite;
use crate::ray::Ray;
use glam::Vec3A;

/// Shadow rays stop this fraction short of the light (pbrt-v4 `ShadowEpsilon`, util/math.h),
/// so a light lying on a surface is not blocked by that surface.
pub const SHADOW_EPSILON: f32 = 1e-4;

/// The smallest offset ever applied, in world units. Near the origin the error bound goes to
/// zero and an ulp step would create subnormal offsets (docs/robustness.md case 18, Psychopath's
/// note); Wächter & Binder (Ray Tracing Gems ch. 6) use `n/65536` there. We use the same
/// absolute floor everywhere: it is far below any feature size illum is meant for.
pub const MIN_SPAWN_OFFSET: f32 = 1.0 / 65536.0;

/// Moves `p` off its surface along the unit geometric normal `n_geom`, to the side of `w`.
#[inline]
pub fn offset_ray_origin(p: Vec3A, p_error: Vec3A, n_geom: Vec3A, w: Vec3A) -> Vec3A {
    let d = n_geom.abs().dot(p_error).max(MIN_SPAWN_OFFSET);
    let offset = if w.dot(n_geom) < 0.0 {
        -(n_geom * d)
    } else {
        n_geom * d
    };
    // Round each component away from p so the offset survives the addition: one ulp step,
    // the one the offset's sign asks for (pbrt-v4's loop).
    away(p + offset, offset)
}

/// Each component of `v` one ulp toward +∞ where `o`'s is positive
/// ([`crate::float::next_float_up`]), toward −∞ where it is negative
/// ([`crate::float::next_float_down`]), unchanged where it is zero.
#[inline]
fn away(v: Vec3A, o: Vec3A) -> Vec3A {
    Vec3A::new(step(v.x, o.x), step(v.y, o.y), step(v.z, o.z))
}

/// [`away`] of one component, written as selects on the bits rather than branches (the sign of
/// an offset component follows the surface's normal, which no predictor guesses): a step up
/// adds one to the bits of `v + 0` (−0 made +0) where that is not negative and subtracts one
/// where it is, a step down is the negated step up of `−v`, and a non-finite `v` stays. The
/// same bits as `away_branching` (`tests::selects_equal_branches`).
#[inline(always)]
fn step(v: f32, o: f32) -> f32 {
    let up_bits = |v: f32| {
        let b = (v + 0.0).to_bits();
        if v >= 0.0 {
            b.wrapping_add(1)
        } else {
            b.wrapping_sub(1)
        }
    };
    let (up, down) = (up_bits(v), up_bits(-v) ^ 0x8000_0000);
    let bits = v.to_bits();
    let moved = if o > 0.0 {
        up
    } else if o < 0.0 {
        down
    } else {
        bits
    };
    f32::from_bits(if v.is_finite() { moved } else { bits })
}

/// A ray leaving the surface at `p` in direction `dir`.
#[inline]
pub fn spawn_ray(p: Vec3A, p_error: Vec3A, n_geom: Vec3A, dir: Vec3A) -> Option<Ray> {
    Ray::new(offset_ray_origin(p, p_error, n_geom, dir), dir)
}

/// A ray from the surface at `p` toward the point `target`, with the `t_max` that stops it
/// [`SHADOW_EPSILON`] short of the target. `None` if the target is (numerically) at the origin.
#[inline]
pub fn spawn_ray_to(p: Vec3A, p_error: Vec3A, n_geom: Vec3A, target: Vec3A) -> Option<(Ray, f32)> {
    let origin = offset_ray_origin(p, p_error, n_geom, target - p);
    let (ray, dist) = Ray::toward(origin, target - origin)?;
    if !positive_finite(dist) {
        return None;
    }
    Some((ray, dist * (1.0 - SHADOW_EPSILON)))
}

/// [`away`] by `next_float_up` and `next_float_down`: the definition.
#[cfg(test)]
fn away_branching(v: Vec3A, o: Vec3A) -> Vec3A {
    use crate::float::{next_float_down, next_float_up};
    let step = |v: f32, o: f32| {
        if o > 0.0 {
            next_float_up(v)
        } else if o < 0.0 {
            next_float_down(v)
        } else {
            v
        }
    };
    Vec3A::new(step(v.x, o.x), step(v.y, o.y), step(v.z, o.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selects_equal_branches() {
        let special = crate::float::EDGE_VALUES;
        let offsets = [1.0f32, -1.0, 0.0, -0.0, 1e-30, -f32::MAX, f32::NAN];
        let mut rng = crate::xorshift::XorShift64::new(0x853c_49e6_748f_ea9b);
        let mut values: Vec<f32> = special.to_vec();
        values.extend((0..20_000).map(|_| f32::from_bits(rng.next_u64() as u32)));
        for (i, &v) in values.iter().enumerate() {
            for (j, &o) in offsets.iter().enumerate() {
                let vs = Vec3A::new(v, values[(i + 1) % values.len()], -v);
                let os = Vec3A::new(o, offsets[(j + 1) % offsets.len()], -o);
                let (got, want) = (away(vs, os), away_branching(vs, os));
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    want.to_array().map(f32::to_bits),
                    "v {vs:?}, o {os:?}"
                );
            }
        }
    }

    #[test]
    fn offset_is_on_the_side_of_travel_and_survives_rounding() {
        let n = Vec3A::Y;
        for scale in [1.0f32, 1e2, 1e4, 1e6] {
            let p = Vec3A::new(scale, 0.0, -scale);
            let err = Vec3A::splat(crate::float::gamma(5)) * p.abs();
            let up = offset_ray_origin(p, err, n, Vec3A::new(0.3, 1.0, 0.0));
            let down = offset_ray_origin(p, err, n, Vec3A::new(0.3, -1.0, 0.0));
            assert!(up.y > p.y, "offset up at |p| = {scale}");
            assert!(down.y < p.y, "offset down at |p| = {scale}");
            assert_eq!(up.x, p.x, "no tangential offset for an axis normal");
        }
    }

    #[test]
    fn exact_zero_moves_by_a_normal_sized_step_not_a_subnormal() {
        let o = offset_ray_origin(Vec3A::ZERO, Vec3A::ZERO, Vec3A::Y, Vec3A::Y);
        assert!(o.y >= MIN_SPAWN_OFFSET, "offset {o} is at least the floor");
        assert!(o.y.is_normal(), "never a subnormal step");
    }

    #[test]
    fn shadow_ray_stops_short_of_the_light() {
        let target = Vec3A::new(0.0, 10.0, 0.0);
        let (ray, t_max) = spawn_ray_to(Vec3A::ZERO, Vec3A::ZERO, Vec3A::Y, target).unwrap();
        let reach = ray.at(t_max);
        assert!(reach.y < target.y && reach.y > target.y * (1.0 - 2.0 * SHADOW_EPSILON));
        assert!(spawn_ray_to(Vec3A::ZERO, Vec3A::ZERO, Vec3A::Y, Vec3A::ZERO).is_some());
    }
}
