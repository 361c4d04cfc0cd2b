//! Ray statistics, gathered per tile without locks and summed at the end.

use serde::Serialize;

/// Rays traced, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    pub camera: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflection + self.refraction
    }
}

/// Everything a render counts.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RenderStats {
    pub rays: RayCounts,
    /// Secondary rays not traced because their path weight fell below `min_weight`
    /// (adaptive depth control, Hall & Greenberg 1983).
    pub rays_saved_by_adc: u64,
    /// Secondary rays not traced because the depth cap forbade them.
    pub rays_cut_by_max_depth: u64,
    /// Total internal reflections (the transmitted share went into reflection).
    pub total_internal_reflections: u64,
    /// Deepest ray-tree level reached (0 = camera rays only).
    pub deepest_level: u32,
    /// `depth_histogram[k]`: camera samples whose ray tree reached depth k.
    pub depth_histogram: Vec<u64>,
    /// Sample values that were NaN or infinite and were replaced by black (must stay 0).
    pub nonfinite_samples: u64,
    /// Hits on parametric surfaces whose exact Newton refinement fell back to the documented
    /// fallback (see `illum_geometry::SurfaceHit::refine_fallback`).
    pub refine_fallbacks: u64,
    /// Camera samples traced.
    pub samples: u64,
    /// Adaptive anti-aliasing: samples traced at pixel corners (each tile traces its own
    /// (w+1)×(h+1) grid, so a corner on a tile border is traced by both tiles).
    pub aa_corner_samples: u64,
    /// Adaptive anti-aliasing: samples traced because a square was subdivided (0 for an image
    /// without edges).
    pub aa_extra_samples: u64,
    /// Adaptive anti-aliasing: pixels subdivided at least once.
    pub aa_subdivided_pixels: u64,
}

impl RenderStats {
    pub fn with_depth(max_depth: u32) -> RenderStats {
        RenderStats {
            depth_histogram: vec![0; max_depth as usize + 1],
            ..Default::default()
        }
    }

    pub fn merge(&mut self, o: &RenderStats) {
        self.rays.camera += o.rays.camera;
        self.rays.shadow += o.rays.shadow;
        self.rays.reflection += o.rays.reflection;
        self.rays.refraction += o.rays.refraction;
        self.rays_saved_by_adc += o.rays_saved_by_adc;
        self.rays_cut_by_max_depth += o.rays_cut_by_max_depth;
        self.total_internal_reflections += o.total_internal_reflections;
        self.deepest_level = self.deepest_level.max(o.deepest_level);
        if self.depth_histogram.len() < o.depth_histogram.len() {
            self.depth_histogram.resize(o.depth_histogram.len(), 0);
        }
        for (a, b) in self.depth_histogram.iter_mut().zip(&o.depth_histogram) {
            *a += b;
        }
        self.nonfinite_samples += o.nonfinite_samples;
        self.refine_fallbacks += o.refine_fallbacks;
        self.samples += o.samples;
        self.aa_corner_samples += o.aa_corner_samples;
        self.aa_extra_samples += o.aa_extra_samples;
        self.aa_subdivided_pixels += o.aa_subdivided_pixels;
    }

    /// Record one camera sample whose ray tree reached `depth`.
    #[inline]
    pub fn record_tree_depth(&mut self, depth: u32) {
        self.deepest_level = self.deepest_level.max(depth);
        if let Some(slot) = self.depth_histogram.get_mut(depth as usize) {
            *slot += 1;
        }
    }
}
