//! The accelerator's types: how to build it ([`BuildSettings`]), what the build did
//! ([`BuildStats`]), the tree the queries walk, and [`Accel`] itself with its accessors.

use super::frame::RayFrame;
use super::prim::{Dups, PackedPrim, Tables};
use crate::MaterialId;
use crate::shape::{Plane, SphereRow};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::CwBvh;

/// BVH build effort, mapped to obvhs's presets (`BvhBuildParams::{fast,medium,slow}_build`).
/// `medium` is the default: `slow` costs more build time for no traversal gain and `fast` traverses
/// a little slower (docs/obvhs.md, "Build presets"). `slow`'s triangle pre-splitting does not
/// apply (our build is over boxes), so no primitive is ever referenced twice.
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
/// Bounded primitives up to which the accelerator tests every primitive in a row instead of
/// traversing a BVH ([`TreeLayout::Linear`]). A CWBVH node test decodes and slab-tests eight
/// child boxes and orders the hit ones before a single primitive test runs; for a handful of
/// spheres that costs more than the primitive tests it saves (the crossover, 8–12 spheres, is
/// measured in docs/performance.md). pbrt-v4 reaches the same end with `maxPrimsInNode`.
pub const LINEAR_MAX_PRIMS: usize = 8;

/// How to build the accelerator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BuildSettings {
    pub quality: BvhQuality,
    /// Scenes with at most this many bounded primitives (and at most
    /// [`crate::shape::SphereRow::MAX`]) get [`TreeLayout::Linear`]; 0 always builds a BVH
    /// (tests use it to exercise the tree on small inputs).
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
    /// entries and silently drops subtrees beyond that, docs/obvhs.md pitfall 5).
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
    /// Spatial chunks the tree was built in (`chunked.rs`: 8 for scenes of ≥ 262,144 bounded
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

/// The tree the queries walk ([`TreeLayout`] names it in the statistics).
#[derive(Clone, Default)]
pub(crate) enum Tree {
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
    pub(crate) tree: Tree,
    /// Bounded primitives in BVH leaf order.
    pub(crate) prims: Vec<PackedPrim>,
    /// Dropped duplicates, by the leaf slot of the primitive they duplicate.
    pub(crate) dups: Dups,
    pub(crate) tables: Tables,
    pub(crate) planes: Vec<(Plane, MaterialId, u32)>,
    /// The linear layout's primitives as lanes of the spheres' clear-miss test (`None` for a
    /// tree).
    pub(crate) row: Option<SphereRow>,
    pub(crate) frame: RayFrame,
    pub(crate) input_len: usize,
    pub(crate) stats: BuildStats,
}

impl Default for Accel {
    fn default() -> Accel {
        Accel::build(&[])
    }
}

/// obvhs's near clamp of every CWBVH node test (`cwbvh::node::EPSILON`, obvhs 0.4.0), which the
/// node tests of `wide.rs` and `wide/packet.rs` reproduce.
pub(crate) const OBVHS_NEAR: f32 = 0.0001;

/// Rays in a packet (`wide/packet.rs`, `wide/pretest.rs`).
pub(crate) const PACKET: usize = 8;

/// obvhs's CWBVH traversal stack size (`cwbvh::TRAVERSAL_STACK_SIZE`, obvhs 0.4.0).
pub(crate) const CWBVH_STACK: u32 = 32;

/// Edges on the longest root-to-leaf path of a tree rooted at node 0 of `node_count` nodes,
/// whose node `n`'s children `children(n, out)` appends (iterative: chain trees are deep).
fn max_depth(node_count: usize, children: impl Fn(u32, &mut Vec<u32>)) -> u32 {
    if node_count == 0 {
        return 0;
    }
    let mut max = 0;
    let mut stack = vec![(0u32, 0u32)];
    let mut kids = Vec::with_capacity(8);
    while let Some((node, depth)) = stack.pop() {
        max = max.max(depth);
        kids.clear();
        children(node, &mut kids);
        stack.extend(kids.iter().map(|&k| (k, depth + 1)));
    }
    max
}

/// Depth of a CWBVH (inner levels below the root), as `CwBvh::validate` counts it.
pub(crate) fn cwbvh_depth(bvh: &CwBvh) -> u32 {
    max_depth(bvh.nodes.len(), |node, out| {
        let n = &bvh.nodes[node as usize];
        out.extend(
            (0..8)
                .filter(|&ch| n.child_meta[ch] != 0 && n.imask & (1 << ch) != 0)
                .map(|ch| n.child_node_index(ch)),
        );
    })
}

/// Depth of a BVH2 (edges on the longest root-to-leaf path).
pub(crate) fn bvh2_depth(bvh: &Bvh2) -> u32 {
    max_depth(bvh.nodes.len(), |node, out| {
        let n = &bvh.nodes[node as usize];
        if !n.is_leaf() {
            out.extend([n.first_index, n.first_index + 1]);
        }
    })
}

impl Accel {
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
}
