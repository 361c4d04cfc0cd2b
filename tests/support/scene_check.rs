//! The property every scene document must have, shared by tests/scene_proptest.rs and the
//! `scene` fuzz target (fuzz/fuzz_targets/scene.rs, which includes this file by `#[path]`):
//! the loader either refuses the text with an error located at a line of it, or loads a scene
//! that renders a few pixels without a NaN or infinite sample.
#![allow(dead_code)]

use illum_render::{Hooks, PixelWindow};
use illum_scene::Limits;
use std::path::Path;

/// What became of a document that passed the check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Rendered,
    Refused,
}

/// Small limits keep each input fast; the limit errors themselves are exercised too.
pub const LIMITS: Limits = Limits {
    max_samples: 1 << 24,
    max_depth: 64,
    max_memory: 1 << 28,
};

/// Loads `text` as the file `file`; `Err` says how the property failed.
pub fn check_scene(text: &str, file: &Path) -> Result<Outcome, String> {
    match illum_scene::load_str_with(text, file, &LIMITS) {
        Err(e) => {
            let shown = e.to_string();
            let Some(loc) = e.location.as_ref() else {
                return Err(format!("an error without a location: {shown}"));
            };
            let lines = text.lines().count() + 1;
            if loc.line < 1 || loc.line > lines {
                return Err(format!("line out of range: {shown}"));
            }
            let prefix = format!("{}:{}:{}: ", file.display(), loc.line, loc.column);
            if !shown.starts_with(&prefix) || e.message.is_empty() {
                return Err(format!("not a located message: {shown}"));
            }
            Ok(Outcome::Refused)
        }
        Ok(loaded) => {
            // A 2×2 window in the middle of the frame, few samples, shallow trees.
            let mut s = loaded.scene.settings;
            let (cx, cy) = (s.width / 2, s.height / 2);
            s.window = Some(PixelWindow {
                x0: cx.saturating_sub(1),
                y0: cy.saturating_sub(1),
                x1: (cx + 1).min(s.width),
                y1: (cy + 1).min(s.height),
            });
            s.spp = s.spp.min(2);
            s.max_depth = s.max_depth.min(6);
            let w = &loaded.scene.world;
            let out = illum_render::render(w, &loaded.scene.camera, &s, Hooks::default());
            // The film never holds a non-finite value (the renderer replaces such samples);
            // the count of replaced samples is what can tell a NaN happened.
            match out.stats.nonfinite_samples {
                0 => Ok(Outcome::Rendered),
                n => Err(format!("{n} NaN or infinite sample(s)")),
            }
        }
    }
}
