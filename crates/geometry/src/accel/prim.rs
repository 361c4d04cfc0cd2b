//! The accelerator's primitives: the input [`Primitive`] (a shape with its material) and the
//! 64-byte [`PackedPrim`] it expands to (`expand.rs`), which the BVH's leaves and the
//! brute-force reference test.

use crate::MaterialId;
use crate::shape::{
    HitGeometry, Parametric, Shape, ShapeHit, Sphere, Triangle, TriangleMesh, WatertightRay,
};
use illum_math::{Ray, Vec3A};
use std::sync::Arc;

/// A shape with its material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub material: MaterialId,
}

/// What a primitive is: the view [`PackedPrim::shape`] unpacks (by value; after inlining, a branch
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

/// A bounded primitive packed into one 64-byte, 64-byte-aligned cache line, so a leaf test
/// touches one line; the vertices stay 16-byte `Vec3A`s that the traversal tests as stored
/// (the layouts measured against it are in docs/performance.md, "Memory").
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(64))]
pub(crate) struct PackedPrim {
    /// The triangle (plain, grid or mesh), or a sphere's centre in `p0` and radius in `p1.x`.
    geom: Triangle,
    /// The kind in the top three bits ([`KIND_SHIFT`]), the surface or mesh table index below.
    kind_table: u32,
    /// Grid slot (cells) or face (mesh triangles).
    sub: u32,
    pub material: MaterialId,
    /// Index in the caller's input slice ([`crate::SurfaceHit::prim`]).
    pub input: u32,
}

const _: () = assert!(std::mem::size_of::<PackedPrim>() == 64);

const KIND_SHIFT: u32 = 29;
const TABLE_MASK: u32 = (1 << KIND_SHIFT) - 1;
const SPHERE: u32 = 0;
const TRIANGLE: u32 = 1;
const CELL: u32 = 2;
const MESH_TRI: u32 = 3;
/// A mesh triangle whose material has a cut-out mask: a kind of its own, so the hot path's
/// kind test sends it out of line and unmasked triangles pay nothing for masks.
const MASKED_MESH_TRI: u32 = 4;

impl PackedPrim {
    /// Packs `shape`. Table indices must be below 2^29 (each stands for an input primitive,
    /// far more than memory allows).
    pub fn new(shape: PrimShape, material: MaterialId, input: u32) -> PackedPrim {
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
        PackedPrim {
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
            // MESH_TRI or MASKED_MESH_TRI.
            _ => PrimShape::MeshTri {
                tri: self.geom,
                mesh: table,
                face: self.sub,
            },
        }
    }

    /// This mesh triangle, tested against its material's cut-out mask (no effect on other kinds).
    pub fn masked(mut self) -> PackedPrim {
        if self.kind_table >> KIND_SHIFT == MESH_TRI {
            self.kind_table = MASKED_MESH_TRI << KIND_SHIFT | (self.kind_table & TABLE_MASK);
        }
        self
    }

    pub fn is_masked(&self) -> bool {
        self.kind_table >> KIND_SHIFT == MASKED_MESH_TRI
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

impl PackedPrim {
    /// The hot path: branches on the kind bits and tests the stored vertices in place, without
    /// the [`PackedPrim::shape`] view's copy of the 48-byte triangle per test.
    #[inline(always)]
    pub fn intersect(&self, tables: &Tables, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        match self.kind_table >> KIND_SHIFT {
            MESH_TRI | TRIANGLE => self.intersect_triangle(&WatertightRay::new(ray), t_max),
            CELL => tables.surfaces[(self.kind_table & TABLE_MASK) as usize]
                .intersect_cell(self.sub, &self.geom, ray, t_max),
            MASKED_MESH_TRI => self.intersect_masked(tables, &WatertightRay::new(ray), t_max),
            _ => Sphere {
                center: self.geom.p0,
                radius: self.geom.p1.x,
            }
            .intersect(ray, t_max),
        }
    }

    /// [`PackedPrim::intersect`] for a tree traversal, with the ray's part of the triangle test done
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
            _ => self.intersect_not_triangle(tables, ray, wray, t_max),
        }
    }

    /// The triangle whose watertight test decides this primitive's hits before anything else
    /// (plain and mesh triangles, masked ones too): a ray its f32 edge functions put outside
    /// misses it. `None` for spheres and grid cells.
    #[inline(always)]
    pub fn watertight_triangle(&self) -> Option<&Triangle> {
        matches!(
            self.kind_table >> KIND_SHIFT,
            TRIANGLE | MESH_TRI | MASKED_MESH_TRI
        )
        .then_some(&self.geom)
    }

    /// A plain or mesh triangle; `sub` is the mesh face (0 for a plain triangle, as
    /// [`ShapeHit::new`] has it).
    #[inline(always)]
    fn intersect_triangle(&self, wray: &WatertightRay, t_max: f32) -> Option<ShapeHit> {
        self.geom
            .intersect_watertight(wray, t_max)
            .map(|h| ShapeHit { sub: self.sub, ..h })
    }

    /// Spheres, grid cells and masked triangles, out of line: kept out of the traversal
    /// closure, the triangle path stays small enough to be inlined into obvhs's traversal loop.
    #[inline(never)]
    fn intersect_not_triangle(
        &self,
        tables: &Tables,
        ray: &Ray,
        wray: &WatertightRay,
        t_max: f32,
    ) -> Option<ShapeHit> {
        if self.is_masked() {
            return self.intersect_masked(tables, wray, t_max);
        }
        self.intersect(tables, ray, t_max)
    }

    /// A masked mesh triangle: its hit, unless the mask is clear there (the ray passes on to
    /// whatever lies behind, for closest-hit and occlusion queries alike).
    #[inline]
    fn intersect_masked(
        &self,
        tables: &Tables,
        wray: &WatertightRay,
        t_max: f32,
    ) -> Option<ShapeHit> {
        let h = self.intersect_triangle(wray, t_max)?;
        let mesh = &tables.meshes[(self.kind_table & TABLE_MASK) as usize];
        match mesh.alpha_mask(self.material) {
            Some(mask) if !mesh.solid_at(mask, self.sub as usize, &h) => None,
            _ => Some(h),
        }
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

    pub fn surface(&self, tables: &Tables, ray: &Ray, hit: ShapeHit) -> HitGeometry {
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
        // Plain and mesh triangles straight from the stored vertices (the build asks for every
        // primitive's box several times; decoding the whole shape first is most of the cost).
        if matches!(
            self.kind_table >> KIND_SHIFT,
            TRIANGLE | MESH_TRI | MASKED_MESH_TRI
        ) {
            return self.geom.bounds();
        }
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
            let p = PackedPrim::new(shape, 41, u32::MAX - 1);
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
