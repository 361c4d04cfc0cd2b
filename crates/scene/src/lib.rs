//! illum-scene: from files to a [`illum_render::Scene`].
//!
//! Owns the TOML scene format ([`load`]), the typed span-aware document reader behind it
//! ([`doc`]) and scene errors that name the file, line, column and key ([`error`]). Nothing is
//! rendered here; nothing downstream parses text.
#![forbid(unsafe_code)]

pub mod doc;
pub mod error;
pub mod load;
pub mod objects;

pub use error::SceneError;
pub use load::{LoadedScene, load_file, load_str};
