//! Frame times of the renderer on the adapter from the environment (lavapipe / llvmpipe here).
//!
//! `draw`: prepare + render + queue submit + wait for the GPU; `readback`: the same plus the
//! copy to a buffer, mapping and un-padding rows. Scenes: `small` (example 3, 600 path
//! vertices) and `large` (1,000 obstacles, 10,000-segment path).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::Vec2;
use quadplan::render::samples::{example3_scene, stress_scene};
use quadplan::render::{Camera, FrameBuilder, HeadlessContext, OffscreenRenderer, RenderStyle};

fn frames(c: &mut Criterion) {
    let context = match HeadlessContext::new() {
        Ok(context) => context,
        Err(e) => {
            eprintln!("render bench skipped: {e}");
            return;
        }
    };
    eprintln!("render bench adapter: {}", context.adapter_summary());
    let scenes = [
        ("small", example3_scene(600)),
        ("large", stress_scene(1000, 10_000)),
    ];
    let mut group = c.benchmark_group("frame");
    group.sample_size(10);
    group.warm_up_time(std::time::Duration::from_millis(500));
    group.measurement_time(std::time::Duration::from_secs(3));
    for (width, height) in [(1280u32, 720u32), (640, 360)] {
        let mut offscreen = match OffscreenRenderer::with_context(context.clone(), width, height) {
            Ok(offscreen) => offscreen,
            Err(e) => {
                eprintln!("render bench skipped: {e}");
                return;
            }
        };
        for (name, scene) in &scenes {
            let camera =
                Camera::framing(scene.workspace_min, scene.workspace_max, offscreen.aspect());
            let id = format!("{name}/{width}x{height}");
            group.bench_function(BenchmarkId::new("draw", &id), |b| {
                b.iter(|| offscreen.draw(scene, &camera).map_err(|e| e.to_string()));
            });
            group.bench_function(BenchmarkId::new("readback", &id), |b| {
                b.iter(|| {
                    offscreen
                        .render(scene, &camera)
                        .map(|i| i.width())
                        .map_err(|e| e.to_string())
                });
            });
        }
    }
    group.finish();
}

/// The CPU half of `prepare`: turning the scene into instance arrays.
fn build(c: &mut Criterion) {
    let scene = stress_scene(1000, 10_000);
    let camera = Camera::framing(scene.workspace_min, scene.workspace_max, 16.0 / 9.0);
    let style = RenderStyle::default();
    let mut builder = FrameBuilder::default();
    c.bench_function("frame_builder/large", |b| {
        b.iter(|| {
            builder
                .build(&scene, &camera, Vec2::new(1280.0, 720.0), &style)
                .lines
                .len()
        });
    });
}

criterion_group!(benches, build, frames);
criterion_main!(benches);
