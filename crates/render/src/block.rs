//! Blocks of pixel centres traced as packets: a tile's one-sample-per-pixel pinhole render
//! (local or Whitted, over a CWBVH) in blocks of 4 × 2 pixels ([`packet_tile`]), each block's
//! camera rays one packet, then each light's shadow rays of its hits one packet
//! ([`pinhole_centres`]). Every pixel and count is what `pixel::fixed_pixel` gives it alone.

use crate::camera::Camera;
use crate::differential::RayDifferential;
use crate::film::PixelWindow;
use crate::integrator::{MAX_PACKET_LIGHTS, ShadowRays, Shadows, Tracer};
use crate::pixel::sample_differential;
use crate::stats::RenderStats;
use crate::stream::SampleStream;
use illum_math::Rgb;
use std::sync::atomic::{AtomicBool, Ordering};

/// [`render_tile`] for one sample at each pixel centre through a pinhole, local or Whitted:
/// the tile in blocks of 4 × 2 pixels, each block's camera rays traced as one packet
/// ([`pinhole_centres`]; the same pixels as [`fixed_pixel`]'s).
pub(crate) fn packet_tile(
    tracer: &Tracer<'_>,
    camera: &Camera,
    (tile, rows): (PixelWindow, &mut [&mut [Rgb]]),
    cancel: Option<&AtomicBool>,
    mut stats: RenderStats,
) -> Option<RenderStats> {
    const W: u32 = 4;
    const H: u32 = 2;
    let mut shadow_rays = ShadowRays::new();
    for y0 in (tile.y0..tile.y1).step_by(H as usize) {
        let y1 = (y0 + H).min(tile.y1);
        let j0 = (y0 - tile.y0) as usize;
        for x0 in (tile.x0..tile.x1).step_by(W as usize) {
            // One relaxed load per block, nothing next to the samples.
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                // A cancelled tile stays black, as if never started.
                for row in &mut rows[..(y1 - tile.y0) as usize] {
                    row.fill(Rgb::ZERO);
                }
                return None;
            }
            let x1 = (x0 + W).min(tile.x1);
            let mut pixels = [(0, 0); (H * W) as usize];
            let mut n = 0;
            for y in y0..y1 {
                for x in x0..x1 {
                    pixels[n] = (x, y);
                    n += 1;
                }
            }
            let mut out = [Rgb::ZERO; (H * W) as usize];
            let at = (&pixels[..n], &mut out[..n]);
            pinhole_centres(tracer, camera, at, &mut shadow_rays, &mut stats);
            for (&(x, y), v) in pixels[..n].iter().zip(out) {
                rows[j0 + (y - y0) as usize][(x - tile.x0) as usize] = v;
            }
        }
    }
    Some(stats)
}

/// The pixel centres `pixels` (at most `Accel::PACKET`), one sample each through a pinhole
/// under the local or Whitted integrator: what [`fixed_pixel`] gives them with one sample, bit
/// for bit, with their camera rays traced as one packet (`Accel::closest_hits`).
pub(crate) fn pinhole_centres(
    tracer: &Tracer<'_>,
    camera: &Camera,
    (pixels, out): (&[(u32, u32)], &mut [Rgb]),
    shadow_rays: &mut ShadowRays,
    stats: &mut RenderStats,
) {
    const N: usize = illum_geometry::Accel::PACKET;
    debug_assert!(camera.lens().is_none() && pixels.len() <= N && out.len() == pixels.len());
    let s = tracer.settings;
    let mut rays = [None; N];
    for (r, &(x, y)) in rays.iter_mut().zip(pixels) {
        stats.samples += 1;
        *r = camera.ray(x as f32 + 0.5, y as f32 + 0.5, s.width, s.height);
        match r {
            Some(_) => stats.rays.camera += 1,
            None => stats.nonfinite_samples += 1,
        }
    }
    out.fill(Rgb::ZERO);
    let Some(first) = rays.iter().flatten().next().copied() else {
        return;
    };
    // The traced rays packed to the front, each with its pixel's place.
    let mut traced = [first; N];
    let mut place = [0; N];
    let mut n = 0;
    for (k, r) in rays.iter().enumerate() {
        if let Some(r) = r {
            (traced[n], place[n]) = (*r, k);
            n += 1;
        }
    }
    let mut hits = [None; N];
    tracer
        .world
        .accel
        .closest_hits(&traced[..n], f32::INFINITY, &mut hits[..n]);
    // `sample`'s differential spacing, whatever the plan did to the sample count.
    let spacing = 1.0 / (s.spp.max(1) as f32).sqrt();
    let diffs: [Option<RayDifferential>; N] = std::array::from_fn(|j| {
        // Only a hit reads its differential (a miss returns the background or an emitter).
        if j >= n || tracer.world.textures.images.is_empty() || hits[j].is_none() {
            return None;
        }
        let (x, y) = pixels[place[j]];
        let centre = (x as f32 + 0.5, y as f32 + 0.5);
        sample_differential(camera, centre, (s.width, s.height), spacing, None)
    });
    // The hits' shadow rays, noted by the local model itself, then traced a light at a time as
    // packets (neighbouring points toward one light: one octant, mostly one path).
    shadow_rays.noted = [0; MAX_PACKET_LIGHTS];
    let mut blocked = [0u32; MAX_PACKET_LIGHTS];
    let mut shaded = [Rgb::ZERO; N];
    let packets = tracer.packet_shadows();
    if packets {
        for (j, (ray, hit)) in traced[..n].iter().zip(&hits).enumerate() {
            if let Some(hit) = hit {
                let at = (ray, diffs[j].as_ref());
                shaded[j] = tracer.record_shadows(at, hit, shadow_rays, j, stats);
            }
        }
        let lights = tracer.world.lights.len();
        let noted = shadow_rays.segments.iter().zip(&shadow_rays.noted);
        for (b, (rays, &mask)) in blocked.iter_mut().zip(noted).take(lights) {
            *b = tracer.world.accel.occluded_where(rays, mask);
        }
    }
    for (j, ((ray, hit), &k)) in traced[..n].iter().zip(&hits).zip(&place).enumerate() {
        let (x, y) = pixels[k];
        // What `sample` does after its ray, for the pinhole's sample 0. Only area lights read
        // the stream, and with packet shadows there are none: no hash to compute then.
        let mut stream = if packets {
            SampleStream::of_pixel(0, 0, 0)
        } else {
            SampleStream::of_pixel(SampleStream::pixel_hash(x, y), 0, s.seed)
        };
        let noted = shadow_rays
            .noted
            .iter()
            .filter(|n| *n >> j & 1 == 1)
            .count() as u32;
        let mut shadows = if !packets {
            Shadows::Trace
        } else if blocked.iter().all(|b| b >> j & 1 == 0) {
            Shadows::Shaded {
                color: shaded[j],
                rays: noted,
            }
        } else {
            Shadows::Known {
                rays: shadow_rays,
                blocked: &blocked,
                k: j,
            }
        };
        let mut deepest = 0;
        let value = tracer.radiance_at_hit(
            (ray, diffs[j].as_ref()),
            *hit,
            &mut shadows,
            0,
            Rgb::ONE,
            &mut stream,
            stats,
            &mut deepest,
        );
        stats.record_tree_depth(deepest);
        out[k] = if value.is_finite() {
            value
        } else {
            stats.nonfinite_samples += 1;
            Rgb::ZERO
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;
    use crate::pixel::fixed_pixel;
    use crate::settings::IntegratorKind;
    use illum_math::Vec3A;

    /// A scene that gets the CWBVH: a floor plane, spheres and loose triangles (one a
    /// mirror), two point lights and a directional one, all casting shadows.
    fn tree_world() -> crate::World {
        use illum_geometry::{Accel, Plane, Primitive, Shape, Sphere, Triangle};
        use illum_shading::{Light, LightKind, Material};
        let mut prims = vec![Primitive {
            shape: Shape::Plane(Plane::from_equation(0.0, 1.0, 0.0, 0.0).unwrap()),
            material: 0,
        }];
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1du64);
        let mut next = move || rng.unit_f32();
        for k in 0..30 {
            let c = Vec3A::new(next() * 8.0 - 4.0, next() * 2.0, next() * 8.0 - 4.0);
            prims.push(Primitive {
                shape: Shape::Sphere(Sphere::new(c, 0.2 + next() * 0.6).unwrap()),
                material: 1 + k % 2,
            });
            let e = |n: &mut dyn FnMut() -> f32| Vec3A::new(n() - 0.5, n(), n() - 0.5) * 2.0;
            let (a, b) = (e(&mut next), e(&mut next));
            if let Some(t) = Triangle::new(c, c + a, c + b) {
                prims.push(Primitive {
                    shape: Shape::Triangle(t),
                    material: 1,
                });
            }
        }
        let light = |kind, diffuse| Light {
            kind,
            ambient: Rgb::splat(0.05),
            diffuse,
            specular: Rgb::ONE,
            attenuation: [1.0, 0.05, 0.01],
            cast_shadows: true,
        };
        let mut mirror = Material::local(Rgb::splat(0.1), Rgb::splat(0.2), Rgb::ONE, 40.0);
        mirror.reflect = Rgb::splat(0.6);
        crate::World {
            accel: Accel::build(&prims),
            primitives: prims,
            materials: vec![
                Material::local(Rgb::splat(0.2), Rgb::splat(0.7), Rgb::splat(0.3), 8.0),
                Material::local(
                    Rgb::splat(0.1),
                    Rgb::new(0.8, 0.4, 0.2),
                    Rgb::splat(0.5),
                    60.0,
                ),
                mirror,
            ],
            lights: vec![
                light(
                    LightKind::Point {
                        position: Vec3A::new(3.0, 6.0, 2.0),
                    },
                    Rgb::ONE,
                ),
                light(
                    LightKind::Point {
                        position: Vec3A::new(-4.0, 3.0, -1.0),
                    },
                    Rgb::splat(0.5),
                ),
                light(
                    LightKind::Directional {
                        direction: Vec3A::new(0.3, -1.0, 0.2).normalize(),
                    },
                    Rgb::splat(0.3),
                ),
            ],
            background: Rgb::new(0.1, 0.1, 0.2),
            textures: Default::default(),
        }
    }

    /// A block of pixel centres traced as packets (camera rays, then shadow rays) gives every
    /// pixel and every count that [`fixed_pixel`] gives it alone, under both integrators.
    #[test]
    fn packet_blocks_equal_single_pixels() {
        use crate::plan::EffectPlan;
        use crate::settings::RenderSettings;
        let world = tree_world();
        let camera = Camera::new(
            Vec3A::new(0.0, 4.0, 9.0),
            Vec3A::new(0.0, 0.5, 0.0),
            Vec3A::Y,
            Projection::Perspective { fov_y_deg: 60.0 },
        )
        .unwrap();
        for integrator in [IntegratorKind::Local, IntegratorKind::Whitted] {
            let s = RenderSettings {
                width: 64,
                height: 48,
                integrator,
                spp: 1,
                ..Default::default()
            };
            let plan = EffectPlan::new(&world, &camera, &s);
            let tracer = Tracer {
                world: &world,
                settings: &s,
                plan: &plan,
            };
            assert!(
                tracer.packet_shadows(),
                "the block's shadow rays go as packets"
            );
            let (mut packed, mut single) = (RenderStats::with_depth(5), RenderStats::with_depth(5));
            // One set of shadow rays for every block, as a tile keeps it: a block reads only
            // what it noted itself.
            let mut shadow_rays = ShadowRays::new();
            for y0 in (0..48).step_by(2) {
                for x0 in (0..64).step_by(4) {
                    let pixels: Vec<(u32, u32)> =
                        (0..8).map(|k| (x0 + k % 4, y0 + k / 4)).collect();
                    let mut out = [Rgb::ZERO; 8];
                    let at = (&pixels[..], &mut out[..]);
                    pinhole_centres(&tracer, &camera, at, &mut shadow_rays, &mut packed);
                    for (&(x, y), got) in pixels.iter().zip(out) {
                        let want = fixed_pixel(&tracer, &camera, (x, y), 1, 0..1, &mut single);
                        assert_eq!(
                            got.to_array().map(f32::to_bits),
                            want.to_array().map(f32::to_bits),
                            "{integrator:?} pixel ({x},{y})"
                        );
                    }
                }
            }
            assert_eq!(packed.rays, single.rays, "{integrator:?}");
            assert_eq!(packed.samples, single.samples);
            assert_eq!(packed.depth_histogram, single.depth_histogram);
            assert!(packed.rays.shadow > 1000, "{:?}", packed.rays);
            if integrator == IntegratorKind::Whitted {
                assert!(packed.rays.reflection > 100, "{:?}", packed.rays);
            }
        }
    }
}
