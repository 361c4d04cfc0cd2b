//! The `--stats` JSON document.

use illum_render::{RenderOutput, Scene};
use serde_json::{Value, json};

pub fn stats_json(
    scene: &Scene,
    out: &RenderOutput,
    load_seconds: f64,
    write_seconds: f64,
) -> Value {
    let s = &scene.settings;
    let st = &out.stats;
    let b = scene.world.accel.stats();
    let layout = format!("{:?}", b.layout).to_lowercase();
    let bvh = json!({
            "quality": b.quality.name(),
            "build_seconds": b.build_seconds,
            "nodes": b.node_count,
            "primitives": b.primitive_count,
            "duplicates_dropped": b.duplicates_dropped,
            "planes": b.plane_count,
            "parametric_surfaces": b.surface_count,
            "grid_triangles": b.grid_triangles,
            "mesh_triangles": b.mesh_triangles,
            "mesh_degenerate_skipped": b.mesh_degenerate_skipped,
            "depth": b.tree_depth,
            "layout": layout,
            "chunks": b.chunks,
    });
    // What the scene's geometry and the frame keep in memory (array lengths × element sizes),
    // the breakdown behind scripts/bench-peers' peak RSS line.
    let memory = json!({
        "mesh_bytes": b.memory.mesh_bytes,
        "primitive_bytes": b.memory.primitive_bytes,
        "bvh_bytes": b.memory.tree_bytes,
        "texture_bytes": scene.world.textures.heap_bytes(),
        "film_bytes": std::mem::size_of_val(out.film.pixels.as_slice()),
    });
    json!({
        "seconds": out.seconds,
        "load_seconds": load_seconds,
        "write_seconds": write_seconds,
        "threads": out.threads,
        // Per pool thread: tiles rendered, seconds in tiles, first tile's start and last tile's
        // end (seconds from the render's start) — where a speed-up below 2× went.
        "thread_times": out.thread_times.iter().map(|t| json!({
            "tiles": t.tiles,
            "busy_seconds": t.busy_seconds,
            "first_tile_start_seconds": t.first_tile_start_seconds,
            "last_tile_end_seconds": t.last_tile_end_seconds,
        })).collect::<Vec<_>>(),
        "width": s.width,
        "height": s.height,
        "spp": s.spp,
        "aa": s.aa.name(),
        // The f32 as written (0.05), not its f64 expansion (0.05000000074505806).
        "aa_threshold": s.aa_threshold.to_string().parse::<f64>().unwrap_or_default(),
        "aa_max_level": s.aa_max_level,
        "integrator": s.integrator.name(),
        "model": s.model.name(),
        "max_depth": s.max_depth,
        "min_weight": s.min_weight,
        "seed": s.seed,
        "primitives": scene.world.accel.len(),
        "rays": {
            "camera": st.rays.camera,
            "shadow": st.rays.shadow,
            "reflection": st.rays.reflection,
            "refraction": st.rays.refraction,
            "total": st.rays.total(),
        },
        "rays_saved_by_adc": st.rays_saved_by_adc,
        "rays_cut_by_max_depth": st.rays_cut_by_max_depth,
        "samples_cut_by_max_depth": st.samples_cut_by_max_depth,
        "total_internal_reflections": st.total_internal_reflections,
        "deepest_level": st.deepest_level,
        "depth_histogram": st.depth_histogram,
        "nonfinite_samples": st.nonfinite_samples,
        "samples": st.samples,
        "aa_corner_samples": st.aa_corner_samples,
        "aa_extra_samples": st.aa_extra_samples,
        "aa_subdivided_pixels": st.aa_subdivided_pixels,
        "refine_fallbacks": st.refine_fallbacks,
        "bvh": bvh,
        "memory": memory,
        "effects": out.plan.decisions,
    })
}
