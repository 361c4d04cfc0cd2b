//! The TOML scene format (see README "Scene format" for every key): reading the file, then
//! one module per table — [`crate::settings`] (`[render]`), [`crate::camera`],
//! [`crate::light`], [`crate::material`] and [`crate::object`] (one file per kind).

use crate::error::{Location, SceneError};
use crate::limits::Limits;
use crate::material::Materials;
use crate::settings::RenderTable;
use crate::toml_reader::{Source, Table};
use illum_geometry::{BuildSettings, PlanarMap};
use illum_render::{Scene, Textures, World};
use std::collections::BTreeMap;
use std::path::Path;
use toml::de::DeTable;

/// A scene as loaded, with what `illum check` reports about it.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    /// Number of `[[object]]` entries per kind.
    pub objects_by_kind: BTreeMap<String, usize>,
    /// Material names, indexed by material id.
    pub material_names: Vec<String>,
    /// Time spent building the accelerator (part of loading), for `illum render -v`.
    pub accel_seconds: f64,
    /// What loading had to skip or assume, one located line each (`FILE:LINE: what`); the
    /// commands print them to stderr as `warning: …` and `illum check` lists them.
    pub warnings: Vec<String>,
}

/// Largest file accepted as a scene (a scene is a short text; anything bigger is a mistake).
pub const MAX_SCENE_BYTES: u64 = 64 << 20;

/// Reads and parses a scene file within the default [`Limits`].
pub fn load_file(path: &Path) -> Result<LoadedScene, SceneError> {
    load_file_with(path, &Limits::default())
}

/// Reads and parses a scene file; settings beyond `limits` are errors located at their key.
pub fn load_file_with(path: &Path, limits: &Limits) -> Result<LoadedScene, SceneError> {
    let meta = std::fs::metadata(path)
        .map_err(|e| SceneError::new(path, None, "", format!("cannot read the scene file: {e}")))?;
    if !meta.is_file() {
        return Err(SceneError::new(path, None, "", "not a regular file"));
    }
    if meta.len() > MAX_SCENE_BYTES {
        return Err(SceneError::new(
            path,
            None,
            "",
            format!(
                "{} bytes is larger than the {MAX_SCENE_BYTES}-byte limit for a scene file",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| SceneError::new(path, None, "", format!("cannot read the scene file: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        // Quoted from the bytes themselves: the invalid ones escaped, never echoed raw.
        let offset = e.utf8_error().valid_up_to();
        let at = Location::from_bytes(e.as_bytes(), offset..offset + 1);
        SceneError::new(path, Some(at), "", "the scene file is not valid UTF-8")
    })?;
    load_str_with(&text, path, limits)
}

/// Parses scene text within the default [`Limits`]; `path` names the file in errors and anchors
/// relative paths.
pub fn load_str(text: &str, path: &Path) -> Result<LoadedScene, SceneError> {
    load_str_with(text, path, &Limits::default())
}

/// Parses scene text; settings beyond `limits` are errors located at their key.
pub fn load_str_with(text: &str, path: &Path, limits: &Limits) -> Result<LoadedScene, SceneError> {
    let src = Source { file: path, text };
    let doc = DeTable::parse(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let message = e.message().trim_end();
        // The TOML parser says "duplicate key" without the key: name it from the span, which
        // covers the second definition.
        let quoted = text
            .get(span.clone())
            .map(|k| k.trim().trim_matches(['"', '\'']))
            .filter(|k| !k.is_empty() && !k.contains('\n'));
        match quoted {
            Some(key) if message.starts_with("duplicate key") => src.error(
                span.clone(),
                key,
                format!(
                    "TOML syntax error: duplicate key `{key}`: it is already defined in this \
                     table (a key or a [table] may appear only once)"
                ),
            ),
            _ => src.error(span, "", format!("TOML syntax error: {message}")),
        }
    })?;
    let root = Table {
        src: &src,
        map: doc.get_ref(),
        span: 0..0,
        path: String::new(),
    };
    scene(&root, limits)
}

const TOP_KEYS: &[&str] = &["render", "camera", "light", "materials", "object"];

/// The document as a scene: each table read by its module, then the accelerator built.
fn scene(root: &Table<'_, '_>, limits: &Limits) -> Result<LoadedScene, SceneError> {
    root.check_keys(TOP_KEYS)?;
    let render = match root.get("render") {
        Some(v) => crate::settings::render(&v.table()?, limits)?,
        None => RenderTable::default(),
    };
    let camera = crate::camera::camera(&root.require("camera")?.table()?)?;
    let mut materials = Materials::from_table(root, limits)?;
    let lights = root
        .tables("light")?
        .iter()
        .map(crate::light::light)
        .collect::<Result<Vec<_>, _>>()?;
    let mut prims = Vec::new();
    let mut objects_by_kind = BTreeMap::new();
    let mut warnings = Vec::new();
    let mut planar = Vec::new();
    for obj in root.tables("object")? {
        let kind = crate::object::object(&obj, limits, &mut materials, &mut warnings, &mut prims)?;
        let map = crate::object::planar_map(&obj)?;
        planar.resize(prims.len(), map);
        *objects_by_kind.entry(kind.to_string()).or_insert(0) += 1;
    }
    let build_start = std::time::Instant::now();
    let accel = illum_geometry::Accel::build_with(
        &prims,
        BuildSettings {
            quality: render.bvh,
            ..Default::default()
        },
    );
    let accel_seconds = build_start.elapsed().as_secs_f64();
    let textures = Textures {
        images: std::mem::take(&mut materials.textures.images),
        // Only a scene with image textures reads the planar maps.
        planar: if planar.iter().all(|m| *m == PlanarMap::default()) {
            Vec::new()
        } else {
            planar
        },
    };
    let world = World {
        accel,
        primitives: prims,
        materials: materials.list,
        lights,
        background: render.background,
        textures,
    };
    Ok(LoadedScene {
        scene: Scene {
            world,
            camera,
            settings: render.settings,
        },
        objects_by_kind,
        material_names: materials.names,
        warnings,
        accel_seconds,
    })
}
