//! The effect plan: before rendering, decide which effects this scene and these settings call
//! for, so that the renderer traces no ray and evaluates no term that no material or light needs.
//!
//! Every decision is conservative: an effect is turned off only when it provably contributes
//! nothing to any pixel (see [`light_reach`] for the one non-trivial proof), so the image is the
//! one the full tracer would make.

use crate::camera::{Camera, Projection};
use crate::world::{AaMode, IntegratorKind, RenderSettings, World};
use illum_geometry::{Primitive, Shape};
use illum_math::{Rgb, Vec3A};
use illum_shading::{Light, LightKind, Material};
use serde::Serialize;

/// One decision of the plan, with the reason printed by `illum check` and put in `--stats`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Decision {
    pub effect: String,
    pub enabled: bool,
    pub reason: String,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffectPlan {
    /// Trace mirror-reflection rays (some material in use has `reflect > 0`).
    pub reflection: bool,
    /// Trace refraction rays (some material in use has `transmit > 0`). Total internal
    /// reflection of a transmissive material sends its transmitted share along the mirror
    /// direction; that ray belongs to the refraction branch and is counted as a refraction ray.
    pub refraction: bool,
    /// Shadow rays may pass through transmissive surfaces (and must visit every crossing);
    /// otherwise the cheaper first-blocker query answers.
    pub transmitted_shadows: bool,
    /// Per light: its diffuse and specular ("direct") term can reach a surface the camera can
    /// see. When false only its ambient term is added, and no shadow ray is traced for it.
    pub direct: Vec<bool>,
    /// Per light: trace shadow rays.
    pub shadow_rays: Vec<bool>,
    /// Per light: evaluate the distance attenuation `1/(a + b·d + c·d²)`.
    pub attenuation: Vec<bool>,
    /// Some material in use has `ks > 0` (the highlight is evaluated only for those).
    pub specular: bool,
    /// More than one sample per pixel (fixed `spp > 1`, or adaptive anti-aliasing).
    pub supersampling: bool,
    pub decisions: Vec<Decision>,
}

/// `"name"` or `#index` for material `i`.
fn label(names: &[String], i: usize) -> String {
    names
        .get(i)
        .map_or_else(|| format!("#{i}"), |n| format!("\"{n}\""))
}

fn list(items: &[String]) -> String {
    const SHOWN: usize = 6;
    if items.len() <= SHOWN {
        items.join(", ")
    } else {
        format!(
            "{} and {} more",
            items[..SHOWN].join(", "),
            items.len() - SHOWN
        )
    }
}

impl EffectPlan {
    /// The plan for `world` seen by `camera` with `settings`; materials are named by index.
    pub fn new(world: &World, camera: &Camera, settings: &RenderSettings) -> EffectPlan {
        EffectPlan::with_names(world, camera, settings, &[])
    }

    /// The same plan, with material names (indexed by material id) in the reasons.
    pub fn with_names(
        world: &World,
        camera: &Camera,
        settings: &RenderSettings,
        names: &[String],
    ) -> EffectPlan {
        let used = used_materials(world);
        let in_use: Vec<(usize, &Material)> = world
            .materials
            .iter()
            .enumerate()
            .filter(|(i, _)| used[*i])
            .collect();
        let which = |pred: &dyn Fn(&Material) -> bool| -> Vec<String> {
            in_use
                .iter()
                .filter(|(_, m)| pred(m))
                .map(|(i, _)| label(names, *i))
                .collect()
        };
        let reflecting = which(&|m| m.reflects());
        let transmitting = which(&|m| m.transmits());
        let whitted = settings.integrator == IntegratorKind::Whitted;
        let mut decisions = Vec::new();
        let mut decide = |effect: &str, enabled: bool, reason: String| {
            decisions.push(Decision {
                effect: effect.to_string(),
                enabled,
                reason,
            });
            enabled
        };
        let secondary_reason = |mats: &[String], what: &str| -> String {
            if !whitted {
                "the local integrator traces no secondary rays".into()
            } else if settings.max_depth == 0 {
                "max_depth = 0: camera rays only".into()
            } else if mats.is_empty() {
                format!("no material in use has {what} > 0")
            } else {
                format!("{what} > 0 in {}", list(mats))
            }
        };
        let secondary = whitted && settings.max_depth > 0;
        let reflection = decide(
            "reflection rays",
            secondary && !reflecting.is_empty(),
            secondary_reason(&reflecting, "reflect"),
        );
        let mut refraction_reason = secondary_reason(&transmitting, "transmit");
        if secondary && !transmitting.is_empty() {
            refraction_reason += " (total internal reflection sends the transmitted share along the mirror direction, counted here)";
        }
        let refraction = decide(
            "refraction rays",
            secondary && !transmitting.is_empty(),
            refraction_reason,
        );
        decide(
            "adaptive depth control",
            (reflection || refraction) && settings.min_weight > 0.0,
            if !(reflection || refraction) {
                "no secondary rays".into()
            } else if settings.min_weight > 0.0 {
                format!(
                    "secondary rays whose path weight is below min_weight = {} are not traced",
                    settings.min_weight
                )
            } else {
                "min_weight = 0: every ray up to max_depth is traced".into()
            },
        );

        let mut direct = Vec::with_capacity(world.lights.len());
        let mut shadow_rays = Vec::with_capacity(world.lights.len());
        let mut attenuation = Vec::with_capacity(world.lights.len());
        for (i, light) in world.lights.iter().enumerate() {
            let reach = light_reach_with(world, camera, settings, light, &used);
            let lit = decide(
                &format!("direct light, light {i}"),
                reach.is_ok(),
                match &reach {
                    Ok(()) => {
                        "the light's diffuse/specular term can reach a visible surface".into()
                    }
                    Err(why) => format!("{why}: only its ambient term is added"),
                },
            );
            direct.push(lit);
            let shadows = lit && light.cast_shadows;
            shadow_rays.push(decide(
                &format!("shadow rays, light {i}"),
                shadows,
                if !light.cast_shadows {
                    "cast_shadows = false".into()
                } else if !lit {
                    "the light lights no visible surface".into()
                } else {
                    "the light casts shadows".into()
                },
            ));
            let att = lit && !light.is_unattenuated();
            attenuation.push(decide(
                &format!("distance attenuation, light {i}"),
                att,
                if !lit {
                    "the light lights no visible surface".into()
                } else if att {
                    format!("attenuation = {:?}", light.attenuation)
                } else if matches!(light.kind, LightKind::Directional { .. }) {
                    "a directional light is not attenuated".into()
                } else {
                    "attenuation is [1, 0, 0]".into()
                },
            ));
        }
        let transmitted_shadows = decide(
            "shadows through transmissive surfaces",
            !transmitting.is_empty() && shadow_rays.iter().any(|&s| s),
            if !shadow_rays.iter().any(|&s| s) {
                "no shadow rays".into()
            } else if transmitting.is_empty() {
                "nothing transmits: shadow rays stop at the first blocker".into()
            } else {
                format!(
                    "{} transmit: shadow rays visit every crossing and multiply its transmit",
                    list(&transmitting)
                )
            },
        );

        let mut specular = false;
        for (i, m) in world.materials.iter().enumerate() {
            let on = used[i] && m.specular != Rgb::ZERO;
            specular |= on;
            decide(
                &format!("specular highlight, material {}", label(names, i)),
                on,
                if !used[i] {
                    "no object uses this material".into()
                } else if on {
                    format!("ks = {:?}", m.specular.to_array())
                } else {
                    "ks = 0: the highlight is not evaluated".into()
                },
            );
        }

        let (supersampling, why) = if world.accel.is_empty() {
            (
                false,
                "the scene has no surfaces: every ray sees the background, one sample per pixel is exact".to_string(),
            )
        } else {
            match settings.aa {
                AaMode::Adaptive => (
                    true,
                    format!(
                        "adaptive (Whitted 1980): pixel corners first, a square is subdivided only where its corners differ by more than {} (sRGB), down to level {}; flat regions get no extra samples{}",
                        settings.aa_threshold,
                        settings.aa_max_level,
                        if settings.spp > 1 {
                            format!(" (spp = {} is not used)", settings.spp)
                        } else {
                            String::new()
                        }
                    ),
                ),
                AaMode::Fixed if settings.spp > 1 => (
                    true,
                    format!(
                        "fixed: spp = {} stratified samples in every pixel",
                        settings.spp
                    ),
                ),
                AaMode::Fixed => (false, "spp = 1: one ray through each pixel centre".into()),
            }
        };
        let supersampling = decide("supersampling", supersampling, why);
        EffectPlan {
            reflection,
            refraction,
            transmitted_shadows,
            direct,
            shadow_rays,
            attenuation,
            specular,
            supersampling,
            decisions,
        }
    }
}

/// `used[m]`: some primitive of the accelerator carries material `m` — the answer of
/// `Accel::used_materials`, computed from the world's input primitives when it has them
/// (`World::new`): planes, spheres and triangles always count (a dropped duplicate keeps its
/// material), a parametric surface when one of its grid triangles has area, a mesh through
/// `TriangleMesh::mark_used_materials`. The accelerator's own answer walks every expanded
/// primitive (80 B each): on a 1M-triangle mesh that pass took 9 ms, twice per plan, on one
/// thread before the render starts (docs/performance.md, "Mesh rendering vs raw obvhs").
fn used_materials(world: &World) -> Vec<bool> {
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

/// Relative margin of the geometric tests below: a point light must sit this far inside its
/// enclosing sphere (and every camera ray origin this far outside), so that rounding in the
/// shading of a hit can never make the test's answer wrong.
const ENCLOSURE_MARGIN: f32 = 1e-3;

/// `Ok` when `light`'s direct (diffuse + specular) term can be non-zero at some surface point a
/// camera or secondary ray can reach; `Err(reason)` with a proof otherwise. The rules, each exact:
///
/// 1. The light has `Ld = Ls = 0`, or every material in use has `kd·Ld = 0` and `ks·Ls = 0`
///    channel by channel (checker colours included): the direct term is exactly 0 everywhere.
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
fn light_reach_with(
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
        let kd = match &m.checker {
            Some(c) => m.diffuse.abs() * c.color_a.abs().max(c.color_b.abs()),
            None => m.diffuse,
        };
        u && (kd * light.diffuse != Rgb::ZERO || m.specular * light.specular != Rgb::ZERO)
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
        LightKind::Point { position } => {
            for (k, p) in world.primitives.iter().enumerate() {
                let Shape::Sphere(s) = &p.shape else {
                    continue;
                };
                let opaque = world
                    .materials
                    .get(p.material as usize)
                    .is_some_and(|m| m.transmit == Rgb::ZERO);
                let inside = (position - s.center).length() < s.radius * (1.0 - ENCLOSURE_MARGIN);
                if light.cast_shadows
                    && opaque
                    && inside
                    && camera_outside(
                        camera,
                        settings,
                        s.center,
                        s.radius * (1.0 + ENCLOSURE_MARGIN),
                    )
                {
                    return Err(format!(
                        "the point light is enclosed by opaque sphere #{k} and the camera is outside it"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// True when every camera ray origin lies farther than `radius` from `center`.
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
    dist2.is_finite() && dist2 > radius * radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_geometry::{Plane, Sphere};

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
        let world = shell_world(light_at(Vec3A::new(0.0, 0.5, 0.0)));
        let persp = Projection::Perspective { fov_y_deg: 60.0 };
        let outside = camera(Vec3A::new(0.0, 0.0, 5.0), persp);
        assert!(light_reach(&world, &outside, &settings, &world.lights[0]).is_err());
        let inside = camera(Vec3A::new(0.0, 0.0, 0.5), persp);
        assert!(light_reach(&world, &inside, &settings, &world.lights[0]).is_ok());
        // An orthographic view 4 units high from z = 5: its rectangle of origins is outside.
        let ortho = Projection::Orthographic { view_height: 4.0 };
        assert!(
            light_reach(
                &world,
                &camera(Vec3A::new(0.0, 0.0, 5.0), ortho),
                &settings,
                &world.lights[0]
            )
            .is_err()
        );
        // From z = 1.5 the rectangle still avoids the unit sphere; from z = 0.9 it cuts it.
        assert!(
            light_reach(
                &world,
                &camera(Vec3A::new(0.0, 0.0, 1.5), ortho),
                &settings,
                &world.lights[0]
            )
            .is_err()
        );
        assert!(
            light_reach(
                &world,
                &camera(Vec3A::new(0.0, 0.0, 0.9), ortho),
                &settings,
                &world.lights[0]
            )
            .is_ok()
        );
        // A light on the shell itself (not strictly inside) or one that casts no shadows is on.
        let on_shell = shell_world(light_at(Vec3A::new(0.0, 0.9999, 0.0)));
        assert!(light_reach(&on_shell, &outside, &settings, &on_shell.lights[0]).is_ok());
        let mut no_shadows = shell_world(light_at(Vec3A::new(0.0, 0.5, 0.0)));
        no_shadows.lights[0].cast_shadows = false;
        assert!(light_reach(&no_shadows, &outside, &settings, &no_shadows.lights[0]).is_ok());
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
