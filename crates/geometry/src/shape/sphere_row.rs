//! Two clear-miss tests of [`Sphere::roots`] for a row of primitives at once, four spheres per
//! SIMD vector (structure of arrays), for the accelerator's linear layout: a ray tested against
//! a handful of spheres misses most of them, and one vector test replaces four scalar ones and
//! their branches. Each lane performs the scalar test's f32 operations in the same order
//! (glam's `Vec3A::dot` sums `(x·x' + y·y') + z·z'), so its values are the bits `roots`
//! computes, and a lane reports a miss only where `roots` gives no positive root:
//! - `roots`' own pretest: the line passes farther than `r` from the centre;
//! - the sphere lies behind an origin outside it: `b = f·d ≥ 0` makes `q = −b − √Δ ≤ 0`, and
//!   `c = (|f| − r)(|f| + r) > 0` makes `c/q` negative too, so neither root is positive (no
//!   hit for `intersect`, no crossing for `crossings`) — a ray leaving a sphere's outside, a
//!   shadow ray from its lit side, a sphere behind the camera.
//!
//! Every other primitive is a candidate and gets its full test, which decides as it always did.

use super::sphere::Sphere;
use glam::Vec4;
use illum_math::Ray;

/// Four lanes: sphere centres by coordinate, radii and the pretest's bound on `|v|²`.
#[derive(Clone, Copy, Debug)]
struct Lanes {
    cx: Vec4,
    cy: Vec4,
    cz: Vec4,
    /// The radius; NaN for a primitive that is not a sphere (no `c > 0` then).
    r: Vec4,
    /// `r²·1.000001` where the pretest applies (`r² ≥ 1e-20`); NaN for a lane that is always a
    /// candidate (no `|v|²` exceeds NaN): a tiny sphere, a primitive that is not a sphere.
    bound: Vec4,
}

/// Up to [`SphereRow::MAX`] primitives in slot order, as lanes.
#[derive(Clone, Debug, Default)]
pub struct SphereRow {
    lanes: Vec<Lanes>,
    /// One bit per slot of the row.
    slots: u64,
}

impl SphereRow {
    /// Slots a row holds (one bit each in [`SphereRow::candidates`]' mask).
    pub const MAX: usize = 64;

    /// The row of `prims` in slot order (`None`: a primitive that is not a sphere, always a
    /// candidate); `None` for more than [`SphereRow::MAX`] primitives.
    pub fn new(prims: impl ExactSizeIterator<Item = Option<Sphere>>) -> Option<SphereRow> {
        let n = prims.len();
        if n > Self::MAX {
            return None;
        }
        let mut flat: Vec<[f32; 5]> = prims
            .map(|s| match s {
                Some(s) => {
                    let r2 = s.radius * s.radius;
                    let bound = if r2 >= 1e-20 {
                        r2 * Sphere::CLEAR_MISS
                    } else {
                        f32::NAN
                    };
                    [s.center.x, s.center.y, s.center.z, s.radius, bound]
                }
                None => [0.0, 0.0, 0.0, f32::NAN, f32::NAN],
            })
            .collect();
        // Padding lanes lie outside `slots`: what they compute is never read.
        flat.resize(n.div_ceil(4) * 4, [0.0; 5]);
        let lane = |c: &[[f32; 5]], k: usize| Vec4::new(c[0][k], c[1][k], c[2][k], c[3][k]);
        let lanes = flat
            .chunks_exact(4)
            .map(|c| Lanes {
                cx: lane(c, 0),
                cy: lane(c, 1),
                cz: lane(c, 2),
                r: lane(c, 3),
                bound: lane(c, 4),
            })
            .collect();
        let slots = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        Some(SphereRow { lanes, slots })
    }

    /// The slots `ray` may hit, one bit each (slot `i` is bit `i`): every slot but the spheres
    /// with one of the module's clear misses.
    #[inline]
    pub fn candidates(&self, ray: &Ray) -> u64 {
        let (o, d) = (ray.origin, ray.dir);
        let (ox, oy, oz) = (Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z));
        let (dx, dy, dz) = (Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z));
        let mut misses = 0u64;
        for (k, l) in self.lanes.iter().enumerate() {
            // `f = o − c`, `b = f·d`, `v = f − b·d`, `|v|²`, as `roots` computes them.
            let (fx, fy, fz) = (ox - l.cx, oy - l.cy, oz - l.cz);
            let b = fx * dx + fy * dy + fz * dz;
            let (vx, vy, vz) = (fx - b * dx, fy - b * dy, fz - b * dz);
            let vv = vx * vx + vy * vy + vz * vz;
            // `|f|` and `c` as `roots` computes them (glam's `length` is `√(f·f)`).
            let f_len = (fx * fx + fy * fy + fz * fz).sqrt();
            let c = (f_len - l.r) * (f_len + l.r);
            let behind = b.cmpge(Vec4::ZERO) & c.cmpgt(Vec4::ZERO);
            let miss = vv.cmpgt(l.bound) | behind;
            misses |= u64::from(miss.bitmask()) << (4 * k);
        }
        self.slots & !misses
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::Vec3A;

    /// Against the scalar tests on random rays near the silhouettes of spheres of every size,
    /// from outside and inside: every sphere left out has no hit and no crossing, `roots`' own
    /// pretest leaves out exactly the lanes' first test, and every non-sphere slot stays in.
    #[test]
    fn lanes_leave_out_only_spheres_without_a_positive_root() {
        let mut rng = illum_math::xorshift::XorShift64::new(0x9e37_79b9_7f4a_7c15u64);
        let mut next = move || rng.unit_f32();
        let radii = [1.0f32, 1e-3, 1e3, 1e-9, 1e-11, 0.37];
        let spheres: Vec<Option<Sphere>> = (0..7)
            .map(|k| {
                (k != 5).then(|| {
                    let c = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5) * 20.0;
                    Sphere::new(c, radii[k % radii.len()]).unwrap()
                })
            })
            .collect();
        let row = SphereRow::new(spheres.iter().copied()).unwrap();
        let (mut kept, mut clear, mut behind) = (0, 0, 0);
        for i in 0..100_000 {
            let s = spheres[i % 7].unwrap_or(spheres[0].unwrap());
            // Aim near the silhouette, a few ulps of r in or out; start far, near, or on the
            // surface (leaving it either way, as spawned rays do).
            let dir = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let side = dir.any_orthonormal_vector();
            let nudge = 1.0 + (next() - 0.5) * 4e-6;
            let target = s.center + side * (s.radius * nudge);
            let back = match i % 3 {
                0 => s.radius * 3.0 + next() * 30.0,
                1 => -(s.radius * 3.0 + next() * 30.0),
                _ => 0.0,
            };
            let (o, d) = if i % 3 == 2 {
                let n = side;
                let p = s.center + n * s.radius;
                (
                    p,
                    if next() < 0.5 {
                        n + dir * 0.3
                    } else {
                        dir - n * 0.3
                    },
                )
            } else {
                (target - dir * back, dir)
            };
            let Some(ray) = Ray::new(o, d) else {
                continue;
            };
            let got = row.candidates(&ray);
            for (slot, sphere) in spheres.iter().enumerate() {
                let candidate = got >> slot & 1 == 1;
                match sphere {
                    None => assert!(candidate, "slot {slot} is not a sphere"),
                    Some(sp) => {
                        if !candidate {
                            assert!(
                                sp.intersect(&ray, f32::INFINITY).is_none(),
                                "{sp:?} {ray:?}"
                            );
                            assert_eq!(sp.crossings(&ray, f32::INFINITY), 0, "{sp:?} {ray:?}");
                        }
                        let pretest = sp.clear_miss(&ray);
                        assert!(!(pretest && candidate), "slot {slot}, {sp:?}, {ray:?}");
                        kept += u32::from(candidate);
                        clear += u32::from(pretest);
                        behind += u32::from(!candidate && !pretest);
                    }
                }
            }
            assert_eq!(got >> 7, 0, "no bits beyond the row");
        }
        assert!(
            kept > 20_000 && clear > 20_000 && behind > 20_000,
            "{kept} candidates, {clear} clear misses, {behind} behind the origin"
        );
    }

    #[test]
    fn rows_of_every_length_up_to_the_maximum() {
        let s = Sphere::new(Vec3A::new(0.0, 0.0, 5.0), 1.0).unwrap();
        let ray = Ray::new(Vec3A::ZERO, Vec3A::Z).unwrap();
        for n in [0, 1, 4, 5, 8, 63, 64] {
            let row = SphereRow::new(std::iter::repeat_n(Some(s), n)).unwrap();
            let want = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
            assert_eq!(row.candidates(&ray), want, "{n} spheres in the ray's path");
            // The pretest is the line's distance from the centre: 2 > r.
            let aside = Ray::new(Vec3A::new(2.0, 0.0, 0.0), Vec3A::Z).unwrap();
            assert_eq!(row.candidates(&aside), 0, "{n} spheres beside the ray");
        }
        assert!(SphereRow::new(std::iter::repeat_n(Some(s), 65)).is_none());
    }
}
