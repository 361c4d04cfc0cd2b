//! The clear-miss test of [`Sphere::roots`] for a row of primitives at once, four spheres per
//! SIMD vector (structure of arrays), for the accelerator's linear layout: a ray tested against
//! a handful of spheres misses most of them, and one vector test replaces four scalar ones and
//! their branches. Each lane performs the scalar test's f32 operations in the same order
//! (glam's `Vec3A::dot` sums `(x·x' + y·y') + z·z'), so a lane reports a clear miss exactly
//! when `roots` returns `None` from its pretest; every other primitive is a candidate and gets
//! its full test, which then decides as it always did.

use super::sphere::Sphere;
use glam::Vec4;
use illum_math::Ray;

/// Four lanes: sphere centres by coordinate and the pretest's bound on `|v|²`.
#[derive(Clone, Copy, Debug)]
struct Lanes {
    cx: Vec4,
    cy: Vec4,
    cz: Vec4,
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
        let mut flat: Vec<[f32; 4]> = prims
            .map(|s| match s {
                Some(s) => {
                    let r2 = s.radius * s.radius;
                    let bound = if r2 >= 1e-20 {
                        r2 * Sphere::CLEAR_MISS
                    } else {
                        f32::NAN
                    };
                    [s.center.x, s.center.y, s.center.z, bound]
                }
                None => [0.0, 0.0, 0.0, f32::NAN],
            })
            .collect();
        // Padding lanes lie outside `slots`: what they compute is never read.
        flat.resize(n.div_ceil(4) * 4, [0.0; 4]);
        let lanes = flat
            .chunks_exact(4)
            .map(|c| Lanes {
                cx: Vec4::new(c[0][0], c[1][0], c[2][0], c[3][0]),
                cy: Vec4::new(c[0][1], c[1][1], c[2][1], c[3][1]),
                cz: Vec4::new(c[0][2], c[1][2], c[2][2], c[3][2]),
                bound: Vec4::new(c[0][3], c[1][3], c[2][3], c[3][3]),
            })
            .collect();
        let slots = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        Some(SphereRow { lanes, slots })
    }

    /// The slots `ray` may hit, one bit each (slot `i` is bit `i`): every slot but the spheres
    /// [`Sphere::roots`] reports a clear miss for.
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
            misses |= u64::from(vv.cmpgt(l.bound).bitmask()) << (4 * k);
        }
        self.slots & !misses
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::Vec3A;

    /// Against the scalar test on random rays near the silhouettes of spheres of every size:
    /// a lane says "miss" exactly when `roots` does, and every non-sphere slot is a candidate.
    #[test]
    fn lanes_decide_as_the_scalar_pretest() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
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
        let (mut hits, mut misses) = (0, 0);
        for i in 0..100_000 {
            let s = spheres[i % 7].unwrap_or(spheres[0].unwrap());
            // Aim near the silhouette, a few ulps of r in or out, from far or near.
            let dir = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let side = dir.any_orthonormal_vector();
            let nudge = 1.0 + (next() - 0.5) * 4e-6;
            let target = s.center + side * (s.radius * nudge);
            let o = target - dir * (s.radius * 3.0 + next() * 30.0);
            let Some(ray) = Ray::new(o, target - o) else {
                continue;
            };
            let got = row.candidates(&ray);
            for (slot, sphere) in spheres.iter().enumerate() {
                let candidate = got >> slot & 1 == 1;
                match sphere {
                    None => assert!(candidate, "slot {slot} is not a sphere"),
                    Some(sp) => {
                        let clear = sp.clear_miss(&ray);
                        assert_eq!(candidate, !clear, "slot {slot}, {sp:?}, {ray:?}");
                        assert!(candidate || sp.roots(&ray).is_none());
                        hits += u32::from(candidate);
                        misses += u32::from(clear);
                    }
                }
            }
            assert_eq!(got >> 7, 0, "no bits beyond the row");
        }
        assert!(
            hits > 20_000 && misses > 20_000,
            "{hits} candidates, {misses} misses"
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
