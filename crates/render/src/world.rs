//! What a render needs: the world (geometry, materials, lights, background), and a loaded
//! scene's world with its camera and settings.

use crate::camera::Camera;
use crate::settings::RenderSettings;
use illum_geometry::{Accel, PlanarMap, Primitive};
use illum_math::Rgb;
use illum_shading::{ImageTexture, Light, Material};
use std::sync::Arc;

/// The images materials name and how objects without their own coordinates map them.
#[derive(Clone, Debug, Default)]
pub struct Textures {
    /// Indexed by [`illum_shading::TextureId`]; each file loaded once, shared by every material
    /// that names it.
    pub images: Vec<Arc<ImageTexture>>,
    /// Per primitive (input order) its planar mapping; a primitive beyond the end has the
    /// default one.
    pub planar: Vec<PlanarMap>,
}

impl Textures {
    /// Bytes the images hold (their mip pyramids).
    pub fn heap_bytes(&self) -> usize {
        self.images.iter().map(|t| t.heap_bytes()).sum()
    }
}

/// The scene content, independent of how it is rendered.
#[derive(Clone, Debug)]
pub struct World {
    pub accel: Accel,
    /// The primitives `accel` was built from (input order): the effect plan reads their shapes
    /// to prove which lights can reach which surfaces.
    pub primitives: Vec<Primitive>,
    /// Indexed by [`illum_geometry::MaterialId`].
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Radiance of rays that hit nothing.
    pub background: Rgb,
    pub textures: Textures,
}

impl World {
    /// Builds the accelerator over `primitives` and keeps them for the effect plan.
    pub fn new(
        primitives: Vec<Primitive>,
        materials: Vec<Material>,
        lights: Vec<Light>,
        background: Rgb,
    ) -> World {
        World {
            accel: Accel::build(&primitives),
            primitives,
            materials,
            lights,
            background,
            textures: Textures::default(),
        }
    }
}

/// A loaded scene: world, camera and the settings the file asked for.
#[derive(Clone, Debug)]
pub struct Scene {
    pub world: World,
    pub camera: Camera,
    pub settings: RenderSettings,
}
