//! What the render loop ([`crate::frames`]) shares with the page's connections: the view the
//! page chose, the scene (replaced on reload, its error kept when an edit breaks it), the
//! newest frame, and the commands that change them. Every change raises the generation and the
//! running render's cancel flag, so the loop starts over on the new view at once.

use crate::orbit::Orbit;
use crate::source::{self, Source};
use illum_render::{EffectPlan, IntegratorKind};
use illum_shading::ReflectionModel;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;
use tungstenite::Bytes;

/// The effects a page may switch off, by the name it sends, when the plan turned them on.
pub const SWITCHES: &[&str] = &[
    "reflection",
    "refraction",
    "transmitted_shadows",
    "shadows",
    "specular",
    "scatter",
    "environment",
];

/// Whether the plan turned switch `name` on.
pub fn planned(plan: &EffectPlan, name: &str) -> bool {
    match name {
        "reflection" => plan.reflection,
        "refraction" => plan.refraction,
        "transmitted_shadows" => plan.transmitted_shadows,
        "shadows" => plan.shadow_rays.iter().any(|s| *s),
        "specular" => plan.specular,
        "scatter" => plan.scatter,
        "environment" => plan.environment,
        _ => false,
    }
}

/// Switches `name` off in `plan` (only ever off: a plan may not turn on what the plan proved
/// changes no pixel).
pub fn switch_off(plan: &mut EffectPlan, name: &str) {
    match name {
        "reflection" => plan.reflection = false,
        "refraction" => plan.refraction = false,
        "transmitted_shadows" => plan.transmitted_shadows = false,
        "shadows" => plan.shadow_rays.iter_mut().for_each(|s| *s = false),
        "specular" => plan.specular = false,
        "scatter" => plan.scatter = false,
        "environment" => plan.environment = false,
        _ => {}
    }
}

/// What the page chose.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    pub orbit: Orbit,
    pub integrator: IntegratorKind,
    pub model: ReflectionModel,
    /// Effects switched off ([`SWITCHES`] names).
    pub off: Vec<String>,
}

/// One change the page asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Orbit {
        dx: f32,
        dy: f32,
    },
    Pan {
        dx: f32,
        dy: f32,
    },
    Zoom {
        steps: f32,
    },
    Integrator(IntegratorKind),
    Model(ReflectionModel),
    Effect {
        name: String,
        on: bool,
    },
    /// Back to the scene file's camera.
    Reset,
    Save,
}

/// Everything the render thread and the connections share, behind one lock.
pub struct Control {
    pub source: Arc<Source>,
    /// The orbit of the scene file's camera, for [`Command::Reset`] and to tell whether a
    /// reload moved the camera.
    pub home: Orbit,
    pub view: ViewState,
    /// Raised by every change; a render belongs to the generation it started in.
    pub generation: u64,
    pub last_move: Option<Instant>,
    /// Reloads that succeeded (0: the scene as started).
    pub scene_version: u64,
    /// The scene file's current error, if its last edit broke it (the last good scene stays).
    pub scene_error: Option<Value>,
    pub status_id: u64,
    /// Files of the scene: the one it was started with and those it names.
    pub files: Vec<PathBuf>,
}

/// The newest frame, as every connection sends it.
#[derive(Clone)]
pub struct Frame {
    pub id: u64,
    /// The figures, a JSON text (`"type": "frame"`).
    pub meta: String,
    pub png: Bytes,
    pub camera: (illum_math::Vec3A, illum_math::Vec3A, illum_math::Vec3A),
}

pub struct Shared {
    pub control: Mutex<Control>,
    pub wake: Condvar,
    /// The running still render's cancel flag (drag frames are short and never cancelled).
    pub cancel: AtomicBool,
    pub latest: Mutex<Option<Frame>>,
    pub stop: AtomicBool,
    pub scene_path: PathBuf,
    pub width: u32,
    pub height: u32,
}

/// A lock that a panicked holder cannot poison for the others (the data stay consistent:
/// every writer finishes its update before anything can panic).
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Shared {
    pub fn new(scene_path: PathBuf, src: Source, width: u32, height: u32) -> Option<Shared> {
        let cam = src.loaded.scene.camera;
        let home = Orbit::new(cam.eye, src.look_at, src.up)?;
        let settings = src.loaded.scene.settings;
        let files = source::files(&scene_path, &src.text);
        Some(Shared {
            control: Mutex::new(Control {
                view: ViewState {
                    orbit: home,
                    integrator: settings.integrator,
                    model: settings.model,
                    off: Vec::new(),
                },
                home,
                source: Arc::new(src),
                generation: 1,
                last_move: None,
                scene_version: 0,
                scene_error: None,
                status_id: 1,
                files,
            }),
            wake: Condvar::new(),
            cancel: AtomicBool::new(false),
            latest: Mutex::new(None),
            stop: AtomicBool::new(false),
            scene_path,
            width,
            height,
        })
    }

    /// Marks a change: a new generation, the running render cancelled, the loop woken.
    fn changed(&self, c: &mut Control, moved: bool) {
        c.generation += 1;
        if moved {
            c.last_move = Some(Instant::now());
        }
        self.cancel.store(true, Ordering::SeqCst);
        self.wake.notify_all();
    }

    /// Applies a page's command; "save" answers with what it wrote.
    pub fn apply(&self, cmd: Command) -> Result<Option<Value>, String> {
        let mut c = lock(&self.control);
        let half_height = c.source.loaded.scene.camera.half_height();
        let before = c.view.clone();
        match cmd {
            Command::Orbit { dx, dy } => c.view.orbit.orbit(dx, dy),
            Command::Pan { dx, dy } => c.view.orbit.pan(dx, dy, self.height, half_height),
            Command::Zoom { steps } => c.view.orbit.zoom(steps),
            Command::Integrator(k) => c.view.integrator = k,
            Command::Model(m) => c.view.model = m,
            Command::Effect { name, on } => {
                if !SWITCHES.contains(&name.as_str()) {
                    return Err(format!(
                        "unknown effect {name:?}; the switches are {}",
                        SWITCHES.join(", ")
                    ));
                }
                c.view.off.retain(|n| *n != name);
                if !on {
                    c.view.off.push(name);
                    c.view.off.sort();
                }
            }
            Command::Reset => c.view.orbit = c.home,
            Command::Save => {
                drop(c);
                return self.save().map(Some);
            }
        }
        if c.view != before {
            let moved = c.view.orbit != before.orbit;
            self.changed(&mut c, moved);
        }
        Ok(None)
    }

    /// Writes the current frame's camera into a copy of the scene and its image beside it.
    fn save(&self) -> Result<Value, String> {
        let frame = lock(&self.latest).clone().ok_or("no frame to save yet")?;
        let text = lock(&self.control).source.text.clone();
        let (eye, look_at, up) = frame.camera;
        let edited = crate::save::with_camera(&text, eye, look_at, up)
            .ok_or("the scene file has no [camera] table to write the camera into")?;
        let (toml_path, png_path) = crate::save::free_names(&self.scene_path);
        let write = |p: &std::path::Path, bytes: &[u8]| {
            illum_render::output::write_atomic(p, |w| std::io::Write::write_all(w, bytes))
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))
        };
        write(&toml_path, edited.as_bytes())?;
        write(&png_path, &frame.png)?;
        Ok(json!({
            "type": "saved",
            "scene": toml_path.display().to_string(),
            "image": png_path.display().to_string(),
        }))
    }

    /// A reloaded scene replaces the current one (the view's camera stays unless the file's
    /// camera changed); a broken one is kept as the error to show.
    pub fn reloaded(&self, result: Result<Source, illum_scene::SceneError>) {
        let mut c = lock(&self.control);
        match result {
            Ok(src) => {
                let cam = src.loaded.scene.camera;
                if let Some(home) = Orbit::new(cam.eye, src.look_at, src.up)
                    && home != c.home
                {
                    c.home = home;
                    c.view.orbit = home;
                }
                c.files = source::files(&self.scene_path, &src.text);
                c.source = Arc::new(src);
                c.scene_error = None;
                c.scene_version += 1;
                self.changed(&mut c, false);
            }
            Err(e) => {
                c.scene_error = Some(source::error_json(&e));
                self.wake.notify_all();
            }
        }
        c.status_id += 1;
    }

    /// The status message's version: it changes with the scene, its error and its files.
    pub fn status_id(&self) -> u64 {
        lock(&self.control).status_id
    }

    /// The newest frame, unless it is `seen`.
    pub fn frame_after(&self, seen: u64) -> Option<Frame> {
        let f = lock(&self.latest);
        f.as_ref().filter(|f| f.id != seen).cloned()
    }

    /// The status message: the scene, its error if any, its files.
    pub fn status(&self, clients: usize) -> (u64, String) {
        let c = lock(&self.control);
        let dir = self.scene_path.parent().unwrap_or(std::path::Path::new(""));
        let files: Vec<String> = c
            .files
            .iter()
            .map(|f| f.strip_prefix(dir).unwrap_or(f).display().to_string())
            .collect();
        let v = json!({
            "type": "status",
            "scene": self.scene_path.display().to_string(),
            "scene_version": c.scene_version,
            "scene_error": c.scene_error,
            "files": files,
            "clients": clients,
        });
        (c.status_id, v.to_string())
    }
}
