//! The scene parser on arbitrary bytes: it must never panic; an error must have a location
//! (the text is in memory, so every error is about a place in it); a scene that loads must
//! render a few pixels without a NaN or infinite sample. The check is the proptest's
//! (tests/support/scene_check.rs).
#![no_main]

#[path = "../../tests/support/scene_check.rs"]
mod scene_check;

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Err(why) = scene_check::check_scene(&text, Path::new("fuzz.toml")) {
        panic!("{why}");
    }
});
