//! The scene on disk: loading it, the files it names (meshes, their MTL files, any other file a
//! string value names), and whether any of them changed since (polled by size and mtime, the
//! way `make` and cargo decide; no file-system notification thread to leak or to miss NFS).

use illum_math::Vec3A;
use illum_scene::{LoadedScene, SceneError};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// A loaded scene and what the viewer needs beside it.
pub struct Source {
    pub loaded: LoadedScene,
    /// The file's `[camera] look_at` (the [`illum_render::Camera`] keeps only the direction),
    /// the point the view orbits about.
    pub look_at: Vec3A,
    /// The file's `[camera] up`.
    pub up: Vec3A,
    /// The scene file's text as loaded (the copy "save" edits).
    pub text: String,
}

/// Reads and loads the scene; the error is the loader's own, located in the file.
pub fn load(path: &Path) -> Result<Source, SceneError> {
    let limits = illum_scene::Limits::default();
    // One read for the loader and for the camera keys, so the two cannot see different files;
    // the loader reads it itself only to word an error (missing, too large, not UTF-8).
    let text = match std::fs::read(path) {
        Ok(b) if (b.len() as u64) <= illum_scene::load::MAX_SCENE_BYTES => {
            String::from_utf8(b).ok()
        }
        _ => None,
    };
    let Some(text) = text else {
        return Err(match illum_scene::load_file_with(path, &limits) {
            Err(e) => e,
            Ok(_) => SceneError::new(path, None, "", "the scene file changed while it was read"),
        });
    };
    let loaded = illum_scene::load_str_with(&text, path, &limits)?;
    let cam = loaded.scene.camera;
    let doc: Option<toml::Table> = text.parse().ok();
    let camera = doc.as_ref().and_then(|d| d.get("camera"));
    let vector = |key: &str| camera.and_then(|c| c.get(key)).and_then(vec3);
    // The loader accepted the camera, so look_at is there; the fallbacks only guard a TOML
    // parser that disagrees with the loader's.
    let look_at = vector("look_at").unwrap_or(cam.eye + cam.forward);
    let up = vector("up").unwrap_or(Vec3A::Y);
    Ok(Source {
        loaded,
        look_at,
        up,
        text,
    })
}

fn vec3(v: &toml::Value) -> Option<Vec3A> {
    let a = v.as_array()?;
    let n = |i: usize| -> Option<f32> {
        let x = a.get(i)?;
        x.as_float()
            .or_else(|| x.as_integer().map(|i| i as f64))
            .map(|f| f as f32)
    };
    (a.len() == 3).then_some(Vec3A::new(n(0)?, n(1)?, n(2)?))
}

/// The scene file and every file it names: each string value of the TOML that is the path of
/// an existing file relative to the scene's folder (meshes, textures), and the `mtllib` files
/// of the OBJ meshes among them. These are the files the view watches and may serve.
pub fn files(path: &Path, text: &str) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out = vec![path.to_path_buf()];
    let mut strings = Vec::new();
    if let Ok(doc) = text.parse::<toml::Table>() {
        for v in doc.values() {
            collect_strings(v, &mut strings);
        }
    }
    for s in strings {
        let p = dir.join(&s);
        if s.len() > 4096 || !p.is_file() || out.contains(&p) {
            continue;
        }
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
            out.push(p.clone());
            out.extend(mtl_files(&p));
        } else {
            out.push(p);
        }
    }
    out.dedup();
    out
}

fn collect_strings(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::String(s) => out.push(s.clone()),
        toml::Value::Array(a) => a.iter().for_each(|x| collect_strings(x, out)),
        toml::Value::Table(t) => t.values().for_each(|x| collect_strings(x, out)),
        _ => {}
    }
}

/// The MTL files an OBJ names with `mtllib`, and the one beside it of the same stem (the
/// loader's fallback), those that exist.
fn mtl_files(obj: &Path) -> Vec<PathBuf> {
    let dir = obj.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    if let Ok(bytes) = std::fs::read(obj) {
        for line in bytes.split(|&b| b == b'\n') {
            let line = String::from_utf8_lossy(line);
            if let Some(name) = line.trim().strip_prefix("mtllib") {
                let p = dir.join(name.trim());
                if !name.trim().is_empty() && p.is_file() {
                    out.push(p);
                }
            }
        }
    }
    let beside = obj.with_extension("mtl");
    if beside.is_file() && !out.contains(&beside) {
        out.push(beside);
    }
    out
}

/// What identifies a file's version: its size and modification time (`None` when missing).
pub type Stamp = Option<(u64, SystemTime)>;

pub fn stamps(files: &[PathBuf]) -> Vec<Stamp> {
    files
        .iter()
        .map(|f| {
            let m = std::fs::metadata(f).ok()?;
            Some((m.len(), m.modified().ok()?))
        })
        .collect()
}

/// The error as the page shows it: the located text (`file:line:column: message`, the quoted
/// line and the caret underline, as the terminal shows it) and its parts for highlighting.
pub fn error_json(e: &SceneError) -> Value {
    let loc = e.location.as_ref().map(|l| {
        json!({
            "line": l.line,
            "column": l.column,
            "source_line": l.source_line,
            "caret": l.caret,
            "width": l.width,
        })
    });
    json!({
        "file": e.file.display().to_string(),
        "key": e.key,
        "message": e.message,
        "help": e.help,
        "location": loc,
        "text": e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_files_of_a_scene_are_it_its_meshes_and_their_mtl() {
        let dir = std::env::temp_dir().join(format!("illum-view-files-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("m")).unwrap();
        std::fs::write(dir.join("m/a.obj"), "mtllib a.mtl\nv 0 0 0\n").unwrap();
        std::fs::write(dir.join("m/a.mtl"), "newmtl x\n").unwrap();
        let scene = dir.join("s.toml");
        let text = "[[object]]\nkind = \"mesh\"\npath = \"m/a.obj\"\nmaterial = \"nothing.obj\"\n";
        std::fs::write(&scene, text).unwrap();
        let f = files(&scene, text);
        assert_eq!(
            f,
            vec![scene.clone(), dir.join("m/a.obj"), dir.join("m/a.mtl")]
        );
        let before = stamps(&f);
        std::fs::write(dir.join("m/a.mtl"), "newmtl longer\n").unwrap();
        assert_ne!(stamps(&f), before);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_broken_scene_keeps_its_location() {
        let dir = std::env::temp_dir().join(format!("illum-view-err-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = 500\n",
        )
        .unwrap();
        let e = load(&scene).err().unwrap();
        let j = error_json(&e);
        assert_eq!(j["key"], "camera.fov_y");
        assert_eq!(j["location"]["line"], 4);
        assert_eq!(j["location"]["column"], 9);
        assert!(j["text"].as_str().unwrap().contains("^^^"), "{}", j["text"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
