//! Golden-image comparison of the example-3 scene, with a tolerance for the small differences
//! between software rasterisers. Regenerate with `UPDATE_SNAPSHOTS=1 cargo test --test render_snapshot`.

mod render_support;

use std::path::PathBuf;

use quadplan::render::samples::example3_scene;
use quadplan::render::{Camera, RenderedImage};
use render_support::*;

fn snapshot_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.png"))
}

fn check_snapshot(name: &str, image: &RenderedImage) {
    let path = snapshot_path(name);
    if std::env::var("UPDATE_SNAPSHOTS").as_deref() == Ok("1") {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        if let Err(e) = image.write_png(&path) {
            panic!("could not write {}: {e}", path.display());
        }
        eprintln!("updated {}", path.display());
        return;
    }
    let expected = match image::open(&path) {
        Ok(expected) => expected.to_rgba8(),
        Err(e) => panic!(
            "missing snapshot {} ({e}); create it with UPDATE_SNAPSHOTS=1",
            path.display()
        ),
    };
    assert_eq!(
        (expected.width(), expected.height()),
        (image.width(), image.height()),
        "snapshot size"
    );
    let mut differing = 0usize;
    let mut total = 0u64;
    for (a, b) in expected
        .as_raw()
        .chunks_exact(4)
        .zip(image.as_rgba().chunks_exact(4))
    {
        let d = (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap_or(0);
        total += u64::from(d);
        if d > 40 {
            differing += 1;
        }
    }
    let pixels = (image.width() * image.height()) as usize;
    let mean = total as f64 / pixels as f64;
    let actual = std::env::temp_dir().join(format!("{name}.actual.png"));
    if differing * 100 > pixels || mean > 2.0 {
        let _ = image.write_png(&actual);
        panic!(
            "{name}: {differing} of {pixels} pixels differ by more than 40, mean difference {mean:.2}; \
             actual image written to {}",
            actual.display()
        );
    }
}

#[test]
fn example3_matches_its_snapshot() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = example3_scene(200);
    let camera = Camera::framing(scene.workspace_min, scene.workspace_max, offscreen.aspect());
    let image = render(&mut offscreen, &scene, &camera);
    println!(
        "snapshot rendered with {}",
        offscreen.context().adapter_summary()
    );
    // Edges differ with and without MSAA: one snapshot per sample count.
    let name = format!(
        "example3_320x240_msaa{}",
        offscreen.renderer().sample_count()
    );
    check_snapshot(&name, &image);
}
