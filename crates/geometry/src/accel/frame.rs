//! The ray as the BVH sees it: built so that obvhs's traversal never culls a box the ray's
//! primitive test would hit (docs/obvhs.md pitfalls 1, 2 and 4; docs/robustness.md case 6).
//!
//! obvhs's node tests work in f32 on `(box − origin)·inv_direction`, with three traps:
//! - `Ray::new` clamps `1/d` to ±8.4e6 for `|d| ≤ 1.19e-7`, so grazing rays get slab times
//!   that are wrong by up to 12× and miss (90–97 % of them over a flat floor). We fill
//!   `inv_direction` ourselves with the true `1/d`, capped only where `|d|` is so small
//!   (≲ 1e-30 for a unit scene) that the cap tilts the ray by far less than the box padding, and
//!   low enough that no slab product can overflow to ±∞ (∞ − ∞ would give NaN).
//! - The CWBVH node test clamps the near distance to an absolute `1e-4` (not `ray.tmin`), so a
//!   surface closer than that to the origin is skipped. We scale all distances given to obvhs
//!   by a power of two `κ` (exact: it only changes exponents) chosen so that `1e-4/κ` is far
//!   below the box padding; every box around a hit with `t > 0` then ends past the clamp.
//! - Boxes are not widened for the rounding of the slab arithmetic. We pad every primitive box
//!   by `w = 2⁻¹⁴·diag(scene)` (at least one ulp of each coordinate). The slab arithmetic's
//!   error, like the watertight triangle test's own tolerance, grows with the distance from the
//!   origin to the box (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013, bounds it by a few
//!   ulps of that distance); with origins within `3·diag` of every box, all of these together
//!   stay below ~100 ε·diag ≈ 6e-6·diag, a tenth of `w`.
//!
//! To keep that distance bounded, a ray whose origin is more than `2·diag` in front of the
//! scene box is moved along itself to `diag/2` before the box (in f64, rounded once), and the
//! distance moved is added back to every `t`. The brute-force reference uses the same prepared
//! ray, so the two agree exactly; the move only improves the triangle test's accuracy (its
//! error is relative to the distance from the origin). Rays that miss the scene box skip the
//! traversal.

use glam::DVec3;
use illum_math::{Ray, Vec3A};
use obvhs::aabb::Aabb;

/// Box padding relative to the scene diagonal (see the module doc for the error budget).
pub const PAD_RELATIVE: f64 = 1.0 / 16384.0;

/// obvhs's CWBVH near clamp (`cwbvh::node::EPSILON`, obvhs 0.4.0).
const OBVHS_NEAR_CLAMP: f64 = 1e-4;

#[derive(Clone, Copy, Debug)]
pub(crate) struct RayFrame {
    /// Padded scene box; `lo > hi` when the scene has no bounded primitive.
    lo: DVec3,
    hi: DVec3,
    pad: f32,
    diag: f64,
    kappa: f32,
    inv_cap: f32,
    /// Centre of the padded box, and the squared radius around it within which an origin needs
    /// neither the move nor the clip (see [`RayFrame::prepare`]); NaN for an empty frame.
    center: Vec3A,
    near_sq: f32,
    /// The padded box in f32 (exactly `lo`, `hi`), for [`RayFrame::bvh_ray`].
    lo32: Vec3A,
    hi32: Vec3A,
}

/// A ray ready for the BVH and the primitive tests.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prepared {
    /// The ray the primitive tests use (moved when its origin was far away).
    pub ray: Ray,
    /// Added to every `t` measured on `ray` to get the caller's `t`.
    pub shift: f32,
    /// The caller's `t_max` on `ray` (rounded up when moved).
    pub t_max: f32,
    /// Scale of every distance given to obvhs ([`RayFrame::bvh_ray`]).
    pub kappa: f32,
}

impl RayFrame {
    /// Frame for primitives with the given (unpadded, conservative) boxes.
    pub fn new(boxes: impl Iterator<Item = (Vec3A, Vec3A)>) -> RayFrame {
        let mut lo = Vec3A::splat(f32::INFINITY);
        let mut hi = Vec3A::splat(f32::NEG_INFINITY);
        for (a, b) in boxes {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if !(lo.cmple(hi).all()) {
            return RayFrame {
                lo: DVec3::splat(f64::INFINITY),
                hi: DVec3::splat(f64::NEG_INFINITY),
                pad: 0.0,
                diag: 0.0,
                kappa: 1.0,
                inv_cap: 1.0,
                center: Vec3A::NAN,
                near_sq: f32::NAN,
                lo32: Vec3A::INFINITY,
                hi32: Vec3A::NEG_INFINITY,
            };
        }
        let diag = (hi.as_dvec3() - lo.as_dvec3()).length().max(1e-30);
        let pad = (PAD_RELATIVE * diag) as f32;
        let pad = pad.max(f32::MIN_POSITIVE);
        // κ = 2^k with 1e-4/κ ≤ w/8.
        let k = (8.0 * OBVHS_NEAR_CLAMP / f64::from(pad))
            .log2()
            .ceil()
            .clamp(0.0, 100.0);
        let kappa = 2f64.powi(k as i32);
        // |box − origin| ≤ ~5·diag for every box the traversal meets (module doc); keep
        // 5·diag·cap·κ a factor 100 below f32::MAX.
        let padded_diag = diag + 4.0 * f64::from(pad);
        let cap = (f64::from(f32::MAX) / (512.0 * padded_diag * kappa)).min(1e36);
        let mut frame = RayFrame {
            lo: DVec3::ZERO,
            hi: DVec3::ZERO,
            pad,
            diag,
            kappa: kappa as f32,
            inv_cap: cap as f32,
            center: Vec3A::NAN,
            near_sq: f32::NAN,
            lo32: Vec3A::INFINITY,
            hi32: Vec3A::NEG_INFINITY,
        };
        let padded = frame.pad_box(lo, hi);
        frame.lo = padded.min.as_dvec3();
        frame.hi = padded.max.as_dvec3();
        frame.lo32 = padded.min;
        frame.hi32 = padded.max;
        // An origin within 1.25·diag of the centre enters the box (if at all) at
        // t0 ≤ |o − c| + padded_diag/2 < 2·diag, so it is never moved; 1.25 leaves a margin of
        // a quarter diagonal for the f32 rounding of |o − c|² and of the centre.
        frame.center = ((frame.lo + frame.hi) * 0.5).as_vec3a();
        frame.near_sq = (1.25 * diag * (1.25 * diag)) as f32;
        frame
    }

    /// The box obvhs builds over: `[lo − w, hi + w]`, each bound moved at least one ulp.
    pub fn pad_box(&self, lo: Vec3A, hi: Vec3A) -> Aabb {
        let w = Vec3A::splat(self.pad);
        let lo = lo - w;
        let hi = hi + w;
        Aabb::new(
            Vec3A::new(next_down(lo.x), next_down(lo.y), next_down(lo.z)),
            Vec3A::new(next_up(hi.x), next_up(hi.y), next_up(hi.z)),
        )
    }

    pub fn pad(&self) -> f32 {
        self.pad
    }

    /// `None` when the segment `0 < t < t_max` misses the padded scene box.
    #[inline]
    pub fn prepare(&self, ray: &Ray, t_max: f32) -> Option<Prepared> {
        if !(t_max > 0.0) {
            return None;
        }
        if (ray.origin - self.center).length_squared() <= self.near_sq {
            // The common case (camera, shadow and secondary rays of a scene around its
            // objects): no move, and no clip either. The clip only skips work — a ray that
            // misses the padded scene box, or enters it past `t_max`, hits no primitive, since
            // every primitive test reports hits inside its padded box (module doc) — so
            // skipping it changes no answer. It saves the f64 slab test (7 % of a Whitted
            // render in `perf`, docs/performance.md).
            return Some(self.prepared(ray.origin, ray.dir, 0.0, t_max));
        }
        let o = ray.origin.as_dvec3();
        let d = ray.dir.as_dvec3();
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < self.lo[a] || o[a] > self.hi[a] {
                    return None;
                }
            } else {
                let inv = 1.0 / d[a];
                let (ta, tb) = ((self.lo[a] - o[a]) * inv, (self.hi[a] - o[a]) * inv);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        // The box is padded far beyond f64 rounding, so these comparisons need no slack.
        if !(t0 <= t1) || t1 < 0.0 || t0 >= f64::from(t_max) {
            return None;
        }
        let (origin, shift, t_max) = if t0 > 2.0 * self.diag {
            let shift = (t0 - 0.5 * self.diag) as f32;
            let origin = (o + f64::from(shift) * d).as_vec3a();
            let t_max = if t_max.is_finite() {
                ((f64::from(t_max) - f64::from(shift)) as f32).next_up()
            } else {
                t_max
            };
            (origin, shift, t_max)
        } else {
            (ray.origin, 0.0, t_max)
        };
        Some(self.prepared(origin, ray.dir, shift, t_max))
    }

    /// The scale of every distance given to obvhs (every [`Prepared`]'s `kappa`).
    #[inline(always)]
    pub fn kappa(&self) -> f32 {
        self.kappa
    }

    /// `ray` as prepared with no move and a `t_max` of 0: a placeholder for an array slot that
    /// holds no ray.
    #[inline(always)]
    pub fn placeholder(&self, ray: Ray) -> Prepared {
        self.prepared(ray.origin, ray.dir, 0.0, 0.0)
    }

    #[inline(always)]
    fn prepared(&self, origin: Vec3A, dir: Vec3A, shift: f32, t_max: f32) -> Prepared {
        Prepared {
            ray: Ray { origin, dir },
            shift,
            t_max,
            kappa: self.kappa,
        }
    }

    /// The obvhs ray for a prepared ray — own inverse direction, distances scaled by `kappa` —
    /// or `None` when the ray misses the padded scene box or enters it past `t_max`, so the
    /// traversal need not start. Only the trees need it (three divisions), not the linear
    /// layout. The box test is obvhs's own node arithmetic (f32 slabs on `(box − o)·(1/d)`),
    /// whose rounding the padding covers (module doc): it culls only rays no primitive test
    /// could report a hit for, and saves the root-node test of the many rays that miss the
    /// scene (a mesh's camera rays around it) now that near origins skip the f64 clip.
    #[inline]
    pub fn bvh_ray(&self, prep: &Prepared) -> Option<obvhs::ray::Ray> {
        // Per axis `1/d`, beyond the cap the cap with its sign, times `kappa`: the scalar
        // arithmetic lane for lane (one vector division for three). 1/(+0) = +∞ → +cap; the
        // sign always matches `dir`'s (no −0 after `Ray::new`).
        let dir = prep.ray.dir;
        let r = Vec3A::ONE / dir;
        let cap = Vec3A::splat(self.inv_cap);
        let inv = Vec3A::select(r.abs().cmpgt(cap), cap.copysign(r), r) * self.kappa;
        let ray = obvhs::ray::Ray {
            origin: prep.ray.origin,
            direction: dir,
            inv_direction: inv,
            tmin: 0.0,
            tmax: prep.t_max * self.kappa,
        };
        let ta = (self.lo32 - ray.origin) * ray.inv_direction;
        let tb = (self.hi32 - ray.origin) * ray.inv_direction;
        let t_in = ta.min(tb).max_element();
        let t_out = ta.max(tb).min_element();
        (t_in <= t_out && t_out >= 0.0 && t_in <= ray.tmax).then_some(ray)
    }
}

/// `f32::next_up`, bit for bit (NaN and +∞ unchanged, ±0 to the smallest subnormal), as selects
/// rather than branches: a million boxes of mixed-sign coordinates mispredict the sign branch
/// about half the time, which made the padded box the build's most expensive small function.
#[inline]
fn next_up(x: f32) -> f32 {
    let bits = x.to_bits();
    // One step away from zero for a positive pattern, toward it for a negative one.
    let stepped = bits.wrapping_add(1u32.wrapping_sub((bits >> 31) << 1));
    let next = if bits & 0x7fff_ffff == 0 { 1 } else { stepped };
    let keep = x.is_nan() || bits == f32::INFINITY.to_bits();
    f32::from_bits(if keep { bits } else { next })
}

/// `f32::next_down`, bit for bit: `next_down(x) = −next_up(−x)`.
#[inline]
fn next_down(x: f32) -> f32 {
    -next_up(-x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_and_down_are_std_s_bit_for_bit() {
        let specials = illum_math::float::EDGE_VALUES;
        let mut rng = illum_math::xorshift::XorShift64::new(0x9e37_79b9_7f4a_7c15);
        let random = (0..2_000_000).map(|_| f32::from_bits((rng.next_u64() >> 32) as u32));
        for v in specials.into_iter().chain(random) {
            assert_eq!(next_up(v).to_bits(), v.next_up().to_bits(), "up {v:e}");
            assert_eq!(
                next_down(v).to_bits(),
                v.next_down().to_bits(),
                "down {v:e}"
            );
        }
    }
}
