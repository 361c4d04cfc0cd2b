//! The TOML scene format (see README "Scene format" for every key).

use crate::doc::{Result, Source, Table, Value};
use crate::error::{SceneError, nearest};
use crate::limits::Limits;
use crate::objects::{PARAMETRIC_KEYS, TRANSFORM_KEYS, parametric_shapes, place, transform};
use illum_geometry::{
    BuildSettings, BvhQuality, MaterialId, Plane, Primitive, Shape, Sphere, Triangle, TriangleMesh,
};
use illum_math::{Rgb, Vec3A};
use illum_render::settings::{DEFAULT_AA_MAX_LEVEL, DEFAULT_AA_THRESHOLD, MAX_AA_LEVEL};
use illum_render::{AaMode, Camera, IntegratorKind, Projection, RenderSettings, Scene, World};
use illum_shading::{Checker, Light, LightKind, Material, ReflectionModel};
use std::collections::BTreeMap;
use std::path::Path;
use toml::de::DeTable;

/// Defaults of the `[render]` table.
pub const DEFAULT_WIDTH: u32 = 800;
pub const DEFAULT_HEIGHT: u32 = 600;
pub const DEFAULT_MAX_DEPTH: u32 = 5;
/// POV-Ray's `adc_bailout` default, 1/255: below this a ray cannot change an 8-bit pixel.
pub const DEFAULT_MIN_WEIGHT: f32 = 1.0 / 255.0;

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
pub fn load_file(path: &Path) -> std::result::Result<LoadedScene, SceneError> {
    load_file_with(path, &Limits::default())
}

/// Reads and parses a scene file; settings beyond `limits` are errors located at their key.
pub fn load_file_with(
    path: &Path,
    limits: &Limits,
) -> std::result::Result<LoadedScene, SceneError> {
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
        let offset = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
        Source {
            file: path,
            text: &text,
        }
        .error(offset..offset + 1, "", "the scene file is not valid UTF-8")
    })?;
    load_str_with(&text, path, limits)
}

/// Parses scene text within the default [`Limits`]; `path` names the file in errors and anchors
/// relative paths.
pub fn load_str(text: &str, path: &Path) -> std::result::Result<LoadedScene, SceneError> {
    load_str_with(text, path, &Limits::default())
}

/// Parses scene text; settings beyond `limits` are errors located at their key.
pub fn load_str_with(
    text: &str,
    path: &Path,
    limits: &Limits,
) -> std::result::Result<LoadedScene, SceneError> {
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
    Loader { limits: *limits }.scene(&root)
}

/// Turns the document into a scene, one table kind per method.
struct Loader {
    limits: Limits,
}

const TOP_KEYS: &[&str] = &["render", "camera", "light", "materials", "object"];
const RENDER_KEYS: &[&str] = &[
    "width",
    "height",
    "integrator",
    "model",
    "max_depth",
    "spp",
    "background",
    "min_weight",
    "seed",
    "bvh",
    "aa",
    "aa_threshold",
    "aa_max_level",
    "aa_max_depth",
];
const CAMERA_KEYS: &[&str] = &["kind", "eye", "look_at", "up", "fov_y", "view_height"];
const LIGHT_KEYS: &[&str] = &[
    "kind",
    "position",
    "direction",
    "ambient",
    "diffuse",
    "specular",
    "attenuation",
    "cast_shadows",
];
const MATERIAL_KEYS: &[&str] = &[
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
];
const CHECKER_KEYS: &[&str] = &["color_a", "color_b", "size"];
const OBJECT_KINDS: &[&str] = &[
    "sphere",
    "plane",
    "triangle",
    "mesh",
    "parametric_sphere",
    "torus",
    "bezier_patch",
    "teapot",
];

/// One of a fixed set of words, with a suggestion when misspelt.
fn choice<'w>(v: &Value<'_, '_>, options: &[&'w str]) -> Result<&'w str> {
    let s = v.str()?;
    match options.iter().find(|o| **o == s) {
        Some(o) => Ok(o),
        None => {
            let e = v.error(format!(
                "unknown value \"{s}\"; expected one of: {}",
                options.join(", ")
            ));
            Err(match nearest(s, options) {
                Some(n) => e.with_help(format!("did you mean \"{n}\"?")),
                None => e,
            })
        }
    }
}

fn positive(v: &Value<'_, '_>) -> Result<f32> {
    let x = v.f32()?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(v.error(format!("must be > 0, found {x}")))
    }
}

fn non_negative(v: &Value<'_, '_>) -> Result<f32> {
    let x = v.f32()?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(v.error(format!("must be ≥ 0, found {x}")))
    }
}

/// An array of tables (`[[light]]`); a single table is not accepted.
fn tables<'a, 'i>(t: &Table<'a, 'i>, key: &str) -> Result<Vec<Table<'a, 'i>>> {
    let Some(v) = t.get(key) else {
        return Ok(Vec::new());
    };
    let items = v.array().map_err(|_| {
        v.error(format!(
            "expected an array of tables: write each entry as [[{key}]]"
        ))
    })?;
    items.iter().map(|item| item.table()).collect()
}

impl Loader {
    fn scene(&self, root: &Table<'_, '_>) -> std::result::Result<LoadedScene, SceneError> {
        root.check_keys(TOP_KEYS)?;
        let settings = match root.get("render") {
            Some(v) => self.render(&v.table()?)?,
            None => self.render_defaults(),
        };
        let camera_table = root.require("camera")?.table()?;
        let camera = self.camera(&camera_table)?;

        let mut material_names = Vec::new();
        let mut materials = Vec::new();
        if let Some(v) = root.get("materials") {
            let t = v.table()?;
            for (name, _) in t.map.iter() {
                let name: &str = name.get_ref();
                let m = t.require(name)?.table()?;
                materials.push(self.material(&m)?);
                material_names.push(name.to_string());
            }
        }

        let lights = tables(root, "light")?
            .iter()
            .map(|t| self.light(t))
            .collect::<Result<Vec<_>>>()?;

        let mut prims = Vec::new();
        let mut objects_by_kind = BTreeMap::new();
        for obj in tables(root, "object")? {
            let kind = self.object(&obj, &mut material_names, &mut materials, &mut prims)?;
            *objects_by_kind.entry(kind.to_string()).or_insert(0) += 1;
        }

        let build_start = std::time::Instant::now();
        let quality = match root.get("render") {
            Some(v) => v.table()?.or("bvh", BvhQuality::default(), |v| {
                Ok(match choice(v, &["fast", "medium", "slow"])? {
                    "fast" => BvhQuality::Fast,
                    "slow" => BvhQuality::Slow,
                    _ => BvhQuality::Medium,
                })
            })?,
            None => BvhQuality::default(),
        };
        let accel = illum_geometry::Accel::build_with(
            &prims,
            BuildSettings {
                quality,
                ..Default::default()
            },
        );
        let accel_seconds = build_start.elapsed().as_secs_f64();
        let world = World {
            accel,
            primitives: prims,
            materials,
            lights,
            background: settings.1,
        };
        Ok(LoadedScene {
            scene: Scene {
                world,
                camera,
                settings: settings.0,
            },
            objects_by_kind,
            material_names,
            warnings: Vec::new(),
            accel_seconds,
        })
    }

    fn render_defaults(&self) -> (RenderSettings, Rgb) {
        (
            RenderSettings {
                width: DEFAULT_WIDTH,
                height: DEFAULT_HEIGHT,
                integrator: IntegratorKind::Local,
                model: ReflectionModel::Phong,
                max_depth: DEFAULT_MAX_DEPTH,
                spp: 1,
                aa: AaMode::Fixed,
                aa_threshold: DEFAULT_AA_THRESHOLD,
                aa_max_level: DEFAULT_AA_MAX_LEVEL,
                min_weight: DEFAULT_MIN_WEIGHT,
                seed: 0,
                window: None,
            },
            Rgb::ZERO,
        )
    }

    fn render(&self, t: &Table<'_, '_>) -> Result<(RenderSettings, Rgb)> {
        t.check_keys(RENDER_KEYS)?;
        let (d, _) = self.render_defaults();
        let dimension = |v: &Value<'_, '_>| {
            let x = v.u32()?;
            if x == 0 {
                Err(v.error("must be at least 1 pixel"))
            } else {
                Ok(x)
            }
        };
        let settings = RenderSettings {
            width: t.or("width", d.width, dimension)?,
            height: t.or("height", d.height, dimension)?,
            integrator: t.or("integrator", d.integrator, |v| {
                Ok(match choice(v, &["local", "whitted"])? {
                    "whitted" => IntegratorKind::Whitted,
                    _ => IntegratorKind::Local,
                })
            })?,
            model: t.or("model", d.model, |v| {
                Ok(match choice(v, &["phong", "blinn"])? {
                    "blinn" => ReflectionModel::Blinn,
                    _ => ReflectionModel::Phong,
                })
            })?,
            max_depth: t.or("max_depth", d.max_depth, |v| v.u32())?,
            spp: t.or("spp", d.spp, |v| {
                let x = v.u32()?;
                if x == 0 {
                    Err(v.error("must be at least 1 sample per pixel"))
                } else {
                    Ok(x)
                }
            })?,
            aa: t.or("aa", d.aa, |v| {
                Ok(match choice(v, &["fixed", "adaptive"])? {
                    "adaptive" => AaMode::Adaptive,
                    _ => AaMode::Fixed,
                })
            })?,
            aa_threshold: t.or("aa_threshold", d.aa_threshold, non_negative)?,
            aa_max_level: self.aa_max_level(t, d.aa_max_level)?,
            min_weight: t.or("min_weight", d.min_weight, non_negative)?,
            seed: t.or("seed", d.seed, |v| v.u64())?,
            window: None,
        };
        let background = t.or("background", Rgb::ZERO, |v| v.rgb())?;
        self.check_limits(t, &settings)?;
        Ok((settings, background))
    }

    /// The scene's own settings within the limits, each error at the key that breaks it.
    fn check_limits(&self, t: &Table<'_, '_>, s: &RenderSettings) -> Result<()> {
        let at = |keys: &[&str], message: String| match keys.iter().find_map(|k| t.get(k)) {
            Some(v) => v.error(message),
            None => t.error(message),
        };
        self.limits
            .check_depth(s.max_depth)
            .map_err(|e| at(&["max_depth"], e.message))?;
        self.limits
            .check_samples(s.width, s.height, s.spp)
            .map_err(|e| at(&["spp", "width", "height"], e.message))?;
        self.limits
            .check_frame(u64::from(s.width) * u64::from(s.height))
            .map_err(|e| at(&["width", "height"], e.message))?;
        Ok(())
    }

    /// `aa_max_level` (alias `aa_max_depth`; giving both is an error), 0 ..= MAX_AA_LEVEL.
    fn aa_max_level(&self, t: &Table<'_, '_>, default: u32) -> Result<u32> {
        if let (true, Some(v)) = (t.has("aa_max_level"), t.get("aa_max_depth")) {
            return Err(v.error("`aa_max_depth` is another name for `aa_max_level`; give only one"));
        }
        let key = if t.has("aa_max_depth") {
            "aa_max_depth"
        } else {
            "aa_max_level"
        };
        t.or(key, default, |v| {
            let x = v.u32()?;
            if x > MAX_AA_LEVEL {
                Err(v.error(format!(
                    "must be at most {MAX_AA_LEVEL} (a pixel split into 2^{MAX_AA_LEVEL} × 2^{MAX_AA_LEVEL} squares), found {x}"
                )))
            } else {
                Ok(x)
            }
        })
    }

    fn camera(&self, t: &Table<'_, '_>) -> Result<Camera> {
        t.check_keys(CAMERA_KEYS)?;
        let ortho = t.or("kind", false, |v| {
            Ok(choice(v, &["perspective", "orthographic"])? == "orthographic")
        })?;
        let eye = t.req("eye", |v| v.vec3())?;
        let look_at = t.req("look_at", |v| v.vec3())?;
        let up = t.or("up", Vec3A::Y, |v| v.direction())?;
        let (wrong, right) = if ortho {
            ("fov_y", "an orthographic")
        } else {
            ("view_height", "a perspective")
        };
        if let Some(v) = t.get(wrong) {
            return Err(v.error(format!("`{wrong}` does not apply to {right} camera")));
        }
        let projection = if ortho {
            Projection::Orthographic {
                view_height: t.or("view_height", 2.0, positive)?,
            }
        } else {
            Projection::Perspective {
                fov_y_deg: t.or("fov_y", 60.0, |v| {
                    let x = v.f32()?;
                    if x > 0.0 && x < 180.0 {
                        Ok(x)
                    } else {
                        Err(v.error(format!(
                            "must lie strictly between 0 and 180 degrees, found {x}"
                        )))
                    }
                })?,
            }
        };
        Camera::new(eye, look_at, up, projection).map_err(|e| {
            let key = match e {
                illum_render::camera::CameraError::NoViewDirection => "look_at",
                illum_render::camera::CameraError::UpParallelToView => "up",
                illum_render::camera::CameraError::BadExtent => {
                    if ortho {
                        "view_height"
                    } else {
                        "fov_y"
                    }
                }
            };
            match t.get(key) {
                Some(v) => v.error(e.to_string()),
                None => t.error(e.to_string()),
            }
        })
    }

    fn light(&self, t: &Table<'_, '_>) -> Result<Light> {
        t.check_keys(LIGHT_KEYS)?;
        let kind = match choice(&t.require("kind")?, &["point", "directional"])? {
            "point" => {
                if let Some(v) = t.get("direction") {
                    return Err(v.error("a point light has a `position`, not a `direction`"));
                }
                LightKind::Point {
                    position: t.req("position", |v| v.vec3())?,
                }
            }
            _ => {
                if let Some(v) = t.get("position") {
                    return Err(v.error("a directional light has a `direction`, not a `position`"));
                }
                let d = t.req("direction", |v| v.direction())?;
                LightKind::Directional {
                    direction: illum_math::vector::normalize_or(d, -Vec3A::Y),
                }
            }
        };
        let attenuation = t.or("attenuation", [1.0, 0.0, 0.0], |v| {
            let a = v.floats::<3>()?;
            if a.iter().any(|x| *x < 0.0) {
                return Err(v.error("attenuation coefficients [a, b, c] must not be negative"));
            }
            if a.iter().all(|x| *x == 0.0) {
                return Err(
                    v.error("attenuation [0, 0, 0] would divide by zero; use [1, 0, 0] for none")
                );
            }
            Ok(a)
        })?;
        Ok(Light {
            kind,
            ambient: t.or("ambient", Rgb::ZERO, |v| v.rgb())?,
            diffuse: t.or("diffuse", Rgb::ONE, |v| v.rgb())?,
            specular: t.or("specular", Rgb::ONE, |v| v.rgb())?,
            attenuation,
            cast_shadows: t.or("cast_shadows", true, |v| v.bool())?,
        })
    }

    fn material(&self, t: &Table<'_, '_>) -> Result<Material> {
        t.check_keys(MATERIAL_KEYS)?;
        let shininess = t.req("shininess", non_negative)?;
        let checker = t.opt("checker", |v| {
            let c = v.table()?;
            c.check_keys(CHECKER_KEYS)?;
            Ok(Checker {
                color_a: c.req("color_a", |v| v.rgb())?,
                color_b: c.req("color_b", |v| v.rgb())?,
                size: c.req("size", positive)?,
            })
        })?;
        Ok(Material {
            ambient: t.req("ambient", |v| v.rgb())?,
            diffuse: t.req("diffuse", |v| v.rgb())?,
            specular: t.req("specular", |v| v.rgb())?,
            shininess,
            blinn_exponent: t.or("blinn_exponent", 4.0 * shininess, non_negative)?,
            reflect: t.or("reflect", Rgb::ZERO, |v| v.rgb())?,
            transmit: t.or("transmit", Rgb::ZERO, |v| v.rgb())?,
            ior: t.or("ior", 1.0, positive)?,
            fresnel: t.or("fresnel", false, |v| v.bool())?,
            two_sided: t.or("two_sided", true, |v| v.bool())?,
            checker,
        })
    }

    fn material_ref(&self, t: &Table<'_, '_>, names: &[String]) -> Result<MaterialId> {
        let v = t.require("material")?;
        let name = v.str()?;
        match names.iter().position(|n| n == name) {
            Some(i) => Ok(i as MaterialId),
            None => {
                let e = v.error(format!("undefined material \"{name}\""));
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                Err(match nearest(name, &refs) {
                    Some(n) => e.with_help(format!("did you mean \"{n}\"?")),
                    None if names.is_empty() => {
                        e.with_help("define it in a [materials.NAME] table")
                    }
                    None => e.with_help(format!("defined materials: {}", refs.join(", "))),
                })
            }
        }
    }

    /// Adds the primitives of one `[[object]]`; returns its kind.
    /// Adds the primitives of one `[[object]]`; returns its kind. Meshes may add their MTL
    /// materials to the scene's table.
    fn object(
        &self,
        t: &Table<'_, '_>,
        names: &mut Vec<String>,
        materials: &mut Vec<Material>,
        prims: &mut Vec<Primitive>,
    ) -> Result<&'static str> {
        let kind = choice(&t.require("kind")?, OBJECT_KINDS)?;
        let keys: &[&str] = match kind {
            "sphere" => &["center", "radius"],
            "plane" => &["normal", "offset", "equation", "points"],
            "triangle" => &["vertices"],
            "mesh" => &["path"],
            "parametric_sphere" => &["center", "radius"],
            "torus" => &["center", "axis", "major_radius", "minor_radius"],
            "bezier_patch" => &["control_points", "path"],
            _ => &[],
        };
        let parametric = matches!(
            kind,
            "parametric_sphere" | "torus" | "bezier_patch" | "teapot"
        );
        let mut allowed: Vec<&str> = vec!["kind", "material", "name"];
        allowed.extend_from_slice(keys);
        allowed.extend_from_slice(TRANSFORM_KEYS);
        if parametric {
            allowed.extend_from_slice(PARAMETRIC_KEYS);
        }
        t.check_keys(&allowed)?;
        let tr = transform(t)?;
        if kind == "mesh" {
            let shape = self.mesh(t, names, materials)?;
            let (shape, material) = shape;
            prims.push(Primitive {
                shape: place(t, shape, tr)?,
                material,
            });
            return Ok(kind);
        }
        let material = self.material_ref(t, names)?;
        let shapes = match kind {
            "sphere" => {
                let center = t.req("center", |v| v.vec3())?;
                let radius = t.req("radius", positive)?;
                vec![Shape::Sphere(
                    Sphere::new(center, radius).ok_or_else(|| t.error("invalid sphere"))?,
                )]
            }
            "plane" => vec![Shape::Plane(self.plane(t)?)],
            "triangle" => {
                let v = t.require("vertices")?;
                let items = v.array()?;
                if items.len() != 3 {
                    return Err(
                        v.error(format!("a triangle has 3 vertices, found {}", items.len()))
                    );
                }
                let p = [items[0].vec3()?, items[1].vec3()?, items[2].vec3()?];
                vec![Shape::Triangle(Triangle::new(p[0], p[1], p[2]).ok_or_else(|| {
                    v.error("the three vertices are collinear or coincide: the triangle has no area")
                })?)]
            }
            _ => parametric_shapes(kind, t, t.src.file)?,
        };
        for shape in shapes {
            prims.push(Primitive {
                shape: place(t, shape, tr)?,
                material,
            });
        }
        Ok(kind)
    }

    /// `kind = "mesh"`: an OBJ file (path relative to the scene file) with its MTL materials,
    /// or all faces in the object's `material` when given. Returns the mesh and the material of
    /// faces that name none.
    fn mesh(
        &self,
        t: &Table<'_, '_>,
        names: &mut Vec<String>,
        materials: &mut Vec<Material>,
    ) -> Result<(Shape, MaterialId)> {
        let pv = t.require("path")?;
        let rel = pv.str()?;
        let path = t.src.file.parent().unwrap_or(Path::new(".")).join(rel);
        let obj = crate::obj::load_obj_with(&path, &self.limits).map_err(|e| {
            // The OBJ's own error names its file and line; say which scene key led there.
            let mut wrapped = pv.error(format!("cannot load mesh: {e}"));
            wrapped.help = e.help;
            wrapped
        })?;
        let override_material = match t.get("material") {
            Some(_) => Some(self.material_ref(t, names)?),
            None => None,
        };
        let stem = Path::new(rel)
            .file_name()
            .map_or_else(|| rel.to_string(), |n| n.to_string_lossy().into_owned());
        let (default, face_materials) = match override_material {
            Some(m) => (m, Vec::new()),
            None => {
                if obj.materials.is_empty() {
                    return Err(t.error(format!(
                        "the mesh {} has no MTL materials: give the object a `material`",
                        path.display()
                    )));
                }
                let first = materials.len() as MaterialId;
                for m in &obj.materials {
                    materials.push(crate::mtl::material(m));
                    names.push(format!("{stem}:{}", m.name));
                }
                // Faces before any `usemtl`: MTL's default, a grey diffuse surface.
                let needs_default = obj.triangle_materials.iter().any(|m| m.is_none());
                let default = if needs_default {
                    materials.push(crate::mtl::default_material());
                    names.push(format!("{stem}:(default)"));
                    materials.len() as MaterialId - 1
                } else {
                    first
                };
                let per_face: Vec<MaterialId> = obj
                    .triangle_materials
                    .iter()
                    .map(|m| m.map_or(default, |i| first + i))
                    .collect();
                // One material on every face: no per-face table (4 bytes per triangle).
                match per_face.first() {
                    Some(&m) if per_face.iter().all(|&f| f == m) => (m, Vec::new()),
                    _ => (default, per_face),
                }
            }
        };
        let mesh = TriangleMesh::new(
            obj.positions,
            obj.triangles,
            obj.normals,
            obj.triangle_normals,
            face_materials,
        )
        .map_err(|e| pv.error(format!("{}: {e}", path.display())))?;
        Ok((Shape::Mesh(std::sync::Arc::new(mesh)), default))
    }

    fn plane(&self, t: &Table<'_, '_>) -> Result<Plane> {
        let forms = [
            t.has("normal") || t.has("offset"),
            t.has("equation"),
            t.has("points"),
        ];
        match forms.iter().filter(|f| **f).count() {
            0 => {
                return Err(
                    t.error("a plane needs one of: `normal` + `offset`, `equation`, or `points`")
                );
            }
            1 => {}
            _ => {
                let second = ["equation", "points"]
                    .into_iter()
                    .find(|k| t.has(k))
                    .unwrap_or("points");
                return Err(t.get(second).map_or_else(
                    || t.error("give a plane in one form only"),
                    |v| v.error("give a plane in one form only: `normal` + `offset`, `equation`, or `points`"),
                ));
            }
        }
        if forms[0] {
            let nv = t.require("normal")?;
            let n = nv.direction()?;
            let offset = t.req("offset", |v| v.f32())?;
            Plane::from_normal_offset(n, offset).map_err(|e| nv.error(e.to_string()))
        } else if forms[1] {
            let v = t.require("equation")?;
            let [a, b, c, d] = v.floats::<4>()?;
            Plane::from_equation(a, b, c, d)
                .map_err(|e| v.error(format!("{e} ([a, b, c] of ax + by + cz + d = 0)")))
        } else {
            let v = t.require("points")?;
            let items = v.array()?;
            if items.len() != 3 {
                return Err(v.error(format!(
                    "a plane through points needs exactly 3 points, found {}",
                    items.len()
                )));
            }
            let p = [items[0].vec3()?, items[1].vec3()?, items[2].vec3()?];
            Plane::from_points(p[0], p[1], p[2]).map_err(|e| v.error(e.to_string()))
        }
    }
}
