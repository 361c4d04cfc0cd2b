//! `[materials.NAME]` tables and the scene's material list, which objects name by `material`
//! and meshes extend with their MTL materials. A new material key is one entry in
//! [`MATERIAL_KEYS`] and one field in [`material`].

use crate::error::nearest;
use crate::toml_reader::{Result, Table};
use illum_geometry::MaterialId;
use illum_math::Rgb;
use illum_shading::{Brdf, Checker, Material};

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
];
/// The words of `brdf`.
const BRDFS: &[(&str, Brdf)] = &[("lecture", Brdf::Lecture), ("physical", Brdf::Physical)];
const CHECKER_KEYS: &[&str] = &["color_a", "color_b", "size"];

/// The scene's materials, indexed by [`MaterialId`], with their names.
#[derive(Default)]
pub struct Materials {
    pub names: Vec<String>,
    pub list: Vec<Material>,
}

impl Materials {
    /// The `[materials]` table, in file order.
    pub fn from_table(root: &Table<'_, '_>) -> Result<Materials> {
        let mut out = Materials::default();
        if let Some(v) = root.get("materials") {
            let t = v.table()?;
            for (name, _) in t.map.iter() {
                let name: &str = name.get_ref();
                out.add(name.to_string(), material(&t.require(name)?.table()?)?);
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

/// One `[materials.NAME]` table.
pub fn material(t: &Table<'_, '_>) -> Result<Material> {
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
    Ok(Material {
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
        checker,
        brdf: t.or("brdf", Brdf::Lecture, |v| v.one_of(BRDFS))?,
    })
}
