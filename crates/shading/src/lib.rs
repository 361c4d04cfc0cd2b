//! illum-shading: how a lit point looks.
//!
//! Owns materials ([`Material`], with its textures: the checker and mip-mapped images
//! ([`texture`])), lights ([`Light`]: point and directional, with the lecture's distance
//! attenuation `1/(a + b·d + c·d²)`; sphere and quad area lights, [`area`]), the local
//! reflection models behind one interface ([`ReflectionModel`]: Phong and Blinn-Phong, exactly as
//! the textbook writes them) and the dielectric Fresnel equations ([`fresnel`]). Everything here
//! is a pure function of vectors and coefficients: visibility (shadow rays) is the integrator's
//! business, one crate up.
#![forbid(unsafe_code)]

pub mod area;
pub mod brdf;
pub mod delta;
pub mod fresnel;
pub mod light;
pub mod material;
pub mod model;
pub mod texture;
pub mod warp;

pub use area::{AreaLight, AreaSample, AreaShape, EmitterHit};
pub use brdf::{Lobes, Scatter};
pub use delta::Delta;
pub use light::{Incidence, Light, LightKind};
pub use material::{Brdf, Material};
pub use model::ReflectionModel;
pub use texture::{Checker, Filter, ImageTexture, MaterialTextures, Texture, TextureId, Wrap};
