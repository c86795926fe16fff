//! Shared helpers of the renderer's integration tests: one headless device per test binary,
//! small scenes, pixel predicates.
#![allow(dead_code)]

use std::sync::OnceLock;

use glam::{Vec2, Vec3};
use quadplan::render::{
    Camera, ControlHandle, DrawObstacle, DrawScene, HeadlessContext, OffscreenRenderer, PathLegend,
    PathVertex, RenderedImage,
};

pub const WIDTH: u32 = 320;
pub const HEIGHT: u32 = 240;

/// `true` when `QUADPLAN_SKIP_GPU_TESTS=1`: GPU tests return early. Otherwise a missing adapter fails.
pub fn skip_gpu() -> bool {
    std::env::var("QUADPLAN_SKIP_GPU_TESTS").as_deref() == Ok("1")
}

/// The shared context; `None` only when GPU tests are skipped. Panics (fails the test) with the
/// renderer's explanation when no adapter is found.
pub fn context() -> Option<&'static HeadlessContext> {
    if skip_gpu() {
        eprintln!("QUADPLAN_SKIP_GPU_TESTS=1: skipping a GPU test");
        return None;
    }
    static CONTEXT: OnceLock<Result<HeadlessContext, String>> = OnceLock::new();
    let result = CONTEXT.get_or_init(|| {
        let context = HeadlessContext::new().map_err(|e| e.to_string())?;
        eprintln!("render tests use adapter: {}", context.adapter_summary());
        Ok(context)
    });
    match result {
        Ok(context) => Some(context),
        Err(message) => panic!("no GPU adapter for the render tests: {message}"),
    }
}

/// An off-screen renderer on the shared device; `None` when GPU tests are skipped.
pub fn offscreen(width: u32, height: u32) -> Option<OffscreenRenderer> {
    let context = context()?.clone();
    match OffscreenRenderer::with_context(context, width, height) {
        Ok(offscreen) => Some(offscreen),
        Err(e) => panic!("creating the off-screen renderer failed: {e}"),
    }
}

/// Renders, failing the test on error.
pub fn render(
    offscreen: &mut OffscreenRenderer,
    scene: &DrawScene,
    camera: &Camera,
) -> RenderedImage {
    match offscreen.render(scene, camera) {
        Ok(image) => image,
        Err(e) => panic!(
            "rendering failed on {}: {e}",
            offscreen.context().adapter_summary()
        ),
    }
}

/// A small scene: 10 x 10 x 6 m, one box, a straight path at z = 3 beside it.
pub fn small_scene() -> DrawScene {
    let path: Vec<PathVertex> = (0..=40)
        .map(|i| {
            let s = i as f32 / 40.0;
            PathVertex {
                position: Vec3::new(1.0 + 8.0 * s, 8.0, 3.0),
                value: s,
            }
        })
        .collect();
    DrawScene {
        workspace_min: Vec3::ZERO,
        workspace_max: Vec3::new(10.0, 10.0, 6.0),
        obstacles: vec![DrawObstacle::aabb(
            Vec3::new(4.0, 2.0, 0.0),
            Vec3::new(7.0, 5.0, 4.0),
        )],
        path,
        path_legend: PathLegend::Speed { max_mps: 5.0 },
        control_points: vec![
            ControlHandle {
                position: Vec3::new(1.0, 8.0, 3.0),
                pinned: true,
                highlighted: false,
            },
            ControlHandle {
                position: Vec3::new(5.0, 8.0, 3.0),
                pinned: false,
                highlighted: true,
            },
            ControlHandle {
                position: Vec3::new(9.0, 8.0, 3.0),
                pinned: true,
                highlighted: false,
            },
        ],
        start: Vec3::new(1.0, 8.0, 3.0),
        goal: Vec3::new(9.0, 8.0, 3.0),
        ..DrawScene::default()
    }
}

pub fn camera_for(scene: &DrawScene) -> Camera {
    Camera::framing(
        scene.workspace_min,
        scene.workspace_max,
        WIDTH as f32 / HEIGHT as f32,
    )
}

pub fn size() -> Vec2 {
    Vec2::new(WIDTH as f32, HEIGHT as f32)
}

/// The pixel under a projected point, failing when it is off screen.
pub fn pixel_at(image: &RenderedImage, p: Vec2) -> [u8; 4] {
    let (x, y) = (p.x.floor(), p.y.floor());
    assert!(
        x >= 0.0 && y >= 0.0 && x < image.width() as f32 && y < image.height() as f32,
        "{p} is outside the image"
    );
    image.pixel(x as u32, y as u32).unwrap_or_default()
}

/// Pixels within `radius` of `p`.
pub fn pixels_near(image: &RenderedImage, p: Vec2, radius: i32) -> Vec<[u8; 4]> {
    let mut out = Vec::new();
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            let x = p.x.floor() as i32 + dx;
            let y = p.y.floor() as i32 + dy;
            if x >= 0 && y >= 0 {
                if let Some(px) = image.pixel(x as u32, y as u32) {
                    out.push(px);
                }
            }
        }
    }
    out
}

/// Largest per-channel difference of RGB.
pub fn rgb_distance(a: [u8; 4], b: [u8; 4]) -> u8 {
    (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap_or(0)
}

/// Number of pixels whose RGB differs by more than `threshold`.
pub fn differing_pixels(a: &RenderedImage, b: &RenderedImage, threshold: u8) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| rgb_distance(*p, *q) > threshold)
        .count()
}

/// Writes `image` to `$QUADPLAN_RENDER_TEST_OUT/NAME.png` when that variable is set (for looking at).
pub fn maybe_save(image: &RenderedImage, name: &str) {
    if let Some(dir) = std::env::var_os("QUADPLAN_RENDER_TEST_OUT") {
        let path = std::path::Path::new(&dir).join(format!("{name}.png"));
        if let Err(e) = image.write_png(&path) {
            eprintln!("could not save {}: {e}", path.display());
        }
    }
}
