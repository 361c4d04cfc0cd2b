//! A packet's triangle pre-test: the f32 half of the watertight test (the translate, permute
//! and shear of `Triangle::intersect_watertight`, then its edge functions' signs) for all the
//! rays of a packet at once, one ray per AVX2 lane, before each ray's own test of a leaf
//! triangle. Each lane performs that ray's f32 operations on the same operands in the same
//! order, so it finds "certainly outside" exactly where the ray's own test would and return
//! `None` at once; only the other rays go on to their own test, which decides as it always did.
//! So every hit and miss stays that ray's single-ray answer, bit for bit, and a packet pays one
//! vector test per triangle instead of one scalar test per ray for the many misses of a leaf
//! (Wald, Benthin & Boulos, "Getting Rid of Packets", 2008, and Embree's packet kernels test
//! one primitive against a packet's rays in lanes the same way).
//!
//! The lanes share the permutation, so the pre-test runs only for packets whose rays all have
//! the same dominant axis (camera rays and the shadow rays of a block toward one light almost
//! always do); other packets test each ray alone.

use crate::accel::prim::PackedPrim;
use crate::accel::types::PACKET;
use crate::shape::WatertightRay;

/// What a packet traversal gives its primitive visits to pre-test with: the leaf primitives and
/// each ray's watertight set-up (lane `i` is ray `i`).
pub(crate) struct PacketTriangles<'a> {
    pub prims: &'a [PackedPrim],
    pub wrays: [&'a WatertightRay; PACKET],
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use super::PACKET;
    use crate::shape::{Triangle, WatertightRay};
    use glam::Vec3A;
    use std::arch::x86_64::*;

    /// The rays' origins and shear constants by lane, and their common dominant axis.
    pub(crate) struct Lanes {
        origin: [[f32; PACKET]; 3],
        sx: [f32; PACKET],
        sy: [f32; PACKET],
        kz: usize,
    }

    impl Lanes {
        /// The lanes of the rays of `active`; `None` when their dominant axes differ. Lanes of
        /// other rays hold what their set-up holds and are never read by the caller.
        #[inline]
        pub(crate) fn new(wrays: &[&WatertightRay; PACKET], active: u32) -> Option<Lanes> {
            let kz = wrays[active.trailing_zeros() as usize].shear().1;
            let mut lanes = Lanes {
                origin: [[0.0; PACKET]; 3],
                sx: [0.0; PACKET],
                sy: [0.0; PACKET],
                kz,
            };
            for (i, w) in wrays.iter().enumerate() {
                let (o, k, sx, sy) = w.shear();
                if active >> i & 1 == 1 && k != kz {
                    return None;
                }
                (lanes.origin[0][i], lanes.origin[1][i], lanes.origin[2][i]) = (o.x, o.y, o.z);
                (lanes.sx[i], lanes.sy[i]) = (sx, sy);
            }
            Some(lanes)
        }

        /// Bit `i` set where ray `i`'s f32 edge functions prove it misses `tri` (two of them
        /// strictly opposite in sign: `certainly_outside` of `triangle.rs`).
        #[inline]
        #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
        pub(crate) fn outside(&self, tri: &Triangle) -> u32 {
            let load =
                |a: &[f32; PACKET]| _mm256_setr_ps(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
            let (ox, oy, oz) = (
                load(&self.origin[0]),
                load(&self.origin[1]),
                load(&self.origin[2]),
            );
            let (sx, sy) = (load(&self.sx), load(&self.sy));
            // `permute(p − origin, kz)`, then `x += s_x·z`, `y += s_y·z`.
            let vertex = |p: Vec3A| {
                let d = (
                    _mm256_sub_ps(_mm256_set1_ps(p.x), ox),
                    _mm256_sub_ps(_mm256_set1_ps(p.y), oy),
                    _mm256_sub_ps(_mm256_set1_ps(p.z), oz),
                );
                let (x, y, z) = match self.kz {
                    0 => (d.1, d.2, d.0),
                    1 => (d.2, d.0, d.1),
                    _ => d,
                };
                (
                    _mm256_add_ps(x, _mm256_mul_ps(sx, z)),
                    _mm256_add_ps(y, _mm256_mul_ps(sy, z)),
                )
            };
            let (x0, y0) = vertex(tri.p0);
            let (x1, y1) = vertex(tri.p1);
            let (x2, y2) = vertex(tri.p2);
            let edge = |a: __m256, b: __m256, c: __m256, d: __m256| {
                _mm256_sub_ps(_mm256_mul_ps(a, b), _mm256_mul_ps(c, d))
            };
            let e = [
                edge(x1, y2, y1, x2),
                edge(x2, y0, y2, x0),
                edge(x0, y1, y0, x1),
            ];
            let zero = _mm256_setzero_ps();
            let (lt, gt) = (
                |e: __m256| _mm256_cmp_ps::<_CMP_LT_OQ>(e, zero),
                |e: __m256| _mm256_cmp_ps::<_CMP_GT_OQ>(e, zero),
            );
            let negative = _mm256_or_ps(_mm256_or_ps(lt(e[0]), lt(e[1])), lt(e[2]));
            let positive = _mm256_or_ps(_mm256_or_ps(gt(e[0]), gt(e[1])), gt(e[2]));
            _mm256_movemask_ps(_mm256_and_ps(negative, positive)) as u32
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::PACKET;
    use super::avx2::Lanes;
    use crate::shape::{Triangle, WatertightRay};
    use illum_math::{Ray, Vec3A};

    /// Lane for lane the scalar test's verdict: random packets of one dominant axis (each axis
    /// in turn) against triangles of every size and place, rays aimed at their edges and
    /// vertices so that edge functions near zero come up; a packet of mixed axes gets no lanes.
    #[test]
    fn lanes_find_outside_exactly_where_each_ray_does() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1du64);
        let mut next = move || rng.unit_f32() - 0.5;
        let (mut outside, mut inside) = (0, 0);
        for k in 0..4000 {
            let scale = [1.0f32, 1e-3, 1e3, 37.0][k % 4];
            let c = Vec3A::new(next(), next(), next()) * scale * 10.0;
            let p = [0; 3].map(|_| c + Vec3A::new(next(), next(), next()) * scale);
            let tri = Triangle {
                p0: p[0],
                p1: p[1],
                p2: p[2],
            };
            let axis = k % 3;
            let rays: [Ray; PACKET] = std::array::from_fn(|i| {
                // Aim at a vertex, an edge point or a random point near the triangle, along
                // mostly `axis`.
                let (a, b) = (p[i % 3], p[(i + 1) % 3]);
                let target = match i % 3 {
                    0 => a,
                    1 => a + (b - a) * (next() + 0.5),
                    _ => c + Vec3A::new(next(), next(), next()) * scale,
                };
                let mut dir = Vec3A::new(next(), next(), next()) * 0.5;
                dir[axis] = if next() < 0.0 { -1.0 } else { 1.0 };
                Ray::new(target - dir * scale * 5.0, dir).unwrap()
            });
            let wrays = rays.each_ref().map(WatertightRay::new);
            let refs = wrays.each_ref();
            let lanes = Lanes::new(&refs, 0xff).expect("one dominant axis");
            // SAFETY: AVX2 was detected above.
            let got = unsafe { lanes.outside(&tri) };
            for (i, w) in wrays.iter().enumerate() {
                let want = tri.certainly_missed_by(w);
                assert_eq!(got >> i & 1 == 1, want, "ray {:?}, {tri:?}", rays[i]);
                outside += u32::from(want);
                inside += u32::from(!want);
            }
            // A ray of another axis in the packet: no lanes (unless it is left out).
            let other = Ray::new(
                Vec3A::ZERO,
                Vec3A::from([0, 1, 2].map(|a| if a == (axis + 1) % 3 { 1.0 } else { 0.1 })),
            )
            .unwrap();
            let w = WatertightRay::new(&other);
            let mut mixed = refs;
            mixed[3] = &w;
            assert!(Lanes::new(&mixed, 0xff).is_none());
            assert!(Lanes::new(&mixed, 0xf7).is_some());
        }
        assert!(
            outside > 5_000 && inside > 5_000,
            "{outside} outside, {inside} not"
        );
    }
}
