//! Scene text for the integration tests: the TOML preamble most tests share ([render] size,
//! camera, lights, Phong materials, spheres, planes, triangles) from a few calls. Each call
//! starts a table but `key` and `line`, which add keys to the table last started; `table` adds a
//! raw table of the test's own.
//! Numbers are written as Rust's `{:?}` writes them (`1.0`, `[0.0, 1.0, 5.0]`), so tests that
//! replace a key's text or locate an error's line find the text they expect.

use std::fmt::Display;

type V = [f64; 3];

/// A scene being written: its tables in the order given, one blank line between tables.
#[derive(Clone, Debug)]
pub struct SceneText {
    tables: Vec<String>,
}

impl SceneText {
    /// A scene whose `[render]` table sets `width` and `height`.
    pub fn new(width: u32, height: u32) -> Self {
        SceneText {
            tables: vec![format!("[render]\nwidth = {width}\nheight = {height}\n")],
        }
    }

    /// A raw `key = value` line (or several) in the table last started.
    pub fn line(mut self, line: impl Display) -> Self {
        let last = self.tables.last_mut().expect("a [render] table");
        last.push_str(&format!("{line}\n"));
        self
    }

    /// `name = value` in the table last started, the value written as `{:?}` writes it (a
    /// string in quotes, `[f64; 3]` as a TOML array).
    pub fn key(self, name: &str, value: impl std::fmt::Debug) -> Self {
        self.line(format!("{name} = {value:?}"))
    }

    /// A raw table (or several), written as given.
    pub fn table(mut self, text: impl Display) -> Self {
        let mut text = text.to_string();
        if !text.ends_with('\n') {
            text.push('\n');
        }
        self.tables.push(text);
        self
    }

    /// A pinhole `[camera]` at `eye` looking at `look_at`.
    pub fn camera(self, eye: V, look_at: V) -> Self {
        self.table(format!("[camera]\neye = {eye:?}\nlook_at = {look_at:?}"))
    }

    /// An orthographic `[camera]` at `eye` looking at `look_at`, `view_height` world units tall.
    pub fn orthographic_camera(self, eye: V, look_at: V, view_height: f64) -> Self {
        self.table(format!(
            "[camera]\nkind = \"orthographic\"\neye = {eye:?}\nlook_at = {look_at:?}\n\
             view_height = {view_height:?}"
        ))
    }

    /// A point `[[light]]` at `position`.
    pub fn point_light(self, position: V) -> Self {
        self.table(format!(
            "[[light]]\nkind = \"point\"\nposition = {position:?}"
        ))
    }

    /// A directional `[[light]]` travelling along `direction`.
    pub fn directional_light(self, direction: V) -> Self {
        self.table(format!(
            "[[light]]\nkind = \"directional\"\ndirection = {direction:?}"
        ))
    }

    /// A Phong `[materials.NAME]` table.
    pub fn phong(self, name: &str, ambient: V, diffuse: V, specular: V, shininess: f64) -> Self {
        self.table(format!(
            "[materials.{name}]\nambient = {ambient:?}\ndiffuse = {diffuse:?}\n\
             specular = {specular:?}\nshininess = {shininess:?}"
        ))
    }

    /// A sphere `[[object]]`.
    pub fn sphere(self, center: V, radius: f64, material: &str) -> Self {
        self.table(format!(
            "[[object]]\nkind = \"sphere\"\ncenter = {center:?}\nradius = {radius:?}\n\
             material = \"{material}\""
        ))
    }

    /// A triangle `[[object]]`.
    pub fn triangle(self, vertices: [V; 3], material: &str) -> Self {
        self.table(format!(
            "[[object]]\nkind = \"triangle\"\nvertices = {vertices:?}\nmaterial = \"{material}\""
        ))
    }

    /// A plane `[[object]]` in its normal-and-offset form.
    pub fn plane(self, normal: V, offset: f64, material: &str) -> Self {
        self.table(format!(
            "[[object]]\nkind = \"plane\"\nnormal = {normal:?}\noffset = {offset:?}\n\
             material = \"{material}\""
        ))
    }

    /// The scene's TOML text.
    pub fn text(&self) -> String {
        self.tables.join("\n")
    }
}

/// The scene most error and flag tests start from: a 16×12 frame, a unit sphere at the origin
/// under a point light, material `m`.
pub fn sphere_scene() -> SceneText {
    SceneText::new(16, 12)
        .camera([0.0, 1.0, 5.0], [0.0; 3])
        .point_light([1.0, 4.0, 2.0])
        .phong("m", [0.1; 3], [0.5; 3], [0.5; 3], 10.0)
        .sphere([0.0; 3], 1.0, "m")
}

/// The mesh tests' scene: a 48×36 Whitted frame looking from `eye` at `target`, the material
/// `grey`, and one `[[object]]` with the keys `object`.
pub fn grey_object_scene(eye: V, target: V, object: &str) -> String {
    SceneText::new(48, 36)
        .key("integrator", "whitted")
        .camera(eye, target)
        .key("fov_y", 45.0)
        .point_light([2.0, 5.0, 4.0])
        .key("ambient", [0.1; 3])
        .phong("grey", [0.3; 3], [0.6; 3], [0.4; 3], 20.0)
        .table(format!("[[object]]\n{object}"))
        .text()
}
