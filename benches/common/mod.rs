//! What the mesh benchmarks share: the 1M-triangle test mesh, generated in memory (nothing
//! large is committed).

use illum_geometry::TriangleMesh;

/// A (2,3) torus-knot tube, as `scripts/gen-knot` writes it: `seg` rings of `sides` vertices,
/// `2·seg·sides` triangles. With `normals`, each vertex carries the tube's normal (the `vn` of
/// gen-knot's OBJ), so hits go through the interpolated-normal and terminator-lift path an OBJ
/// render takes; without, the geometric normal is used.
pub fn knot(seg: usize, sides: usize, normals: bool) -> TriangleMesh {
    let (p, q, big_r, r, tube) = (2.0f64, 3.0f64, 1.0f64, 0.4f64, 0.18f64);
    let curve = |t: f64| {
        let phi = q * t;
        glam::DVec3::new(
            (big_r + r * phi.cos()) * (p * t).cos(),
            r * phi.sin(),
            (big_r + r * phi.cos()) * (p * t).sin(),
        )
    };
    let mut pos = Vec::with_capacity(seg * sides);
    let mut nor = Vec::with_capacity(if normals { seg * sides } else { 0 });
    for i in 0..seg {
        let t = std::f64::consts::TAU * i as f64 / seg as f64;
        let c = curve(t);
        let tangent = (curve(t + 1e-4) - curve(t - 1e-4)).normalize();
        let side = tangent.cross(glam::DVec3::Y).normalize();
        let up = side.cross(tangent);
        for j in 0..sides {
            let a = std::f64::consts::TAU * j as f64 / sides as f64;
            let n = a.cos() * side + a.sin() * up;
            pos.push((c + tube * n).as_vec3a());
            if normals {
                nor.push(n.as_vec3a());
            }
        }
    }
    let mut tris = Vec::with_capacity(2 * seg * sides);
    for i in 0..seg {
        for j in 0..sides {
            let id = |i: usize, j: usize| ((i % seg) * sides + j % sides) as u32;
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    // Vertex normals share the positions' indices, as gen-knot's `f a//a b//b c//c`.
    let normal_indices = if normals { tris.clone() } else { vec![] };
    TriangleMesh::new(pos, tris, nor, normal_indices, vec![]).expect("valid knot")
}

/// `ILLUM_BENCH_TRIS` (a multiple of 400; default 1,000,000) as (rings, sides) of [`knot`].
pub fn knot_size() -> (usize, usize) {
    let tris: usize = std::env::var("ILLUM_BENCH_TRIS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let sides = 200;
    (tris / (2 * sides), sides)
}
