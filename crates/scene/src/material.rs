//! `[materials.NAME]` tables and the scene's material list, which objects name by `material`
//! and meshes extend with their MTL materials. A new material key is one entry in
//! [`MATERIAL_KEYS`] and one field in [`material`].

use crate::error::nearest;
use crate::limits::Limits;
use crate::texture::TextureFiles;
use crate::toml_reader::{Result, Table};
use illum_geometry::MaterialId;
use illum_math::Rgb;
use illum_shading::{Brdf, Checker, Filter, Material, Texture, Wrap};
use std::path::Path;

pub const MATERIAL_KEYS: &[&str] = &[
    "ambient",
    "diffuse",
    "specular",
    "shininess",
    "blinn_exponent",
    "reflect",
    "transmit",
    "ior",
    "fresnel",
    "two_sided",
    "checker",
    "brdf",
    "ambient_texture",
    "diffuse_texture",
    "specular_texture",
    "texture_wrap",
    "texture_filter",
];
/// The words of `texture_filter`.
const FILTERS: &[(&str, Filter)] = &[("mipmap", Filter::Mipmap), ("bilinear", Filter::Bilinear)];
/// The words of `texture_wrap`.
const WRAPS: &[(&str, Wrap)] = &[("repeat", Wrap::Repeat), ("clamp", Wrap::Clamp)];
/// The words of `brdf`.
const BRDFS: &[(&str, Brdf)] = &[("lecture", Brdf::Lecture), ("physical", Brdf::Physical)];
const CHECKER_KEYS: &[&str] = &["color_a", "color_b", "size"];

/// The scene's materials, indexed by [`MaterialId`], with their names.
#[derive(Default)]
pub struct Materials {
    pub names: Vec<String>,
    pub list: Vec<Material>,
    /// The image textures the materials name.
    pub textures: TextureFiles,
}

impl Materials {
    /// The `[materials]` table, in file order.
    pub fn from_table(root: &Table<'_, '_>, limits: &Limits) -> Result<Materials> {
        let mut out = Materials::default();
        if let Some(v) = root.get("materials") {
            let t = v.table()?;
            for (name, _) in t.map.iter() {
                let name: &str = name.get_ref();
                let m = material(&t.require(name)?.table()?, &mut out.textures, limits)?;
                out.add(name.to_string(), m);
            }
        }
        Ok(out)
    }

    pub fn add(&mut self, name: String, m: Material) -> MaterialId {
        self.names.push(name);
        self.list.push(m);
        self.list.len() as MaterialId - 1
    }

    /// The material an object names with its `material` key (required).
    pub fn reference(&self, t: &Table<'_, '_>) -> Result<MaterialId> {
        let v = t.require("material")?;
        let name = v.str()?;
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return Ok(i as MaterialId);
        }
        let e = v.error(format!("undefined material \"{name}\""));
        let refs: Vec<&str> = self.names.iter().map(String::as_str).collect();
        Err(match nearest(name, &refs) {
            Some(n) => e.with_help(format!("did you mean \"{n}\"?")),
            None if refs.is_empty() => e.with_help("define it in a [materials.NAME] table"),
            None => e.with_help(format!("defined materials: {}", refs.join(", "))),
        })
    }
}

/// One `[materials.NAME]` table; the images it names (relative to the scene file) are loaded
/// into `textures`.
pub fn material(
    t: &Table<'_, '_>,
    textures: &mut TextureFiles,
    limits: &Limits,
) -> Result<Material> {
    t.check_keys(MATERIAL_KEYS)?;
    let shininess = t.req("shininess", |v| v.non_negative())?;
    let checker = t.opt("checker", |v| {
        let c = v.table()?;
        c.check_keys(CHECKER_KEYS)?;
        Ok(Checker {
            color_a: c.req("color_a", |v| v.rgb())?,
            color_b: c.req("color_b", |v| v.rgb())?,
            size: c.req("size", |v| v.positive())?,
        })
    })?;
    let wrap = t.or("texture_wrap", Wrap::Repeat, |v| v.one_of(WRAPS))?;
    let filter = t.or("texture_filter", Filter::Mipmap, |v| v.one_of(FILTERS))?;
    let dir = t.src.file.parent().unwrap_or(Path::new("."));
    let mut image = |key: &str| -> Result<Option<Texture>> {
        t.opt(key, |v| {
            let rel = v.str()?;
            textures
                .load_filtered(&dir.join(rel), wrap, filter, limits)
                .map_err(|why| v.error(why))
        })
    };
    let ambient_texture = image("ambient_texture")?;
    let diffuse_texture = image("diffuse_texture")?;
    let specular_texture = image("specular_texture")?;
    let mut m = Material {
        ambient: t.req("ambient", |v| v.rgb())?,
        diffuse: t.req("diffuse", |v| v.rgb())?,
        specular: t.req("specular", |v| v.rgb())?,
        shininess,
        blinn_exponent: t.or("blinn_exponent", 4.0 * shininess, |v| v.non_negative())?,
        reflect: t.or("reflect", Rgb::ZERO, |v| v.rgb())?,
        transmit: t.or("transmit", Rgb::ZERO, |v| v.rgb())?,
        ior: t.or("ior", 1.0, |v| v.positive())?,
        fresnel: t.or("fresnel", false, |v| v.bool())?,
        two_sided: t.or("two_sided", true, |v| v.bool())?,
        textures: Default::default(),
        brdf: t.or("brdf", Brdf::Lecture, |v| v.one_of(BRDFS))?,
    };
    if let Some(c) = checker {
        if ambient_texture.or(diffuse_texture).is_some() {
            let key = if ambient_texture.is_some() {
                "ambient_texture"
            } else {
                "diffuse_texture"
            };
            return Err(t.error_at(
                key,
                "a material takes `checker` or an ambient/diffuse image texture, not both",
            ));
        }
        m.set_checker(c);
    }
    m.textures.ambient = m.textures.ambient.or(ambient_texture);
    m.textures.diffuse = m.textures.diffuse.or(diffuse_texture);
    m.textures.specular = specular_texture;
    Ok(m)
}
