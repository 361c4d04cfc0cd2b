//! The files of `illum compare` and `illum study`: every output of a finished comparison or
//! study, written atomically into its directory. It depends on the modules that compute and
//! draw ([`crate::compare`], [`crate::study`], [`crate::plot`], [`crate::report`]); none of
//! them depends on it.

use crate::compare::{Comparison, compare_json, compare_markdown};
use crate::figure::{encode_png, write_png_image};
use crate::study::{Study, csv_text};
use illum_render::exr_header::timed_attributes;
use illum_render::output::{write_atomic, write_exr, write_png};
use std::io;
use std::path::{Path, PathBuf};

/// Collects the files written into one directory.
struct Files<'a> {
    dir: &'a Path,
    written: Vec<PathBuf>,
}

impl Files<'_> {
    fn bytes(&mut self, name: &str, bytes: &[u8]) -> io::Result<()> {
        let path = self.dir.join(name);
        write_atomic(&path, |w| io::Write::write_all(w, bytes))?;
        self.written.push(path);
        Ok(())
    }

    fn with(&mut self, name: &str, write: impl FnOnce(&Path) -> io::Result<()>) -> io::Result<()> {
        let path = self.dir.join(name);
        write(&path)?;
        self.written.push(path);
        Ok(())
    }
}

/// Writes every output of `compare` into `dir` (which must exist): per render its EXR and PNG,
/// `side_by_side.png`, `compare.json`, `compare.md`. Returns the files written.
pub fn comparison(dir: &Path, scene_path: &Path, c: &Comparison) -> io::Result<Vec<PathBuf>> {
    let mut files = Files {
        dir,
        written: Vec::new(),
    };
    for r in &c.renders {
        files.with(&format!("{}.exr", r.name), |p| {
            write_exr(
                p,
                &r.output.film,
                &timed_attributes(&r.settings, &r.output, scene_path),
            )
        })?;
        files.with(&format!("{}.png", r.name), |p| write_png(p, &r.output.film))?;
    }
    files.with("side_by_side.png", |p| {
        write_png_image(p, &crate::compare::side_by_side_figure(c))
    })?;
    let json = serde_json::to_string_pretty(&compare_json(scene_path, c))
        .map_err(io::Error::other)?
        + "\n";
    files.bytes("compare.json", json.as_bytes())?;
    files.bytes("compare.md", compare_markdown(scene_path, c).as_bytes())?;
    Ok(files.written)
}

/// Writes `study.csv`, `study.svg`, `study.png`, `report.html` (and `reference.exr` when the
/// reference is a ladder setting) into `dir`, which must exist. `machine` describes the
/// machine the times were measured on (for the report). Returns the files written.
pub fn study(dir: &Path, study: &Study, machine: &str) -> io::Result<Vec<PathBuf>> {
    let mut files = Files {
        dir,
        written: Vec::new(),
    };
    files.bytes("study.csv", csv_text(study)?.as_bytes())?;
    let svg = crate::plot::svg(study).map_err(io::Error::other)?;
    files.bytes("study.svg", svg.as_bytes())?;
    let png = encode_png(&crate::plot::bitmap(study).map_err(io::Error::other)?)?;
    files.bytes("study.png", &png)?;
    files.bytes(
        "report.html",
        crate::report::html(study, &svg, machine)?.as_bytes(),
    )?;
    if let Some(i) = study.reference_index() {
        let p = &study.points[i];
        files.with("reference.exr", |path| {
            write_exr(
                path,
                &p.output.film,
                &timed_attributes(&p.settings, &p.output, &study.scene_path),
            )
        })?;
    }
    Ok(files.written)
}
