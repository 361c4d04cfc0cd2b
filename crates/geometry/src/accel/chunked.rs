//! The chunked build of large scenes, for memory (docs/performance.md, "Memory").
//!
//! obvhs builds a CWBVH in three steps that each hold the whole scene: PLOC (boxes, two node
//! buffers, Morton codes and the BVH2 at once: ≈ 250 bytes per primitive), reinsertion, and the
//! BVH2 → CWBVH conversion (the BVH2 plus a 56-byte cost/decision record per BVH2 node: ≈ 210
//! bytes per primitive). For a million triangles those transients are most of the process's
//! peak. A large scene is therefore built in [`CHUNKS`] spatial chunks: the primitives are split
//! at centroid medians (the first three levels of a top-down object-median build), each chunk
//! goes through obvhs's full pipeline on its own, and the chunk CWBVHs are stitched under one
//! 8-wide root node as they are made. At most two chunks' transients exist at a time (one in
//! PLOC, the one before it in the CWBVH conversion), so they shrink about fourfold; the tree differs from the one-piece build only above the chunk roots, at
//! the same traversal speed (docs/performance.md, "Memory").
//!
//! The stitched root is encoded as obvhs encodes every node (Ylitie, Karras, Laine, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017, §3.1): an origin
//! `p`, per-axis power-of-two scales `2^e` with `p + 255·2^e` covering the node, child boxes
//! quantised outward to 8 bits, and children assigned to the slots whose octant direction their
//! centroid best matches (the paper's greedy ordering, §3.2), so traversal visits them near to
//! far.

use super::frame::RayFrame;
use super::prim::{PackedPrim, Tables};
use super::types::{BvhQuality, CWBVH_STACK, cwbvh_depth};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ploc::PlocBuilder;
use rayon::prelude::*;
use split::median_split;

mod split;

/// Number of chunks of a chunked build: one full root node.
pub(crate) const CHUNKS: usize = 8;

/// Scenes with at least this many bounded primitives are built in chunks (≥ 32,768 per chunk:
/// far above the sizes where the top levels' shape matters for speed; below it the one-piece
/// build's transients are a few tens of megabytes at most).
pub(crate) const CHUNKED_MIN: usize = 1 << 18;

/// Builds the CWBVH of `prims` in [`CHUNKS`] chunks, stitched under one root as they are
/// built. `None` when the stitched tree would be too deep for obvhs's 32-entry CWBVH traversal
/// stack (the caller then builds in one piece, with its BVH2 fallback).
///
/// Memory: the chunks are built in slot order into the final node and index arrays, reusing
/// one PLOC builder, two BVH2s and one box buffer (equal-sized chunks: each chunk's transients
/// land where the one-before-last's were freed).
pub(crate) fn build_chunked(
    prims: &[PackedPrim],
    tables: &Tables,
    frame: &RayFrame,
    quality: BvhQuality,
) -> Option<CwBvh> {
    let padded = |i: u32| {
        let (lo, hi) = prims[i as usize].bounds(tables);
        frame.pad_box(lo, hi)
    };
    let n = prims.len();
    // Boxes are recomputed where needed rather than kept (32 B per primitive): freeing an array
    // that size would also raise glibc's mmap threshold past every chunk transient, which then
    // stays in the heap (~30 MB more at the peak on the 1M-triangle knot; docs/performance.md,
    // "Memory").
    let centroids: Vec<[f32; 3]> = (0..n as u32)
        .into_par_iter()
        .map(|i| padded(i).center().to_array())
        .collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let ranges = median_split(&mut order, &centroids, &padded, CHUNKS);
    drop(centroids);
    // Each chunk's primitives in ascending order: the chunk's boxes are then read nearly in
    // memory order, not at the random places a median selection leaves them (every box a cache
    // miss on a 64 MB primitive array). PLOC orders them by Morton code itself.
    let mut rest = &mut order[..];
    let mut parts = Vec::with_capacity(ranges.len());
    for r in &ranges {
        let (part, tail) = std::mem::take(&mut rest).split_at_mut(r.len());
        parts.push(part);
        rest = tail;
    }
    parts.into_par_iter().for_each(|part| part.sort_unstable());
    // The root first: it needs each chunk's box, and the chunk roots follow it in slot order.
    // (Box unions are exact min/max, so the parallel folds give the serial result.)
    let boxes: Vec<Aabb> = ranges
        .iter()
        .map(|r| {
            order[r.clone()]
                .par_iter()
                .fold(Aabb::empty, |b, &i| b.union(&padded(i)))
                .reduce(Aabb::empty, |a, b| a.union(&b))
        })
        .collect();
    let total = boxes.iter().fold(Aabb::empty(), |acc, b| acc.union(b));
    let slots = assign_slots(&boxes, &total);
    let chunks: Vec<usize> = slots.iter().flatten().copied().collect();
    let mut nodes = Vec::with_capacity(1 + chunks.len() + n / 4);
    nodes.push(root_node(&boxes, &total, &slots));
    nodes.resize(1 + chunks.len(), CwBvhNode::default());
    let mut primitive_indices: Vec<u32> = Vec::with_capacity(n);

    let params = quality.params();
    let largest = ranges.iter().map(|r| r.len()).max().unwrap_or(0);
    let mut ploc = PlocBuilder::with_capacity(largest);
    let mut reinsertion = ReinsertionOptimizer::default();
    let mut chunk_boxes: Vec<Aabb> = Vec::with_capacity(largest);
    // Two stages in a pipeline over both threads: while chunk j's BVH2 goes through obvhs's
    // CWBVH conversion (serial), chunk j + 1 goes through PLOC and reinsertion (parallel). So
    // two BVH2s exist at once (`built` waits for conversion, `building` is being made): ~12
    // bytes per scene triangle more at the peak than one chunk at a time, for about a third of
    // the build's time (docs/performance.md, "Memory"). The result is the serial build's.
    let mut building = (Bvh2::default(), Vec::<u32>::with_capacity(largest));
    let mut built = (Bvh2::default(), Vec::<u32>::with_capacity(largest));
    for step in 0..=chunks.len() {
        let next = chunks.get(step).map(|&c| &order[ranges[c].clone()]);
        let (bvh2, ids) = &mut building;
        let make = || {
            let Some(next) = next else { return };
            ids.clear();
            ids.extend_from_slice(next);
            chunk_boxes.clear();
            chunk_boxes.par_extend(ids.par_iter().map(|&i| padded(i)));
            // As `Accel::build_tree`: PLOC → reinsertion → conversion. (PLOC stores its
            // `indices` in the leaves as slots of `primitive_indices`, so they must be 0..n;
            // mapped through `ids` below, the stitched list is the leaf order of the whole
            // scene.)
            ploc.build_with_bvh(
                bvh2,
                params.ploc_search_distance,
                &chunk_boxes,
                (0..ids.len() as u32).collect(),
                params.sort_precision,
                params.search_depth_threshold,
            );
            reinsertion.run(bvh2, params.reinsertion_batch_ratio, None);
        };
        let convert = || {
            (step > 0).then(|| {
                bvh2_to_cwbvh(&built.0, params.max_prims_per_leaf.clamp(1, 3), true, false)
            })
        };
        // The conversion on this thread and PLOC on the pool: the converter's buffers then come
        // from one allocator arena every time (on a pool thread, glibc gives each its own
        // arena and the peak measured 10–20 MB higher).
        let mut wide = None;
        rayon::in_place_scope(|scope| {
            let mut make = make;
            scope.spawn(move |_| make());
            wide = convert();
        });
        if let Some(wide) = wide {
            if cwbvh_depth(&wide) + 1 >= CWBVH_STACK {
                return None;
            }
            // Chunk node k ≥ 1 goes to `base + k − 1`, its root to slot position `step`.
            let base = nodes.len() as u32;
            let first_prim = primitive_indices.len() as u32;
            let shift = |mut node: CwBvhNode| {
                node.child_base_idx = base + node.child_base_idx.saturating_sub(1);
                node.primitive_base_idx += first_prim;
                node
            };
            nodes[step] = shift(wide.nodes[0]);
            nodes.extend(wide.nodes[1..].iter().map(|&node| shift(node)));
            let ids = &built.1;
            primitive_indices.extend(wide.primitive_indices.iter().map(|&k| ids[k as usize]));
        }
        std::mem::swap(&mut building, &mut built);
    }
    nodes.shrink_to_fit();
    Some(CwBvh {
        nodes,
        primitive_indices,
        total_aabb: total,
        exact_node_aabbs: None,
        uses_spatial_splits: false,
    })
}

/// Slot `s`'s octant direction (as obvhs's converter: bit 2 = −x, bit 1 = −y, bit 0 = −z).
fn slot_direction(s: usize) -> [f32; 3] {
    let sign = |bit: usize| if s & bit != 0 { -1.0 } else { 1.0 };
    [sign(4), sign(2), sign(1)]
}

/// Greedy child-to-slot assignment (Ylitie et al. 2017 §3.2): repeatedly give the cheapest
/// free (child, slot) pair, the cost of child `c` in slot `s` being `(centre_c − centre)·dir(s)`
/// — the convention of obvhs's converter for every other node, which its octant-ordered
/// traversal expects (a child lands in the slot pointing away from it). Returns the child of
/// each slot.
fn assign_slots(children: &[Aabb], node: &Aabb) -> [Option<usize>; 8] {
    let centre = node.center();
    let mut cost = [[f32::MAX; 8]; 8];
    for (c, b) in children.iter().enumerate() {
        let v = b.center() - centre;
        for (s, slot) in cost[c].iter_mut().enumerate() {
            let d = slot_direction(s);
            *slot = d[0] * v.x + d[1] * v.y + d[2] * v.z;
        }
    }
    let mut slot_of_child = [None; 8];
    let mut child_of_slot = [None; 8];
    loop {
        let mut best: Option<(f32, usize, usize)> = None;
        for c in 0..children.len() {
            if slot_of_child[c].is_some() {
                continue;
            }
            for s in 0..8 {
                if child_of_slot[s].is_none() && best.is_none_or(|(b, _, _)| cost[c][s] < b) {
                    best = Some((cost[c][s], c, s));
                }
            }
        }
        let Some((_, c, s)) = best else { break };
        slot_of_child[c] = Some(s);
        child_of_slot[s] = Some(c);
    }
    child_of_slot
}

/// The quantisation grid of a node covering `b`: origin `p = b.min` and per-axis scales `2^e`,
/// the smallest powers of two with `p + 255·2^e ≥ b.max` (each checked in f32, so rounding in
/// the logarithm can only make a scale larger, never too small).
fn grid(b: &Aabb) -> ([f32; 3], [u8; 3]) {
    let (p, mx) = (b.min.to_array(), b.max.to_array());
    let mut e = [0u8; 3];
    for k in 0..3 {
        let extent = (mx[k] - p[k]).max(1e-20);
        let mut scale = (extent / 255.0).log2().ceil().exp2();
        while p[k] + 255.0 * scale < mx[k] {
            scale *= 2.0;
        }
        // A power of two: its biased exponent is the whole encoding (as `CwBvhNode::e`).
        e[k] = (scale.to_bits() >> 23) as u8;
    }
    (p, e)
}

/// The stitched root: an inner node whose children are the chunk roots (boxes `boxes`, the
/// slot of each given by `slots`), stored from node 1 on in slot order.
fn root_node(boxes: &[Aabb], total: &Aabb, slots: &[Option<usize>; 8]) -> CwBvhNode {
    let (p, e) = grid(total);
    let mut root = CwBvhNode {
        p: p.into(),
        e,
        imask: 0,
        child_base_idx: 1,
        primitive_base_idx: 0,
        ..CwBvhNode::default()
    };
    let scale = e.map(|x| f32::from_bits(u32::from(x) << 23));
    for (s, child) in slots.iter().enumerate() {
        let Some(c) = *child else { continue };
        let (lo, hi) = (boxes[c].min.to_array(), boxes[c].max.to_array());
        // Outward: floor of the low plane, ceiling of the high one, in units of the scale.
        let q = |k: usize| {
            let a = ((lo[k] - p[k]) / scale[k]).floor().clamp(0.0, 255.0) as u8;
            let b = ((hi[k] - p[k]) / scale[k]).ceil().clamp(0.0, 255.0) as u8;
            (a, b)
        };
        (root.child_min_x[s], root.child_max_x[s]) = q(0);
        (root.child_min_y[s], root.child_max_y[s]) = q(1);
        (root.child_min_z[s], root.child_max_z[s]) = q(2);
        root.imask |= 1 << s;
        // An inner child: priority bits 24 + slot, count bit set (obvhs's `child_meta`).
        root.child_meta[s] = (24 + s as u8) | 0b0010_0000;
    }
    root
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::Vec3A;

    #[test]
    fn grid_covers_the_box_with_a_power_of_two_scale() {
        for (lo, hi) in [
            ([0.0, 0.0, 0.0], [1.0, 255.0, 256.0]),
            ([-3.5, 1e-3, 7.0], [2.25, 1e-3, 7.0 + 1e-6]),
            ([1e6, -1e6, 0.1], [1e6 + 0.5, 1e6, 0.3]),
        ] {
            let b = Aabb::new(Vec3A::from_array(lo), Vec3A::from_array(hi));
            let (p, e) = grid(&b);
            assert_eq!(p, lo);
            for k in 0..3 {
                let s = f32::from_bits(u32::from(e[k]) << 23);
                assert!(p[k] + 255.0 * s >= hi[k], "axis {k}: {s}");
                // The smallest such power of two (exactly; a flat axis counts as 1e-20 wide).
                let extent = (f64::from(hi[k]) - f64::from(lo[k])).max(1e-20);
                assert!(255.0 * f64::from(s / 2.0) < extent, "axis {k}: {s}");
            }
        }
    }

    #[test]
    fn slots_follow_the_octant_directions() {
        // Eight children at the corners of a cube: each gets the slot of the opposite octant.
        let node = Aabb::new(Vec3A::splat(-2.0), Vec3A::splat(2.0));
        let corner = |s: usize| Vec3A::from_array(slot_direction(s));
        let children: Vec<Aabb> = (0..8)
            .map(|s| Aabb::new(corner(s) - 0.5, corner(s) + 0.5))
            .collect();
        let slots = assign_slots(&children, &node);
        for (s, c) in slots.iter().enumerate() {
            assert_eq!(*c, Some(7 - s));
        }
        // Fewer children than slots: each child once, the rest empty.
        let slots = assign_slots(&children[..3], &node);
        let mut got: Vec<usize> = slots.iter().flatten().copied().collect();
        got.sort();
        assert_eq!(got, vec![0, 1, 2]);
    }
}
