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
    /// Camera samples that lost at least one ray to the depth cap: their pixel is darker than
    /// a deeper render's (a cut ray is black), so `illum render` warns when this is over 1 %.
    pub samples_cut_by_max_depth: u64,
    /// `rays_cut_by_max_depth` as the previous camera sample ended: the cuts since belong to the
    /// sample [`RenderStats::record_tree_depth`] closes.
    #[serde(skip)]
    cuts_counted: u64,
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
        self.samples_cut_by_max_depth += o.samples_cut_by_max_depth;
        self.cuts_counted += o.cuts_counted;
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

    /// Record one camera sample whose ray tree reached `depth` (called once per camera sample,
    /// after its tree is traced).
    #[inline]
    pub fn record_tree_depth(&mut self, depth: u32) {
        if self.rays_cut_by_max_depth != self.cuts_counted {
            self.samples_cut_by_max_depth += 1;
            self.cuts_counted = self.rays_cut_by_max_depth;
        }
        self.deepest_level = self.deepest_level.max(depth);
        if let Some(slot) = self.depth_histogram.get_mut(depth as usize) {
            *slot += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_counts_as_cut_once_however_many_of_its_rays_were_cut() {
        let mut s = RenderStats::with_depth(2);
        s.rays_cut_by_max_depth += 3;
        s.record_tree_depth(2);
        s.record_tree_depth(1);
        s.rays_cut_by_max_depth += 1;
        s.record_tree_depth(2);
        assert_eq!(
            (s.samples_cut_by_max_depth, s.rays_cut_by_max_depth),
            (2, 4)
        );
        let mut total = RenderStats::with_depth(2);
        total.merge(&s);
        total.merge(&s);
        total.record_tree_depth(0);
        assert_eq!(
            total.samples_cut_by_max_depth, 4,
            "merged counts stay in step"
        );
    }
}
