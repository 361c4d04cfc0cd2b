//! The accelerator's internal primitives: what the input [`Primitive`]s expand to.
//!
//! Spheres and triangles stay one primitive each; a parametric surface becomes one primitive per
//! non-degenerate grid triangle, each knowing its surface and grid slot; planes go to a side
//! list. The same expansion feeds the BVH and the brute-force reference.

use super::Primitive;
use crate::MaterialId;
use crate::shape::{
    Parametric, Plane, Shape, ShapeHit, Sphere, SurfaceGeometry, Triangle, TriangleMesh,
    WatertightRay,
};
use illum_math::{Ray, Vec3A};
use std::collections::HashMap;
use std::sync::Arc;

/// What a primitive is: the view [`Prim::shape`] unpacks (by value; after inlining, a branch
/// on the kind and direct reads of the stored vertices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PrimShape {
    Sphere(Sphere),
    Triangle(Triangle),
    /// Grid triangle `sub` of parametric surface `surface`.
    Cell {
        tri: Triangle,
        surface: u32,
        sub: u32,
    },
    /// Triangle `face` of mesh `mesh` (its vertices copied here so traversal reads one place).
    MeshTri {
        tri: Triangle,
        mesh: u32,
        face: u32,
    },
}

/// What expanded primitives refer to: parametric surfaces and meshes, by index.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tables {
    pub surfaces: Vec<Parametric>,
    pub meshes: Vec<Arc<TriangleMesh>>,
}

/// One cache line: 64 bytes, 64-byte aligned (was 80, unaligned, with the duplicate range
/// inline — now in [`Dups`] — and the enum's tag and padding). The vertices stay 16-byte
/// `Vec3A`s, so the traversal closure tests them as stored. Measured in one process against the
/// old 80-byte layout on the same tree (CPU time, 6 runs, docs/performance.md "Memory"):
/// closest hit on incoherent rays 0.89–1.09× (median 1.01×), occlusion 0.99–1.05× (median
/// 1.02×). Packed as 3 × `[f32; 3]` (56 bytes, cache lines straddled) it measured 1.02–1.06×
/// the time of a plain 64-byte `Vec3A` layout, so the 8 bytes stay.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(64))]
pub(crate) struct Prim {
    /// The triangle (plain, grid or mesh), or a sphere's centre in `p0` and radius in `p1.x`.
    geom: Triangle,
    /// The kind in the top two bits ([`KIND_SHIFT`]), the surface or mesh table index below.
    kind_table: u32,
    /// Grid slot (cells) or face (mesh triangles).
    sub: u32,
    pub material: MaterialId,
    /// Index in the caller's input slice ([`crate::SurfaceHit::prim`]).
    pub input: u32,
}

const _: () = assert!(std::mem::size_of::<Prim>() == 64);

const KIND_SHIFT: u32 = 30;
const TABLE_MASK: u32 = (1 << KIND_SHIFT) - 1;
const SPHERE: u32 = 0;
const TRIANGLE: u32 = 1;
const CELL: u32 = 2;
const MESH_TRI: u32 = 3;

impl Prim {
    /// Packs `shape`. Table indices must be below 2^30 (each stands for an input primitive,
    /// far more than memory allows).
    pub fn new(shape: PrimShape, material: MaterialId, input: u32) -> Prim {
        let (geom, kind, table, sub) = match shape {
            PrimShape::Sphere(s) => {
                let geom = Triangle {
                    p0: s.center,
                    p1: Vec3A::new(s.radius, 0.0, 0.0),
                    p2: Vec3A::ZERO,
                };
                (geom, SPHERE, 0, 0)
            }
            PrimShape::Triangle(t) => (t, TRIANGLE, 0, 0),
            PrimShape::Cell { tri, surface, sub } => (tri, CELL, surface, sub),
            PrimShape::MeshTri { tri, mesh, face } => (tri, MESH_TRI, mesh, face),
        };
        assert!(table <= TABLE_MASK, "table index {table} out of range");
        Prim {
            geom,
            kind_table: kind << KIND_SHIFT | table,
            sub,
            material,
            input,
        }
    }

    #[inline(always)]
    pub fn shape(&self) -> PrimShape {
        let table = self.kind_table & TABLE_MASK;
        match self.kind_table >> KIND_SHIFT {
            SPHERE => PrimShape::Sphere(Sphere {
                center: self.geom.p0,
                radius: self.geom.p1.x,
            }),
            TRIANGLE => PrimShape::Triangle(self.geom),
            CELL => PrimShape::Cell {
                tri: self.geom,
                surface: table,
                sub: self.sub,
            },
            _ => PrimShape::MeshTri {
                tri: self.geom,
                mesh: table,
                face: self.sub,
            },
        }
    }
}

/// A dropped exact duplicate: it is still reported by `visit_crossings` (its material may
/// differ) and counted by `used_materials`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dup {
    pub material: MaterialId,
    pub input: u32,
}

/// Dropped duplicates by the leaf slot of the primitive they duplicate, sorted by
/// `(slot, input)`. A side table: most scenes have none, and a per-primitive range would cost
/// every primitive 8 bytes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Dups {
    entries: Vec<(u32, Dup)>,
}

impl Dups {
    /// From `(slot, duplicate)` pairs in any order.
    pub fn new(mut entries: Vec<(u32, Dup)>) -> Dups {
        entries.sort_by_key(|&(slot, d)| (slot, d.input));
        entries.shrink_to_fit();
        Dups { entries }
    }

    /// The duplicates of the primitive at `slot`, by input index.
    #[inline]
    pub fn of(&self, slot: usize) -> impl Iterator<Item = &Dup> {
        let e = &self.entries;
        let (lo, hi) = if e.is_empty() {
            (0, 0)
        } else {
            let slot = slot as u32;
            (
                e.partition_point(|x| x.0 < slot),
                e.partition_point(|x| x.0 <= slot),
            )
        };
        e[lo..hi].iter().map(|x| &x.1)
    }

    pub fn iter(&self) -> impl Iterator<Item = &Dup> {
        self.entries.iter().map(|x| &x.1)
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn bytes(&self) -> usize {
        self.entries.len() * std::mem::size_of::<(u32, Dup)>()
    }
}

impl Prim {
    /// The hot path: branches on the kind bits and tests the stored vertices in place (going
    /// through the [`Prim::shape`] view copied the 48-byte triangle per test: occlusion queries
    /// measured 5–8 % slower).
    #[inline(always)]
    pub fn intersect(&self, tables: &Tables, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        match self.kind_table >> KIND_SHIFT {
            MESH_TRI | TRIANGLE => self.intersect_triangle(&WatertightRay::new(ray), t_max),
            CELL => tables.surfaces[(self.kind_table & TABLE_MASK) as usize]
                .intersect_cell(self.sub, &self.geom, ray, t_max),
            _ => Sphere {
                center: self.geom.p0,
                radius: self.geom.p1.x,
            }
            .intersect(ray, t_max),
        }
    }

    /// [`Prim::intersect`] for a tree traversal, with the ray's part of the triangle test done
    /// once per ray (`wray` is `ray`'s): the same hits, bit for bit.
    #[inline(always)]
    pub fn intersect_in_tree(
        &self,
        tables: &Tables,
        ray: &Ray,
        wray: &WatertightRay,
        t_max: f32,
    ) -> Option<ShapeHit> {
        match self.kind_table >> KIND_SHIFT {
            MESH_TRI | TRIANGLE => self.intersect_triangle(wray, t_max),
            _ => self.intersect_not_triangle(tables, ray, t_max),
        }
    }

    /// A plain or mesh triangle; `sub` is the mesh face (0 for a plain triangle, as
    /// [`ShapeHit::new`] has it).
    #[inline(always)]
    fn intersect_triangle(&self, wray: &WatertightRay, t_max: f32) -> Option<ShapeHit> {
        self.geom
            .intersect_watertight(wray, t_max)
            .map(|h| ShapeHit { sub: self.sub, ..h })
    }

    /// Spheres and grid cells, out of line: kept out of the traversal closure, the triangle
    /// path stays small enough to be inlined into obvhs's traversal loop.
    #[inline(never)]
    fn intersect_not_triangle(&self, tables: &Tables, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        self.intersect(tables, ray, t_max)
    }

    #[inline]
    pub fn crossings(&self, tables: &Tables, ray: &Ray, t_max: f32) -> u32 {
        match self.shape() {
            PrimShape::Sphere(s) => s.crossings(ray, t_max),
            _ => u32::from(self.intersect(tables, ray, t_max).is_some()),
        }
    }

    /// See [`crate::Shape::front_face`].
    #[inline]
    pub fn front_face(&self, ray: &Ray, hit: &ShapeHit, geom_normal: Vec3A) -> bool {
        match self.shape() {
            PrimShape::Sphere(_) => Sphere::front_face(hit),
            _ => geom_normal.dot(ray.dir) < 0.0,
        }
    }

    pub fn surface(&self, tables: &Tables, ray: &Ray, hit: ShapeHit) -> SurfaceGeometry {
        match self.shape() {
            PrimShape::Sphere(s) => s.surface(ray, hit),
            PrimShape::Triangle(t) => t.surface(hit),
            PrimShape::Cell { surface, .. } => {
                tables.surfaces[surface as usize].cell_surface(ray, hit)
            }
            PrimShape::MeshTri { tri, mesh, face } => {
                tables.meshes[mesh as usize].surface(face as usize, &tri, hit, ray.dir)
            }
        }
    }

    /// Conservative world bounds, before the BVH's padding.
    pub fn bounds(&self, tables: &Tables) -> (Vec3A, Vec3A) {
        match self.shape() {
            PrimShape::Sphere(s) => {
                // c ± r rounded outward: the f32 sum may round inward by half an ulp.
                let (lo, hi) = s.bounds();
                let down = Vec3A::new(lo.x.next_down(), lo.y.next_down(), lo.z.next_down());
                let up = Vec3A::new(hi.x.next_up(), hi.y.next_up(), hi.z.next_up());
                (down, up)
            }
            PrimShape::Triangle(t) => t.bounds(),
            PrimShape::Cell { tri, surface, sub } => {
                tables.surfaces[surface as usize].cell_bounds(sub, &tri)
            }
            PrimShape::MeshTri { tri, .. } => tri.bounds(),
        }
    }

    /// The triangle a triangle-like primitive (plain, mesh or grid triangle) tests; `None` for
    /// a sphere.
    pub fn triangle(&self) -> Option<Triangle> {
        match self.shape() {
            PrimShape::Sphere(_) => None,
            PrimShape::Triangle(t)
            | PrimShape::Cell { tri: t, .. }
            | PrimShape::MeshTri { tri: t, .. } => Some(t),
        }
    }
}

/// The expanded scene. `prims` are in input order (cells of one surface in slot order).
#[derive(Clone, Debug, Default)]
pub(crate) struct Expanded {
    pub prims: Vec<Prim>,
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
    use crate::shape::Surface;
    let mut k = vec![p.tessellation(), u32::from(p.exact())];
    match p.surface() {
        Surface::Sphere(s) => {
            k.push(0);
            k.extend(bits(s.center));
            k.push(s.radius.to_bits());
        }
        Surface::Torus(t) => {
            k.push(1);
            k.extend(bits(t.center));
            k.extend(bits(t.axis));
            k.push(t.major_radius.to_bits());
            k.push(t.minor_radius.to_bits());
        }
        Surface::Bezier(b) => {
            k.push(2);
            for p in &b.points {
                k.extend(bits(*p));
            }
        }
    }
    Key::Surface(k)
}

/// Expands `input`; with `dedupe`, bit-identical bounded primitives after the first are dropped
/// (recorded in `dups`). Identical primitives make obvhs's PLOC build a chain tree: depth ≈ N,
/// quadratic build time and a CWBVH deeper than its 32-entry traversal stack (obvhs.md §4.5).
pub(crate) fn expand(input: &[Primitive], dedupe: bool) -> Expanded {
    let mut ex = Expanded::default();
    // First prim index of a kept key (and for surfaces: its prim range).
    let mut seen: HashMap<Key, (usize, usize)> = HashMap::new();
    for (i, p) in input.iter().enumerate() {
        let input_id = i as u32;
        let prim = |shape| Prim::new(shape, p.material, input_id);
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
                ex.prims.reserve(m.len());
                for face in 0..m.len() {
                    let Some(tri) = m.triangle(face) else {
                        ex.mesh_degenerate += 1;
                        continue;
                    };
                    let material = m.material(face, p.material);
                    ex.prims.push(Prim::new(
                        PrimShape::MeshTri {
                            tri,
                            mesh,
                            face: face as u32,
                        },
                        material,
                        input_id,
                    ));
                    ex.mesh_triangles += 1;
                }
            }
        }
    }
    if dedupe {
        dedupe_triangles(&mut ex);
    }
    ex
}

/// The triangle's vertex bits, or `None` for a primitive that is not a plain or mesh triangle.
fn triangle_bits(p: &Prim) -> Option<[u32; 9]> {
    match p.shape() {
        PrimShape::Triangle(t) | PrimShape::MeshTri { tri: t, .. } => {
            let [a, b, c] = [bits(t.p0), bits(t.p1), bits(t.p2)];
            Some([a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]])
        }
        _ => None,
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
/// them in `ex.dups` as a `HashMap` keyed by the bits did before — but by sorting 16-byte
/// (hash, index) pairs instead: for a 1M-triangle mesh that is 16 MB of transient memory
/// instead of ~120 MB of hash table (56-byte entries at a load factor ≤ 7/8, doubled), and
/// faster (measured in docs/performance.md).
fn dedupe_triangles(ex: &mut Expanded) {
    let mut order: Vec<(u64, u32)> = ex
        .prims
        .iter()
        .enumerate()
        .filter_map(|(i, p)| triangle_bits(p).map(|k| (hash9(&k), i as u32)))
        .collect();
    if order.len() < 2 {
        return;
    }
    order.sort_unstable();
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

    fn same_bits(a: Vec3A, b: Vec3A) -> bool {
        a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
    }

    #[test]
    fn packed_primitives_round_trip_kind_ids_and_exact_f32_bits() {
        let odd = [
            -0.0,
            f32::MIN_POSITIVE / 8.0, // subnormal
            -f32::MAX,
            1.0 + f32::EPSILON,
            0.1,
            -1e-30,
            3.4e38,
            7.0,
            -2.5e-3,
        ];
        let v = |k: usize| Vec3A::new(odd[k], odd[(k + 4) % 9], odd[(k + 7) % 9]);
        let tri = Triangle {
            p0: v(0),
            p1: v(1),
            p2: v(2),
        };
        let sphere = Sphere {
            center: v(3),
            radius: f32::MIN_POSITIVE,
        };
        let top = (1 << KIND_SHIFT) - 1;
        for shape in [
            PrimShape::Sphere(sphere),
            PrimShape::Triangle(tri),
            PrimShape::Cell {
                tri,
                surface: top,
                sub: u32::MAX,
            },
            PrimShape::MeshTri {
                tri,
                mesh: 7,
                face: 123_456_789,
            },
            PrimShape::MeshTri {
                tri,
                mesh: top,
                face: 0,
            },
        ] {
            let p = Prim::new(shape, 41, u32::MAX - 1);
            assert_eq!((p.material, p.input), (41, u32::MAX - 1));
            let back = p.shape();
            assert_eq!(back, shape);
            let vertices = |s: PrimShape| match s {
                PrimShape::Sphere(s) => vec![s.center, Vec3A::splat(s.radius)],
                PrimShape::Triangle(t)
                | PrimShape::Cell { tri: t, .. }
                | PrimShape::MeshTri { tri: t, .. } => vec![t.p0, t.p1, t.p2],
            };
            for (a, b) in vertices(back).into_iter().zip(vertices(shape)) {
                assert!(same_bits(a, b), "{a} vs {b}");
            }
        }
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

    #[test]
    fn the_duplicate_table_groups_by_slot() {
        let d = |input| Dup { material: 1, input };
        let dups = Dups::new(vec![(5, d(9)), (2, d(4)), (5, d(7)), (0, d(1))]);
        let of = |slot| dups.of(slot).map(|d| d.input).collect::<Vec<_>>();
        assert_eq!(of(5), vec![7, 9]);
        assert_eq!(of(2), vec![4]);
        assert_eq!(of(0), vec![1]);
        assert!(of(1).is_empty() && of(6).is_empty());
        assert_eq!(dups.len(), 4);
        assert!(Dups::default().of(0).next().is_none());
    }
}
