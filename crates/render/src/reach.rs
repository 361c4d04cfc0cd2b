//! What a world can use, proved before rendering: the materials some primitive carries
//! ([`used_materials`]) and whether a light's direct term can reach a surface a ray can get to
//! ([`light_reach`]). The effect plan rests on these proofs.

use crate::camera::{Camera, Projection};
use crate::settings::RenderSettings;
use crate::world::World;
use illum_geometry::{Primitive, Shape};
use illum_math::{Rgb, Vec3A};
use illum_shading::{AreaShape, Light, LightKind, MaterialTextures};

/// `used[m]`: some primitive of the accelerator carries material `m` — the answer of
/// `Accel::used_materials`, computed from the world's input primitives when it has them
/// (`World::new`): planes, spheres and triangles always count (a dropped duplicate keeps its
/// material), a parametric surface when one of its grid triangles has area, a mesh through
/// `TriangleMesh::mark_used_materials`. The accelerator's own answer walks every expanded
/// primitive (80 B each), milliseconds on a 1M-triangle mesh, serial before the render starts
/// (docs/performance.md, "Mesh rendering").
pub(crate) fn used_materials(world: &World) -> Vec<bool> {
    let n = world.materials.len();
    if world.primitives.len() != world.accel.len() {
        return world.accel.used_materials(n);
    }
    let mut used = vec![false; n];
    for p in &world.primitives {
        let present = match &p.shape {
            Shape::Plane(_) | Shape::Sphere(_) | Shape::Triangle(_) => true,
            Shape::Parametric(s) => {
                used.get(p.material as usize) == Some(&false)
                    && (0..s.triangle_slots()).any(|k| s.cell_triangle(k).is_some())
            }
            Shape::Mesh(m) => {
                m.mark_used_materials(p.material, &mut used);
                false
            }
        };
        if present && let Some(u) = used.get_mut(p.material as usize) {
            *u = true;
        }
    }
    used
}

/// Whether light can bounce between surfaces that scatter it diffusely or glossily (`kd` or
/// `ks` > 0): two such primitives, or one that can see itself (a mesh or a parametric surface:
/// not convex). Without it the path tracer's indirect light is the environment's alone, and
/// Whitted's converged image is as good a reference as any; with it only the path tracer is
/// ground truth (`illum study` then defaults to `--reference path`).
pub fn diffuse_interreflection(world: &World) -> bool {
    let used = used_materials(world);
    let scatters = |i: usize| {
        used.get(i) == Some(&true)
            && world
                .materials
                .get(i)
                .is_some_and(|m| m.diffuse != Rgb::ZERO || m.specular != Rgb::ZERO)
    };
    let mut scattering = 0;
    for p in &world.primitives {
        let this = match &p.shape {
            Shape::Plane(_) | Shape::Sphere(_) | Shape::Triangle(_) => {
                scatters(p.material as usize)
            }
            // Not convex, and a mesh's faces may carry materials of their own.
            Shape::Parametric(_) | Shape::Mesh(_) => {
                if (0..world.materials.len()).any(scatters) {
                    return true;
                }
                false
            }
        };
        scattering += usize::from(this);
        if scattering >= 2 {
            return true;
        }
    }
    false
}

/// Relative margin of the geometric tests below: a point light must sit this far inside its
/// enclosing sphere (and every camera ray origin this far outside), so that rounding in the
/// shading of a hit can never make the test's answer wrong.
const ENCLOSURE_MARGIN: f32 = 1e-3;

/// `Ok` when `light`'s direct (diffuse + specular) term can be non-zero at some surface point a
/// camera or secondary ray can reach; `Err(reason)` with a proof otherwise. The rules, each exact:
///
/// 1. The light has `Ld = Ls = 0`, or every material in use has `kd·Ld = 0` and `ks·Ls = 0`
///    channel by channel (texture factors included): the direct term is exactly 0 everywhere.
/// 2. The scene has no surfaces.
/// 3. A directional light with `l·n = 0` for every surface (only planes and triangles, all
///    parallel to the light; a one-sided surface also counts when `l·n ≤ 0`, its lit side faces
///    away): the model gives `max(l·n, 0) = 0` and no highlight, with the same bits the shader
///    computes (plane and triangle normals are constant).
/// 4. A point light that casts shadows, strictly inside an opaque sphere (`transmit = 0`) whose
///    outside holds every camera ray origin: a ray from outside stops at (or reflects off) the outer surface and
///    never gets in; on that surface `l·n < 0` (the light is behind it), and every other point
///    outside is shadowed by the sphere itself. So the light lights nothing any ray can reach.
///
/// 5., 6. Area lights: see [`area_reach`].
///
/// Anything else counts as reachable (the rule never turns off light that could matter).
pub fn light_reach(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    light: &Light,
) -> Result<(), String> {
    light_reach_with(world, camera, settings, light, &used_materials(world))
}

/// [`light_reach`] with the materials in use (`used_materials(world)`) already known.
pub(crate) fn light_reach_with(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    light: &Light,
    used: &[bool],
) -> Result<(), String> {
    if light.diffuse == Rgb::ZERO && light.specular == Rgb::ZERO {
        return Err("the light has no diffuse or specular intensity (Ld = Ls = 0)".into());
    }
    if world.accel.is_empty() {
        return Err("the scene has no surfaces".into());
    }
    let responds = world.materials.iter().zip(used).any(|(m, &u)| {
        let kd = MaterialTextures::bound(m.diffuse, m.textures.diffuse);
        let ks = MaterialTextures::bound(m.specular, m.textures.specular);
        u && (kd * light.diffuse != Rgb::ZERO || ks * light.specular != Rgb::ZERO)
    });
    if !responds {
        return Err(
            "kd·Ld = 0 and ks·Ls = 0 in every channel for every material in use: no surface responds to this light"
                .into(),
        );
    }
    if world.primitives.len() != world.accel.len() {
        // The shapes are not known (a world built without `World::new`): no geometric proof.
        return Ok(());
    }
    match light.kind {
        LightKind::Directional { direction } => {
            let l = -direction;
            let lit = |p: &Primitive, n: Vec3A| {
                let two_sided = world
                    .materials
                    .get(p.material as usize)
                    .is_none_or(|m| m.two_sided);
                let ln = l.dot(n);
                if two_sided { ln != 0.0 } else { ln > 0.0 }
            };
            let any_lit = world.primitives.iter().any(|p| match &p.shape {
                // Curved surfaces and meshes face every direction somewhere: conservatively lit.
                Shape::Sphere(_) | Shape::Parametric(_) | Shape::Mesh(_) => true,
                Shape::Plane(plane) => lit(p, plane.normal),
                Shape::Triangle(t) => lit(p, t.geometric_normal()),
            });
            if !any_lit {
                return Err(
                    "the directional light travels parallel to every surface (or hits only the unlit side of one-sided ones): l·n = 0 everywhere"
                        .into(),
                );
            }
        }
        LightKind::Area(a) => area_reach(world, camera, settings, light, &a.shape)?,
        LightKind::Point { position } => {
            if let Some(k) = light
                .cast_shadows
                .then(|| enclosing_sphere(world, camera, settings, position, 0.0))
                .flatten()
            {
                return Err(format!(
                    "the point light is enclosed by opaque sphere #{k} and the camera is outside it"
                ));
            }
        }
    }
    Ok(())
}

/// The area-light rules of [`light_reach`]: (5) a quad light whose front half-space holds no
/// surface (every primitive bounded and strictly behind its plane, by a margin: a point there
/// has `cos θ_light ≤ 0` for every point of the light, which then gives it nothing); (6) a sphere
/// light that casts shadows, wholly inside an opaque sphere with every camera ray origin outside
/// it (rule 4 for every point of the light).
fn area_reach(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    light: &Light,
    shape: &AreaShape,
) -> Result<(), String> {
    match *shape {
        AreaShape::Quad { corner, normal, .. } => {
            let behind = world.primitives.iter().all(|p| {
                let Some((lo, hi)) = p.shape.bounds() else {
                    return false;
                };
                let margin = ENCLOSURE_MARGIN * (hi - lo + corner.abs()).max_element();
                // The box corner farthest along the normal.
                let far = Vec3A::select(normal.cmpge(Vec3A::ZERO), hi, lo);
                (far - corner).dot(normal) < -margin
            });
            if behind {
                return Err(
                    "every surface lies behind the quad light's emitting side: it lights nothing"
                        .into(),
                );
            }
        }
        AreaShape::Sphere { center, radius } => {
            if let Some(k) = light
                .cast_shadows
                .then(|| enclosing_sphere(world, camera, settings, center, radius))
                .flatten()
            {
                return Err(format!(
                    "the sphere light is enclosed by opaque sphere #{k} and the camera is outside it"
                ));
            }
        }
    }
    Ok(())
}

/// The first opaque sphere that holds the ball (`center`, `radius`) strictly inside it while
/// every camera ray starts outside it (rules 4 and 6 of [`light_reach`]): a light there
/// reaches no visible surface.
fn enclosing_sphere(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    center: Vec3A,
    radius: f32,
) -> Option<usize> {
    world.primitives.iter().enumerate().find_map(|(k, p)| {
        let Shape::Sphere(s) = &p.shape else {
            return None;
        };
        let opaque = world
            .materials
            .get(p.material as usize)
            .is_some_and(|m| m.transmit == Rgb::ZERO);
        let inside = (center - s.center).length() + radius < s.radius * (1.0 - ENCLOSURE_MARGIN);
        let outside = || {
            camera_outside(
                camera,
                settings,
                s.center,
                s.radius * (1.0 + ENCLOSURE_MARGIN),
            )
        };
        (opaque && inside && outside()).then_some(k)
    })
}

/// True when every camera ray origin lies farther than `radius` from `center`; a lens moves
/// origins up to its aperture radius off the pinhole's, so the margin grows by that much.
fn camera_outside(camera: &Camera, settings: &RenderSettings, center: Vec3A, radius: f32) -> bool {
    let q = center - camera.eye;
    let dist2 = match camera.projection {
        Projection::Perspective { .. } => q.length_squared(),
        Projection::Orthographic { .. } => {
            // Origins fill the view rectangle: the nearest is the clamped projection of `q`.
            let hh = camera.half_height();
            let hw = hh * settings.width as f32 / settings.height as f32;
            let (a, b) = (q.dot(camera.right), q.dot(camera.up));
            let (da, db) = (a - a.clamp(-hw, hw), b - b.clamp(-hh, hh));
            let f = q.dot(camera.forward);
            da * da + db * db + f * f
        }
    };
    let reach = radius + camera.lens().map_or(0.0, |l| l.aperture_radius);
    dist2.is_finite() && dist2 > reach * reach
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_geometry::{Plane, Sphere};
    use illum_shading::Material;

    fn light_at(position: Vec3A) -> Light {
        Light {
            kind: LightKind::Point { position },
            ambient: Rgb::splat(0.1),
            diffuse: Rgb::ONE,
            specular: Rgb::ONE,
            attenuation: [1.0, 0.0, 0.0],
            cast_shadows: true,
        }
    }

    #[test]
    fn interreflection_needs_two_scattering_surfaces_or_one_that_sees_itself() {
        let diffuse = Material::local(Rgb::ZERO, Rgb::splat(0.5), Rgb::ZERO, 1.0);
        let mut mirror = Material::local(Rgb::ZERO, Rgb::ZERO, Rgb::ZERO, 1.0);
        mirror.reflect = Rgb::ONE;
        let sphere = |x: f32, material| Primitive {
            shape: Shape::Sphere(Sphere::new(Vec3A::new(x, 0.0, 0.0), 1.0).unwrap()),
            material,
        };
        let world =
            |prims: Vec<Primitive>| World::new(prims, vec![diffuse, mirror], vec![], Rgb::ONE);
        assert!(
            !diffuse_interreflection(&world(vec![sphere(0.0, 0)])),
            "one convex sphere"
        );
        assert!(
            !diffuse_interreflection(&world(vec![sphere(0.0, 0), sphere(3.0, 1)])),
            "a diffuse sphere beside a mirror: no diffuse-to-diffuse light"
        );
        assert!(diffuse_interreflection(&world(vec![
            sphere(0.0, 0),
            sphere(3.0, 0)
        ])));
        // The shell world: a diffuse sphere over a diffuse floor.
        assert!(diffuse_interreflection(&shell_world(light_at(Vec3A::ZERO))));
    }

    fn shell_world(light: Light) -> World {
        let m = Material::local(Rgb::splat(0.1), Rgb::splat(0.5), Rgb::ZERO, 1.0);
        let prims = vec![
            Primitive {
                shape: Shape::Sphere(Sphere::new(Vec3A::ZERO, 1.0).unwrap()),
                material: 0,
            },
            Primitive {
                shape: Shape::Plane(Plane::from_normal_offset(Vec3A::Y, -2.0).unwrap()),
                material: 0,
            },
        ];
        World::new(prims, vec![m], vec![light], Rgb::ZERO)
    }

    fn camera(eye: Vec3A, projection: Projection) -> Camera {
        Camera::new(eye, Vec3A::ZERO, Vec3A::Y, projection).unwrap()
    }

    #[test]
    fn an_enclosed_light_is_off_only_while_every_camera_ray_starts_outside() {
        let settings = RenderSettings::default();
        let lit_from = |world: &World, z: f32, projection| {
            let cam = camera(Vec3A::new(0.0, 0.0, z), projection);
            light_reach(world, &cam, &settings, &world.lights[0]).is_ok()
        };
        let world = shell_world(light_at(Vec3A::new(0.0, 0.5, 0.0)));
        let persp = Projection::Perspective { fov_y_deg: 60.0 };
        assert!(!lit_from(&world, 5.0, persp), "eye outside the shell");
        assert!(lit_from(&world, 0.5, persp), "eye inside the shell");
        // An eye 0.2 outside the unit shell, behind a lens of radius 0.5 whose rays may start
        // inside it.
        let eye = camera(Vec3A::new(0.0, 0.0, 1.2), persp);
        let light = &world.lights[0];
        assert!(light_reach(&world, &eye, &settings, light).is_err());
        let lens = eye.with_lens(0.5, Some(3.0)).unwrap();
        assert!(light_reach(&world, &lens, &settings, light).is_ok());
        // An orthographic view 4 units high from z = 5: its rectangle of origins is outside.
        let ortho = Projection::Orthographic { view_height: 4.0 };
        assert!(!lit_from(&world, 5.0, ortho));
        // From z = 1.5 the rectangle still avoids the unit sphere; from z = 0.9 it cuts it.
        assert!(!lit_from(&world, 1.5, ortho));
        assert!(lit_from(&world, 0.9, ortho));
        // A light on the shell itself (not strictly inside) or one that casts no shadows is on.
        let on_shell = shell_world(light_at(Vec3A::new(0.0, 0.9999, 0.0)));
        assert!(lit_from(&on_shell, 5.0, persp));
        let mut no_shadows = shell_world(light_at(Vec3A::new(0.0, 0.5, 0.0)));
        no_shadows.lights[0].cast_shadows = false;
        assert!(lit_from(&no_shadows, 5.0, persp));
    }

    #[test]
    fn materials_in_use_from_the_primitives_match_the_accelerators_answer() {
        use illum_geometry::{
            Parametric, ParametricSphere, ParametricSurface, Triangle, TriangleMesh,
        };
        use std::sync::Arc;
        let v = |x: f32, y: f32| Vec3A::new(x, y, 0.0);
        let tri = Triangle::new(v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)).unwrap();
        // Faces: 0 good (material 1), 1 degenerate (material 2, on no other face), 2 good
        // (material 1 again), 3 good with an out-of-range id, 4 degenerate (material 3, which
        // a good face 5 also carries).
        let positions = vec![v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0), v(2.0, 0.0)];
        let faces = vec![
            [0, 1, 2],
            [0, 1, 3],
            [1, 3, 2],
            [0, 2, 3],
            [0, 0, 1],
            [0, 3, 2],
        ];
        let multi = TriangleMesh::new(
            positions.clone(),
            faces,
            vec![],
            vec![],
            vec![1, 2, 1, 99, 3, 3],
        )
        .unwrap();
        // Every face degenerate, no per-face materials: its material 4 is never hit.
        let flat = TriangleMesh::new(
            positions,
            vec![[0, 1, 3], [0, 0, 2]],
            vec![],
            vec![],
            vec![],
        )
        .unwrap();
        let ps = ParametricSphere::new(Vec3A::new(5.0, 0.0, 0.0), 1.0).unwrap();
        let prims = vec![
            Primitive {
                shape: Shape::Mesh(Arc::new(multi)),
                material: 0,
            },
            Primitive {
                shape: Shape::Mesh(Arc::new(flat)),
                material: 4,
            },
            // An exact duplicate of the first good face: dropped at build, its material kept.
            Primitive {
                shape: Shape::Triangle(tri),
                material: 5,
            },
            Primitive {
                shape: Shape::Parametric(
                    Parametric::new(ParametricSurface::Sphere(ps), 8, true).unwrap(),
                ),
                material: 6,
            },
            Primitive {
                shape: Shape::Plane(Plane::from_normal_offset(Vec3A::Y, -2.0).unwrap()),
                material: 8,
            },
        ];
        let m = Material::local(Rgb::splat(0.1), Rgb::splat(0.5), Rgb::ZERO, 1.0);
        let world = World::new(prims, vec![m; 9], vec![light_at(Vec3A::Y)], Rgb::ZERO);
        let expect = [false, true, false, true, false, true, true, false, true];
        assert_eq!(
            world.accel.used_materials(9),
            expect,
            "the accelerator's answer"
        );
        assert_eq!(used_materials(&world), expect, "from the primitives");
        assert_eq!(world.accel.stats().duplicates_dropped, 1);
        // A world without its primitive list falls back to the accelerator.
        let mut bare = world.clone();
        bare.primitives.clear();
        assert_eq!(used_materials(&bare), expect);
    }

    fn area(shape: illum_shading::AreaShape, samples: Option<u32>) -> Light {
        Light {
            kind: LightKind::Area(illum_shading::AreaLight { shape, samples }),
            ..light_at(Vec3A::ZERO)
        }
    }

    /// Rules 5 and 6: a quad light facing away from every (bounded) surface, a sphere light
    /// wholly inside an opaque sphere.
    #[test]
    fn area_lights_that_reach_nothing_are_off_with_their_reason() {
        let settings = RenderSettings::default();
        let cam = camera(
            Vec3A::new(0.0, 0.0, 5.0),
            Projection::Perspective { fov_y_deg: 60.0 },
        );
        let ball = |light: Light| {
            let mut w = shell_world(light);
            w = World::new(
                vec![w.primitives[0].clone()],
                w.materials,
                w.lights,
                Rgb::ZERO,
            );
            w
        };
        let quad = |edge_u: Vec3A, edge_v: Vec3A| {
            area(
                AreaShape::quad(Vec3A::new(-1.0, 2.0, -1.0), edge_u, edge_v).unwrap(),
                None,
            )
        };
        let (x, z) = (Vec3A::X * 2.0, Vec3A::Z * 2.0);
        // x × z = −y: the quad at y = 2 faces the unit sphere below it; z × x faces away.
        let facing = ball(quad(x, z));
        assert!(light_reach(&facing, &cam, &settings, &facing.lights[0]).is_ok());
        let away = ball(quad(z, x));
        let why = light_reach(&away, &cam, &settings, &away.lights[0]).unwrap_err();
        assert!(why.contains("behind the quad light"), "{why}");
        let sphere = |r: f32| {
            area(
                AreaShape::sphere(Vec3A::new(0.0, 0.5, 0.0), r).unwrap(),
                Some(3),
            )
        };
        let inside = ball(sphere(0.3));
        let why = light_reach(&inside, &cam, &settings, &inside.lights[0]).unwrap_err();
        assert!(why.contains("enclosed by opaque sphere #0"), "{why}");
        let through = ball(sphere(0.6));
        assert!(light_reach(&through, &cam, &settings, &through.lights[0]).is_ok());
    }

    #[test]
    fn without_the_primitive_list_no_geometric_rule_applies() {
        let settings = RenderSettings::default();
        let mut world = shell_world(light_at(Vec3A::new(0.0, 0.5, 0.0)));
        world.primitives.clear();
        let cam = camera(
            Vec3A::new(0.0, 0.0, 5.0),
            Projection::Perspective { fov_y_deg: 60.0 },
        );
        assert!(light_reach(&world, &cam, &settings, &world.lights[0]).is_ok());
    }
}
