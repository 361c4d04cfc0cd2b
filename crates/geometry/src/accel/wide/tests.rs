use super::super::best::Best;
use super::super::tests::mixed_scene;
use super::super::types::{Accel, Tree};
use super::packet::PACKET;
use super::*;
use crate::test_support::{Rng, Stream};
use illum_math::Vec3A;

/// The levels this CPU runs besides obvhs's reference.
fn levels() -> Vec<NodeTest> {
    let all = [NodeTest::Sse2, NodeTest::Avx2];
    let levels: Vec<NodeTest> = all.into_iter().filter(|l| l.available()).collect();
    if cfg!(target_arch = "x86_64") {
        assert!(levels.contains(&NodeTest::Sse2), "x86-64 always has SSE2");
    }
    levels
}

/// A node of random bytes (any `child_meta`, planes mostly ordered) at a random place and scale: the node
/// test's arithmetic does not depend on the node being one a build could make.
fn random_node(rng: &mut Rng) -> CwBvhNode {
    let mut bytes = || rng.next_u64().to_le_bytes();
    let mut node = CwBvhNode {
        child_meta: bytes(),
        child_min_x: bytes(),
        child_max_x: bytes(),
        child_min_y: bytes(),
        child_max_y: bytes(),
        child_min_z: bytes(),
        child_max_z: bytes(),
        ..CwBvhNode::default()
    };
    node.p = glam::Vec3::new(
        rng.range(-4.0, 4.0),
        rng.range(-4.0, 4.0),
        rng.range(-4.0, 4.0),
    );
    // Exponents for child grids from 2^-13 to 2^-1 per step (boxes of 1/32 to 128 units).
    for e in &mut node.e {
        *e = 114 + (rng.next_u64() % 13) as u8;
    }
    // Mostly proper boxes (min ≤ max), some inverted ones.
    for c in 0..8 {
        for (lo, hi) in [
            (&mut node.child_min_x, &mut node.child_max_x),
            (&mut node.child_min_y, &mut node.child_max_y),
            (&mut node.child_min_z, &mut node.child_max_z),
        ] {
            if lo[c] > hi[c] && !rng.next_u64().is_multiple_of(8) {
                std::mem::swap(&mut lo[c], &mut hi[c]);
            }
        }
    }
    node.imask = rng.next_u64() as u8;
    node
}

/// A ray as `RayFrame::bvh_ray` makes them, with some zero components (the reciprocal then
/// clamped, or left infinite so `0 · ∞` makes NaNs the min/max order must treat as obvhs does).
fn random_ray(rng: &mut Rng, node: &CwBvhNode) -> obvhs::ray::Ray {
    let origin = Vec3A::new(
        rng.range(-8.0, 8.0),
        rng.range(-8.0, 8.0),
        rng.range(-8.0, 8.0),
    );
    // Mostly aimed into the node's grid, so that many children are hit and many missed.
    let grid = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 255.0 * node.compute_extent();
    let target = Vec3A::from(node.p) + grid;
    let mut d = if rng.next_u64().is_multiple_of(4) {
        rng.unit()
    } else {
        (target - origin).normalize()
    };
    let mut inv = Vec3A::ONE / d;
    for a in 0..3 {
        match rng.next_u64() % 8 {
            0 => {
                d[a] = 0.0;
                inv[a] = 1e30;
            }
            1 => {
                d[a] = 0.0;
                inv[a] = f32::INFINITY;
            }
            _ => {}
        }
    }
    // Some rays start inside the grid with a `tmax` about obvhs's 1e-4 near clamp.
    let near = rng.next_u64().is_multiple_of(4);
    let tmax = match rng.next_u64() % 3 {
        _ if near => rng.range(0.0, 2e-4),
        0 => f32::INFINITY,
        _ => rng.range(0.0, 20.0),
    };
    obvhs::ray::Ray {
        origin: if near { target } else { origin },
        direction: d,
        inv_direction: inv,
        tmin: 0.0,
        tmax,
    }
}

#[test]
fn both_levels_equal_obvhs_on_random_nodes() {
    let mut rng = Rng::new(16);
    let levels = levels();
    let (mut nonzero, mut partial) = (0, 0);
    for _ in 0..200_000 {
        let node = random_node(&mut rng);
        let ray = random_ray(&mut rng, &node);
        let oct_inv4 = (rng.next_u64() % 8) as u32 * 0x0101_0101;
        let want = node.intersect_ray_simd(&ray, oct_inv4);
        for &level in &levels {
            let got = node_hits(level, &node, &ray, oct_inv4).unwrap();
            assert_eq!(got, want, "{level:?} on {node:?} with {ray:?}");
        }
        nonzero += u32::from(want != 0);
        partial += u32::from(want != 0 && want != node_hits_all(&node, oct_inv4));
    }
    // Otherwise the comparison would say little: many nodes hit, and many only in part.
    assert!(nonzero > 30_000 && partial > 20_000, "{nonzero} {partial}");
}

/// The mask of a node whose every child is hit.
fn node_hits_all(node: &CwBvhNode, oct_inv4: u32) -> u32 {
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    gather_mask(0xff, child_bits8, bit_index8)
}

/// The traversal loops at every level return obvhs's hits and occlusions on a mixed scene.
#[test]
fn both_levels_traverse_as_obvhs_does() {
    let accel = Accel::build(&mixed_scene(Vec3A::ZERO));
    let Tree::Wide(bvh) = &accel.tree else {
        panic!("a normal scene gets the CWBVH");
    };
    let mut rng = Rng::new(61);
    let (mut hits, mut blocked) = (0, 0);
    for k in 0..20_000 {
        let origin = Vec3A::new(
            rng.range(-9.0, 9.0),
            rng.range(-1.0, 7.0),
            rng.range(-9.0, 9.0),
        );
        let Some(ray) = Ray::new(origin, rng.unit()) else {
            continue;
        };
        let t_max = if k % 2 == 0 {
            f32::INFINITY
        } else {
            rng.range(0.5, 12.0)
        };
        let Some(prep) = accel.frame.prepare(&ray, t_max) else {
            continue;
        };
        let Some(bray) = accel.frame.bvh_ray(&prep) else {
            continue;
        };
        let wray = WatertightRay::new(&prep.ray);
        let closest_at = |f: fn(&CwBvh, obvhs::ray::Ray, &mut ClosestQuery)| {
            let mut q = ClosestQuery {
                prims: &accel.prims,
                tables: &accel.tables,
                ray: &prep.ray,
                wray: &wray,
                kappa: prep.kappa,
                best: Best::new(prep.t_max),
            };
            f(bvh, bray, &mut q);
            q.best
                .hit
                .map(|(h, input, slot)| (h.t.to_bits(), h.sub, input, slot))
        };
        let q = OcclusionQuery {
            prims: &accel.prims,
            tables: &accel.tables,
            prep: &prep,
            wray: &wray,
            t_max,
        };
        let want = closest_at(closest_obvhs);
        let want_blocked = occluded_obvhs(bvh, bray, &q);
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: SSE2 is part of x86-64 itself.
            let sse2 = |b: &CwBvh, r: obvhs::ray::Ray, q: &mut ClosestQuery| unsafe {
                closest_sse2(b, r, q)
            };
            assert_eq!(closest_at(sse2), want, "SSE2 closest, ray {ray:?}");
            // SAFETY: as above.
            let got = unsafe { occluded_sse2(bvh, bray, &q) };
            assert_eq!(got, want_blocked, "SSE2 occluded");
            if NodeTest::Avx2.available() {
                // SAFETY: this CPU has every feature the AVX2 loops enable.
                let avx2 = |b: &CwBvh, r: obvhs::ray::Ray, q: &mut ClosestQuery| unsafe {
                    closest_avx2(b, r, q)
                };
                assert_eq!(closest_at(avx2), want, "AVX2 closest, ray {ray:?}");
                // SAFETY: as above.
                let got = unsafe { occluded_avx2(bvh, bray, &q) };
                assert_eq!(got, want_blocked, "AVX2 occluded");
            }
        }
        hits += u32::from(want.is_some());
        blocked += u32::from(want_blocked);
    }
    assert!(
        hits > 4000 && blocked > 4000,
        "{hits} hits, {blocked} blocked"
    );
}

/// Bundles of eight rays: from one origin through a small cone (a camera's neighbouring
/// pixels, mostly one octant), from a small patch toward one point (shadow rays toward a point
/// light), and fully random ones (mixed octants, the fallback to single rays).
fn bundles(rng: &mut Rng, count: usize) -> Vec<Vec<(Ray, f32)>> {
    (0..count)
        .map(|k| {
            let spread = [0.002, 0.02, 0.3][k % 3];
            let origin = Vec3A::new(
                rng.range(-9.0, 9.0),
                rng.range(-1.0, 7.0),
                rng.range(-9.0, 9.0),
            );
            let aim = rng.unit();
            let target = Vec3A::new(rng.range(-6.0, 6.0), rng.range(3.0, 9.0), 0.0);
            (0..PACKET)
                .filter_map(|i| {
                    let t_max = if i % 3 == 2 {
                        rng.range(0.5, 12.0)
                    } else {
                        f32::INFINITY
                    };
                    match k % 4 {
                        0 | 1 => Ray::new(origin, aim + rng.unit() * spread).map(|r| (r, t_max)),
                        2 => {
                            let o = origin + rng.unit() * spread * 4.0;
                            let d = target - o;
                            Ray::new(o, d).map(|r| (r, d.length() * 0.999))
                        }
                        _ => Ray::new(origin + rng.unit() * 3.0, rng.unit()).map(|r| (r, t_max)),
                    }
                })
                .collect()
        })
        .collect()
}

/// `Accel::closest_hits` and `Accel::occluded_rays` return, ray for ray, what `closest_hit` and
/// `occluded` return, on the mixed scene and on a dense mesh, at every node test level.
#[test]
fn packets_equal_single_rays() {
    let mut dense = mixed_scene(Vec3A::ZERO);
    let (v, f, n) = crate::test_support::icosphere(5, Vec3A::new(-2.0, 2.0, 1.0), 2.0);
    dense.push(super::super::tests::mesh_prim(&v, &f, Some(&n)));
    let mut rng = Rng::new(73);
    let (mut hits, mut blocked, mut rays) = (0, 0, 0);
    for prims in [mixed_scene(Vec3A::ZERO), dense] {
        let accel = Accel::build(&prims);
        assert!(
            matches!(accel.tree, Tree::Wide(_)),
            "a normal scene gets the CWBVH"
        );
        for level in [NodeTest::Obvhs].into_iter().chain(levels()) {
            for bundle in bundles(&mut rng, 3000) {
                let (segments, t_max): (Vec<Ray>, f32) =
                    (bundle.iter().map(|(r, _)| *r).collect(), bundle[0].1);
                let mut got = vec![None; segments.len()];
                with_level(level, || accel.closest_hits(&segments, t_max, &mut got));
                let mask = with_level(level, || accel.occluded_rays(&bundle));
                for (i, (r, s_max)) in bundle.iter().enumerate() {
                    let want = with_level(level, || accel.closest_hit(r, t_max));
                    assert_eq!(got[i], want, "{level:?} closest, ray {i} of {bundle:?}");
                    let want_blocked = with_level(level, || accel.occluded(r, *s_max));
                    assert_eq!(mask >> i & 1 == 1, want_blocked, "{level:?} occluded {r:?}");
                    hits += u32::from(want.is_some());
                    blocked += u32::from(want_blocked);
                    rays += 1;
                }
                assert_eq!(mask >> bundle.len(), 0, "no bits past the bundle");
            }
        }
    }
    assert!(
        hits > rays / 3 && blocked > rays / 4,
        "{hits} hits and {blocked} blocked of {rays}"
    );
}

/// `f` with every query at `level`. The level is process-wide and every level returns the same
/// bits, so tests running beside this one are unaffected.
fn with_level<T>(level: NodeTest, f: impl FnOnce() -> T) -> T {
    assert!(use_node_test(level));
    let out = f();
    use_node_test(NodeTest::detect());
    out
}
