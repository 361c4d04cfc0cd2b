//! Indexed triangle meshes (from OBJ files), with optional per-vertex normals interpolated into
//! shading normals.
//!
//! A mesh is one input primitive that the accelerator expands into one BVH primitive per
//! triangle (like a parametric surface's grid), so 1M triangles cost one `Primitive`, not a
//! million. Each triangle keeps its own f32 vertices, read from the *shared* positions, so the
//! watertight test sees identical values on both sides of every shared edge.

use super::Triangle;
use super::alpha::AlphaMask;
use crate::MaterialId;
use crate::hit::{HitGeometry, ShapeHit};
use illum_math::float::gamma;
use illum_math::{Vec2, Vec3A};
use std::sync::Arc;

/// Why a mesh was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshError {
    /// A triangle refers to a vertex (or normal) index that does not exist.
    IndexOutOfRange { triangle: usize },
    /// A position or normal is NaN or infinite.
    NonFinite,
    /// Per-triangle tables (normal indices, materials) do not match the triangle count.
    LengthMismatch,
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::IndexOutOfRange { triangle } => write!(
                f,
                "triangle {triangle} refers to a vertex that does not exist"
            ),
            MeshError::NonFinite => {
                f.write_str("a vertex position or normal is not a finite number")
            }
            MeshError::LengthMismatch => {
                f.write_str("per-triangle tables do not match the triangle count")
            }
        }
    }
}

impl std::error::Error for MeshError {}

#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    positions: Vec<Vec3A>,
    triangles: Vec<[u32; 3]>,
    /// Vertex normals (any length; normalised on use) and, per triangle, the normal of each
    /// corner. Both empty when the mesh has none (the geometric normal is used).
    normals: Vec<Vec3A>,
    normal_indices: Vec<[u32; 3]>,
    /// The corners' normals have their positions' indices (OBJ `f a//a b//b c//c`, PLY): then
    /// `normal_indices` is empty and `triangles` serves for both, 12 bytes per triangle less.
    normals_by_position: bool,
    /// Per-triangle material (empty: the primitive's material everywhere).
    materials: Vec<MaterialId>,
    /// Texture coordinates (OBJ `vt`, PLY `u`/`v`) and, per triangle, the coordinate of each
    /// corner. Both empty when the mesh has none (the planar mapping is used).
    uvs: Vec<Vec2>,
    uv_indices: Vec<[u32; 3]>,
    /// Cut-out masks by face material (MTL `map_d`), sorted by material; empty for most meshes.
    masks: Vec<(MaterialId, Arc<AlphaMask>)>,
}

impl TriangleMesh {
    /// Validates and builds a mesh. Degenerate (zero-area) triangles are allowed here and
    /// skipped at expansion; the loader reports them.
    pub fn new(
        positions: Vec<Vec3A>,
        triangles: Vec<[u32; 3]>,
        normals: Vec<Vec3A>,
        normal_indices: Vec<[u32; 3]>,
        materials: Vec<MaterialId>,
    ) -> Result<TriangleMesh, MeshError> {
        if !positions.iter().chain(&normals).all(|p| p.is_finite()) {
            return Err(MeshError::NonFinite);
        }
        if (!normal_indices.is_empty() && normal_indices.len() != triangles.len())
            || (!materials.is_empty() && materials.len() != triangles.len())
        {
            return Err(MeshError::LengthMismatch);
        }
        let np = positions.len() as u64;
        if let Some(i) = triangles
            .iter()
            .position(|t| t.iter().any(|&v| u64::from(v) >= np))
        {
            return Err(MeshError::IndexOutOfRange { triangle: i });
        }
        let nn = normals.len() as u64;
        if let Some(i) = normal_indices
            .iter()
            .position(|t| t.iter().any(|&v| u64::from(v) >= nn))
        {
            return Err(MeshError::IndexOutOfRange { triangle: i });
        }
        let normals_by_position = !normal_indices.is_empty() && normal_indices == triangles;
        Ok(TriangleMesh {
            positions,
            triangles,
            normals,
            normal_indices: if normals_by_position {
                Vec::new()
            } else {
                normal_indices
            },
            normals_by_position,
            materials,
            uvs: Vec::new(),
            uv_indices: Vec::new(),
            masks: Vec::new(),
        })
    }

    /// The mesh with cut-out masks: faces whose material has one are solid only where it is,
    /// at their interpolated texture coordinates. Dropped when the mesh has no texture
    /// coordinates (the caller warns); of two masks for one material the first is kept.
    pub fn with_alpha_masks(
        mut self,
        mut masks: Vec<(MaterialId, Arc<AlphaMask>)>,
    ) -> TriangleMesh {
        if !self.has_uvs() {
            return self;
        }
        masks.sort_by_key(|m| m.0);
        masks.dedup_by_key(|m| m.0);
        self.masks = masks;
        self
    }

    /// The cut-out mask of faces in `material`, if any.
    #[inline]
    pub fn alpha_mask(&self, material: MaterialId) -> Option<&AlphaMask> {
        if self.masks.is_empty() {
            return None;
        }
        let k = self.masks.binary_search_by_key(&material, |m| m.0).ok()?;
        Some(&self.masks[k].1)
    }

    /// True when a hit with barycentrics `hit.uv` on face `face` lands on a solid texel of
    /// `mask` (the face's coordinates blended as [`crate::texture_uv`] blends them, so the cut
    /// follows the colour texture exactly).
    #[inline]
    pub fn solid_at(&self, mask: &AlphaMask, face: usize, hit: &ShapeHit) -> bool {
        let Some(c) = self.corner_uvs(face) else {
            return true;
        };
        let (b1, b2) = (hit.uv.x, hit.uv.y);
        mask.solid(c[0] * (1.0 - b1 - b2) + c[1] * b1 + c[2] * b2)
    }

    /// The mesh with texture coordinates: `uv_indices` holds, per triangle, the index into
    /// `uvs` of each corner (the same shape as the normal indices). Empty tables remove them.
    pub fn with_uvs(
        mut self,
        uvs: Vec<Vec2>,
        uv_indices: Vec<[u32; 3]>,
    ) -> Result<TriangleMesh, MeshError> {
        if !uvs.iter().all(|t| t.is_finite()) {
            return Err(MeshError::NonFinite);
        }
        if !uv_indices.is_empty() && uv_indices.len() != self.triangles.len() {
            return Err(MeshError::LengthMismatch);
        }
        let n = uvs.len() as u64;
        if let Some(i) = uv_indices
            .iter()
            .position(|t| t.iter().any(|&k| u64::from(k) >= n))
        {
            return Err(MeshError::IndexOutOfRange { triangle: i });
        }
        self.uvs = uvs;
        self.uv_indices = uv_indices;
        Ok(self)
    }

    pub fn has_uvs(&self) -> bool {
        !self.uv_indices.is_empty()
    }

    /// The texture coordinates of triangle `face`'s three corners, if the mesh has them.
    #[inline]
    pub fn corner_uvs(&self, face: usize) -> Option<[Vec2; 3]> {
        let c = self.uv_indices.get(face)?;
        Some(c.map(|k| self.uvs[k as usize]))
    }

    pub fn positions(&self) -> &[Vec3A] {
        &self.positions
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    pub fn has_normals(&self) -> bool {
        self.normals_by_position || !self.normal_indices.is_empty()
    }

    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Heap bytes of the mesh's arrays (lengths × element sizes).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.positions.as_slice())
            + size_of_val(self.triangles.as_slice())
            + size_of_val(self.normals.as_slice())
            + size_of_val(self.normal_indices.as_slice())
            + size_of_val(self.materials.as_slice())
            + size_of_val(self.uvs.as_slice())
            + size_of_val(self.uv_indices.as_slice())
            + size_of_val(self.masks.as_slice())
    }

    /// Material of triangle `face`, or `default`.
    #[inline]
    pub fn material(&self, face: usize, default: MaterialId) -> MaterialId {
        self.materials.get(face).copied().unwrap_or(default)
    }

    /// Sets `used[m]` for every material `m` (below `used.len()`) some non-degenerate face
    /// carries, `default` standing for faces without their own: the materials the accelerator
    /// keeps for this mesh (degenerate faces are skipped at expansion). Reads the per-face
    /// table once and tests a face's area only while its material is not yet marked, so a
    /// 1M-face mesh costs about a millisecond, not a pass over the expanded primitives.
    pub fn mark_used_materials(&self, default: MaterialId, used: &mut [bool]) {
        if self.materials.is_empty() {
            if used.get(default as usize) == Some(&false)
                && (0..self.len()).any(|f| self.triangle(f).is_some())
            {
                used[default as usize] = true;
            }
            return;
        }
        for (face, &m) in self.materials.iter().enumerate() {
            if used.get(m as usize) == Some(&false) && self.triangle(face).is_some() {
                used[m as usize] = true;
            }
        }
    }

    /// Triangle `face` as a shape; `None` when it has no area (it is never hit).
    #[inline]
    pub fn triangle(&self, face: usize) -> Option<Triangle> {
        let [a, b, c] = self.triangles[face];
        Triangle::new(
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        )
    }

    /// The mesh under an affine map: positions through the map, normals through its inverse
    /// transpose, winding reversed by a mirroring map so the cross-product normal keeps its side.
    pub fn transformed(&self, tr: &crate::transform::Transform) -> TriangleMesh {
        let mirror = tr.determinant() < 0.0;
        let flip = |t: &[u32; 3]| if mirror { [t[0], t[2], t[1]] } else { *t };
        TriangleMesh {
            positions: self.positions.iter().map(|p| tr.point(*p)).collect(),
            triangles: self.triangles.iter().map(flip).collect(),
            normals: self.normals.iter().map(|n| tr.normal(*n)).collect(),
            normal_indices: self.normal_indices.iter().map(flip).collect(),
            normals_by_position: self.normals_by_position,
            materials: self.materials.clone(),
            uvs: self.uvs.clone(),
            uv_indices: self.uv_indices.iter().map(flip).collect(),
            masks: self.masks.clone(),
        }
    }

    /// Surface geometry at a hit on triangle `face` (`tri` is that triangle) by a ray travelling
    /// along `ray_dir`; it arrived on the front when it runs against the geometric normal.
    ///
    /// With vertex normals: the shading normal is their barycentric blend, turned to the
    /// geometric normal's side if it points the other way (so shading never sees the back of a
    /// surface it is in front of), and — for hits on the front — the hit point is lifted by
    /// Hanika's shadow-terminator fix (Ray Tracing Gems II ch. 4, "Hacking the Shadow
    /// Terminator"): `P' = P − Σ bᵢ·min(0, (P − Aᵢ)·nᵢ)·nᵢ`, projecting onto each vertex's tangent
    /// plane where P lies below it. Secondary rays leave from P', so a coarse mesh with smooth
    /// normals does not shadow its own lit side.
    pub fn surface(
        &self,
        face: usize,
        tri: &Triangle,
        hit: ShapeHit,
        ray_dir: Vec3A,
    ) -> HitGeometry {
        let mut g = tri.surface(hit);
        let front_face = g.geom_normal.dot(ray_dir) < 0.0;
        let corners = if self.normals_by_position {
            self.triangles.get(face)
        } else {
            self.normal_indices.get(face)
        };
        let Some(corners) = corners else {
            return g;
        };
        let (b1, b2) = (hit.uv.x, hit.uv.y);
        let b = [1.0 - b1 - b2, b1, b2];
        // The three corners' `try_normalize` at once: their `length_recip`s as one vector
        // division (lane for lane `1/√(n·n)`, the same bits), so the three square roots and
        // divisions do not wait on each other.
        let n = corners.map(|i| self.normals[i as usize]);
        let rcp = Vec3A::new(
            n[0].length_squared(),
            n[1].length_squared(),
            n[2].length_squared(),
        )
        .sqrt()
        .recip();
        let n = [0, 1, 2].map(|k| {
            let r = rcp[k];
            if r.is_finite() && r > 0.0 {
                n[k] * r
            } else {
                g.geom_normal
            }
        });
        let blend = n[0] * b[0] + n[1] * b[1] + n[2] * b[2];
        let mut ns = blend.try_normalize().unwrap_or(g.geom_normal);
        if ns.dot(g.geom_normal) < 0.0 {
            ns = -ns;
        }
        g.shading_normal = ns;
        if front_face {
            let p = g.point;
            let a = [tri.p0, tri.p1, tri.p2];
            let mut lift = Vec3A::ZERO;
            for k in 0..3 {
                // Only vertex normals on the front side describe the smooth surface above P.
                let nk = if n[k].dot(g.geom_normal) < 0.0 {
                    -n[k]
                } else {
                    n[k]
                };
                lift -= b[k] * (p - a[k]).dot(nk).min(0.0) * nk;
            }
            let lifted = p + lift;
            if lifted.is_finite() {
                g.point = lifted;
                g.point_error += gamma(4) * lifted.abs();
            }
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::{Ray, Vec2};

    fn quad(normals: bool) -> TriangleMesh {
        let positions = vec![Vec3A::ZERO, Vec3A::X, Vec3A::new(1.0, 1.0, 0.0), Vec3A::Y];
        let tris = vec![[0, 1, 2], [0, 2, 3]];
        let (ns, ni) = if normals {
            (
                vec![
                    Vec3A::new(-1.0, -1.0, 2.0),
                    Vec3A::new(1.0, -1.0, 2.0),
                    Vec3A::new(1.0, 1.0, 2.0),
                    Vec3A::new(-1.0, 1.0, 2.0),
                ],
                tris.clone(),
            )
        } else {
            (vec![], vec![])
        };
        TriangleMesh::new(positions, tris, ns, ni, vec![]).unwrap()
    }

    #[test]
    fn rejects_bad_meshes() {
        let e = TriangleMesh::new(vec![Vec3A::ZERO], vec![[0, 0, 1]], vec![], vec![], vec![]);
        assert_eq!(e, Err(MeshError::IndexOutOfRange { triangle: 0 }));
        let e = TriangleMesh::new(vec![Vec3A::splat(f32::NAN)], vec![], vec![], vec![], vec![]);
        assert_eq!(e, Err(MeshError::NonFinite));
        let e = TriangleMesh::new(
            vec![Vec3A::ZERO; 3],
            vec![[0, 1, 2]],
            vec![],
            vec![],
            vec![1, 2],
        );
        assert_eq!(e, Err(MeshError::LengthMismatch));
    }

    #[test]
    fn shading_normal_interpolates_and_stays_on_the_geometric_side() {
        let m = quad(true);
        let tri = m.triangle(0).unwrap();
        let ray = Ray::new(Vec3A::new(0.75, 0.25, 1.0), -Vec3A::Z).unwrap();
        let h = tri.intersect(&ray, f32::INFINITY).unwrap();
        let g = m.surface(0, &tri, h, -Vec3A::Z);
        assert!(g.shading_normal.dot(g.geom_normal) > 0.0);
        assert!((g.shading_normal.length() - 1.0).abs() < 1e-6);
        // Barycentric blend of the corner normals at (0.75, 0.25).
        let b = [1.0 - h.uv.x - h.uv.y, h.uv.x, h.uv.y];
        let want = (Vec3A::new(-1.0, -1.0, 2.0).normalize() * b[0]
            + Vec3A::new(1.0, -1.0, 2.0).normalize() * b[1]
            + Vec3A::new(1.0, 1.0, 2.0).normalize() * b[2])
            .normalize();
        assert!(
            (g.shading_normal - want).length() < 1e-6,
            "{} vs {want}",
            g.shading_normal
        );
        // Normals tilt outward (a dome): P lies below the vertex tangent planes → lifted.
        assert!(
            g.point.z > 0.0,
            "terminator fix lifts the point: {}",
            g.point
        );
        let flat = quad(false);
        let gf = flat.surface(0, &tri, h, -Vec3A::Z);
        assert_eq!(gf.shading_normal, gf.geom_normal);
        assert_eq!(gf.point.z, 0.0, "no vertex normals, no lift");
    }

    #[test]
    fn normals_indexed_like_the_positions_share_the_position_indices() {
        // The same surface twice: normal indices equal to the position indices (kept once), and
        // the normals stored in reverse order with their own indices.
        let shared = quad(true);
        let ns: Vec<Vec3A> = [[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]
            .iter()
            .map(|&[x, y]| Vec3A::new(x, y, 2.0))
            .collect();
        let own = TriangleMesh::new(
            shared.positions.clone(),
            shared.triangles.clone(),
            ns,
            vec![[3, 2, 1], [3, 1, 0]],
            vec![],
        )
        .unwrap();
        assert!(shared.has_normals() && own.has_normals());
        assert_eq!(own.heap_bytes() - shared.heap_bytes(), 2 * 12);
        for (face, at) in [(0, (0.75, 0.25)), (1, (0.2, 0.7))] {
            let tri = shared.triangle(face).unwrap();
            let ray = Ray::new(Vec3A::new(at.0, at.1, 1.0), -Vec3A::Z).unwrap();
            let h = tri.intersect(&ray, f32::INFINITY).unwrap();
            let (a, b) = (
                shared.surface(face, &tri, h, -Vec3A::Z),
                own.surface(face, &tri, h, -Vec3A::Z),
            );
            assert_eq!(a.shading_normal, b.shading_normal);
            assert_eq!(a.point, b.point);
            assert_ne!(a.shading_normal, a.geom_normal);
        }
        // Mirrored, both keep their normals on the same side.
        let tr = crate::transform::Transform::new(
            glam::Mat3A::from_diagonal(glam::Vec3::new(-1.0, 1.0, 1.0)),
            Vec3A::ZERO,
        )
        .unwrap();
        let (ms, mo) = (shared.transformed(&tr), own.transformed(&tr));
        let tri = ms.triangle(0).unwrap();
        let ray = Ray::new(Vec3A::new(-0.75, 0.25, 1.0), -Vec3A::Z).unwrap();
        let h = tri.intersect(&ray, f32::INFINITY).unwrap();
        let (a, b) = (
            ms.surface(0, &tri, h, -Vec3A::Z),
            mo.surface(0, &tri, h, -Vec3A::Z),
        );
        assert_eq!(a.shading_normal, b.shading_normal);
    }

    #[test]
    fn back_face_hits_are_not_lifted() {
        let m = quad(true);
        let tri = m.triangle(0).unwrap();
        let h = ShapeHit::new(1.0, Vec2::new(0.3, 0.3));
        let g = m.surface(0, &tri, h, Vec3A::Z);
        assert_eq!(g.point.z, 0.0);
    }

    #[test]
    fn uv_tables_are_validated_and_follow_a_mirroring_transform() {
        let uvs = vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let m = quad(false)
            .with_uvs(uvs.clone(), vec![[0, 1, 2], [0, 2, 3]])
            .unwrap();
        assert!(m.has_uvs());
        assert_eq!(m.corner_uvs(1), Some([Vec2::ZERO, Vec2::ONE, Vec2::Y]));
        assert_eq!(
            quad(false).with_uvs(uvs.clone(), vec![[0, 1, 4], [0, 2, 3]]),
            Err(MeshError::IndexOutOfRange { triangle: 0 })
        );
        assert_eq!(
            quad(false).with_uvs(uvs.clone(), vec![[0, 1, 2]]),
            Err(MeshError::LengthMismatch)
        );
        let mirror = crate::transform::Transform::new(
            illum_math::Mat3A::from_diagonal(glam::Vec3::new(-1.0, 1.0, 1.0)),
            Vec3A::ZERO,
        )
        .unwrap();
        // The winding is reversed with the positions, so each corner keeps its coordinate.
        let t = m.transformed(&mirror);
        assert_eq!(t.triangles()[0], [0, 2, 1]);
        assert_eq!(t.corner_uvs(0), Some([Vec2::ZERO, Vec2::ONE, Vec2::X]));
    }

    #[test]
    fn mirroring_transform_keeps_the_normal_side() {
        let m = quad(false);
        let mirror = crate::transform::Transform::new(
            illum_math::Mat3A::from_diagonal(glam::Vec3::new(-1.0, 1.0, 1.0)),
            Vec3A::ZERO,
        )
        .unwrap();
        let t = m.transformed(&mirror);
        let n0 = m.triangle(0).unwrap().geometric_normal();
        let n1 = t.triangle(0).unwrap().geometric_normal();
        assert!(
            (n0 - n1).length() < 1e-6,
            "mirrored in x, the +z normal stays +z: {n1}"
        );
    }
}
