//! Output paths are checked before any work, so a render is never lost to a path it cannot
//! write (exit 2 before rendering, not exit 1 after it).

use crate::failure::Failure;
use illum_render::output::ImageFormat;
use std::path::Path;

/// Creates and removes a file in `dir`, as the atomic write will (its temporary file goes
/// beside the target): the only sure test of writability (permission bits say nothing about
/// read-only mounts, ACLs or /proc).
pub fn probe_writable(dir: &Path, target: &Path) -> Result<(), Failure> {
    let probe = dir.join(format!(".illum-probe.{}.tmp", std::process::id()));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|e| {
            Failure::input(format!(
                "{}: cannot write in {}: {e}",
                target.display(),
                dir.display()
            ))
        })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The directory a file path is written in.
fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Checks a file output before any work: not a directory, its directory exists and is
/// writable, and it is not a device or FIFO that a rename would replace.
pub fn check_file(path: &Path) -> Result<(), Failure> {
    if path.is_dir() {
        return Err(Failure::input(format!(
            "{}: is a directory; give a file name",
            path.display()
        )));
    }
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "{}: the directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    // Renaming over a device or a FIFO (say /dev/null) would replace it, not write into it.
    if let Ok(meta) = std::fs::symlink_metadata(path)
        && !meta.is_file()
        && !meta.file_type().is_symlink()
    {
        return Err(Failure::input(format!(
            "{}: exists and is not a regular file; illum only replaces regular files",
            path.display()
        )));
    }
    probe_writable(dir, path)
}

/// Checks an image output before any work: [`check_file`] and a known extension.
pub fn check_image(path: &Path) -> Result<ImageFormat, Failure> {
    check_file(path)?;
    ImageFormat::from_path(path).ok_or_else(|| {
        Failure::input(format!(
            "{}: unknown image format; use a .png or .exr file name",
            path.display()
        ))
    })
}

/// Creates an output directory (if missing) and checks it is writable, before any work.
pub fn prepare_dir(dir: &Path) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::input(format!(
            "{}: exists and is not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot create the directory: {e}",
            dir.display()
        ))
    })?;
    probe_writable(dir, dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directories_and_missing_parents_are_refused() {
        let tmp = std::env::temp_dir();
        let e = check_image(&tmp)
            .err()
            .map(|f| f.message)
            .unwrap_or_default();
        assert!(e.ends_with("is a directory; give a file name"), "{e}");
        let e = check_image(&tmp.join("no-such-dir-illum/x.png"))
            .err()
            .map(|f| f.message)
            .unwrap_or_default();
        assert!(e.contains("does not exist"), "{e}");
        let e = check_image(&tmp.join("x.jpg"))
            .err()
            .map(|f| f.message)
            .unwrap_or_default();
        assert!(e.contains("unknown image format"), "{e}");
        assert!(matches!(
            check_image(&tmp.join("x.exr")),
            Ok(ImageFormat::Exr)
        ));
    }
}
