//! What the input [`Primitive`]s expand to: spheres and triangles stay one primitive each; a
//! parametric surface becomes one primitive per non-degenerate grid triangle, each knowing its
//! surface and grid slot; a mesh one per non-degenerate face; planes go to a side list.
//! Bit-identical bounded primitives are dropped here (docs/obvhs.md pitfall 5). The same
//! expansion feeds the BVH and the brute-force reference.

use super::prim::{Dup, PackedPrim, PrimShape, Primitive, Tables};
use crate::MaterialId;
use crate::shape::{Parametric, ParametricSurface, Plane, Shape};
use illum_math::Vec3A;
use rayon::prelude::*;
use std::collections::HashMap;

/// The expanded scene. `prims` are in input order (cells of one surface in slot order).
#[derive(Clone, Debug, Default)]
pub(crate) struct Expanded {
    pub prims: Vec<PackedPrim>,
    pub dups: Vec<(usize, Dup)>,
    pub tables: Tables,
    pub planes: Vec<(Plane, MaterialId, u32)>,
    pub grid_triangles: usize,
    /// Mesh triangles expanded, and zero-area mesh triangles skipped.
    pub mesh_triangles: usize,
    pub mesh_degenerate: usize,
}

/// Exact-duplicate key: the primitive's defining f32 bits (so only bit-identical copies match;
/// a triangle with rotated vertices is a different primitive to the watertight test).
#[derive(Clone, PartialEq, Eq, Hash)]
enum Key {
    Sphere([u32; 4]),
    Surface(Vec<u32>),
}

fn bits(v: Vec3A) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn surface_key(p: &Parametric) -> Key {
    let mut k = vec![p.tessellation(), u32::from(p.exact())];
    match p.surface() {
        ParametricSurface::Sphere(s) => {
            k.push(0);
            k.extend(bits(s.center));
            k.push(s.radius.to_bits());
        }
        ParametricSurface::Torus(t) => {
            k.push(1);
            k.extend(bits(t.center));
            k.extend(bits(t.axis));
            k.push(t.major_radius.to_bits());
            k.push(t.minor_radius.to_bits());
        }
        ParametricSurface::Bezier(b) => {
            k.push(2);
            for p in &b.points {
                k.extend(bits(*p));
            }
        }
    }
    Key::Surface(k)
}

/// Expands `input`; with `dedupe`, bit-identical bounded primitives after the first are dropped
/// (recorded in `dups`): identical primitives make obvhs's PLOC build a chain tree, depth ≈ N
/// (docs/obvhs.md pitfall 5).
pub(crate) fn expand(input: &[Primitive], dedupe: bool) -> Expanded {
    let mut ex = Expanded::default();
    // First prim index of a kept key (and for surfaces: its prim range).
    let mut seen: HashMap<Key, (usize, usize)> = HashMap::new();
    for (i, p) in input.iter().enumerate() {
        let input_id = i as u32;
        let prim = |shape| PackedPrim::new(shape, p.material, input_id);
        let single = |shape: PrimShape,
                      key: Key,
                      ex: &mut Expanded,
                      seen: &mut HashMap<Key, (usize, usize)>| {
            if dedupe && let Some(&(first, _)) = seen.get(&key) {
                ex.dups.push((
                    first,
                    Dup {
                        material: p.material,
                        input: input_id,
                    },
                ));
                return;
            }
            if dedupe {
                seen.insert(key, (ex.prims.len(), ex.prims.len() + 1));
            }
            ex.prims.push(prim(shape));
        };
        match &p.shape {
            Shape::Plane(pl) => ex.planes.push((*pl, p.material, input_id)),
            Shape::Sphere(s) => {
                let key = Key::Sphere([
                    s.center.x.to_bits(),
                    s.center.y.to_bits(),
                    s.center.z.to_bits(),
                    s.radius.to_bits(),
                ]);
                single(PrimShape::Sphere(*s), key, &mut ex, &mut seen);
            }
            // Triangles are deduplicated after the loop, by sorting (see `dedupe_triangles`).
            Shape::Triangle(t) => ex.prims.push(prim(PrimShape::Triangle(*t))),
            Shape::Parametric(param) => {
                let key = surface_key(param);
                if dedupe && let Some(&(first, end)) = seen.get(&key) {
                    for k in first..end {
                        ex.dups.push((
                            k,
                            Dup {
                                material: p.material,
                                input: input_id,
                            },
                        ));
                    }
                    continue;
                }
                let surface = ex.tables.surfaces.len() as u32;
                ex.tables.surfaces.push(param.clone());
                let start = ex.prims.len();
                for sub in 0..param.triangle_slots() {
                    if let Some(tri) = param.cell_triangle(sub) {
                        ex.prims.push(prim(PrimShape::Cell { tri, surface, sub }));
                    }
                }
                ex.grid_triangles += ex.prims.len() - start;
                if dedupe {
                    seen.insert(key, (start, ex.prims.len()));
                }
            }
            Shape::Mesh(m) => {
                let mesh = ex.tables.meshes.len() as u32;
                ex.tables.meshes.push(m.clone());
                let packed = |face: usize, tri| {
                    let material = m.material(face, p.material);
                    let packed = PackedPrim::new(
                        PrimShape::MeshTri {
                            tri,
                            mesh,
                            face: face as u32,
                        },
                        material,
                        input_id,
                    );
                    if m.alpha_mask(material).is_some() {
                        packed.masked()
                    } else {
                        packed
                    }
                };
                let degenerate = (0..m.len())
                    .into_par_iter()
                    .filter(|&face| m.triangle(face).is_none())
                    .count();
                ex.mesh_degenerate += degenerate;
                ex.mesh_triangles += m.len() - degenerate;
                if degenerate == 0 {
                    // One face, one primitive: written in place over both threads (an indexed
                    // collect; no transient copy of the 64 B/face array).
                    ex.prims
                        .par_extend((0..m.len()).into_par_iter().map(|face| {
                            let tri = m.triangle(face).expect("counted non-degenerate");
                            packed(face, tri)
                        }));
                } else {
                    ex.prims.reserve(m.len() - degenerate);
                    ex.prims.extend(
                        (0..m.len()).filter_map(|face| Some(packed(face, m.triangle(face)?))),
                    );
                }
            }
        }
    }
    if dedupe {
        dedupe_triangles(&mut ex);
    }
    ex
}

/// The triangle's vertex bits, or `None` for a primitive that is not a plain or mesh triangle
/// or is masked (a masked copy and a solid one are not the same surface).
fn triangle_bits(p: &PackedPrim) -> Option<[u32; 9]> {
    if p.is_masked() {
        return None;
    }
    match p.shape() {
        PrimShape::Triangle(t) | PrimShape::MeshTri { tri: t, .. } => {
            let [a, b, c] = [bits(t.p0), bits(t.p1), bits(t.p2)];
            Some([a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]])
        }
        _ => None,
    }
}

/// A triangle's bits' hash and its index, ordered as the pair `(hash, index)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct HashIndex(u64, u32);

impl rdst::RadixKey for HashIndex {
    const LEVELS: usize = 12;

    /// Byte `level` of `hash · 2^32 + index`, least significant first (rdst's order).
    #[inline]
    fn get_level(&self, level: usize) -> u8 {
        if level < 4 {
            (self.1 >> (8 * level)) as u8
        } else {
            (self.0 >> (8 * (level - 4))) as u8
        }
    }
}

/// FNV-1a over the nine words: only a sort key (equal bits ⇒ equal hash; collisions are
/// resolved by comparing the bits).
fn hash9(k: &[u32; 9]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &w in k {
        h = (h ^ u64::from(w)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Drops bit-identical plain and mesh triangles after the first (in input order), recording
/// them in `ex.dups`. By sorting 16-byte (hash, index) pairs rather than through a hash map keyed
/// by the bits: for a 1M-triangle mesh a fraction of the map's transient memory (figures in
/// docs/performance.md, "Memory").
fn dedupe_triangles(ex: &mut Expanded) {
    let mut order: Vec<HashIndex> = ex
        .prims
        .par_iter()
        .enumerate()
        .filter_map(|(i, p)| triangle_bits(p).map(|k| HashIndex(hash9(&k), i as u32)))
        .collect();
    if order.len() < 2 {
        return;
    }
    // The pairs are distinct (the index is in each), so every sort gives the same order. A
    // radix sort of the 12 key bytes (the comparison sort was 7 % of a 1M-triangle build's
    // samples, `perf`), by rdst's in-place sorts: its default out-of-place passes added their
    // 16-byte-per-triangle buffer to the process's peak.
    {
        use rdst::RadixSort;
        order.radix_sort_builder().with_low_mem_tuner().sort();
    }
    // dup_of[i] = the kept primitive that primitive i duplicates (u32::MAX: kept).
    let mut dup_of: Vec<u32> = Vec::new();
    let mut run = 0;
    while run < order.len() {
        let mut end = run + 1;
        while end < order.len() && order[end].0 == order[run].0 {
            end += 1;
        }
        // Within one hash, the lowest index of each distinct bit pattern is kept.
        for j in run + 1..end {
            let kj = triangle_bits(&ex.prims[order[j].1 as usize]);
            if let Some(first) = (run..j)
                .map(|k| order[k].1)
                .find(|&k| triangle_bits(&ex.prims[k as usize]) == kj)
            {
                if dup_of.is_empty() {
                    dup_of = vec![u32::MAX; ex.prims.len()];
                }
                // The first of its pattern is itself kept (indices ascend within the run).
                let first = if dup_of[first as usize] == u32::MAX {
                    first
                } else {
                    dup_of[first as usize]
                };
                dup_of[order[j].1 as usize] = first;
            }
        }
        run = end;
    }
    drop(order);
    if dup_of.is_empty() {
        return;
    }
    // Compact in place, remapping every recorded duplicate to the kept primitive's new index.
    let mut new_index = vec![u32::MAX; ex.prims.len()];
    let mut kept = 0u32;
    for (i, n) in new_index.iter_mut().enumerate() {
        if dup_of[i] == u32::MAX {
            *n = kept;
            kept += 1;
        }
    }
    for d in &mut ex.dups {
        d.0 = new_index[d.0] as usize;
    }
    for (i, p) in ex.prims.iter().enumerate() {
        if dup_of[i] != u32::MAX {
            ex.dups.push((
                new_index[dup_of[i] as usize] as usize,
                Dup {
                    material: p.material,
                    input: p.input,
                },
            ));
            if matches!(p.shape(), PrimShape::MeshTri { .. }) {
                ex.mesh_triangles -= 1;
            }
        }
    }
    let mut i = 0;
    ex.prims.retain(|_| {
        i += 1;
        dup_of[i - 1] == u32::MAX
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The radix sort orders the pairs as the comparison sort does: by hash, then index, with
    /// hashes that differ in any one byte and runs of equal hashes.
    #[test]
    fn radix_order_is_the_pairs_order() {
        use rdst::RadixSort;
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1d);
        let pairs: Vec<HashIndex> = (0..60_000u32)
            .map(|i| {
                let state = rng.next_u64();
                let hash = match i % 3 {
                    0 => state,
                    1 => 0xff << (8 * (state % 8)),
                    _ => state % 7,
                };
                HashIndex(hash, (state >> 32) as u32 ^ i.wrapping_mul(0x9e37_79b9))
            })
            .collect();
        let mut want = pairs.clone();
        want.sort_unstable();
        let mut got = pairs;
        got.radix_sort_builder().with_low_mem_tuner().sort();
        assert_eq!(got, want);
    }
    use crate::shape::TriangleMesh;
    use std::sync::Arc;

    fn same_bits(a: Vec3A, b: Vec3A) -> bool {
        a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
    }

    #[test]
    fn expanded_mesh_triangles_are_the_mesh_s_own_vertices() {
        // A fan with a zero-area face (skipped) and odd coordinates.
        let positions = vec![
            Vec3A::new(0.1, -0.0, 3.0e-39),
            Vec3A::new(1.0 / 3.0, 2.0, -7.5),
            Vec3A::new(-1e7, 0.25, 1e-3),
            Vec3A::new(5.0, 5.0, 5.0),
        ];
        let faces = vec![[0, 1, 2], [0, 0, 3], [2, 1, 3]];
        let m = Arc::new(TriangleMesh::new(positions, faces, vec![], vec![], vec![]).unwrap());
        let ex = expand(
            &[Primitive {
                shape: Shape::Mesh(m.clone()),
                material: 4,
            }],
            true,
        );
        assert_eq!((ex.mesh_triangles, ex.mesh_degenerate), (2, 1));
        for (p, face) in ex.prims.iter().zip([0usize, 2]) {
            let (got, want) = (p.triangle().unwrap(), m.triangle(face).unwrap());
            assert!(same_bits(got.p0, want.p0));
            assert!(same_bits(got.p1, want.p1));
            assert!(same_bits(got.p2, want.p2));
            assert!(matches!(p.shape(), PrimShape::MeshTri { face: f, .. } if f as usize == face));
            assert_eq!((p.material, p.input), (4, 0));
        }
    }
}
