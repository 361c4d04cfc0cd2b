//! The scene parser on arbitrary bytes: it must never panic; an error must have a location
//! (the text is in memory, so every error is about a place in it); a scene that loads must
//! render a few pixels without a NaN or infinite sample.
#![no_main]

use illum_render::{Hooks, PixelWindow};
use illum_scene::Limits;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // Small limits keep each input fast; the limit errors themselves are exercised too.
    let limits = Limits {
        max_samples: 1 << 24,
        max_depth: 64,
        max_memory: 1 << 28,
    };
    match illum_scene::load_str_with(&text, Path::new("fuzz.toml"), &limits) {
        Err(e) => {
            assert!(e.location.is_some(), "an error without a location: {e}");
            let shown = e.to_string();
            assert!(shown.starts_with("fuzz.toml:"), "{shown}");
        }
        Ok(loaded) => {
            let mut s = loaded.scene.settings;
            // A 2×2 window in the middle of the frame, few samples, shallow trees.
            let (cx, cy) = (s.width / 2, s.height / 2);
            s.window = Some(PixelWindow {
                x0: cx.saturating_sub(1),
                y0: cy.saturating_sub(1),
                x1: (cx + 1).min(s.width),
                y1: (cy + 1).min(s.height),
            });
            s.spp = s.spp.min(4);
            s.max_depth = s.max_depth.min(8);
            let w = &loaded.scene.world;
            let out = illum_render::render(w, &loaded.scene.camera, &s, Hooks::default());
            assert!(out.film.pixels.iter().all(|p| p.is_finite()));
            assert_eq!(out.stats.nonfinite_samples, 0, "a NaN or infinite sample");
        }
    }
});
