//! The OBJ/MTL path on arbitrary bytes: OBJ text, then optionally a NUL byte and MTL text.
//! It must never panic; errors name the file; every triangle of a mesh that loads has indices
//! inside the positions and finite corners.
#![no_main]

use illum_scene::Limits;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let limits = Limits {
        max_samples: 1 << 24,
        max_depth: 64,
        max_memory: 1 << 28,
    };
    match illum_scene::parse_obj(obj, Path::new("fuzz.obj"), mtl, &limits) {
        Err(e) => {
            let shown = e.to_string();
            assert!(
                shown.starts_with("fuzz.obj") || shown.starts_with("fuzz.mtl"),
                "{shown}"
            );
        }
        Ok(mesh) => {
            assert_eq!(mesh.triangles.len(), mesh.triangle_lines.len());
            assert_eq!(mesh.triangles.len(), mesh.triangle_materials.len());
            for (i, t) in mesh.triangles.iter().enumerate() {
                assert!(t.iter().all(|&k| (k as usize) < mesh.positions.len()));
                let [a, b, c] = mesh.triangle(i);
                assert!(a.is_finite() && b.is_finite() && c.is_finite());
                assert!(mesh.triangle_lines[i] >= 1);
                if let Some(m) = mesh.triangle_materials[i] {
                    assert!((m as usize) < mesh.materials.len());
                }
            }
        }
    }
});
