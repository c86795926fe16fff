//! Renders the synthetic example scenes to PNG files with the off-screen renderer.
//!
//! `cargo run --release --example render_demo -- [OUT.png] [WIDTHxHEIGHT]` writes OUT.png (like the
//! project's example 3) and OUT-example1.png (like example 1); default `demo.png`, 1280x720.

use std::path::PathBuf;
use std::process::ExitCode;

use quadplan::render::samples::{example1_scene, example3_scene};
use quadplan::render::{Camera, OffscreenRenderer, RenderError, RenderStyle};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("demo: {error}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), RenderError> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "demo.png".to_owned()));
    let (width, height) = args
        .next()
        .and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        })
        .unwrap_or((1280, 720));
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "demo".to_owned());
    let second = out.with_file_name(format!("{stem}-example1.png"));

    let started = std::time::Instant::now();
    let mut offscreen = OffscreenRenderer::new(width, height)?;
    println!(
        "adapter: {} (MSAA x{})",
        offscreen.context().adapter_summary(),
        offscreen.renderer().sample_count()
    );
    // Thicker lines for a 720p report figure.
    let style = RenderStyle {
        path_width_px: (height as f32 / 100.0).max(4.0),
        ..RenderStyle::default()
    };
    offscreen.renderer_mut().set_style(style);
    // Viewing angles chosen per scene: example 3 from higher up so the z = 5 route reads in plan.
    let views = [
        (example3_scene(600), &out, -62.0_f32, 42.0_f32),
        (example1_scene(600), &second, -118.0, 24.0),
    ];
    for (scene, path, azimuth_deg, elevation_deg) in views {
        let mut camera = Camera {
            azimuth: azimuth_deg.to_radians(),
            elevation: elevation_deg.to_radians(),
            ..Camera::default()
        };
        camera.frame_bounds(scene.workspace_min, scene.workspace_max, offscreen.aspect());
        let image = offscreen.render(&scene, &camera)?;
        image.write_png(path)?;
        let stats = offscreen.renderer().stats();
        println!(
            "wrote {} ({width}x{height}, {} draw calls, {} mesh instances, {} line segments)",
            path.display(),
            stats.draw_calls,
            stats.mesh_instances,
            stats.line_segments
        );
    }
    println!("total {:.2} s", started.elapsed().as_secs_f64());
    Ok(())
}
