//! Building the accelerator: expansion into packed primitives, the tree (one piece, or in
//! chunks for large scenes: `chunked.rs`), the reordering into leaf order, and the statistics.

use super::chunked;
use super::expand;
use super::frame::RayFrame;
use super::prim::{Dups, PackedPrim, PrimShape, Primitive, Tables};
use super::types::{
    Accel, BuildSettings, BuildStats, CWBVH_STACK, MemoryStats, Tree, TreeLayout, bvh2_depth,
    cwbvh_depth,
};
use crate::shape::SphereRow;
use obvhs::aabb::Aabb;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ploc::PlocBuilder;
use std::time::Instant;

impl Accel {
    /// Builds the accelerator over `prims` with the default settings (medium quality);
    /// [`SurfaceHit::prim`] indexes into this slice.
    pub fn build(prims: &[Primitive]) -> Accel {
        Accel::build_with(prims, BuildSettings::default())
    }

    pub fn build_with(prims: &[Primitive], settings: BuildSettings) -> Accel {
        Accel::build_chunked_from(prims, settings, chunked::CHUNKED_MIN)
    }

    /// [`Accel::build_with`], building in chunks from `chunked_min` bounded primitives on
    /// (tests force the chunked build on small scenes with it).
    pub(crate) fn build_chunked_from(
        prims: &[Primitive],
        settings: BuildSettings,
        chunked_min: usize,
    ) -> Accel {
        let start = Instant::now();
        let mut ex = expand::expand(prims, true);
        // Bounds are computed again where boxes are needed rather than kept in a 32 B/primitive
        // array: peak memory matters more than this pass (docs/performance.md).
        let frame = RayFrame::new(ex.prims.iter().map(|p| p.bounds(&ex.tables)));
        let (tree, order, chunks) =
            Self::build_tree(&ex.prims, &ex.tables, &frame, settings, chunked_min);
        // Duplicates follow their kept primitive's leaf slot.
        let dups = if ex.dups.is_empty() {
            Dups::default()
        } else {
            let mut new_slot = vec![0u32; order.len()];
            for (slot, &old) in order.iter().enumerate() {
                new_slot[old as usize] = slot as u32;
            }
            Dups::new(ex.dups.iter().map(|&(k, d)| (new_slot[k], d)).collect())
        };
        // Leaf order, in place: a second array would be the build's largest transient.
        permute_in_place(&mut ex.prims, &order);
        drop(order);
        let mut prims_sorted = std::mem::take(&mut ex.prims);
        prims_sorted.shrink_to_fit();

        let (node_count, tree_depth, layout) = match &tree {
            Tree::Empty => (0, 0, TreeLayout::Empty),
            Tree::Linear => (0, 0, TreeLayout::Linear),
            Tree::Wide(b) => (b.nodes.len(), cwbvh_depth(b), TreeLayout::Wide),
            Tree::Binary(b) => (b.nodes.len(), bvh2_depth(b), TreeLayout::Binary),
        };
        let stats = BuildStats {
            build_seconds: 0.0,
            node_count,
            primitive_count: prims_sorted.len(),
            duplicates_dropped: dups.len(),
            plane_count: ex.planes.len(),
            surface_count: ex.tables.surfaces.len(),
            mesh_triangles: ex.mesh_triangles,
            mesh_degenerate_skipped: ex.mesh_degenerate,
            grid_triangles: ex.grid_triangles,
            tree_depth,
            layout,
            quality: settings.quality,
            box_padding: frame.pad(),
            chunks,
            memory: MemoryStats::default(),
        };
        let row = match tree {
            Tree::Linear => SphereRow::new(prims_sorted.iter().map(|p| match p.shape() {
                PrimShape::Sphere(s) => Some(s),
                _ => None,
            })),
            _ => None,
        };
        let mut accel = Accel {
            row,
            tree,
            prims: prims_sorted,
            dups,
            tables: ex.tables,
            planes: ex.planes,
            frame,
            input_len: prims.len(),
            stats,
        };
        accel.stats.memory = accel.memory();
        accel.stats.build_seconds = start.elapsed().as_secs_f64();
        accel
    }

    /// PLOC → reinsertion → CWBVH conversion, as obvhs's `build_cwbvh` does, but with the depth
    /// check between (obvhs's builders `validate()` in debug builds, which panics on the very
    /// trees we want to catch). Returns the tree, the leaf order of `prims` and the number of
    /// chunks it was built in (0: one piece). Large scenes are built in chunks
    /// ([`chunked::build_chunked`]); boxes are made here from the primitives (padded by `frame`)
    /// and freed before the CWBVH conversion.
    fn build_tree(
        prims: &[PackedPrim],
        tables: &Tables,
        frame: &RayFrame,
        settings: BuildSettings,
        chunked_min: usize,
    ) -> (Tree, Vec<u32>, usize) {
        if prims.is_empty() {
            return (Tree::Empty, Vec::new(), 0);
        }
        let n = prims.len();
        // A row's candidates are one 64-bit mask.
        if n <= settings.linear_max_prims.min(SphereRow::MAX) {
            // Input order, as the brute-force reference.
            return (Tree::Linear, (0..n as u32).collect(), 0);
        }
        let quality = settings.quality;
        let check_permutation = |order: &[u32]| {
            let mut seen = vec![false; n];
            for &i in order {
                assert!(
                    !std::mem::replace(&mut seen[i as usize], true),
                    "primitive {i} referenced twice"
                );
            }
            assert!(seen.iter().all(|&s| s), "every primitive is in the BVH");
        };
        if n >= chunked_min.max(2 * chunked::CHUNKS)
            && let Some(wide) = chunked::build_chunked(prims, tables, frame, quality)
        {
            check_permutation(&wide.primitive_indices);
            let order = wide.primitive_indices.clone();
            return (Tree::Wide(wide), order, chunked::CHUNKS);
        }
        let boxes: Vec<Aabb> = prims
            .iter()
            .map(|p| {
                let (lo, hi) = p.bounds(tables);
                frame.pad_box(lo, hi)
            })
            .collect();
        let params = quality.params();
        let indices: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut bvh2 = PlocBuilder::with_capacity(boxes.len()).build(
            params.ploc_search_distance,
            &boxes,
            indices,
            params.sort_precision,
            params.search_depth_threshold,
        );
        ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
        drop(boxes);
        if n > 1 {
            let wide = bvh2_to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, 3), true, false);
            if cwbvh_depth(&wide) < CWBVH_STACK {
                check_permutation(&wide.primitive_indices);
                let order = wide.primitive_indices.clone();
                return (Tree::Wide(wide), order, 0);
            }
        }
        bvh2.max_depth = bvh2_depth(&bvh2) as usize + 1;
        check_permutation(&bvh2.primitive_indices);
        let order = bvh2.primitive_indices.clone();
        // Leaves index `primitive_indices` slots; after reordering slot = primitive.
        (Tree::Binary(bvh2), order, 0)
    }

    /// Heap bytes held after the build (see [`MemoryStats`]).
    fn memory(&self) -> MemoryStats {
        use std::mem::size_of;
        let tree_bytes = match &self.tree {
            Tree::Empty | Tree::Linear => 0,
            Tree::Wide(b) => b.nodes.len() * size_of::<CwBvhNode>() + b.primitive_indices.len() * 4,
            Tree::Binary(b) => {
                b.nodes.len() * size_of::<obvhs::bvh2::node::Bvh2Node>()
                    + (b.primitive_indices.len() + b.parents.len() + b.primitives_to_nodes.len())
                        * 4
            }
        };
        MemoryStats {
            primitive_bytes: self.prims.len() * size_of::<PackedPrim>() + self.dups.bytes(),
            tree_bytes,
            mesh_bytes: self.tables.meshes.iter().map(|m| m.heap_bytes()).sum(),
        }
    }
}

/// Reorders `v` so that `v[slot]` becomes the old `v[order[slot]]` (`order` a permutation),
/// in place: one bit per element instead of a second copy of `v`.
pub(crate) fn permute_in_place<T: Copy>(v: &mut [T], order: &[u32]) {
    assert_eq!(v.len(), order.len());
    let mut done = vec![0u64; v.len().div_ceil(64)];
    for start in 0..v.len() {
        if done[start / 64] & (1 << (start % 64)) != 0 {
            continue;
        }
        // Follow the cycle through `start`: each slot takes the element its order names.
        let first = v[start];
        let mut slot = start;
        loop {
            done[slot / 64] |= 1 << (slot % 64);
            let from = order[slot] as usize;
            if from == start {
                v[slot] = first;
                break;
            }
            v[slot] = v[from];
            slot = from;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_in_place_gathers() {
        // A few cycles of different lengths and fixed points.
        let order = [3u32, 0, 1, 2, 4, 6, 5, 9, 7, 8];
        let mut v: Vec<u32> = (0..10).map(|i| 100 + i).collect();
        let want: Vec<u32> = order.iter().map(|&i| 100 + i).collect();
        permute_in_place(&mut v, &order);
        assert_eq!(v, want);
        // A pseudo-random permutation of 1,000 (more than one bit word).
        let mut order: Vec<u32> = (0..1000).collect();
        let mut x = 12345u64;
        for i in (1..order.len()).rev() {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            order.swap(i, (x >> 33) as usize % (i + 1));
        }
        let mut v: Vec<u64> = (0..1000).map(|i| i * 7).collect();
        permute_in_place(&mut v, &order);
        assert!(v.iter().zip(&order).all(|(&a, &o)| a == u64::from(o) * 7));
        // Hundreds of short cycles (many more than the lanes moved at once) among fixed points:
        // each block of 1–17 slots rotated by one, every fifth block left alone.
        let mut order: Vec<u32> = Vec::new();
        let mut block = 0u32;
        while order.len() < 5000 {
            let (first, len) = (order.len() as u32, 1 + block % 17);
            for k in 0..len {
                let rotated = if block.is_multiple_of(5) {
                    k
                } else {
                    (k + 1) % len
                };
                order.push(first + rotated);
            }
            block += 1;
        }
        let mut v: Vec<u64> = (0..order.len() as u64).map(|i| i * 3 + 1).collect();
        permute_in_place(&mut v, &order);
        assert!(
            v.iter()
                .zip(&order)
                .all(|(&a, &o)| a == u64::from(o) * 3 + 1)
        );
    }
}
