//! "Save": the current camera written into a copy of the scene file, and the current image
//! beside it, as `NAME.view-N.toml` and `NAME.view-N.png` in the scene's folder (N the first
//! number free for both), so the original is never touched and relative mesh paths still hold.

use illum_math::Vec3A;
use std::path::{Path, PathBuf};

fn vector(v: Vec3A) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// `text` with `[camera]`'s `eye`, `look_at` and `up` set to the given values, every other line
/// as written (comments included). A key the table lacks is added under its header; a file
/// without a `[camera]` header (the loader requires one) is returned as `None`.
pub fn with_camera(text: &str, eye: Vec3A, look_at: Vec3A, up: Vec3A) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let header = lines.iter().position(|l| l.trim() == "[camera]")?;
    let end = lines[header + 1..]
        .iter()
        .position(|l| l.trim_start().starts_with('['))
        .map_or(lines.len(), |i| header + 1 + i);
    let values = [("eye", eye), ("look_at", look_at), ("up", up)];
    let mut seen = [false; 3];
    let mut out: Vec<String> = Vec::with_capacity(lines.len() + 3);
    for (i, line) in lines.iter().enumerate() {
        let key = line.split('=').next().unwrap_or("").trim();
        match values.iter().position(|(k, _)| *k == key) {
            Some(k) if i > header && i < end => {
                seen[k] = true;
                out.push(format!("{} = {}", values[k].0, vector(values[k].1)));
            }
            _ => out.push((*line).to_string()),
        }
        if i == header {
            for (k, (name, v)) in values.iter().enumerate() {
                let present = lines[header + 1..end]
                    .iter()
                    .any(|l| l.split('=').next().unwrap_or("").trim() == *name);
                if !present {
                    seen[k] = true;
                    out.push(format!("{name} = {}", vector(*v)));
                }
            }
        }
    }
    seen.iter().all(|s| *s).then(|| out.join("\n") + "\n")
}

/// The first `NAME.view-N.toml` / `NAME.view-N.png` pair of which neither exists.
pub fn free_names(scene: &Path) -> (PathBuf, PathBuf) {
    let stem = scene
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let dir = scene.parent().unwrap_or(Path::new("."));
    let mut n = 1u32;
    loop {
        let toml = dir.join(format!("{stem}.view-{n}.toml"));
        let png = dir.join(format!("{stem}.view-{n}.png"));
        if !toml.exists() && !png.exists() {
            return (toml, png);
        }
        n += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_keys_are_replaced_and_nothing_else() {
        let text = "# top\n[render]\nwidth = 10\n\n[camera]\neye = [0.0, 2.2, 7.5] # old\n\
                    look_at = [0, 0.7, 0]\nfov_y = 38.0\n\n[[light]]\nup = 1\n";
        let out = with_camera(text, Vec3A::new(1.0, 2.0, 3.5), Vec3A::ZERO, Vec3A::Y).unwrap();
        assert_eq!(
            out,
            "# top\n[render]\nwidth = 10\n\n[camera]\nup = [0.0, 1.0, 0.0]\n\
             eye = [1.0, 2.0, 3.5]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 38.0\n\n[[light]]\nup = 1\n"
        );
        assert_eq!(
            with_camera("[render]\n", Vec3A::ONE, Vec3A::ZERO, Vec3A::Y),
            None
        );
    }
}
