//! `quadplan solve`: the success path on the imposed straight line (example 2), its JSON and CSV,
//! the exit codes, and that a failed run leaves no file behind.

use quadplan::cli::{write_csv_atomic, CSV_HEADER};
use quadplan::planner::{Motion, Path, Segment, Trajectory, Vehicle};
use std::path::PathBuf;
use std::process::{Command, Output};

const EXAMPLE2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/example2.toml");

fn quadplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadplan"))
        .args(args)
        .output()
        .unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn solves_example2_with_json_and_csv() {
    let dir = temp_dir("success");
    let csv = dir.join("example2.csv");
    let csv_arg = csv.to_str().unwrap();
    let output = quadplan(&[
        "solve", EXAMPLE2, "--json", "--csv", csv_arg, "--dt", "0.01",
    ]);
    let stdout = String::from_utf8(output.stdout).unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stdout}{stderr}");

    // Exactly one JSON object on stdout.
    assert_eq!(stdout.trim_end().lines().count(), 1, "{stdout}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let t = json["T"].as_f64().unwrap();
    assert!(t > 1.0 && t < 20.0, "T = {t}");
    assert_eq!(json["status"], "converged");
    assert_eq!(json["verified"], true);
    assert!(json["iterations"].as_u64().unwrap() >= 1);
    assert!(json["solve_ms"].as_f64().unwrap() >= 0.0);
    assert!(json["max_violation"].as_f64().unwrap() >= 0.0);
    assert!(json["binding"]
        .as_array()
        .unwrap()
        .iter()
        .all(|b| b.is_string()));
    assert_eq!(json["routes_tried"], 1);
    assert_eq!(json["scene"], "Example 2: imposed straight line");

    // The CSV: exact header, t = 0 first, t = T last, limits held.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(json["csv_rows"].as_u64(), Some(rows.len() as u64));
    assert!(rows.iter().all(|r| r.len() == 15));
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[rows.len() - 1][0], t, "last row must be at T exactly");
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(rows.windows(2).all(|w| w[1][0] - w[0][0] <= 0.01 + 1e-12));
    let angle_limit = (10.0f64 + 0.01).to_radians();
    for r in &rows {
        for w in &r[7..11] {
            assert!(*w <= 180.0 * 1.001, "rotor speed {w} at t = {}", r[0]);
            assert!(*w > 0.0);
        }
        for a in &r[4..7] {
            assert!(a.abs() <= angle_limit, "angle {a} at t = {}", r[0]);
        }
    }
    // Start and goal positions.
    assert_eq!(&rows[0][1..4], &[1.0, 1.0, 0.0]);
    let last = &rows[rows.len() - 1];
    assert!((last[1] - 12.0).abs() < 1e-9 && (last[2] - 6.0).abs() < 1e-9);
    assert!((last[3] - 9.0).abs() < 1e-9);
    // Nothing but the CSV in the directory (no temp file left).
    assert_eq!(entries(&dir), vec!["example2.csv".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn human_summary() {
    let output = quadplan(&["solve", EXAMPLE2]);
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    for key in [
        "scene:",
        "status:        converged",
        "T:",
        "iterations:",
        "solve time:",
        "max violation:",
        "binding:",
        "verification:  holds",
    ] {
        assert!(stdout.contains(key), "{key} missing from\n{stdout}");
    }
}

#[test]
fn an_unverified_result_exits_1() {
    let dir = temp_dir("unverified");
    let text = std::fs::read_to_string(EXAMPLE2)
        .unwrap()
        .replace("samples = 60", "samples = 60\nmax_iterations = 1");
    let scene = dir.join("one-iteration.toml");
    std::fs::write(&scene, text).unwrap();
    let output = quadplan(&["solve", scene.to_str().unwrap(), "--json"]);
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert_eq!(output.status.code(), Some(1), "{stdout}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_ne!(json["status"], "converged");
    assert_eq!(json["verified"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_dt_exits_2_and_leaves_no_file() {
    let dir = temp_dir("bad-dt");
    let csv = dir.join("out.csv");
    let csv_arg = csv.to_str().unwrap();
    let cases: [&[&str]; 6] = [
        &["--dt", "0"],
        &["--dt", "-0.01"],
        &["--dt", "nan"],
        &["--dt", "inf"],
        &["--dt=-inf"],
        &["--dt", "1e-300"],
    ];
    for dt in cases {
        let mut args = vec!["solve", EXAMPLE2, "--csv", csv_arg];
        args.extend_from_slice(dt);
        let output = quadplan(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{dt:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.starts_with("--dt: "), "{stderr}");
        assert!(output.stdout.is_empty());
    }
    let output = quadplan(&["solve", EXAMPLE2, "--dt", "fast"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn csv_in_a_missing_directory_exits_2_and_creates_nothing() {
    let dir = temp_dir("missing-dir");
    let csv = dir.join("no-such-dir").join("out.csv");
    let output = quadplan(&["solve", EXAMPLE2, "--csv", csv.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("does not exist"), "{stderr}");
    assert!(entries(&dir).is_empty());
    // The scene file itself.
    let scene = dir.join("scene.toml");
    std::fs::copy(EXAMPLE2, &scene).unwrap();
    let output = quadplan(&[
        "solve",
        scene.to_str().unwrap(),
        "--csv",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        std::fs::read_to_string(EXAMPLE2).unwrap()
    );
    std::fs::remove_file(&scene).unwrap();
    // A directory in place of the file.
    let output = quadplan(&["solve", EXAMPLE2, "--csv", dir.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(entries(&dir).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

fn resting_trajectory() -> Trajectory {
    let path = Path::straight([1.0, 1.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0], 6).unwrap();
    Trajectory {
        vehicle: Vehicle::default(),
        segments: vec![Segment {
            path,
            motion: Motion::uniform(2),
            duration_s: 3.0,
        }],
    }
}

#[test]
fn atomic_writer_cleans_up_after_a_failed_rename() {
    let dir = temp_dir("rename");
    // The target is a non-empty directory: writing the temp file works, renaming over it fails.
    let target = dir.join("out.csv");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), "x").unwrap();
    assert!(write_csv_atomic(&target, &resting_trajectory(), 0.1).is_err());
    assert_eq!(entries(&dir), vec!["out.csv".to_string()]);
    // A bad step writes nothing.
    let file = dir.join("new.csv");
    assert!(write_csv_atomic(&file, &resting_trajectory(), f64::NAN).is_err());
    assert!(!file.exists());
    // A good run: rows at 0, 0.1, ..., 3.0 and nothing else in the directory.
    let rows = write_csv_atomic(&file, &resting_trajectory(), 0.1).unwrap();
    assert_eq!(rows, 31);
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.lines().count(), 32);
    assert!(text.lines().last().unwrap().starts_with("3,"));
    let mut names = entries(&dir);
    names.sort();
    assert_eq!(names, vec!["new.csv".to_string(), "out.csv".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_subcommand_is_a_usage_error() {
    assert_eq!(quadplan(&[]).status.code(), Some(2));
    assert_eq!(quadplan(&["solve"]).status.code(), Some(2));
}
