//! Packets: up to eight rays of one octant taken through the CWBVH together, one node fetch for
//! all of them (Wald, Slusallek, Benthin & Wagner, "Interactive Rendering with Coherent Ray
//! Tracing", 2001; the masked packet traversal of Embree's hybrid mode, Wald et al. 2014).
//!
//! Each ray keeps its own node test (the level's arithmetic, so the same child decisions as its
//! single-ray traversal), its own `tmax` and its own running best hit. Rays of one octant share
//! obvhs's child order (an inner child's priority is its slot xor the octant), so the packet
//! visits a node's primitives highest bit first and its children nearest first, as obvhs's
//! `traverse!` does for one ray: restricted to one ray, the packet's visits are that ray's
//! single-ray visits in the same order with the same `tmax` at each, and each ray returns what
//! its single-ray traversal returns, bit for bit — even where a primitive's answer depends on
//! the limit it is tested with (a refined parametric cell at the same `t` as its neighbour):
//! `tests::packets_equal_single_rays`.
//!
//! The stack holds a child and its ray mask per entry. A CWBVH traversed here is less than
//! [`CWBVH_STACK`] levels deep (deeper trees are traversed as the BVH2), and each level pops one
//! entry and pushes at most eight, so [`STACK`] entries always suffice.

use crate::accel::types::CWBVH_STACK;
use obvhs::cwbvh::{CwBvh, node::CwBvhNode};

pub(crate) use crate::accel::types::PACKET;

/// Stack entries: seven more per level below the root, plus the root's.
const STACK: usize = 7 * CWBVH_STACK as usize + 8;

/// obvhs's `ray_get_octant_inv4` (private in obvhs 0.4.0): each axis's bit set where the
/// direction is not negative, repeated in every byte.
#[inline(always)]
pub(crate) fn octant_inv4(dir: glam::Vec3A) -> u32 {
    // One vector compare for the three signs (`x < 0` is bit 0 of the mask), then x's bit
    // moved to 4 and z's to 1, repeated in every byte.
    let not_negative = !dir.cmplt(glam::Vec3A::ZERO).bitmask() & 7;
    ((not_negative & 1) << 2 | (not_negative & 2) | not_negative >> 2) * 0x0101_0101
}

/// The rays of `mask` whose hit mask in `hits` has bit `bit`.
#[inline(always)]
fn rays_with(hits: &[u32; PACKET], mask: u32, bit: u32) -> u32 {
    let mut out = 0;
    let mut m = mask;
    while m != 0 {
        let i = m.trailing_zeros();
        m &= m - 1;
        out |= ((hits[i as usize] >> bit) & 1) << i;
    }
    out
}

/// Primitive `slot` tested for each ray of `rays_in` still in `alive`, in ray order; a ray that
/// `visit` says is done (an occluded shadow ray) leaves `alive`.
#[inline(always)]
fn visit_rays(
    rays: &mut [obvhs::ray::Ray; PACKET],
    slot: usize,
    rays_in: u32,
    alive: &mut u32,
    visit: &mut impl FnMut(&mut [obvhs::ray::Ray; PACKET], usize, usize) -> bool,
) {
    let mut m = rays_in & *alive;
    while m != 0 {
        let i = m.trailing_zeros();
        m &= m - 1;
        if !visit(rays, i as usize, slot) {
            *alive &= !(1 << i);
        }
    }
}

/// The inner child in slot `slot` (0–7) of `node`: its inner children are stored in slot
/// order from `child_base_idx` (obvhs's `traverse!`).
#[inline(always)]
fn child_at_slot(node: &CwBvhNode, slot: u32) -> u32 {
    node.child_base_idx + (u32::from(node.imask) & !(u32::MAX << slot)).count_ones()
}

/// The node `bit` of a node's hit mask names (an inner child's bit, 24–31).
#[inline(always)]
fn inner_child(node: &CwBvhNode, bit: u32, oct_inv4: u32) -> u32 {
    child_at_slot(node, (bit - 24) ^ (oct_inv4 & 0xff))
}

/// The packet's stack: a node and the rays that enter it, per entry.
pub(crate) struct Stack {
    entries: [(u32, u32); STACK],
    len: usize,
}

impl Stack {
    #[inline(always)]
    pub(crate) fn push(&mut self, node: u32, rays: u32) {
        self.entries[self.len] = (node, rays);
        self.len += 1;
    }
}

/// The loop both packet traversals share: from the root with the rays of `active`, each popped
/// node given to `step(node, mask, alive, stack)` with the rays of `mask` still alive; `step`
/// visits the node's primitives (clearing a finished ray from `alive`) and pushes the children
/// to enter, the one to visit first last.
#[inline(always)]
pub(crate) fn walk(
    bvh: &CwBvh,
    active: u32,
    mut step: impl FnMut(&CwBvhNode, u32, &mut u32, &mut Stack),
) {
    if bvh.nodes.is_empty() {
        return;
    }
    let mut stack = Stack {
        entries: [(0, 0); STACK],
        len: 0,
    };
    let mut alive = active;
    let (mut index, mut mask) = (0u32, active);
    loop {
        mask &= alive;
        if mask != 0 {
            step(&bvh.nodes[index as usize], mask, &mut alive, &mut stack);
        }
        if stack.len == 0 {
            return;
        }
        stack.len -= 1;
        (index, mask) = stack.entries[stack.len];
    }
}

/// The packet traversal, the node test and the primitive visit given: `visit(i, slot)` tests
/// primitive `slot` for ray `i` and returns false when ray `i` is done (an occluded shadow ray).
/// `rays[i]` is ray `i`'s obvhs ray; `visit` may lower its `tmax`.
#[inline(always)]
pub(crate) fn traverse(
    bvh: &CwBvh,
    rays: &mut [obvhs::ray::Ray; PACKET],
    active: u32,
    oct_inv4: u32,
    test: impl Fn(&CwBvhNode, &obvhs::ray::Ray, u32) -> u32,
    mut visit: impl FnMut(&mut [obvhs::ray::Ray; PACKET], usize, usize) -> bool,
) {
    walk(bvh, active, |node, mask, alive, stack| {
        let mut hits = [0u32; PACKET];
        let mut any = 0;
        let mut m = mask;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            let h = test(node, &rays[i], oct_inv4);
            hits[i] = h;
            any |= h;
        }
        // The node's primitives first, highest bit first as obvhs visits them.
        let mut prims = any & 0x00ff_ffff;
        while prims != 0 {
            let bit = 31 - prims.leading_zeros();
            prims &= !(1 << bit);
            let slot = (node.primitive_base_idx + bit) as usize;
            let rays_in = rays_with(&hits, mask & *alive, bit);
            visit_rays(rays, slot, rays_in, alive, &mut visit);
        }
        // Inner children pushed lowest bit first, so the nearest (obvhs's first) pops first.
        let mut inner = any & 0xff00_0000;
        while inner != 0 {
            let bit = inner.trailing_zeros();
            inner &= inner - 1;
            let rays_in = rays_with(&hits, mask & *alive, bit);
            if rays_in != 0 {
                stack.push(inner_child(node, bit, oct_inv4), rays_in);
            }
        }
    });
}

/// Transposes the 8 × 8 bit matrix whose row `i` is byte `i` of `x` (bit `j` of a byte is
/// column `j`): three rounds of block swaps (Warren, "Hacker's Delight", 2nd ed., §7-3).
#[inline(always)]
pub(crate) fn transpose8(mut x: u64) -> u64 {
    let t = (x ^ (x >> 7)) & 0x00aa_00aa_00aa_00aa;
    x ^= t ^ (t << 7);
    let t = (x ^ (x >> 14)) & 0x0000_cccc_0000_cccc;
    x ^= t ^ (t << 14);
    let t = (x ^ (x >> 28)) & 0x0000_0000_f0f0_f0f0;
    x ^ t ^ (t << 28)
}

/// The packet traversal with the AVX2 node test split in two: what every ray of the packet
/// shares (the eight children's quantized planes widened once, near and far already chosen by
/// the octant every ray has) and what each ray computes (its slab times for all eight children
/// in one register, obvhs's arithmetic in obvhs's order: the values `node_hits_avx2` computes).
/// A node's result is one byte per ray, transposed into one byte of rays per child.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use super::{PACKET, transpose8};
    use crate::accel::types::OBVHS_NEAR as NEAR;
    use crate::accel::wide::pretest::{PacketTriangles, avx2::Lanes};
    use obvhs::cwbvh::{CwBvh, node::CwBvhNode};
    use std::arch::x86_64::*;

    /// The rays of `mask` entering each child: byte `j` for child lane `j`.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    fn child_rays(node: &CwBvhNode, rays: &[obvhs::ray::Ray; PACKET], mask: u32) -> u64 {
        let widen = |v: [u8; 8]| {
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_cvtsi64_si128(
                u64::from_le_bytes(v) as i64,
            )))
        };
        // Every ray of a packet has the octant of the first one.
        let lead = &rays[mask.trailing_zeros() as usize].direction;
        let pick = |lo: [u8; 8], hi: [u8; 8], neg: bool| {
            if neg {
                (widen(hi), widen(lo))
            } else {
                (widen(lo), widen(hi))
            }
        };
        let (x0, x1) = pick(node.child_min_x, node.child_max_x, lead.x < 0.0);
        let (y0, y1) = pick(node.child_min_y, node.child_max_y, lead.y < 0.0);
        let (z0, z1) = pick(node.child_min_z, node.child_max_z, lead.z < 0.0);
        let extent = node.compute_extent();
        let p = glam::Vec3A::from(node.p);
        let near = _mm256_set1_ps(NEAR);
        let mut out = 0u64;
        let mut m = mask;
        while m != 0 {
            let i = m.trailing_zeros();
            m &= m - 1;
            let ray = &rays[i as usize];
            // `node_setup`'s folding of the node's scale and origin into the ray.
            let d = extent * ray.inv_direction;
            let o = (p - ray.origin) * ray.inv_direction;
            let slab = |q: __m256, d: f32, o: f32| {
                _mm256_add_ps(_mm256_mul_ps(q, _mm256_set1_ps(d)), _mm256_set1_ps(o))
            };
            let tmin = _mm256_max_ps(
                slab(x0, d.x, o.x),
                _mm256_max_ps(slab(y0, d.y, o.y), slab(z0, d.z, o.z)),
            );
            let tmax = _mm256_min_ps(
                slab(x1, d.x, o.x),
                _mm256_min_ps(slab(y1, d.y, o.y), slab(z1, d.z, o.z)),
            );
            let tmin = _mm256_max_ps(tmin, near);
            let tmax = _mm256_min_ps(tmax, _mm256_set1_ps(ray.tmax));
            let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(tmin, tmax)) as u64;
            out |= hit << (8 * i);
        }
        transpose8(out)
    }

    /// [`super::traverse`] with [`child_rays`] as its node test; the same visits.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    pub(crate) fn traverse(
        bvh: &CwBvh,
        rays: &mut [obvhs::ray::Ray; PACKET],
        active: u32,
        oct_inv4: u32,
        tris: &PacketTriangles,
        mut visit: impl FnMut(&mut [obvhs::ray::Ray; PACKET], usize, usize) -> bool,
    ) {
        let oct = oct_inv4 & 7;
        let pretest = Lanes::new(&tris.wrays, active);
        super::walk(bvh, active, |node, mask, alive, stack| {
            let per_child = child_rays(node, rays, mask);
            // Inner children by obvhs's priority (slot xor octant), the highest first; the
            // leaves' primitives by their bit, the highest first, as obvhs visits them, so
            // that each ray meets its primitives in its single-ray order.
            let mut by_priority = [(0u32, 0u32); 8];
            let mut priorities = 0u32;
            // Leaf lanes hold disjoint bit ranges: each bit is written once, read only where
            // `prim_bits` has it.
            let mut prim_rays = [0u8; 32];
            let mut prim_bits = 0u32;
            let mut lanes = per_child;
            while lanes != 0 {
                let lane = lanes.trailing_zeros() / 8;
                lanes &= !(0xff << (8 * lane));
                let meta = u32::from(node.child_meta[lane as usize]);
                let rays_in = ((per_child >> (8 * lane)) & 0xff) as u32;
                if meta & 0x18 == 0x18 {
                    let slot = meta & 7;
                    by_priority[(slot ^ oct) as usize] =
                        (super::child_at_slot(node, slot), rays_in);
                    priorities |= 1 << (slot ^ oct);
                } else {
                    // A leaf: its primitives' unary count and their offset (none for an empty
                    // lane).
                    let mut prims = (meta >> 5) << (meta & 0x1f);
                    prim_bits |= prims;
                    while prims != 0 {
                        let bit = prims.trailing_zeros();
                        prims &= prims - 1;
                        prim_rays[bit as usize] = rays_in as u8;
                    }
                }
            }
            while prim_bits != 0 {
                let bit = 31 - prim_bits.leading_zeros();
                prim_bits &= !(1 << bit);
                let slot = (node.primitive_base_idx + bit) as usize;
                let mut rays_in = u32::from(prim_rays[bit as usize]) & *alive;
                // One vector pre-test leaves out the rays it proves outside.
                if let Some(pretest) = &pretest
                    && rays_in != 0
                    && let Some(tri) = tris.prims[slot].watertight_triangle()
                {
                    rays_in &= !pretest.outside(tri);
                }
                super::visit_rays(rays, slot, rays_in, alive, &mut visit);
            }
            while priorities != 0 {
                let k = priorities.trailing_zeros();
                priorities &= priorities - 1;
                let (child, rays_in) = by_priority[k as usize];
                stack.push(child, rays_in);
            }
        });
    }
}

/// One closest-hit packet loop and one occlusion packet loop per level, as `cwbvh_loops!`
/// makes the single-ray ones; `$walk` is the level's packet traversal ([`traverse`] with its
/// node test, or [`avx2::traverse`]).
macro_rules! packet_loops {
    ($(#[$attr:meta])* $closest:ident, $occluded:ident, $walk:path) => {
        $(#[$attr])*
        pub(crate) fn $closest(
            bvh: &CwBvh,
            rays: &mut [obvhs::ray::Ray; PACKET],
            active: u32,
            oct_inv4: u32,
            qs: &mut [ClosestQuery; PACKET],
        ) {
            let tris = PacketTriangles {
                prims: qs[0].prims,
                wrays: std::array::from_fn(|i| qs[i].wray),
            };
            $walk(bvh, rays, active, oct_inv4, &tris, |rays, i, slot| {
                if let Some(t) = closest_test(&mut qs[i], slot) {
                    rays[i].tmax = rays[i].tmax.min(t);
                }
                true
            });
        }

        $(#[$attr])*
        pub(crate) fn $occluded(
            bvh: &CwBvh,
            rays: &mut [obvhs::ray::Ray; PACKET],
            active: u32,
            oct_inv4: u32,
            qs: &[OcclusionQuery; PACKET],
            blocked: &mut u32,
        ) {
            let tris = PacketTriangles {
                prims: qs[0].prims,
                wrays: std::array::from_fn(|i| qs[i].wray),
            };
            $walk(bvh, rays, active, oct_inv4, &tris, |_, i, slot| {
                if blocks(&qs[i], slot) {
                    *blocked |= 1 << i;
                    return false;
                }
                true
            });
        }
    };
}

pub(crate) use packet_loops;

#[cfg(test)]
mod tests {
    use super::{octant_inv4, transpose8};

    #[test]
    fn octant_inv4_sets_each_axis_that_is_not_negative() {
        for x in [-1.0f32, -0.0, 0.0, 2.0] {
            for y in [-3.0f32, -0.0, 0.0, 1e-30] {
                for z in [-f32::INFINITY, -0.0, 0.0, 5.0] {
                    let want = (if x < 0.0 { 0 } else { 0x0404_0404 })
                        | (if y < 0.0 { 0 } else { 0x0202_0202 })
                        | (if z < 0.0 { 0 } else { 0x0101_0101 });
                    let got = octant_inv4(glam::Vec3A::new(x, y, z));
                    assert_eq!(got, want, "({x}, {y}, {z})");
                }
            }
        }
    }

    #[test]
    fn transpose8_moves_bit_i_j_to_j_i() {
        let mut rng = illum_math::xorshift::XorShift64::new(0x9e37_79b9_7f4a_7c15);
        for _ in 0..10_000 {
            let x = rng.next_u64();
            let mut want = 0u64;
            for i in 0..8 {
                for j in 0..8 {
                    want |= ((x >> (8 * i + j)) & 1) << (8 * j + i);
                }
            }
            assert_eq!(transpose8(x), want, "{x:#x}");
        }
    }
}
