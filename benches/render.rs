//! Whole renders: the local and Whitted integrators on the scenes in `scenes/`, at a reduced
//! resolution so one iteration stays short, on 2 threads (the CI machine's core count) and on 1
//! thread (for the scaling ratio). Reports rays per second through criterion's throughput.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use illum_render::{Hooks, IntegratorKind, render};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    for scene_name in ["default", "whitted", "local"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(format!("{scene_name}.toml"));
        if !path.exists() {
            continue;
        }
        let mut loaded = illum_scene::load_file(&path).expect("scene loads");
        let s = &mut loaded.scene.settings;
        s.width = 400;
        s.height = 300;
        for integrator in [IntegratorKind::Local, IntegratorKind::Whitted] {
            let mut scene = loaded.scene.clone();
            scene.settings.integrator = integrator;
            for threads in [1usize, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let rays = pool
                    .install(|| {
                        render(
                            &scene.world,
                            &scene.camera,
                            &scene.settings,
                            Hooks::default(),
                        )
                    })
                    .stats
                    .rays
                    .total();
                g.throughput(Throughput::Elements(rays));
                let id = BenchmarkId::new(
                    format!("{scene_name}/{}", integrator.name()),
                    format!("{threads}t"),
                );
                g.bench_function(id, |b| {
                    b.iter(|| {
                        pool.install(|| {
                            render(
                                &scene.world,
                                &scene.camera,
                                &scene.settings,
                                Hooks::default(),
                            )
                        })
                    })
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
