//! Mesh rendering against the raw obvhs traversal of the same rays: a whole render of
//! a 1M-triangle mesh by the real renderer (`illum_render::render`, local integrator, one point
//! light with shadows, 800 × 600, 1 sample per pixel, 2 threads) next to obvhs's own traversal
//! of exactly the rays that render traced, on the same tree, on the same 2-thread pool.
//!
//! - `mesh_render/illum_render`: `render(...)`: camera rays, closest hits with the full
//!   `SurfaceHit` (interpolated vertex normal, terminator lift), the effect plan, Phong shading,
//!   shadow rays through `Accel::occluded`, tiles and the film.
//! - `mesh_render/illum_queries`: the same rays, pre-generated, through `Accel::closest_hit`
//!   and `Accel::occluded` only (no ray generation, no shading, no film): splits the render's
//!   cost into the query path and the rest.
//! - `mesh_render/raw_obvhs`: the same rays through [`illum_geometry::RawTraversal`] — obvhs's
//!   `ray_traverse` (camera rays) and `ray_traverse_miss` (shadow rays) with obvhs's ray and a
//!   Möller–Trumbore closure on a contiguous leaf-order triangle array: traversal alone.
//!
//! The rays: camera rays are made by the renderer's own `Camera::ray` at the film positions the
//! render loop uses (`sampler::sample_offset` with the pixel's `PixelRng` and the scene's seed);
//! shadow rays are derived from illum's `closest_hit` of each camera ray with the renderer's own
//! functions and conditions (`EffectPlan` decisions, `Light::incidence`,
//! `ReflectionModel::direct`, the integrator's two-sided orientation, `spawn::spawn_ray_to`).
//! Both are checked against the render's own ray counts (`RenderStats::rays`), so the three
//! passes trace the same number of rays of each kind; all three visit the rays in the render's
//! order (16 × 16 tiles, row-major inside a tile, a pixel's shadow ray right after its camera
//! ray) and hand out one tile per rayon task, as the render loop does.
//!
//! The alternating rounds also time the query pass at each node-test level this CPU runs
//! (`illum_geometry::accel::NodeTest`: obvhs's own, SSE2, AVX2; every level is first checked to
//! find the same hits) and print each level's median and its per-round speed-up over the
//! previous level on a `mesh_render node tests:` line.
//!
//! Criterion measures the three one after the other; with `cargo bench` the bench then also
//! runs `ILLUM_BENCH_ROUNDS` (default 15) rounds that alternate the three, and prints their
//! median times and the median over rounds of each round's ratio illum render rays/s ÷ raw
//! rays/s on one `mesh_render:` line (the figure `scripts/bench-peers` quotes: on a shared
//! machine, a ratio taken within one round keeps load changes out of it). Set
//! `ILLUM_BENCH_TRIS` (a multiple of 400) to change the triangle count.

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use illum_geometry::accel::{NodeTest, RawTraversal, node_test, use_node_test};
use illum_geometry::{Primitive, Shape, SurfaceHit};
use illum_math::spawn::{spawn_ray, spawn_ray_to};
use illum_math::{Ray, Rgb, Vec3A};
use illum_render::frame::tiles;
use illum_render::sampler::{PixelRng, sample_offset};
use illum_render::{
    AaMode, Camera, EffectPlan, Hooks, IntegratorKind, Projection, RenderSettings, World, render,
};
use illum_shading::{Light, LightKind, Material, ReflectionModel};
use rayon::prelude::*;
use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One ray of the render, in the order the render traces them.
#[derive(Clone, Copy)]
enum Job {
    /// A camera ray (closest hit, unbounded).
    Camera(Ray),
    /// A shadow ray with its `t_max` (occlusion).
    Shadow(Ray, f32),
}

/// The knot (with gen-knot's vertex normals and knot.mtl's material) under one point light,
/// seen from above so that it fills a good part of an 800 × 600 frame.
fn scene() -> (World, Camera, RenderSettings) {
    let (seg, sides) = common::knot_size();
    let mesh = Arc::new(common::knot(seg, sides, true));
    // scripts/gen-knot's knot.mtl: Ka, Kd, Ks, Ns 60, illum 2.
    let material = Material::local(
        Rgb::new(0.6, 0.08, 0.05),
        Rgb::new(0.75, 0.1, 0.06),
        Rgb::splat(0.6),
        60.0,
    );
    let light = Light {
        kind: LightKind::Point {
            position: Vec3A::new(3.0, 5.0, 4.0),
        },
        ambient: Rgb::splat(0.1),
        diffuse: Rgb::ONE,
        specular: Rgb::ONE,
        attenuation: [1.0, 0.0, 0.0],
        cast_shadows: true,
    };
    let world = World::new(
        vec![Primitive {
            shape: Shape::Mesh(mesh),
            material: 0,
        }],
        vec![material],
        vec![light],
        Rgb::ZERO,
    );
    let camera = Camera::new(
        Vec3A::new(0.0, 2.6, 2.6),
        Vec3A::ZERO,
        Vec3A::Y,
        Projection::Perspective { fov_y_deg: 40.0 },
    )
    .expect("valid camera");
    let settings = RenderSettings {
        width: 800,
        height: 600,
        integrator: IntegratorKind::Local,
        model: ReflectionModel::Phong,
        spp: 1,
        aa: AaMode::Fixed,
        ..RenderSettings::default()
    };
    (world, camera, settings)
}

/// The integrator's orientation (`integrator::orient`): normals flipped toward the viewer on a
/// back face of a two-sided material. Returns (geometric, shading).
fn orient(hit: &SurfaceHit, m: &Material) -> (Vec3A, Vec3A) {
    if hit.front_face || !m.two_sided {
        (hit.geom_normal, hit.shading_normal)
    } else {
        (-hit.geom_normal, -hit.shading_normal)
    }
}

/// The shadow rays `Tracer::shade_local` traces at `hit` (seen along `ray`), in light order:
/// only for lights the plan keeps with shadows, whose unshadowed direct term is non-zero.
fn shadow_rays(
    world: &World,
    plan: &EffectPlan,
    model: ReflectionModel,
    ray: &Ray,
    hit: &SurfaceHit,
    out: &mut Vec<Job>,
) {
    let m = &world.materials[hit.material as usize];
    let (geom, shading) = orient(hit, m);
    // Checker textures only (image textures need the hit's coordinates).
    let kd = m.procedural_at(hit.point).map_or(m.diffuse, |p| p.diffuse);
    for (i, light) in world.lights.iter().enumerate() {
        if !plan.direct[i] || !plan.shadow_rays[i] {
            continue;
        }
        let Some(inc) = light.incidence(hit.point) else {
            continue;
        };
        let direct = model.direct(kd, m, light, shading, inc.l, -ray.dir);
        if direct == Rgb::ZERO || inc.attenuation == 0.0 {
            continue;
        }
        let spawned = match light.kind {
            LightKind::Point { position } => {
                spawn_ray_to(hit.point, hit.point_error, geom, position)
            }
            LightKind::Directional { .. } => {
                spawn_ray(hit.point, hit.point_error, geom, inc.l).map(|r| (r, f32::INFINITY))
            }
            // `incidence` is `None` for area lights: never reached.
            LightKind::Area(_) => None,
        };
        if let Some((r, t)) = spawned {
            out.push(Job::Shadow(r, t));
        }
    }
}

/// The render's rays, per tile in the render's tile order.
fn render_rays(
    world: &World,
    camera: &Camera,
    s: &RenderSettings,
    plan: &EffectPlan,
) -> Vec<Vec<Job>> {
    assert!(
        !plan.supersampling && s.aa == AaMode::Fixed,
        "one sample per pixel"
    );
    assert!(
        !plan.reflection && !plan.refraction,
        "local: camera and shadow rays only"
    );
    assert!(!plan.transmitted_shadows, "shadows by Accel::occluded");
    tiles(s.window())
        .par_iter()
        .map(|t| {
            let mut jobs = Vec::new();
            for y in t.y0..t.y1 {
                for x in t.x0..t.x1 {
                    let mut rng = PixelRng::new(x, y, s.seed);
                    let (dx, dy) = sample_offset(0, 1, &mut rng);
                    let Some(ray) = camera.ray(x as f32 + dx, y as f32 + dy, s.width, s.height)
                    else {
                        continue;
                    };
                    jobs.push(Job::Camera(ray));
                    if let Some(hit) = world.accel.closest_hit(&ray, f32::INFINITY) {
                        shadow_rays(world, plan, s.model, &ray, &hit, &mut jobs);
                    }
                }
            }
            jobs
        })
        .collect()
}

/// (camera rays that hit, shadow rays occluded) by `closest` and `occluded`, one tile per task.
fn trace(
    tiles: &[Vec<Job>],
    closest: impl Fn(&Ray) -> bool + Sync,
    occluded: impl Fn(&Ray, f32) -> bool + Sync,
) -> (u64, u64) {
    tiles
        .par_iter()
        .map(|jobs| {
            let (mut hits, mut blocked) = (0u64, 0u64);
            for j in jobs {
                match j {
                    Job::Camera(r) => hits += u64::from(closest(r)),
                    Job::Shadow(r, t) => blocked += u64::from(occluded(r, *t)),
                }
            }
            (hits, blocked)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn raw_pass(raw: &RawTraversal<'_>, tiles: &[Vec<Job>]) -> (u64, u64) {
    trace(
        tiles,
        |r| raw.closest(r.origin, r.dir, f32::INFINITY).is_finite(),
        |r, t| raw.occluded(r.origin, r.dir, t),
    )
}

fn query_pass(world: &World, tiles: &[Vec<Job>]) -> (u64, u64) {
    trace(
        tiles,
        |r| world.accel.closest_hit(r, f32::INFINITY).is_some(),
        |r, t| world.accel.occluded(r, t),
    )
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (world, camera, settings) = pool.install(scene);
    let go = || pool.install(|| render(&world, &camera, &settings, Hooks::default()));
    let out = go();
    let stats = &out.stats;
    let jobs = pool.install(|| render_rays(&world, &camera, &settings, &out.plan));
    let cameras = jobs
        .iter()
        .flatten()
        .filter(|j| matches!(j, Job::Camera(_)))
        .count() as u64;
    let shadows = jobs
        .iter()
        .flatten()
        .filter(|j| matches!(j, Job::Shadow(..)))
        .count() as u64;
    assert_eq!(
        cameras, stats.rays.camera,
        "camera rays: derived vs the render's count"
    );
    assert_eq!(
        shadows, stats.rays.shadow,
        "shadow rays: derived vs the render's count"
    );
    assert_eq!(stats.rays.total(), cameras + shadows, "no other rays");
    let raw = world.accel.raw_traversal();
    let (qh, qo) = pool.install(|| query_pass(&world, &jobs));
    let (rh, ro) = pool.install(|| raw_pass(&raw, &jobs));
    // The node-test levels this CPU runs, each checked to find the same hits.
    let detected = node_test();
    let levels: Vec<NodeTest> = [NodeTest::Obvhs, NodeTest::Sse2, NodeTest::Avx2]
        .into_iter()
        .filter(|l| l.available())
        .collect();
    for &l in &levels {
        assert!(use_node_test(l));
        let got = pool.install(|| query_pass(&world, &jobs));
        assert_eq!(got, (qh, qo), "{} node test: the same hits", l.name());
    }
    use_node_test(detected);
    let a = world.accel.stats();
    eprintln!(
        "mesh: {} triangles, {} nodes, depth {}, {:?}, built in {:.3} s",
        a.mesh_triangles, a.node_count, a.tree_depth, a.layout, a.build_seconds
    );
    eprintln!(
        "rays: {cameras} camera ({qh} hit = {:.1} % of the frame; raw obvhs {rh}), {shadows} shadow \
         ({qo} occluded; raw obvhs {ro}), {} in total",
        100.0 * qh as f64 / cameras as f64,
        cameras + shadows
    );
    let rays = cameras + shadows;
    let mut tp: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            black_box(EffectPlan::new(&world, &camera, &settings));
            t.elapsed().as_secs_f64()
        })
        .collect();
    eprintln!("EffectPlan::new: {:.3} ms", median(&mut tp) * 1e3);

    let mut g = c.benchmark_group("mesh_render");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(rays));
    g.bench_function("illum_render", |b| b.iter(|| black_box(go())));
    g.bench_function("illum_queries", |b| {
        b.iter(|| pool.install(|| query_pass(&world, &jobs)))
    });
    g.bench_function("raw_obvhs", |b| {
        b.iter(|| pool.install(|| raw_pass(&raw, &jobs)))
    });
    g.finish();

    // Alternating rounds: only under `cargo bench` (not when `cargo test` runs the bench once).
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let rounds: usize = std::env::var("ILLUM_BENCH_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(15)
        .max(1);
    let time = |f: &dyn Fn()| {
        let t = Instant::now();
        f();
        t.elapsed().as_secs_f64()
    };
    let (mut tr, mut tq, mut tw) = (Vec::new(), Vec::new(), Vec::new());
    let mut tl: Vec<Vec<f64>> = vec![Vec::new(); levels.len()];
    for _ in 0..rounds {
        // The query pass at each node-test level, back to back.
        for (&l, t) in levels.iter().zip(&mut tl) {
            use_node_test(l);
            t.push(time(&|| {
                black_box(pool.install(|| query_pass(&world, &jobs)));
            }));
        }
        use_node_test(detected);
        tr.push(time(&|| {
            black_box(go());
        }));
        tq.push(time(&|| {
            black_box(pool.install(|| query_pass(&world, &jobs)));
        }));
        tw.push(time(&|| {
            black_box(pool.install(|| raw_pass(&raw, &jobs)));
        }));
    }
    // The ratio of each round (its three passes ran within about a second of each other),
    // then the median over rounds: load that changes between rounds cancels out.
    let mut ratio: Vec<f64> = tw.iter().zip(&tr).map(|(w, r)| w / r).collect();
    let mut ratio_q: Vec<f64> = tw.iter().zip(&tq).map(|(w, q)| w / q).collect();
    let mut ratio_rq: Vec<f64> = tq.iter().zip(&tr).map(|(q, r)| q / r).collect();
    // Each level's queries against the previous level's in the same round.
    let mut line = format!(
        "mesh_render node tests (queries pass, {rounds} rounds, detected {}):",
        detected.name()
    );
    for k in 0..levels.len() {
        line += &format!(
            " {} {:.1} ms",
            levels[k].name(),
            median(&mut tl[k].clone()) * 1e3
        );
        if k > 0 {
            let mut per: Vec<f64> = tl[k - 1].iter().zip(&tl[k]).map(|(a, b)| a / b).collect();
            line += &format!(" ({:.3}x {})", median(&mut per), levels[k - 1].name());
        }
    }
    eprintln!("{line}");
    let (r, q, w) = (median(&mut tr), median(&mut tq), median(&mut tw));
    let m = |t: f64| rays as f64 / t / 1e6;
    eprintln!(
        "mesh_render: {rays} rays ({cameras} camera + {shadows} shadow), 2 threads, \
         {rounds} alternating rounds, medians: illum render {:.3} Mrays/s ({:.1} ms), illum \
         queries {:.3} Mrays/s ({:.1} ms), raw obvhs {:.3} Mrays/s ({:.1} ms); per-round ratios, \
         medians: render/raw {:.3} (target >= 0.8), queries/raw {:.3}, render/queries {:.3}",
        m(r),
        r * 1e3,
        m(q),
        q * 1e3,
        m(w),
        w * 1e3,
        median(&mut ratio),
        median(&mut ratio_q),
        median(&mut ratio_rq),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
