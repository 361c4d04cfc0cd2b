//! The accelerator: the one place that answers "what does this ray hit?" for a whole scene.
//!
//! One obvhs BVH (a compressed 8-wide CWBVH, Ylitie, Karras, Laine, HPG 2017, built by PLOC,
//! Meister & Bittner 2018) over every bounded primitive — spheres, triangles and the grid
//! triangles of parametric surfaces — built once. Primitives are stored in the BVH's leaf order
//! (obvhs `primitive_indices`), so a leaf's primitives are read contiguously with no index
//! indirection (obvhs.md: indirection costs 10–17 %); each keeps its input index for
//! [`SurfaceHit::prim`]. Planes (unbounded) are tested in a short list beside the BVH. Scenes
//! of ≥ 262,144 bounded primitives are built in 8 spatial chunks stitched under one root
//! (`build.rs`), which bounds the build's memory (docs/performance.md, "Memory").
//! Queries:
//! - [`Accel::closest_hit`]: the nearest surface with `0 < t < t_max`;
//! - [`Accel::occluded`]: any surface on the segment (the shadow query; stops at the first);
//! - [`Accel::visit_crossings`]: every surface on the segment with its crossing count, for
//!   shadows through transmissive materials.
//!
//! Guards against obvhs 0.4.0's traps (obvhs.md §4), each tested in `tests.rs`:
//! - −0.0 direction components: removed by `illum_math::Ray::new` (`d + 0.0`);
//! - the `1/d` clamp, the 1e-4 near clamp and unwidened boxes: our own obvhs ray and padded
//!   boxes ([`frame`]);
//! - Möller–Trumbore cracks: never used; the closure runs illum's watertight test;
//! - identical primitives (chain trees): bit-identical duplicates are dropped at build and
//!   reported in [`BuildStats::duplicates_dropped`];
//! - the CWBVH's fixed 32-entry traversal stack: the tree's depth is measured after the build,
//!   and a tree too deep for it is traversed as the BVH2 it was converted from (whose stack is
//!   sized from the depth) instead;
//! - pre-split duplicates in `primitive_indices`: none, since the build runs PLOC on our own
//!   boxes (obvhs only pre-splits triangles in `build_cwbvh_from_tris`); checked at build.
//!
//! Ties: hits at the same `t` are ordered by (input index, grid slot), so the BVH returns
//! exactly what the brute-force reference [`BruteForce`] returns, in any traversal order.

mod brute;
mod build;
mod frame;
mod prim;
#[cfg(test)]
pub(crate) mod tests;

pub use brute::BruteForce;
pub use frame::PAD_RELATIVE;

use crate::shape::{Plane, Shape, ShapeHit, WatertightRay};
use crate::{MaterialId, SurfaceHit};
use frame::{Prepared, RayFrame};
use illum_math::{Ray, Vec3A};
// `obvhs::traverse!` names `UVec2` unqualified.
use glam::UVec2;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::ploc::PlocBuilder;
use obvhs::ray::RayHit;
use prim::{Dups, Prim, Tables};
use std::ops::ControlFlow;
use std::time::Instant;

/// A shape with its material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub material: MaterialId,
}

/// BVH build effort, mapped to obvhs's presets (`BvhBuildParams::{fast,medium,slow}_build`).
/// obvhs.md measured `slow` at ≈1.7× `medium`'s build time with no traversal gain, and `fast`
/// at 5–11 % below `medium`. `slow`'s triangle pre-splitting does not apply (our build is over
/// boxes), so no primitive is ever referenced twice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BvhQuality {
    Fast,
    #[default]
    Medium,
    Slow,
}

impl BvhQuality {
    pub fn params(self) -> BvhBuildParams {
        match self {
            BvhQuality::Fast => BvhBuildParams::fast_build(),
            BvhQuality::Medium => BvhBuildParams::medium_build(),
            BvhQuality::Slow => BvhBuildParams::slow_build(),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            BvhQuality::Fast => "fast",
            BvhQuality::Medium => "medium",
            BvhQuality::Slow => "slow",
        }
    }
}

/// Bounded primitives up to which the accelerator tests every primitive in a row instead of
/// traversing a BVH ([`TreeLayout::Linear`]). A CWBVH node test decodes and slab-tests eight
/// child boxes and orders the hit ones before a single primitive test runs; for a handful of
/// spheres that costs more than the primitive tests it saves. Measured with callgrind (whole
/// process, 400×300, 1 thread; docs/performance.md): the Whitted peer scene (3 spheres) takes
/// 281 M instructions linearly against 368 M through the CWBVH, the local one 145 M against
/// 196 M; on random-sphere scenes the two cross between 8 and 12 spheres (8: 187 M vs 190 M,
/// 12: 224 M vs 197 M). pbrt-v4 reaches the same end with `maxPrimsInNode` (one leaf).
pub const LINEAR_MAX_PRIMS: usize = 8;

/// How to build the accelerator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BuildSettings {
    pub quality: BvhQuality,
    /// Scenes with at most this many bounded primitives get [`TreeLayout::Linear`]; 0 always
    /// builds a BVH (tests use it to exercise the tree on small inputs).
    pub linear_max_prims: usize,
}

impl Default for BuildSettings {
    fn default() -> BuildSettings {
        BuildSettings {
            quality: BvhQuality::default(),
            linear_max_prims: LINEAR_MAX_PRIMS,
        }
    }
}

/// Which tree the queries traverse.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TreeLayout {
    /// No bounded primitive.
    #[default]
    Empty,
    /// No tree: at most [`BuildSettings::linear_max_prims`] primitives, each tested in turn.
    Linear,
    /// The CWBVH (the normal case).
    Wide,
    /// The BVH2, because the CWBVH was at least 32 levels deep (its traversal stack has 32
    /// entries and silently drops subtrees beyond that, obvhs.md §4.5).
    Binary,
}

/// What the build did, for `--stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Wall time of [`Accel::build_with`]: expansion, tessellation, boxes, BVH, reordering.
    pub build_seconds: f64,
    /// Nodes of the traversed tree.
    pub node_count: usize,
    /// Primitives in the BVH (after expansion into grid triangles and deduplication).
    pub primitive_count: usize,
    /// Input primitives that were bit-identical copies of an earlier one (a duplicated
    /// parametric surface counts once per grid triangle).
    pub duplicates_dropped: usize,
    /// Input planes, tested beside the BVH.
    pub plane_count: usize,
    /// Parametric surfaces and the grid triangles they contributed.
    pub surface_count: usize,
    pub grid_triangles: usize,
    /// Triangles contributed by meshes, and zero-area mesh triangles skipped (never hit).
    pub mesh_triangles: usize,
    pub mesh_degenerate_skipped: usize,
    /// Depth of the traversed tree (inner-node levels below the root).
    pub tree_depth: u32,
    pub layout: TreeLayout,
    pub quality: BvhQuality,
    /// Box padding used, world units (see `frame`).
    pub box_padding: f32,
    /// Spatial chunks the tree was built in (`build.rs`: 8 for scenes of ≥ 262,144 bounded
    /// primitives, to bound the build's memory), 0 for a one-piece build.
    pub chunks: usize,
    /// What the built accelerator keeps in memory.
    pub memory: MemoryStats,
}

/// Heap bytes the accelerator holds after the build (lengths × element sizes; capacities are
/// trimmed), for `--stats` and docs/performance.md's memory breakdown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryStats {
    /// Bounded primitives in leaf order (64 bytes each: vertex copy, ids, material) and the
    /// duplicate table.
    pub primitive_bytes: usize,
    /// The traversed tree: nodes and leaf-order indices (CWBVH nodes are 80 bytes).
    pub tree_bytes: usize,
    /// Meshes the primitives refer to, each counted once: positions and normals (16 bytes
    /// each), index triples (12 bytes per triangle, twice with normals), per-face materials.
    pub mesh_bytes: usize,
}

#[derive(Clone, Default)]
enum Tree {
    #[default]
    Empty,
    Linear,
    Wide(CwBvh),
    Binary(Bvh2),
}

impl std::fmt::Debug for Tree {
    // obvhs's `Bvh2` has no `Debug`; the node arrays are not worth printing anyway.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Tree::Empty => f.write_str("Tree::Empty"),
            Tree::Linear => f.write_str("Tree::Linear"),
            Tree::Wide(b) => write!(f, "Tree::Wide({} nodes)", b.nodes.len()),
            Tree::Binary(b) => write!(f, "Tree::Binary({} nodes)", b.nodes.len()),
        }
    }
}

/// The scene's geometry, ready for queries. Immutable once built, so it is shared by all render
/// threads without locks.
#[derive(Clone, Debug)]
pub struct Accel {
    tree: Tree,
    /// Bounded primitives in BVH leaf order.
    prims: Vec<Prim>,
    /// Dropped duplicates, by the leaf slot of the primitive they duplicate.
    dups: Dups,
    tables: Tables,
    planes: Vec<(Plane, MaterialId, u32)>,
    frame: RayFrame,
    input_len: usize,
    stats: BuildStats,
}

impl Default for Accel {
    fn default() -> Accel {
        Accel::build(&[])
    }
}

/// The running closest hit: ordered by `(t, input, sub)` so that every visiting order agrees.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Best {
    t_max: f32,
    hit: Option<(ShapeHit, u32, usize)>,
}

impl Best {
    #[inline(always)]
    pub fn new(t_max: f32) -> Best {
        Best { t_max, hit: None }
    }

    /// The `t_max` to test the next primitive with: a hit at exactly the current best `t` must
    /// still be returned, to be compared by index.
    #[inline(always)]
    pub fn limit(&self) -> f32 {
        match &self.hit {
            Some((h, _, _)) => h.t.next_up(),
            None => self.t_max,
        }
    }

    /// Offers a hit of primitive `slot` (input index `input`); true when it became the best.
    #[inline(always)]
    pub fn offer(&mut self, h: ShapeHit, input: u32, slot: usize) -> bool {
        let better = match &self.hit {
            None => true,
            Some((b, bi, _)) => (h.t, input, h.sub) < (b.t, *bi, b.sub),
        };
        if better {
            self.hit = Some((h, input, slot));
        }
        better
    }
}

/// The closest-hit test of the primitive at `slot` against the best hit so far, for a tree
/// traversal: its scaled distance (`t·κ`, the traversal's units) when it became the best. One
/// body for the CWBVH loop and the BVH2 closure; inlined into both.
#[inline(always)]
fn closest_test(
    prims: &[Prim],
    tables: &Tables,
    ray: &Ray,
    wray: &WatertightRay,
    kappa: f32,
    best: &mut Best,
    slot: usize,
) -> Option<f32> {
    let p = &prims[slot];
    let h = p.intersect_in_tree(tables, ray, wray, best.limit())?;
    best.offer(h, p.input, slot).then_some(h.t * kappa)
}

/// Iterative depth of a CWBVH (inner levels below the root), as `CwBvh::validate` counts it.
fn cwbvh_depth(bvh: &CwBvh) -> u32 {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut max = 0;
    let mut stack = vec![(0u32, 0u32)];
    while let Some((node, depth)) = stack.pop() {
        max = max.max(depth);
        let n = &bvh.nodes[node as usize];
        for ch in 0..8 {
            if n.child_meta[ch] != 0 && n.imask & (1 << ch) != 0 {
                stack.push((n.child_node_index(ch), depth + 1));
            }
        }
    }
    max
}

/// Iterative depth of a BVH2 (edges on the longest root-to-leaf path).
fn bvh2_depth(bvh: &Bvh2) -> u32 {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut max = 0;
    let mut stack = vec![(0u32, 0u32)];
    while let Some((node, depth)) = stack.pop() {
        max = max.max(depth);
        let n = &bvh.nodes[node as usize];
        if !n.is_leaf() {
            stack.push((n.first_index, depth + 1));
            stack.push((n.first_index + 1, depth + 1));
        }
    }
    max
}

/// obvhs's CWBVH traversal stack size (`cwbvh::TRAVERSAL_STACK_SIZE`, obvhs 0.4.0).
const CWBVH_STACK: u32 = 32;

impl Accel {
    /// Builds the accelerator over `prims` with the default settings (medium quality);
    /// [`SurfaceHit::prim`] indexes into this slice.
    pub fn build(prims: &[Primitive]) -> Accel {
        Accel::build_with(prims, BuildSettings::default())
    }

    pub fn build_with(prims: &[Primitive], settings: BuildSettings) -> Accel {
        Accel::build_chunked_from(prims, settings, build::CHUNKED_MIN)
    }

    /// [`Accel::build_with`], building in chunks from `chunked_min` bounded primitives on
    /// (tests force the chunked build on small scenes with it).
    pub(crate) fn build_chunked_from(
        prims: &[Primitive],
        settings: BuildSettings,
        chunked_min: usize,
    ) -> Accel {
        let start = Instant::now();
        let mut ex = prim::expand(prims, true);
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
        build::permute_in_place(&mut ex.prims, &order);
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
        let mut accel = Accel {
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
    /// ([`build::build_chunked`]); boxes are made here from the primitives (padded by `frame`)
    /// and freed before the CWBVH conversion.
    fn build_tree(
        prims: &[Prim],
        tables: &Tables,
        frame: &RayFrame,
        settings: BuildSettings,
        chunked_min: usize,
    ) -> (Tree, Vec<u32>, usize) {
        if prims.is_empty() {
            return (Tree::Empty, Vec::new(), 0);
        }
        let n = prims.len();
        if n <= settings.linear_max_prims {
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
        if n >= chunked_min.max(2 * build::CHUNKS)
            && let Some(wide) = build::build_chunked(prims, tables, frame, quality)
        {
            check_permutation(&wide.primitive_indices);
            let order = wide.primitive_indices.clone();
            return (Tree::Wide(wide), order, build::CHUNKS);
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

    /// What the build did.
    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }

    /// Number of input primitives, bounded and unbounded (dropped duplicates included).
    pub fn len(&self) -> usize {
        self.input_len
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `used[m]` is true when some primitive carries material `m` (of `material_count`).
    pub fn used_materials(&self, material_count: usize) -> Vec<bool> {
        let mut used = vec![false; material_count];
        let all = self
            .planes
            .iter()
            .map(|p| p.1)
            .chain(self.prims.iter().map(|p| p.material))
            .chain(self.dups.iter().map(|d| d.material));
        for m in all {
            if let Some(u) = used.get_mut(m as usize) {
                *u = true;
            }
        }
        used
    }

    /// Runs obvhs's own structural checks on the built tree (panics on a violation) and
    /// returns its depth. For tests: it walks every node.
    pub fn validate(&self) -> u32 {
        let boxes: Vec<Aabb> = self
            .prims
            .iter()
            .map(|p| {
                let (lo, hi) = p.bounds(&self.tables);
                self.frame.pad_box(lo, hi)
            })
            .collect();
        match &self.tree {
            Tree::Empty | Tree::Linear => 0,
            Tree::Wide(b) => b.validate(&boxes, true).max_depth,
            Tree::Binary(b) => {
                b.validate(&boxes, true, false);
                bvh2_depth(b)
            }
        }
    }

    /// Closest bounded hit on the prepared ray (`t` on `prep.ray`), as `(hit, slot)`.
    #[inline]
    fn closest_bounded(&self, prep: &Prepared) -> Option<(ShapeHit, usize)> {
        let (prims, surfaces, ray, kappa) = (&self.prims, &self.tables, &prep.ray, prep.kappa);
        let mut best = Best::new(prep.t_max);
        if let Tree::Linear = self.tree {
            // The traversal closure's body, written out so it inlines (a closure call per
            // primitive was a tenth of a 3-sphere render's instructions).
            for (slot, p) in prims.iter().enumerate() {
                if let Some(h) = p.intersect(surfaces, ray, best.limit()) {
                    best.offer(h, p.input, slot);
                }
            }
            return best.hit.map(|(h, _, slot)| (h, slot));
        }
        // Trees only: a scene of spheres small enough for the linear layout would pay the
        // triangle set-up for nothing.
        let wray = WatertightRay::new(ray);
        let mut closure = |_: &obvhs::ray::Ray, slot: usize| -> f32 {
            closest_test(prims, surfaces, ray, &wray, kappa, &mut best, slot)
                .unwrap_or(f32::INFINITY)
        };
        let mut rh = RayHit::none();
        match &self.tree {
            Tree::Empty | Tree::Linear => {}
            Tree::Wide(b) => {
                // obvhs's `traverse!` with the primitive test written into the loop: the same
                // traversal as `CwBvh::ray_traverse` (obvhs's own body of it), whose closure
                // call LLVM left out of line — spilling the traversal's SSE state at every
                // primitive. Accepting `t < tmax` is `ray_traverse`'s rule.
                let mut traverse_ray = self.frame.bvh_ray(prep)?;
                let mut state = b.new_traversal(traverse_ray.direction);
                let mut node;
                obvhs::traverse!(
                    b,
                    node,
                    state,
                    node.intersect_ray(&traverse_ray, state.oct_inv4),
                    {
                        let slot = state.primitive_id as usize;
                        if let Some(t) =
                            closest_test(prims, surfaces, ray, &wray, kappa, &mut best, slot)
                        {
                            traverse_ray.tmax = traverse_ray.tmax.min(t);
                        }
                    }
                );
            }
            Tree::Binary(b) => {
                b.ray_traverse(self.frame.bvh_ray(prep)?, &mut rh, &mut closure);
            }
        }
        best.hit.map(|(h, _, slot)| (h, slot))
    }

    /// The nearest hit with `0 < t < t_max`.
    pub fn closest_hit(&self, ray: &Ray, t_max: f32) -> Option<SurfaceHit> {
        let bounded = self.frame.prepare(ray, t_max).and_then(|prep| {
            let (h, slot) = self.closest_bounded(&prep)?;
            let t = prep.shift + h.t;
            (t < t_max).then_some((prep, h, slot, t))
        });
        finish_closest(ray, t_max, bounded, &self.planes, |slot| {
            (&self.prims[slot], &self.tables)
        })
    }

    /// True when any surface lies on the segment `0 < t < t_max`.
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if self
            .planes
            .iter()
            .any(|(p, _, _)| p.intersect(ray, t_max).is_some())
        {
            return true;
        }
        let Some(prep) = self.frame.prepare(ray, t_max) else {
            return false;
        };
        let (prims, surfaces, pray) = (&self.prims, &self.tables, &prep.ray);
        let blocks = |h: Option<ShapeHit>| h.is_some_and(|h| prep.shift + h.t < t_max);
        if let Tree::Linear = self.tree {
            return prims
                .iter()
                .any(|p| blocks(p.intersect(surfaces, pray, prep.t_max)));
        }
        let wray = WatertightRay::new(pray);
        // obvhs stops an any-hit traversal at the first `t` below the ray's `tmax`.
        let closure = |_: &obvhs::ray::Ray, slot: usize| -> f32 {
            if blocks(prims[slot].intersect_in_tree(surfaces, pray, &wray, prep.t_max)) {
                0.0
            } else {
                f32::INFINITY
            }
        };
        match &self.tree {
            Tree::Empty | Tree::Linear => false,
            Tree::Wide(b) => {
                // As in `closest_bounded`: `CwBvh::ray_traverse_miss`'s body, the test inline.
                let Some(traverse_ray) = self.frame.bvh_ray(&prep) else {
                    return false;
                };
                let mut state = b.new_traversal(traverse_ray.direction);
                let mut node;
                let mut hit = false;
                'traversal: {
                    obvhs::traverse!(
                        b,
                        node,
                        state,
                        node.intersect_ray(&traverse_ray, state.oct_inv4),
                        {
                            let p = &prims[state.primitive_id as usize];
                            if blocks(p.intersect_in_tree(surfaces, pray, &wray, prep.t_max)) {
                                hit = true;
                                break 'traversal;
                            }
                        }
                    );
                }
                hit
            }
            Tree::Binary(b) => self
                .frame
                .bvh_ray(&prep)
                .is_some_and(|r| !b.ray_traverse_miss(r, closure)),
        }
    }

    /// Calls `visit(material, crossings)` for every primitive the segment `0 < t < t_max`
    /// crosses (in no particular order; each primitive once, a dropped duplicate with its own
    /// material); stops as soon as `visit` breaks. Returns `true` when the walk completed.
    pub fn visit_crossings(
        &self,
        ray: &Ray,
        t_max: f32,
        mut visit: impl FnMut(MaterialId, u32) -> ControlFlow<()>,
    ) -> bool {
        for (p, m, _) in &self.planes {
            if p.intersect(ray, t_max).is_some() && visit(*m, 1).is_break() {
                return false;
            }
        }
        let Some(prep) = self.frame.prepare(ray, t_max) else {
            return true;
        };
        let (prims, surfaces, dups, pray) = (&self.prims, &self.tables, &self.dups, &prep.ray);
        // True to go on.
        let mut visit_slot = |slot: usize| -> bool {
            let p = &prims[slot];
            let n = p.crossings(surfaces, pray, prep.t_max);
            if n > 0 {
                if visit(p.material, n).is_break() {
                    return false;
                }
                for d in dups.of(slot) {
                    if visit(d.material, n).is_break() {
                        return false;
                    }
                }
            }
            true
        };
        // obvhs stops an any-hit traversal at the first `t` below the ray's `tmax`.
        let closure = |_: &obvhs::ray::Ray, slot: usize| -> f32 {
            if visit_slot(slot) { f32::INFINITY } else { 0.0 }
        };
        match &self.tree {
            Tree::Empty => true,
            Tree::Linear => (0..prims.len()).all(visit_slot),
            Tree::Wide(b) => self
                .frame
                .bvh_ray(&prep)
                .is_none_or(|r| b.ray_traverse_miss(r, closure)),
            Tree::Binary(b) => self
                .frame
                .bvh_ray(&prep)
                .is_none_or(|r| b.ray_traverse_miss(r, closure)),
        }
    }
}

/// Shared by [`Accel`] and [`BruteForce`]: planes against the best bounded hit, then the full
/// record for the winner.
#[inline]
pub(crate) fn finish_closest<'a>(
    ray: &Ray,
    t_max: f32,
    bounded: Option<(Prepared, ShapeHit, usize, f32)>,
    planes: &[(Plane, MaterialId, u32)],
    prim_at: impl Fn(usize) -> (&'a Prim, &'a Tables),
) -> Option<SurfaceHit> {
    // Planes compete in the caller's t; a plane at exactly the bounded t wins on a lower input.
    let mut best_plane: Option<(ShapeHit, usize)> = None;
    let mut best_key = bounded
        .as_ref()
        .map(|(_, _, slot, t)| (*t, prim_at(*slot).0.input));
    for (k, (p, _, input)) in planes.iter().enumerate() {
        let limit = best_key.map_or(t_max, |(t, _)| t.next_up());
        if let Some(h) = p.intersect(ray, limit)
            && best_key.is_none_or(|b| (h.t, *input) < b)
        {
            best_key = Some((h.t, *input));
            best_plane = Some((h, k));
        }
    }
    if let Some((h, k)) = best_plane {
        let (p, material, input) = &planes[k];
        let g = p.surface(ray, h);
        return Some(SurfaceHit {
            t: h.t,
            point: g.point,
            point_error: g.point_error,
            geom_normal: g.geom_normal,
            shading_normal: g.shading_normal,
            uv: g.uv,
            front_face: g.geom_normal.dot(ray.dir) < 0.0,
            prim: *input,
            material: *material,
            refine_fallback: false,
        });
    }
    let (prep, h, slot, t) = bounded?;
    let (p, surfaces) = prim_at(slot);
    let g = p.surface(surfaces, &prep.ray, h);
    Some(SurfaceHit {
        t,
        point: g.point,
        point_error: g.point_error,
        geom_normal: g.geom_normal,
        shading_normal: g.shading_normal,
        uv: g.uv,
        front_face: p.front_face(&prep.ray, &h, g.geom_normal),
        prim: p.input,
        material: p.material,
        refine_fallback: g.refine_fallback,
    })
}

/// **For benchmarks only**: the raw obvhs traversal of an [`Accel`]'s own tree, to measure how
/// close the project's query path comes to obvhs's ceiling on the same rays (`benches/bvh.rs`).
///
/// "Raw" means: obvhs's own ray (`obvhs::ray::Ray::new`, its `1/d` clamp included), the same
/// CWBVH (or BVH2) the queries use, and a closure that only runs a triangle test on a
/// contiguous array in leaf order — obvhs's `Triangle::intersect` (Möller–Trumbore, the
/// closure obvhs's own benchmarks use) or illum's watertight test ([`RawTraversal::closest_watertight`]).
/// No scene-box clip, no ray frame, no tie ordering, no hit record, no planes. Only triangle
/// primitives are kept (spheres and cells are skipped), so it is meaningful for meshes.
/// Not a query API: it ignores every guard listed in the module doc.
pub struct RawTraversal<'a> {
    tree: &'a Tree,
    mt: Vec<obvhs::triangle::Triangle>,
    wt: Vec<crate::shape::Triangle>,
}

impl Accel {
    /// See [`RawTraversal`] (benchmarks only).
    pub fn raw_traversal(&self) -> RawTraversal<'_> {
        let wt: Vec<crate::shape::Triangle> = self
            .prims
            .iter()
            .map(|p| {
                // A triangle no ray can hit: spheres are not part of the raw measurement.
                p.triangle().unwrap_or(crate::shape::Triangle {
                    p0: Vec3A::splat(f32::NAN),
                    p1: Vec3A::splat(f32::NAN),
                    p2: Vec3A::splat(f32::NAN),
                })
            })
            .collect();
        let mt = wt
            .iter()
            .map(|t| obvhs::triangle::Triangle {
                v0: t.p0,
                v1: t.p1,
                v2: t.p2,
            })
            .collect();
        RawTraversal {
            tree: &self.tree,
            mt,
            wt,
        }
    }
}

impl RawTraversal<'_> {
    /// Closest `t` (∞ on a miss) of obvhs's traversal with obvhs's Möller–Trumbore closure.
    #[inline]
    pub fn closest(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> f32 {
        let tris = &self.mt;
        self.traverse(origin, dir, t_max, |r, id| tris[id].intersect(r))
    }

    /// As [`RawTraversal::closest`] with illum's watertight triangle test in the closure.
    #[inline]
    pub fn closest_watertight(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> f32 {
        let tris = &self.wt;
        self.traverse(origin, dir, t_max, |r, id| {
            let ir = Ray {
                origin: r.origin,
                dir: r.direction,
            };
            tris[id]
                .intersect(&ir, r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
    }

    /// obvhs's closest-hit traversal of the tree with the leaf test `f`.
    #[inline]
    fn traverse(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        t_max: f32,
        f: impl Fn(&obvhs::ray::Ray, usize) -> f32,
    ) -> f32 {
        let mut ray = obvhs::ray::Ray::new(origin, dir, 0.0, t_max);
        let mut rh = RayHit::none();
        match self.tree {
            Tree::Empty => {}
            Tree::Linear => {
                for id in 0..self.wt.len() {
                    ray.tmax = ray.tmax.min(f(&ray, id));
                }
                rh.t = if ray.tmax < t_max {
                    ray.tmax
                } else {
                    f32::INFINITY
                };
            }
            Tree::Wide(b) => {
                b.ray_traverse(ray, &mut rh, &f);
            }
            Tree::Binary(b) => {
                b.ray_traverse(ray, &mut rh, &f);
            }
        }
        rh.t
    }

    /// True when obvhs's any-hit traversal (Möller–Trumbore closure) finds a blocker in
    /// `[0, t_max]`.
    #[inline]
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> bool {
        let ray = obvhs::ray::Ray::new(origin, dir, 0.0, t_max);
        let tris = &self.mt;
        let f = |r: &obvhs::ray::Ray, id: usize| tris[id].intersect(r);
        match self.tree {
            Tree::Empty => false,
            Tree::Linear => (0..tris.len()).any(|id| f(&ray, id) < t_max),
            Tree::Wide(b) => !b.ray_traverse_miss(ray, f),
            Tree::Binary(b) => !b.ray_traverse_miss(ray, f),
        }
    }
}
