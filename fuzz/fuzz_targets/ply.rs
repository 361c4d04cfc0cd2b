//! The PLY path on arbitrary bytes. It must never panic; errors name the file; every triangle
//! of a mesh that loads has indices inside the positions, finite corners, and normals and UVs
//! are one per vertex or absent.
#![no_main]

use illum_scene::Limits;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let limits = Limits {
        max_samples: 1 << 24,
        max_depth: 64,
        max_memory: 1 << 28,
    };
    match illum_scene::parse_ply(data, Path::new("fuzz.ply"), &limits) {
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("fuzz.ply"), "{shown}");
        }
        Ok(mesh) => {
            let n = mesh.positions.len();
            assert!(mesh.positions.iter().all(|p| p.is_finite()));
            assert!(mesh.triangles.iter().flatten().all(|&k| (k as usize) < n));
            assert!(mesh.normals.is_empty() || mesh.normals.len() == n);
            assert!(mesh.normals.iter().all(|v| v.is_finite()));
            assert!(mesh.uvs.is_empty() || mesh.uvs.len() == n);
            assert!(mesh.uvs.iter().flatten().all(|c| c.is_finite()));
        }
    }
});
