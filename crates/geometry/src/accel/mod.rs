//! The accelerator: the one place that answers "what does this ray hit?" for a whole scene.
//!
//! One obvhs BVH (a compressed 8-wide CWBVH, Ylitie, Karras, Laine, HPG 2017, built by PLOC,
//! Meister & Bittner 2018) over every bounded primitive — spheres, triangles and the grid
//! triangles of parametric surfaces — built once. Primitives are stored in the BVH's leaf order
//! (obvhs `primitive_indices`), so a leaf's primitives are read contiguously with no index
//! indirection (docs/obvhs.md, "Leaf order"); each keeps its input index for
//! [`SurfaceHit::prim`](crate::SurfaceHit::prim). Planes (unbounded) are tested in a short list
//! beside the BVH. Scenes of ≥ 262,144 bounded primitives are built in 8 spatial chunks stitched
//! under one root (`chunked.rs`), which bounds the build's memory (docs/performance.md, "Memory").
//!
//! Files: `types.rs` (settings, statistics, [`Accel`]), `prim.rs` and `expand.rs` (the packed
//! primitives), `frame.rs` (the ray as the BVH sees it), `build.rs` and `chunked.rs` (the
//! build), `query.rs` (the queries), `wide.rs` (their CWBVH loops, compiled per x86-64 feature
//! level and chosen at run time: [`NodeTest`]), `best.rs` (the running closest hit),
//! `brute.rs` (the reference), `raw.rs` (benchmarks only).
//!
//! Queries:
//! - [`Accel::closest_hit`]: the nearest surface with `0 < t < t_max`;
//! - [`Accel::occluded`]: any surface on the segment (the shadow query; stops at the first);
//! - [`Accel::visit_crossings`]: every surface on the segment with its crossing count, for
//!   shadows through transmissive materials.
//!
//! Guards against obvhs 0.4.0's pitfalls (docs/obvhs.md, each pinned by a test named there):
//! - −0.0 direction components (pitfall 1): removed by `illum_math::Ray::new` (`d + 0.0`);
//! - the 1e-4 near clamp (2), the `1/d` clamp and unwidened boxes (4): our own obvhs ray and
//!   padded boxes (`frame.rs`);
//! - Möller–Trumbore cracks (3): never used; the leaf test is illum's watertight test;
//! - identical primitives and the CWBVH's fixed 32-entry traversal stack (5): bit-identical
//!   duplicates are dropped at build and reported in [`BuildStats::duplicates_dropped`]; the
//!   tree's depth is measured after the build, and a tree too deep for the stack is traversed
//!   as the BVH2 it was converted from (whose stack is sized from the depth) instead;
//! - pre-split duplicates in `primitive_indices` (6): none, since the build runs PLOC on our
//!   own boxes (obvhs only pre-splits triangles in `build_cwbvh_from_tris`); checked at build.
//!
//! Ties: hits at the same `t` are ordered by (input index, grid slot), so the BVH returns
//! exactly what the brute-force reference [`BruteForce`] returns, in any traversal order.

mod best;
mod brute;
mod build;
mod chunked;
mod expand;
mod frame;
mod prim;
mod query;
mod raw;
#[cfg(test)]
pub(crate) mod tests;
mod types;
mod wide;

pub use brute::BruteForce;
pub use frame::PAD_RELATIVE;
pub use prim::Primitive;
pub use raw::RawTraversal;
pub use types::{
    Accel, BuildSettings, BuildStats, BvhQuality, LINEAR_MAX_PRIMS, MemoryStats, TreeLayout,
};
pub use wide::{NodeTest, node_hits, node_test, use_node_test};
