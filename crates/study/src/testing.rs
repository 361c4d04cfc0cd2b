//! Fixtures for the unit tests: a small scene with a mirror and a glass ball, and a real quick
//! study of it.

use crate::ladder::Ladder;
use crate::study::{Metric, Study, StudyOptions, run};
use illum_render::Scene;
use std::path::Path;

/// `scenes/mirror-glass.toml` (a mirror ball and a glass ball on a checkered floor) at 24×16.
pub fn tiny_scene() -> Scene {
    let text = include_str!("../../../scenes/mirror-glass.toml")
        .replace("width = 640", "width = 24")
        .replace("height = 360", "height = 16");
    assert!(text.contains("width = 24") && text.contains("height = 16"));
    illum_scene::load_str(&text, Path::new("mirror-glass.toml"))
        .expect("valid scene")
        .scene
}

/// A one-thread pool (the fixtures' images do not depend on it).
pub fn pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool")
}

/// The quick ladder on [`tiny_scene`], one run per setting, errors in relMSE.
pub fn tiny_study() -> Study {
    let options = StudyOptions {
        repeat: 1,
        metric: Metric::Relmse,
        reference: None,
        path_reference: None,
    };
    run(
        Path::new("mirror-glass.toml"),
        &tiny_scene(),
        &Ladder::quick(),
        &options,
        &pool(),
        &|_, _, _| {},
    )
}
