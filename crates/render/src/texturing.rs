//! A material at a hit with its textures applied: the checker at the hit point, images at the
//! hit's texture coordinates ([`illum_geometry::uv`]) over the footprint of the ray's
//! differential ([`crate::differential`]). The one place the integrators read textures.

use crate::differential::RayDifferential;
use crate::world::World;
use illum_geometry::{SurfaceHit, texture_uv};
use illum_math::Rgb;
use illum_shading::{Filter, Material, Texture};

/// `m` with `ka`, `kd`, `ks` multiplied by their textures at `hit`; `None` when `m` has no
/// texture (use it as it is: no copy on the untextured path).
#[inline]
pub(crate) fn material_at(
    world: &World,
    hit: &SurfaceHit,
    m: &Material,
    diff: Option<&RayDifferential>,
) -> Option<Material> {
    let t = m.textures;
    if t.is_empty() {
        return None;
    }
    // The scene's `checker` key (the checker on ka and kd, nothing on ks): one factor for
    // both, where `procedural_at` computes it per coefficient (the same value).
    if let (Some(Texture::Checker(c)), None) = (t.diffuse, t.specular)
        && t.ambient == t.diffuse
    {
        let f = c.factor(hit.point);
        let mut out = *m;
        out.ambient *= f;
        out.diffuse *= f;
        return Some(out);
    }
    if let Some(procedural) = m.procedural_at(hit.point) {
        return Some(procedural);
    }
    let mut out = *m;
    let map = world
        .textures
        .planar
        .get(hit.prim as usize)
        .copied()
        .unwrap_or_default();
    // A world built without its primitives cannot say where on the shape the hit is: its
    // images read as 1 (the coefficients as written).
    let images = &world.textures.images;
    let mipmapped = |tex: Option<Texture>| match tex {
        Some(Texture::Image { id, .. }) => images
            .get(id as usize)
            .is_some_and(|i| i.filter == Filter::Mipmap),
        _ => false,
    };
    // Only a mip-mapped lookup reads the footprint.
    let diff =
        diff.filter(|_| mipmapped(t.ambient) || mipmapped(t.diffuse) || mipmapped(t.specular));
    let footprint = world.primitives.get(hit.prim as usize).map(|p| {
        let offsets = diff.and_then(|d| d.footprint(hit.point, hit.geom_normal));
        texture_uv(&p.shape, hit, &map, offsets)
    });
    let factor = |tex: Option<Texture>| match tex {
        None => Rgb::ONE,
        Some(Texture::Checker(c)) => c.factor(hit.point),
        Some(Texture::Image { id, .. }) => {
            match (&footprint, world.textures.images.get(id as usize)) {
                (Some(f), Some(image)) => image.lookup(f.uv, f.duv),
                _ => Rgb::ONE,
            }
        }
    };
    let kd = factor(t.diffuse);
    // One lookup when ka and kd name the same texture (MTL exporters often write both).
    out.ambient *= if t.ambient == t.diffuse {
        kd
    } else {
        factor(t.ambient)
    };
    out.diffuse *= kd;
    out.specular *= factor(t.specular);
    Some(out)
}
