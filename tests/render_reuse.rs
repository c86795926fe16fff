//! The renderer reuses its GPU buffers, batches instances, and copes with a large scene.

mod render_support;

use glam::Vec2;
use quadplan::render::samples::{example3_scene, stress_scene};
use quadplan::render::{ray_sphere_hit, Camera, RenderStyle};
use render_support::*;

#[test]
fn buffers_are_reused_between_frames() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = example3_scene(300);
    let mut camera = Camera::framing(scene.workspace_min, scene.workspace_max, offscreen.aspect());
    let _ = render(&mut offscreen, &scene, &camera);
    let after_first = offscreen.renderer().stats();
    for _ in 0..3 {
        camera.orbit(0.2, 0.05);
        let _ = render(&mut offscreen, &scene, &camera);
        assert_eq!(
            offscreen.renderer().stats().buffer_reallocations,
            after_first.buffer_reallocations,
            "a steady scene re-created GPU buffers"
        );
    }
    // A smaller scene fits the grown buffers too.
    let _ = render(&mut offscreen, &small_scene(), &camera_for(&small_scene()));
    assert_eq!(
        offscreen.renderer().stats().buffer_reallocations,
        after_first.buffer_reallocations
    );
}

#[test]
fn thousand_obstacles_and_ten_thousand_segments_use_few_draw_calls() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = stress_scene(1000, 10_000);
    let camera = Camera::framing(scene.workspace_min, scene.workspace_max, offscreen.aspect());
    let started = std::time::Instant::now();
    let image = render(&mut offscreen, &scene, &camera);
    let elapsed = started.elapsed();
    maybe_save(&image, "stress");
    let stats = offscreen.renderer().stats();
    println!(
        "large scene: {stats:?} in {elapsed:?} on {}",
        offscreen.context().adapter_summary()
    );
    assert!(stats.line_segments >= 10_000);
    assert!(stats.mesh_instances >= 1000);
    assert!(stats.draw_calls <= 16, "{} draw calls", stats.draw_calls);
    assert!(image.pixels().any(|p| p != [0; 4]));
}

#[test]
fn picking_ray_through_a_handle_hits_it() {
    let scene = small_scene();
    let camera = camera_for(&scene);
    let diagonal = (scene.workspace_max - scene.workspace_min).length();
    let radius = RenderStyle::default()
        .handle_radius
        .unwrap_or(diagonal * 0.008);
    for handle in &scene.control_points {
        let pixel = camera.project(handle.position, size());
        assert!(pixel.is_some());
        let ray = camera.world_from_pixel_ray(pixel.unwrap_or_default(), size());
        let hit = ray_sphere_hit(&ray, handle.position, radius);
        assert!(
            hit.is_some(),
            "ray through {pixel:?} missed the handle at {}",
            handle.position
        );
        // A ray 40 px away misses.
        let off =
            camera.world_from_pixel_ray(pixel.unwrap_or_default() + Vec2::new(40.0, 0.0), size());
        assert!(ray_sphere_hit(&off, handle.position, radius).is_none());
    }
}
