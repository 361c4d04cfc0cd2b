//! A material at a hit with its textures applied: the checker at the hit point, images at the
//! hit's texture coordinates ([`illum_geometry::uv`]) over the footprint of the ray's
//! differential ([`crate::differential`]). The one place the integrators read textures.

use crate::differential::RayDifferential;
use crate::world::World;
use illum_geometry::{SurfaceHit, texture_uv};
use illum_math::Rgb;
use illum_shading::{Filter, Material, Texture};

/// A material at a hit: its `ka` and `kd` with their textures applied, and the material
/// everything else is read from (`ks` included).
#[derive(Clone, Copy)]
pub(crate) struct AtHit<'m> {
    pub(crate) material: &'m Material,
    pub(crate) ambient: Rgb,
    pub(crate) diffuse: Rgb,
}

/// `m` at `hit`: without textures, or with the checker on `ka` and `kd` alone (the scene's
/// `checker` key), `m` itself with the two coefficients scaled, no copy of the material; else
/// the copy with `ka`, `kd`, `ks` multiplied by their textures ([`textured`]), kept in
/// `scratch`.
#[inline]
pub(crate) fn material_at<'m>(
    world: &World,
    hit: &SurfaceHit,
    m: &'m Material,
    diff: Option<&RayDifferential>,
    scratch: &'m mut Option<Material>,
) -> AtHit<'m> {
    let t = &m.textures;
    let (ambient, diffuse) = if t.is_empty() {
        (m.ambient, m.diffuse)
    } else if let (Some(Texture::Checker(c)), None) = (&t.diffuse, &t.specular)
        && t.ambient == t.diffuse
    {
        // One factor for both (`procedural_at` computes the same value per coefficient).
        let f = c.factor(hit.point);
        (m.ambient * f, m.diffuse * f)
    } else {
        let out = scratch.insert(textured(world, hit, m, diff));
        return AtHit {
            material: out,
            ambient: out.ambient,
            diffuse: out.diffuse,
        };
    };
    AtHit {
        material: m,
        ambient,
        diffuse,
    }
}

/// `m` with `ka`, `kd`, `ks` multiplied by their textures at `hit`: out of line, so that
/// [`material_at`]'s checker and untextured paths inline into the integrators.
#[inline(never)]
fn textured(
    world: &World,
    hit: &SurfaceHit,
    m: &Material,
    diff: Option<&RayDifferential>,
) -> Material {
    if let Some(procedural) = m.procedural_at(hit.point) {
        return procedural;
    }
    let t = m.textures;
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
    out
}
