//! illum-scene: from files to a [`illum_render::Scene`].
//!
//! Owns the TOML scene format ([`load`], one module per table: [`settings`], [`camera`],
//! [`light`], [`material`], [`object`] with one file per kind), the typed span-aware TOML
//! reader behind it ([`toml_reader`]), scene errors that name the file, line, column and key
//! ([`error`]), OBJ meshes validated into triangles ([`obj`]) with their MTL materials
//! ([`mtl`]) and their image textures ([`texture`]), PLY meshes ([`ply`]), and the resource
//! limits checked before any work starts ([`limits`]). Nothing is rendered here; nothing
//! downstream parses text.
#![forbid(unsafe_code)]

pub mod camera;
pub mod error;
pub mod light;
pub mod limits;
pub mod load;
pub mod material;
pub mod mtl;
pub mod obj;
pub mod object;
pub mod ply;
pub mod settings;
pub mod texture;
pub mod toml_reader;
mod wavefront_text;

pub use error::SceneError;
pub use limits::Limits;
pub use load::{LoadedScene, load_file, load_file_with, load_str, load_str_with};
pub use mtl::ObjMaterial;
pub use obj::{MtlUse, ObjMesh, load_obj, load_obj_with, parse_obj};
pub use ply::{PlyMesh, load_ply, parse_ply};
