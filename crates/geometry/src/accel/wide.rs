//! The CWBVH traversal loops, compiled once per x86-64 feature level and chosen at run time, with
//! a node test that decodes and slab-tests all eight children at the CPU's width.
//!
//! obvhs's `CwBvhNode::intersect_ray_simd` tests four children per SSE operation and builds each
//! lane with a scalar u8→f32 conversion. Here the eight quantized planes of one axis are widened
//! by integer unpacking (SSE2) or `vpmovzxbd` (AVX2, all eight children in one 256-bit register),
//! then the same arithmetic in the same order as obvhs — multiply then add, never fused, the same
//! min/max nesting and operand order — so every child decision is obvhs's, bit for bit
//! (`tests::both_levels_equal_obvhs_on_random_nodes`). The whole closest-hit and occlusion loops,
//! primitive test included, are instantiated inside a `#[target_feature]` function per level, so
//! the triangle test gets AVX2 code too. AVX-512 is not used: a node's eight children fill 256
//! bits, and 512 would take two nodes or two rays of a packet per test (not built). Packets of
//! up to eight rays of one octant (`packet.rs`) run the same node test per ray and share the
//! node's fetch and decoding.
//!
//! `unsafe` is allowed in this module only (the crate denies it elsewhere): the calls from
//! portable code into the `#[target_feature]` instantiations — AVX2 after
//! `is_x86_feature_detected!` said the CPU has it, SSE2 which every x86-64 CPU has. The need,
//! measured (docs/performance.md, "Triangle meshes: what each change bought"): the AVX2 loops
//! take the 256² knot render from 298.3 M to 208.6 M instructions (callgrind), and
//! `benches/mesh_render.rs` times the query pass at each level (1M-triangle knot, 2 threads:
//! AVX2 178.6 ms against SSE2's 212.8 ms, 1.20×).
#![allow(unsafe_code)]

use super::best::Best;
use super::frame::Prepared;
use super::prim::{PackedPrim, Tables};
use super::types::OBVHS_NEAR as NEAR;
use crate::shape::{ShapeHit, WatertightRay};
use illum_math::Ray;
// `obvhs::traverse!` names `UVec2` unqualified.
use glam::UVec2;
use obvhs::cwbvh::{CwBvh, node::CwBvhNode};
use packet::PACKET;
use pretest::PacketTriangles;
use std::sync::atomic::{AtomicU8, Ordering};

/// The node-test level the traversal loops run at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NodeTest {
    /// obvhs's own `CwBvhNode::intersect_ray` (the reference; any CPU).
    Obvhs,
    /// Eight children in two 128-bit halves (every x86-64 CPU).
    Sse2,
    /// Eight children in one 256-bit register (with BMI1/2, LZCNT and POPCNT for the masks).
    Avx2,
}

impl NodeTest {
    pub fn name(self) -> &'static str {
        match self {
            NodeTest::Obvhs => "obvhs",
            NodeTest::Sse2 => "sse2",
            NodeTest::Avx2 => "avx2",
        }
    }

    /// The widest level this CPU runs.
    pub fn detect() -> NodeTest {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("bmi1")
                && std::arch::is_x86_feature_detected!("bmi2")
                && std::arch::is_x86_feature_detected!("lzcnt")
                && std::arch::is_x86_feature_detected!("popcnt")
            {
                return NodeTest::Avx2;
            }
            NodeTest::Sse2
        }
        #[cfg(not(target_arch = "x86_64"))]
        NodeTest::Obvhs
    }

    /// True when this CPU can run `self`.
    pub fn available(self) -> bool {
        match self {
            NodeTest::Obvhs => true,
            NodeTest::Sse2 => cfg!(target_arch = "x86_64"),
            NodeTest::Avx2 => NodeTest::detect() == NodeTest::Avx2,
        }
    }

    fn code(self) -> u8 {
        match self {
            NodeTest::Obvhs => 1,
            NodeTest::Sse2 => 2,
            NodeTest::Avx2 => 3,
        }
    }
}

/// The chosen level's code (0: not chosen yet), so the detection runs once per process.
static LEVEL: AtomicU8 = AtomicU8::new(0);

/// The level the queries use: the CPU's widest unless [`use_node_test`] chose another.
pub fn node_test() -> NodeTest {
    match LEVEL.load(Ordering::Relaxed) {
        1 => NodeTest::Obvhs,
        2 => NodeTest::Sse2,
        3 => NodeTest::Avx2,
        _ => {
            let level = NodeTest::detect();
            LEVEL.store(level.code(), Ordering::Relaxed);
            level
        }
    }
}

/// Makes every query in this process use `level` (for benchmarks and tests: every level returns
/// the same bits). Returns false, changing nothing, when this CPU cannot run it.
pub fn use_node_test(level: NodeTest) -> bool {
    if !level.available() {
        return false;
    }
    LEVEL.store(level.code(), Ordering::Relaxed);
    true
}

/// The per-node scalars of obvhs's `intersect_ray_simd`: the node's scale and origin folded into
/// the ray (`adj_dir`, `adj_orig`, computed as obvhs does), the quantized planes as `u64`s
/// (min x, max x, min y, max y, min z, max z), and the child bits and shifts.
#[inline(always)]
fn node_setup(
    node: &CwBvhNode,
    ray: &obvhs::ray::Ray,
    oct_inv4: u32,
) -> (glam::Vec3A, glam::Vec3A, [u64; 6], u64, u64) {
    let adj_dir = node.compute_extent() * ray.inv_direction;
    let adj_orig = (glam::Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    let q = u64::from_le_bytes;
    let planes = [
        q(node.child_min_x),
        q(node.child_max_x),
        q(node.child_min_y),
        q(node.child_max_y),
        q(node.child_min_z),
        q(node.child_max_z),
    ];
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    (adj_dir, adj_orig, planes, child_bits8, bit_index8)
}

/// The planes near and far per axis, min and max swapped where the direction is negative
/// (obvhs's `rdx`, `rdy`, `rdz`).
#[inline(always)]
fn near_far(ray: &obvhs::ray::Ray, p: [u64; 6]) -> [u64; 6] {
    let q = |lo: u64, hi: u64, neg: bool| if neg { (hi, lo) } else { (lo, hi) };
    let (x0, x1) = q(p[0], p[1], ray.direction.x < 0.0);
    let (y0, y1) = q(p[2], p[3], ray.direction.y < 0.0);
    let (z0, z1) = q(p[4], p[5], ray.direction.z < 0.0);
    [x0, x1, y0, y1, z0, z1]
}

/// obvhs's hit mask from the eight children's slab results (bit `j` of `hits`): each hit
/// child's bits shifted to its slot (`CwBvhNode::intersect_ray_simd`'s last loop).
#[inline(always)]
fn gather_mask(hits: u32, child_bits8: u64, bit_index8: u64) -> u32 {
    let mut mask = 0;
    let mut rest = hits;
    while rest != 0 {
        let j = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let child_bits = ((child_bits8 >> (j * 8)) as u32) & 0xff;
        let bit_index = ((bit_index8 >> (j * 8)) as u32) & 0xff;
        mask |= child_bits << bit_index;
    }
    mask
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{NEAR, gather_mask, near_far, node_setup};
    use obvhs::cwbvh::node::CwBvhNode;
    use std::arch::x86_64::*;

    /// The node test with SSE2 only (the x86-64 baseline): children 0–3 and 4–7 in two halves.
    #[inline]
    #[target_feature(enable = "sse2")]
    pub(super) fn node_hits_sse2(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
        let (d, o, q, child_bits8, bit_index8) = node_setup(node, ray, oct_inv4);
        let q = near_far(ray, q);
        let zero = _mm_setzero_si128();
        // Eight u8 planes as two vectors of four f32s (exact: integers below 256).
        let widen = |v: u64| {
            let w = _mm_unpacklo_epi8(_mm_cvtsi64_si128(v as i64), zero);
            (
                _mm_cvtepi32_ps(_mm_unpacklo_epi16(w, zero)),
                _mm_cvtepi32_ps(_mm_unpackhi_epi16(w, zero)),
            )
        };
        let (dx, dy, dz) = (_mm_set1_ps(d.x), _mm_set1_ps(d.y), _mm_set1_ps(d.z));
        let (ox, oy, oz) = (_mm_set1_ps(o.x), _mm_set1_ps(o.y), _mm_set1_ps(o.z));
        let slab = |q: __m128, d: __m128, o: __m128| _mm_add_ps(_mm_mul_ps(q, d), o);
        let (x0, x1) = (widen(q[0]), widen(q[1]));
        let (y0, y1) = (widen(q[2]), widen(q[3]));
        let (z0, z1) = (widen(q[4]), widen(q[5]));
        let half = |x0: __m128, x1: __m128, y0: __m128, y1: __m128, z0: __m128, z1: __m128| {
            let (tmin_x, tmax_x) = (slab(x0, dx, ox), slab(x1, dx, ox));
            let (tmin_y, tmax_y) = (slab(y0, dy, oy), slab(y1, dy, oy));
            let (tmin_z, tmax_z) = (slab(z0, dz, oz), slab(z1, dz, oz));
            let tmin = _mm_max_ps(tmin_x, _mm_max_ps(tmin_y, tmin_z));
            let tmax = _mm_min_ps(tmax_x, _mm_min_ps(tmax_y, tmax_z));
            let tmin = _mm_max_ps(tmin, _mm_set1_ps(NEAR));
            let tmax = _mm_min_ps(tmax, _mm_set1_ps(ray.tmax));
            _mm_movemask_ps(_mm_cmple_ps(tmin, tmax)) as u32
        };
        let lo = half(x0.0, x1.0, y0.0, y1.0, z0.0, z1.0);
        let hi = half(x0.1, x1.1, y0.1, y1.1, z0.1, z1.1);
        gather_mask(lo | hi << 4, child_bits8, bit_index8)
    }

    /// The node test with AVX2: all eight children in one register; the hit mask built without
    /// a branch (per-lane shifts, then an OR across lanes).
    #[inline]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    pub(super) fn node_hits_avx2(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
        let (d, o, q, _, _) = node_setup(node, ray, oct_inv4);
        let widen_i = |v: u64| _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(v as i64));
        let widen = |v: u64| _mm256_cvtepi32_ps(widen_i(v));
        // Both planes of an axis through obvhs's slab arithmetic, then near and far chosen per
        // lane by the direction's sign: the values obvhs computes from the planes it chose
        // first, without the scalar selects.
        let axis = |lo: u64, hi: u64, d: f32, o: f32, dir: f32| {
            let (d, o) = (_mm256_set1_ps(d), _mm256_set1_ps(o));
            let t_lo = _mm256_add_ps(_mm256_mul_ps(widen(lo), d), o);
            let t_hi = _mm256_add_ps(_mm256_mul_ps(widen(hi), d), o);
            let neg = _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_set1_ps(dir), _mm256_setzero_ps());
            (
                _mm256_blendv_ps(t_lo, t_hi, neg),
                _mm256_blendv_ps(t_hi, t_lo, neg),
            )
        };
        let dir = ray.direction;
        let (tmin_x, tmax_x) = axis(q[0], q[1], d.x, o.x, dir.x);
        let (tmin_y, tmax_y) = axis(q[2], q[3], d.y, o.y, dir.y);
        let (tmin_z, tmax_z) = axis(q[4], q[5], d.z, o.z, dir.z);
        let tmin = _mm256_max_ps(tmin_x, _mm256_max_ps(tmin_y, tmin_z));
        let tmax = _mm256_min_ps(tmax_x, _mm256_min_ps(tmax_y, tmax_z));
        let tmin = _mm256_max_ps(tmin, _mm256_set1_ps(NEAR));
        let tmax = _mm256_min_ps(tmax, _mm256_set1_ps(ray.tmax));
        // `_mm_cmple_ps`'s predicate (LE, ordered), as obvhs compares.
        let hit = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LE_OS>(tmin, tmax));
        // obvhs's `get_child_and_index_bits`, one child per lane (its byte-wise SWAR never
        // carries across bytes, so the lanes hold the same values): inner children (both bits
        // 0x18 set) get the ray octant xor-ed into their slot, leaves keep their offset; the
        // child bits are the meta byte's top three.
        let meta = widen_i(u64::from_le_bytes(node.child_meta));
        let oct = _mm256_cvtepu8_epi32(_mm_set1_epi32(oct_inv4 as i32));
        let inner = _mm256_and_si256(
            _mm256_and_si256(meta, _mm256_slli_epi32::<1>(meta)),
            _mm256_set1_epi32(0x10),
        );
        let inner = _mm256_cmpeq_epi32(inner, _mm256_set1_epi32(0x10));
        let bit_index = _mm256_and_si256(
            _mm256_xor_si256(meta, _mm256_and_si256(oct, inner)),
            _mm256_set1_epi32(0x1f),
        );
        let child_bits = _mm256_srli_epi32::<5>(meta);
        let bits = _mm256_and_si256(_mm256_sllv_epi32(child_bits, bit_index), hit);
        let v = _mm_or_si128(
            _mm256_castsi256_si128(bits),
            _mm256_extracti128_si256::<1>(bits),
        );
        let v = _mm_or_si128(v, _mm_shuffle_epi32::<0b01_00_11_10>(v));
        let v = _mm_or_si128(v, _mm_shuffle_epi32::<0b10_11_00_01>(v));
        _mm_cvtsi128_si32(v) as u32
    }
}

/// The running state of one closest-hit traversal: the primitive test's inputs and the best hit.
pub(crate) struct ClosestQuery<'a> {
    pub prims: &'a [PackedPrim],
    pub tables: &'a Tables,
    pub ray: &'a Ray,
    pub wray: &'a WatertightRay,
    pub kappa: f32,
    pub best: Best,
}

/// The inputs of one occlusion traversal.
pub(crate) struct OcclusionQuery<'a> {
    pub prims: &'a [PackedPrim],
    pub tables: &'a Tables,
    pub prep: &'a Prepared,
    pub wray: &'a WatertightRay,
    /// The caller's `t_max` (a hit blocks when `prep.shift + t < t_max`).
    pub t_max: f32,
}

/// The closest-hit test of the primitive at `slot` against the best hit so far: its scaled
/// distance (`t·κ`, the traversal's units) when it became the best.
#[inline(always)]
pub(crate) fn closest_test(q: &mut ClosestQuery, slot: usize) -> Option<f32> {
    let p = &q.prims[slot];
    let h = p.intersect_in_tree(q.tables, q.ray, q.wray, q.best.limit())?;
    q.best.offer(h, p.input, slot).then_some(h.t * q.kappa)
}

/// True when the primitive at `slot` lies on the occlusion query's segment.
#[inline(always)]
pub(crate) fn blocks(q: &OcclusionQuery, slot: usize) -> bool {
    let h: Option<ShapeHit> =
        q.prims[slot].intersect_in_tree(q.tables, &q.prep.ray, q.wray, q.prep.t_max);
    h.is_some_and(|h| q.prep.shift + h.t < q.t_max)
}

/// One closest-hit and one occlusion loop per node test: obvhs's `traverse!` (the body of
/// `CwBvh::ray_traverse` / `ray_traverse_miss`, with their acceptance rules) with the primitive
/// test written into the loop, since a closure call left out of line spills the traversal's
/// vector state at every primitive.
macro_rules! cwbvh_loops {
    ($(#[$attr:meta])* $closest:ident, $occluded:ident, $test:path) => {
        $(#[$attr])*
        fn $closest(bvh: &CwBvh, mut ray: obvhs::ray::Ray, q: &mut ClosestQuery) {
            let mut state = bvh.new_traversal(ray.direction);
            let mut node;
            obvhs::traverse!(bvh, node, state, $test(node, &ray, state.oct_inv4), {
                if let Some(t) = closest_test(q, state.primitive_id as usize) {
                    ray.tmax = ray.tmax.min(t);
                }
            });
        }

        $(#[$attr])*
        fn $occluded(bvh: &CwBvh, ray: obvhs::ray::Ray, q: &OcclusionQuery) -> bool {
            let mut state = bvh.new_traversal(ray.direction);
            let mut node;
            obvhs::traverse!(bvh, node, state, $test(node, &ray, state.oct_inv4), {
                if blocks(q, state.primitive_id as usize) {
                    return true;
                }
            });
            false
        }
    };
}

#[inline(always)]
fn node_hits_obvhs(node: &CwBvhNode, ray: &obvhs::ray::Ray, oct_inv4: u32) -> u32 {
    node.intersect_ray(ray, oct_inv4)
}

cwbvh_loops!(
    #[inline(never)]
    closest_obvhs,
    occluded_obvhs,
    node_hits_obvhs
);
#[cfg(target_arch = "x86_64")]
cwbvh_loops!(
    #[inline(never)]
    #[target_feature(enable = "sse2")]
    closest_sse2,
    occluded_sse2,
    x86::node_hits_sse2
);
#[cfg(target_arch = "x86_64")]
cwbvh_loops!(
    #[inline(never)]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    closest_avx2,
    occluded_avx2,
    x86::node_hits_avx2
);

/// The closest-hit traversal of `bvh` at the chosen level; the best hit is left in `q.best`.
#[inline]
pub(crate) fn closest(bvh: &CwBvh, ray: obvhs::ray::Ray, q: &mut ClosestQuery) {
    match node_test() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `node_test` returns `Avx2` only when `is_x86_feature_detected!` found every
        // feature `closest_avx2` enables.
        NodeTest::Avx2 => unsafe { closest_avx2(bvh, ray, q) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64 itself.
        NodeTest::Sse2 => unsafe { closest_sse2(bvh, ray, q) },
        _ => closest_obvhs(bvh, ray, q),
    }
}

/// True when the occlusion traversal of `bvh` at the chosen level finds a blocking primitive.
#[inline]
pub(crate) fn occluded(bvh: &CwBvh, ray: obvhs::ray::Ray, q: &OcclusionQuery) -> bool {
    match node_test() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `closest`.
        NodeTest::Avx2 => unsafe { occluded_avx2(bvh, ray, q) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64 itself.
        NodeTest::Sse2 => unsafe { occluded_sse2(bvh, ray, q) },
        _ => occluded_obvhs(bvh, ray, q),
    }
}

/// The packet traversal with obvhs's node test (the reference; any CPU).
#[inline(always)]
fn walk_obvhs(
    bvh: &CwBvh,
    rays: &mut [obvhs::ray::Ray; PACKET],
    active: u32,
    oct_inv4: u32,
    _tris: &PacketTriangles,
    visit: impl FnMut(&mut [obvhs::ray::Ray; PACKET], usize, usize) -> bool,
) {
    packet::traverse(bvh, rays, active, oct_inv4, node_hits_obvhs, visit);
}

/// The packet traversal with the SSE2 node test.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "sse2")]
fn walk_sse2(
    bvh: &CwBvh,
    rays: &mut [obvhs::ray::Ray; PACKET],
    active: u32,
    oct_inv4: u32,
    _tris: &PacketTriangles,
    visit: impl FnMut(&mut [obvhs::ray::Ray; PACKET], usize, usize) -> bool,
) {
    packet::traverse(
        bvh,
        rays,
        active,
        oct_inv4,
        |n, r, o| x86::node_hits_sse2(n, r, o),
        visit,
    );
}

packet::packet_loops!(
    #[inline(never)]
    closest_packet_obvhs,
    occluded_packet_obvhs,
    walk_obvhs
);
#[cfg(target_arch = "x86_64")]
packet::packet_loops!(
    #[inline(never)]
    #[target_feature(enable = "sse2")]
    closest_packet_sse2,
    occluded_packet_sse2,
    walk_sse2
);
#[cfg(target_arch = "x86_64")]
packet::packet_loops!(
    #[inline(never)]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    closest_packet_avx2,
    occluded_packet_avx2,
    packet::avx2::traverse
);

/// The closest-hit traversal of the packet `rays` (the rays of bit mask `active`, all of octant
/// `oct_inv4`) at the chosen level; ray `i`'s best hit is left in `qs[i].best`.
#[inline]
pub(crate) fn closest_packet(
    bvh: &CwBvh,
    rays: &mut [obvhs::ray::Ray; PACKET],
    active: u32,
    oct_inv4: u32,
    qs: &mut [ClosestQuery; PACKET],
) {
    match node_test() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `closest`.
        NodeTest::Avx2 => unsafe { closest_packet_avx2(bvh, rays, active, oct_inv4, qs) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64 itself.
        NodeTest::Sse2 => unsafe { closest_packet_sse2(bvh, rays, active, oct_inv4, qs) },
        _ => closest_packet_obvhs(bvh, rays, active, oct_inv4, qs),
    }
}

/// The occlusion traversal of the packet `rays` (as in [`closest_packet`]): the bit of each ray
/// a primitive blocks is set in the returned mask.
#[inline]
pub(crate) fn occluded_packet(
    bvh: &CwBvh,
    rays: &mut [obvhs::ray::Ray; PACKET],
    active: u32,
    oct_inv4: u32,
    qs: &[OcclusionQuery; PACKET],
) -> u32 {
    let mut blocked = 0;
    match node_test() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `closest`.
        NodeTest::Avx2 => unsafe {
            occluded_packet_avx2(bvh, rays, active, oct_inv4, qs, &mut blocked)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64 itself.
        NodeTest::Sse2 => unsafe {
            occluded_packet_sse2(bvh, rays, active, oct_inv4, qs, &mut blocked)
        },
        _ => occluded_packet_obvhs(bvh, rays, active, oct_inv4, qs, &mut blocked),
    }
    blocked
}

/// The node test at `level` on its own, for the tests and `benches/bvh.rs`'s node-test pass;
/// `None` when this CPU cannot run it.
pub fn node_hits(
    level: NodeTest,
    node: &CwBvhNode,
    ray: &obvhs::ray::Ray,
    oct_inv4: u32,
) -> Option<u32> {
    if !level.available() {
        return None;
    }
    Some(match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `available` checked that this CPU has AVX2 and the rest.
        NodeTest::Avx2 => unsafe { x86::node_hits_avx2(node, ray, oct_inv4) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64 itself.
        NodeTest::Sse2 => unsafe { x86::node_hits_sse2(node, ray, oct_inv4) },
        _ => node_hits_obvhs(node, ray, oct_inv4),
    })
}

pub(crate) mod packet;
pub(crate) mod pretest;
#[cfg(test)]
mod tests;
