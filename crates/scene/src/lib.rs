//! illum-scene: from files to a [`illum_render::Scene`].
//!
//! Owns the TOML scene format ([`load`]), the typed span-aware document reader behind it
//! ([`doc`]), scene errors that name the file, line, column and key ([`error`]), OBJ/MTL
//! meshes validated into triangles ([`obj`]) and the resource limits checked before any work
//! starts ([`limits`]). Nothing is
//! rendered here; nothing downstream parses text.
#![forbid(unsafe_code)]

pub mod doc;
pub mod error;
pub mod limits;
pub mod load;
pub mod mtl;
pub mod obj;
pub mod objects;

pub use error::SceneError;
pub use limits::Limits;
pub use load::{LoadedScene, load_file, load_file_with, load_str, load_str_with};
pub use obj::{ObjMaterial, ObjMesh, load_obj, load_obj_with, parse_obj_str};
