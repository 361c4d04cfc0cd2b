//! The chunked build through the query API: a chunked tree answers every query exactly as the
//! brute-force reference (and so as the one-piece tree).

use super::super::chunked::CHUNKS;
use super::super::types::CWBVH_STACK;
use super::{
    Accel, BruteForce, BuildSettings, BvhQuality, Primitive, TreeLayout, agree, direction_strategy,
    floor, mixed_scene, runner,
};
use crate::shape::{Shape, TriangleMesh};
use crate::test_support::{Rng, Stream};
use illum_math::{Ray, Vec3A};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::sync::Arc;

#[test]
fn chunked_trees_equal_brute_force() {
    for offset in [Vec3A::ZERO, Vec3A::splat(1e4), Vec3A::new(1e6, -1e6, 1e6)] {
        let prims = mixed_scene(offset);
        let brute = BruteForce::build(&prims);
        for quality in [BvhQuality::Fast, BvhQuality::Medium] {
            let accel = Accel::build_chunked_from(
                &prims,
                BuildSettings {
                    quality,
                    ..Default::default()
                },
                0,
            );
            let stats = *accel.stats();
            assert_eq!(stats.layout, TreeLayout::Wide);
            assert_eq!(stats.chunks, CHUNKS, "forced chunking: {stats:?}");
            let depth = accel.validate();
            assert!(depth < CWBVH_STACK);
            assert_eq!(depth, stats.tree_depth);
            let one_piece = Accel::build_with(
                &prims,
                BuildSettings {
                    quality,
                    ..Default::default()
                },
            );
            assert_eq!(one_piece.stats().chunks, 0);
            assert_eq!(stats.primitive_count, one_piece.stats().primitive_count);
            let origin = (-9.0f32..9.0, -1.0f32..7.0, -9.0f32..9.0)
                .prop_map(move |(x, y, z)| offset + Vec3A::new(x, y, z));
            let t_max = prop_oneof![Just(f32::INFINITY), 0.5f32..30.0];
            let hits = std::cell::Cell::new(0u32);
            let result =
                runner(1500).run(&(origin, direction_strategy(), t_max), |(o, d, t_max)| {
                    let Some(ray) = Ray::new(o, d) else {
                        return Ok(());
                    };
                    let hit = agree(&accel, &brute, &ray, t_max).map_err(TestCaseError::fail)?;
                    hits.set(hits.get() + u32::from(hit));
                    Ok(())
                });
            if let Err(e) = result {
                panic!("chunked BVH ≠ brute force at {offset}, {quality:?}: {e}");
            }
            assert!(hits.get() > 300, "the rays must hit often: {}", hits.get());
        }
    }
}

#[test]
fn a_chunked_mesh_with_duplicates_keeps_them_behind_their_slot() {
    // A 40×40 floor as loose triangles, the same floor as a mesh (every mesh triangle a
    // duplicate of a loose one, with another material), built in chunks.
    let mut prims = floor(40, 8.0, Vec3A::ZERO);
    let n = prims.len();
    let tris: Vec<_> = prims
        .iter()
        .map(|p| match &p.shape {
            Shape::Triangle(t) => *t,
            _ => unreachable!("floor() makes triangles"),
        })
        .collect();
    let positions: Vec<Vec3A> = tris.iter().flat_map(|t| [t.p0, t.p1, t.p2]).collect();
    let faces: Vec<[u32; 3]> = (0..n as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    let mesh = TriangleMesh::new(positions, faces, vec![], vec![], vec![]).unwrap();
    prims.push(Primitive {
        shape: Shape::Mesh(Arc::new(mesh)),
        material: 9,
    });
    let accel = Accel::build_chunked_from(&prims, BuildSettings::default(), 0);
    assert_eq!(accel.stats().chunks, CHUNKS);
    assert_eq!(accel.stats().duplicates_dropped, n);
    accel.validate();
    let brute = BruteForce::build(&prims);
    let mut rng = Rng::new(11);
    for _ in 0..2000 {
        let o = Vec3A::new(
            rng.range(-5.0, 5.0),
            rng.range(0.5, 3.0),
            rng.range(-5.0, 5.0),
        );
        let ray = Ray::new(o, rng.unit()).unwrap();
        agree(&accel, &brute, &ray, f32::INFINITY).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn a_chunked_build_is_the_same_on_any_number_of_threads() {
    // The split, the box folds and the two-stage pipeline run on the pool: the tree (every node
    // bit and the leaf order) must not depend on how many threads it has.
    let prims = mixed_scene(Vec3A::new(3.0, -2.0, 1e3));
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| Accel::build_chunked_from(&prims, BuildSettings::default(), 0))
    };
    let wide = |a: &Accel| match &a.tree {
        super::super::types::Tree::Wide(w) => (w.nodes.clone(), w.primitive_indices.clone()),
        _ => panic!("forced chunking builds a CWBVH"),
    };
    let one = build(1);
    assert_eq!(one.stats().chunks, CHUNKS);
    let (nodes, order) = wide(&one);
    for threads in [2, 3, 5] {
        let (n, o) = wide(&build(threads));
        assert!(n == nodes, "{threads} threads: other nodes");
        assert_eq!(o, order, "{threads} threads: other leaf order");
    }
}
