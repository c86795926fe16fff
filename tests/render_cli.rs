//! `quadplan render`: a picture is written off screen on a software adapter, bad sizes are
//! refused with exit status 2 and no file left behind.

use std::path::PathBuf;
use std::process::Command;

fn skip() -> bool {
    std::env::var("QUADPLAN_SKIP_GPU_TESTS").as_deref() == Ok("1")
}

fn scene(name: &str) -> String {
    format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(test: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("quadplan-render-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn quadplan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quadplan"))
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn writes_a_picture_of_a_solved_scene() {
    if skip() {
        return;
    }
    let dir = out_dir("solved");
    let png = dir.join("example2.png");
    let png_arg = png.to_string_lossy().to_string();
    let run = quadplan(&[
        "render",
        &scene("example2"),
        "--out",
        &png_arg,
        "--width",
        "320",
        "--height",
        "240",
        "--ghosts",
        "3",
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("rendered by"), "{stdout}");
    assert!(stdout.contains("converged"), "{stdout}");
    let image = image::open(&png).expect("a PNG").to_rgba8();
    assert_eq!(image.dimensions(), (320, 240));
    // Not blank: a silent GL failure gives one colour (all zero) everywhere.
    let first = *image.get_pixel(0, 0);
    let differing = image.pixels().filter(|p| **p != first).count();
    assert!(
        differing > 320 * 240 / 50,
        "only {differing} pixels differ from the background"
    );
    assert!(image.pixels().any(|p| p.0 != [0, 0, 0, 0]));
    // No temporary file is left next to it.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(Result::ok)
        .filter(|e| e.path() != png)
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn draws_the_scene_without_solving() {
    if skip() {
        return;
    }
    let dir = out_dir("nosolve");
    let png = dir.join("scene.png");
    let png_arg = png.to_string_lossy().to_string();
    let run = quadplan(&[
        "render",
        &scene("example3-free"),
        "--out",
        &png_arg,
        "--width",
        "200",
        "--height",
        "150",
        "--no-solve",
        "--camera=-100,68,26",
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!String::from_utf8_lossy(&run.stdout).contains("iterations"));
    assert_eq!(image::open(&png).expect("a PNG").width(), 200);
}

#[test]
fn bad_sizes_and_cameras_are_refused() {
    let dir = out_dir("bad");
    let png = dir.join("never.png");
    let png_arg = png.to_string_lossy().to_string();
    for extra in [
        &["--width", "0"][..],
        &["--height", "100000"][..],
        &["--camera", "1,2"][..],
        &["--time", "-1"][..],
    ] {
        let mut args = vec!["render", "SCENE", "--out", &png_arg, "--no-solve"];
        let path = scene("example2");
        args[1] = &path;
        args.extend_from_slice(extra);
        let run = quadplan(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{extra:?}: {stderr}");
        // Our message is one line (the software driver may warn on lines of its own).
        let ours: Vec<&str> = stderr
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.contains("XDG_RUNTIME_DIR"))
            .collect();
        assert_eq!(ours.len(), 1, "one line: {stderr}");
        assert!(!png.exists());
    }
}
