//! MTL files: read as bytes into [`ObjMaterial`]s, every value the renderer relies on checked
//! with its file, line and column, then mapped onto illum's model (Wavefront's MTL `illum`
//! models 0–10; every mapping is documented in README "Meshes").
//!
//! Texture maps `map_Ka`, `map_Kd`, `map_Ks` and the cut-out `map_d` name an image relative to
//! the MTL file, with `/` or `\` separators as exporters write them; of their
//! options `-clamp on|off` is read, the others (`-bm`, `-s`, `-o`, …) are skipped with a warning.

use crate::error::{Location, SceneError};
use crate::wavefront_text::{Line, finite_number, lines, located, warning};
use illum_math::Rgb;
use illum_shading::Material;
use std::path::{Path, PathBuf};

/// An image an MTL map line names, with where it was asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Resolved against the MTL file's directory.
    pub path: PathBuf,
    /// `-clamp on`: the edge texels extend outward (repeat otherwise).
    pub clamp: bool,
    /// The MTL file, the map line and its key, for errors about the image.
    pub file: PathBuf,
    pub location: Location,
    pub key: &'static str,
}

impl TextureRef {
    /// An error about the image, located at the line that named it.
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        SceneError::new(&self.file, Some(self.location.clone()), self.key, message)
    }
}

/// A material from an MTL file (colours as written; `None` where the file is silent).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMaterial {
    pub name: String,
    /// `Ka`
    pub ambient: Option<Rgb>,
    /// `Kd`
    pub diffuse: Option<Rgb>,
    /// `Ks`
    pub specular: Option<Rgb>,
    /// `Ns`, the Phong exponent
    pub shininess: Option<f32>,
    /// `Ni`, the index of refraction
    pub ior: Option<f32>,
    /// `d`, opacity in [0, 1] (or `Tr` = 1 − d; `d` wins when both are given)
    pub dissolve: Option<f32>,
    /// `Tf`, the transmission filter colour
    pub transmission: Option<Rgb>,
    /// `illum`, the illumination model 0–10
    pub illum: Option<u8>,
    /// `map_Ka`, `map_Kd`, `map_Ks`: images multiplying `Ka`, `Kd`, `Ks`.
    pub ambient_map: Option<TextureRef>,
    pub diffuse_map: Option<TextureRef>,
    pub specular_map: Option<TextureRef>,
    /// `map_d`: a cut-out mask, the surface solid where the image's alpha is ≥ 0.5.
    pub alpha_map: Option<TextureRef>,
}

impl ObjMaterial {
    fn named(name: String) -> ObjMaterial {
        ObjMaterial {
            name,
            ambient: None,
            diffuse: None,
            specular: None,
            shininess: None,
            ior: None,
            dissolve: None,
            transmission: None,
            illum: None,
            ambient_map: None,
            diffuse_map: None,
            specular_map: None,
            alpha_map: None,
        }
    }
}

/// The materials of one MTL file, in file order. Keys illum does not use (`map_bump`, `Pr`,
/// …) are skipped; `Ni 0`, which exporters write for "no refraction", is a warning and ior 1.
pub fn parse_mtl(
    file: &Path,
    text: &[u8],
    warnings: &mut Vec<String>,
) -> Result<Vec<ObjMaterial>, SceneError> {
    let mut out: Vec<ObjMaterial> = Vec::new();
    // `Tr` of the current material, applied at its end unless `d` was given.
    let mut transparency: Option<f32> = None;
    for line in lines(text) {
        let ws = line.words();
        let Some(head) = ws.first() else { continue };
        let key = match head.str() {
            Some(k @ ("Ka" | "Kd" | "Ks" | "Ke" | "Tf" | "Ns" | "Ni" | "d" | "Tr" | "illum")) => k,
            Some(k @ ("map_Ka" | "map_Kd" | "map_Ks" | "map_d")) => {
                let Some(m) = out.last_mut() else {
                    return Err(located(
                        file,
                        text,
                        line.span(),
                        k,
                        format!("`{k}` before any `newmtl`"),
                    ));
                };
                let key = match k {
                    "map_Ka" => "map_Ka",
                    "map_Kd" => "map_Kd",
                    "map_Ks" => "map_Ks",
                    _ => "map_d",
                };
                let r = texture_ref(file, text, &line, &ws[1..], key, warnings)?;
                match key {
                    "map_Ka" => m.ambient_map = Some(r),
                    "map_Kd" => m.diffuse_map = Some(r),
                    "map_Ks" => m.specular_map = Some(r),
                    _ => m.alpha_map = Some(r),
                }
                continue;
            }
            Some("newmtl") => {
                let name = line.rest();
                if name.is_empty() {
                    return Err(located(
                        file,
                        text,
                        line.span(),
                        "newmtl",
                        "a material needs a name",
                    ));
                }
                close(out.last_mut(), transparency.take());
                out.push(ObjMaterial::named(name.into_owned()));
                continue;
            }
            _ => continue,
        };
        let Some(m) = out.last_mut() else {
            return Err(located(
                file,
                text,
                line.span(),
                key,
                format!("`{key}` before any `newmtl`"),
            ));
        };
        let args = &ws[1..];
        if key == "illum" {
            m.illum = Some(illum_model(file, text, &line, args)?);
            continue;
        }
        let colour = key.starts_with('K') || key == "Tf";
        let n = if colour { 3 } else { 1 };
        if args.len() != n {
            return Err(located(
                file,
                text,
                line.span(),
                key,
                format!("`{key}` takes {n} number(s), found {}", args.len()),
            ));
        }
        let mut x = [0.0f32; 3];
        for (slot, w) in x.iter_mut().zip(args) {
            *slot = finite_number(file, text, w, key)?;
            let (ok, range) = match key {
                "Ni" => (*slot >= 0.0, "> 0"),
                "d" | "Tr" => ((0.0..=1.0).contains(slot), "in [0, 1]"),
                _ => (*slot >= 0.0, "≥ 0"),
            };
            if !ok {
                return Err(located(
                    file,
                    text,
                    w.span.clone(),
                    key,
                    format!("`{key}` must be {range}, found {slot}"),
                ));
            }
        }
        let rgb = Rgb::from(x);
        match key {
            "Ka" => m.ambient = Some(rgb),
            "Kd" => m.diffuse = Some(rgb),
            "Ks" => m.specular = Some(rgb),
            "Tf" => m.transmission = Some(rgb),
            "Ns" => m.shininess = Some(x[0]),
            "Ni" if x[0] == 0.0 => {
                warnings.push(warning(
                    file,
                    line.number,
                    "Ni",
                    "an index of refraction of 0 has no meaning: using 1 (no refraction)",
                ));
                m.ior = Some(1.0);
            }
            "Ni" => m.ior = Some(x[0]),
            "d" => m.dissolve = Some(x[0]),
            "Tr" => transparency = Some(x[0]),
            _ => {} // `Ke`: checked, not used (lights are scene objects).
        }
    }
    close(out.last_mut(), transparency);
    Ok(out)
}

/// Number arguments of each map option (the `-o`, `-s`, `-t` vectors take 1 to 3).
const MAP_OPTIONS: &[(&str, usize, &str)] = &[
    ("-blendu", 1, "texture blending"),
    ("-blendv", 1, "texture blending"),
    ("-bm", 1, "the bump multiplier"),
    ("-boost", 1, "mip-map sharpening"),
    ("-cc", 1, "colour correction"),
    ("-clamp", 1, ""),
    ("-imfchan", 1, "the channel choice"),
    ("-mm", 2, "the value range"),
    ("-o", 3, "the coordinate offset"),
    ("-s", 3, "the coordinate scale"),
    ("-t", 3, "turbulence"),
    ("-texres", 1, "the resolution"),
];

/// A map line's options and file name (the rest of the line: names may hold spaces).
fn texture_ref(
    file: &Path,
    text: &[u8],
    line: &Line<'_>,
    args: &[crate::wavefront_text::Word<'_>],
    key: &'static str,
    warnings: &mut Vec<String>,
) -> Result<TextureRef, SceneError> {
    let mut clamp = false;
    let mut i = 0;
    while let Some(opt) = args
        .get(i)
        .and_then(|w| w.str())
        .filter(|w| w.starts_with('-'))
    {
        let Some(&(name, n, what)) = MAP_OPTIONS.iter().find(|o| o.0 == opt) else {
            break;
        };
        i += 1;
        let mut taken = 0;
        while taken < n && i < args.len() {
            let w = args[i].str().unwrap_or("");
            let number = w.parse::<f32>().is_ok();
            // The vector options take up to three numbers; the others one word each.
            if n == 3 && !number && taken > 0 {
                break;
            }
            if name == "-clamp" {
                clamp = w == "on";
            }
            i += 1;
            taken += 1;
        }
        if name != "-clamp" {
            warnings.push(warning(
                file,
                line.number,
                key,
                &format!("option `{name}` ({what}) is not supported: skipped"),
            ));
        }
    }
    let Some(first) = args.get(i) else {
        return Err(located(
            file,
            text,
            line.span(),
            key,
            format!("`{key}` names no image file"),
        ));
    };
    let start = first.span.start;
    let end = args.last().map_or(start, |w| w.span.end);
    let name = String::from_utf8_lossy(&text[start..end]).replace('\\', "/");
    let dir = file.parent().unwrap_or(Path::new(""));
    Ok(TextureRef {
        path: dir.join(name),
        clamp,
        file: file.to_path_buf(),
        location: Location::from_bytes(text, start..end),
        key,
    })
}

/// Ends a material: `Tr` gives the opacity when `d` did not.
fn close(m: Option<&mut ObjMaterial>, transparency: Option<f32>) {
    if let (Some(m), Some(tr)) = (m, transparency) {
        m.dissolve = m.dissolve.or(Some(1.0 - tr));
    }
}

fn illum_model(
    file: &Path,
    text: &[u8],
    line: &Line<'_>,
    args: &[crate::wavefront_text::Word<'_>],
) -> Result<u8, SceneError> {
    match args {
        [w] => w.str().and_then(|s| s.parse().ok()).ok_or_else(|| {
            located(
                file,
                text,
                w.span.clone(),
                "illum",
                format!(
                    "`{}` is not an illumination model (an integer 0–10)",
                    w.shown()
                ),
            )
        }),
        _ => Err(located(
            file,
            text,
            line.span(),
            "illum",
            format!("`illum` takes 1 integer, found {}", args.len()),
        )),
    }
}

/// MTL's defaults where a file is silent: `Kd` 0.8 grey (the MTL specification's default
/// diffuse), no ambient, no specular.
pub fn default_material() -> Material {
    Material::local(Rgb::ZERO, Rgb::splat(0.8), Rgb::ZERO, 1.0)
}

/// The illum material for an MTL material.
///
/// - `Ka` → ambient, `Kd` → diffuse, `Ks` → specular, `Ns` → shininess (α), `Ni` → ior.
/// - `illum` 0: colour only — `Kd` becomes the ambient coefficient, no diffuse or specular;
///   1: ambient + diffuse (specular dropped); 2 (and absent): + the specular highlight;
///   3: + mirror reflection weighted by `Ks`; 5: the same with dielectric Fresnel (`Ni`);
///   4, 6: refraction with `Ni`, transmission from `Tf` (or `1 − d`), reflection by `Ks`;
///   7: the same with Fresnel; 8, 9, 10 (reflection/glass "without ray tracing", shadows on
///   invisible surfaces): the local model of 2, no secondary rays.
pub fn material(m: &ObjMaterial) -> Material {
    let d = default_material();
    let ka = m.ambient.unwrap_or(d.ambient);
    let kd = m.diffuse.unwrap_or(d.diffuse);
    let ks = m.specular.unwrap_or(d.specular);
    let shininess = m.shininess.unwrap_or(1.0).max(0.0);
    let mut out = Material::local(ka, kd, ks, shininess);
    out.ior = m.ior.filter(|n| *n > 0.0).unwrap_or(1.0);
    let transmission = m
        .transmission
        .unwrap_or_else(|| Rgb::splat(1.0 - m.dissolve.unwrap_or(1.0).clamp(0.0, 1.0)));
    match m.illum.unwrap_or(2) {
        0 => {
            out.ambient = kd;
            out.diffuse = Rgb::ZERO;
            out.specular = Rgb::ZERO;
        }
        1 => out.specular = Rgb::ZERO,
        3 => out.reflect = ks,
        5 => {
            out.reflect = ks;
            out.fresnel = true;
        }
        4 | 6 => {
            out.reflect = ks;
            out.transmit = transmission;
        }
        7 => {
            out.reflect = ks;
            out.transmit = transmission;
            out.fresnel = true;
        }
        _ => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &[u8]) -> Result<Vec<ObjMaterial>, String> {
        parse_mtl(Path::new("m.mtl"), text, &mut Vec::new()).map_err(|e| e.to_string())
    }

    #[test]
    fn the_parser_reads_what_tobj_reads() {
        let text = "# two materials\nnewmtl a b\nKa 0.1 0.2 0.3\nKd 0.5 0.5 0.5\nKs 1 1 1\n\
                    Ns 96.5\nNi 1.45\nd 0.25\nillum 7\nmap_Kd a.png\n\nnewmtl c\nTr 0.75\n\
                    Tf 0.9 1 0.9\n";
        let ours = parse(text.as_bytes()).unwrap();
        let (theirs, _) = tobj::load_mtl_buf(&mut text.as_bytes()).unwrap();
        assert_eq!(ours.len(), theirs.len());
        for (o, t) in ours.iter().zip(&theirs) {
            assert_eq!(o.name, t.name);
            assert_eq!(o.ambient, t.ambient.map(Rgb::from));
            assert_eq!(o.diffuse, t.diffuse.map(Rgb::from));
            assert_eq!(o.specular, t.specular.map(Rgb::from));
            assert_eq!(o.shininess, t.shininess);
            assert_eq!(o.ior, t.optical_density);
            assert_eq!(o.illum, t.illumination_model);
        }
        assert_eq!(ours[0].name, "a b", "names may hold spaces");
        assert_eq!(ours[0].dissolve, Some(0.25));
        assert_eq!(ours[1].dissolve, Some(0.25), "Tr = 1 − d");
        assert_eq!(ours[1].transmission, Some(Rgb::new(0.9, 1.0, 0.9)));
    }

    #[test]
    fn map_lines_resolve_against_the_mtl_with_either_separator_and_skip_options() {
        let text =
            b"newmtl a\nmap_Kd .\\tex\\wood grain.jpg\nmap_Ka -clamp on -s 2 2 1 -bm 0.5 a.png\n\
                     map_Ks -o 0.5 s.exr\nmap_d alpha.png\n";
        let mut warnings = Vec::new();
        let m = parse_mtl(Path::new("dir/m.mtl"), text, &mut warnings).unwrap();
        let kd = m[0].diffuse_map.as_ref().unwrap();
        assert_eq!(kd.path, Path::new("dir/./tex/wood grain.jpg"));
        assert!(!kd.clamp);
        assert_eq!(kd.location.line, 2);
        let ka = m[0].ambient_map.as_ref().unwrap();
        assert_eq!(
            (ka.path.as_path(), ka.clamp),
            (Path::new("dir/a.png"), true)
        );
        assert_eq!(
            m[0].specular_map.as_ref().unwrap().path,
            Path::new("dir/s.exr")
        );
        assert_eq!(
            m[0].alpha_map.as_ref().unwrap().path,
            Path::new("dir/alpha.png")
        );
        assert_eq!(warnings.len(), 3, "{warnings:?}");
        assert!(
            warnings[0].starts_with("dir/m.mtl:3: `map_Ka`: option `-s`"),
            "{warnings:?}"
        );
        assert!(warnings[1].contains("option `-bm`"), "{warnings:?}");
        let e = parse(b"newmtl a\nmap_Kd -clamp on\n").unwrap_err();
        assert!(e.contains("names no image file"), "{e}");
        let e = ka.error("cannot read it").to_string();
        assert!(e.starts_with("dir/m.mtl:3:"), "{e}");
    }

    #[test]
    fn d_wins_over_tr_in_either_order() {
        let m = parse(b"newmtl a\nTr 0.5\nd 0.9\nnewmtl b\nd 0.9\nTr 0.5\n").unwrap();
        assert_eq!((m[0].dissolve, m[1].dissolve), (Some(0.9), Some(0.9)));
    }

    #[test]
    fn bad_values_are_located_and_names_may_be_any_bytes() {
        let e = parse(b"newmtl a\nillum x\n").unwrap_err();
        assert!(e.starts_with("m.mtl:2:7: `illum`:"), "{e}");
        let e = parse(b"newmtl a\nKd 1 \xff 1\n").unwrap_err();
        assert!(
            e.starts_with("m.mtl:2:6: `Kd`: `\\xff` is not a number"),
            "{e}"
        );
        let e = parse(b"newmtl a\nd 1.5\n").unwrap_err();
        assert!(e.contains("`d` must be in [0, 1]"), "{e}");
        let m = parse(b"# \xe9\nnewmtl caf\xe9\nKd 1 0 0\n").unwrap();
        assert_eq!(m[0].name, "caf\u{fffd}");
        let mut warnings = Vec::new();
        let m = parse_mtl(Path::new("m.mtl"), b"newmtl g\nNi 0\n", &mut warnings).unwrap();
        assert_eq!(m[0].ior, Some(1.0));
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].starts_with("m.mtl:2: `Ni`: "), "{warnings:?}");
    }

    fn mtl(illum: Option<u8>) -> ObjMaterial {
        ObjMaterial {
            name: "m".into(),
            ambient: Some(Rgb::splat(0.1)),
            diffuse: Some(Rgb::new(0.8, 0.2, 0.1)),
            specular: Some(Rgb::splat(0.5)),
            shininess: Some(64.0),
            ior: Some(1.5),
            dissolve: Some(0.25),
            transmission: None,
            illum,
            ambient_map: None,
            diffuse_map: None,
            specular_map: None,
            alpha_map: None,
        }
    }

    #[test]
    fn illum_models_map_to_effects() {
        let m = material(&mtl(Some(0)));
        assert_eq!(
            (m.ambient, m.diffuse, m.specular),
            (Rgb::new(0.8, 0.2, 0.1), Rgb::ZERO, Rgb::ZERO)
        );
        let m = material(&mtl(Some(1)));
        assert_eq!(m.specular, Rgb::ZERO);
        let m = material(&mtl(None));
        assert_eq!(
            (m.specular, m.shininess, m.reflect, m.transmit),
            (Rgb::splat(0.5), 64.0, Rgb::ZERO, Rgb::ZERO)
        );
        let m = material(&mtl(Some(3)));
        assert_eq!(
            (m.reflect, m.transmit, m.fresnel),
            (Rgb::splat(0.5), Rgb::ZERO, false)
        );
        let m = material(&mtl(Some(5)));
        assert!(m.fresnel && m.reflect == Rgb::splat(0.5));
        let m = material(&mtl(Some(4)));
        assert_eq!(
            (m.transmit, m.ior),
            (Rgb::splat(0.75), 1.5),
            "transmission 1 − d"
        );
        let mut glass = mtl(Some(7));
        glass.transmission = Some(Rgb::new(0.9, 1.0, 0.9));
        let m = material(&glass);
        assert_eq!(
            (m.transmit, m.fresnel),
            (Rgb::new(0.9, 1.0, 0.9), true),
            "Tf wins over d"
        );
        for illum in [8, 9, 10] {
            let m = material(&mtl(Some(illum)));
            assert_eq!(
                (m.reflect, m.transmit),
                (Rgb::ZERO, Rgb::ZERO),
                "illum {illum}: no ray tracing"
            );
        }
    }
}
