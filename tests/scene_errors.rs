//! Every class of bad scene input gives a one-line `FILE:LINE:COL: FIELD: message` error, from
//! the library and from the CLI (exit code 2, no panic).

use quadplan::scene::{self, SceneError};
use std::path::PathBuf;
use std::process::Command;

/// A valid planar scene with an imposed polyline and one obstacle (it is never solved here).
const BASE: &str = r#"name = "test scene"
fixed_altitude_m = 5.0
vehicle_radius_m = 0.3

[vehicle]
mass_kg = 0.5
rotor_speed_max_radps = 180.0

[workspace]
min = [0.0, 0.0, 0.0]
max = [10.0, 10.0, 14.0]

[start]
position = [1.5, 0.5, 5.0]
yaw_rad = 0.0

[goal]
position = [8.5, 8.5, 5.0]
yaw_rad = 0.0

[path]
mode = "imposed"
waypoints = [[1.5, 0.5, 5.0], [1.5, 8.5, 5.0], [8.5, 8.5, 5.0]]

[motion]
control_points = 2

[[obstacles]]
shape = "box"
min = [3.0, 2.0, 0.0]
max = [5.0, 5.0, 14.0]

[[obstacles]]
shape = "sphere"
center = [8.0, 3.0, 5.0]
radius = 1.0

[[obstacles]]
shape = "cylinder"
center_xy = [6.0, 6.0]
radius = 0.5
z_min = 0.0
z_max = 14.0

[solver]
samples = 30
"#;

/// The free-path `[path]` table that replaces the imposed one in free-mode cases.
const FREE_PATH: &str = "[path]\nmode = \"free\"\ncontrol_points = 6\nyaw = \"free\"\n";
const IMPOSED_PATH: &str =
    "[path]\nmode = \"imposed\"\nwaypoints = [[1.5, 0.5, 5.0], [1.5, 8.5, 5.0], [8.5, 8.5, 5.0]]\n";

/// `BASE` with `from` replaced by `to` (which must occur).
fn edit(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "{from:?} is not in the scene");
    base.replacen(from, to, 1)
}

fn free_base() -> String {
    edit(BASE, IMPOSED_PATH, FREE_PATH)
}

/// 1-based line of the first occurrence of `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in text"));
    text[..at].matches('\n').count() + 1
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "quadplan-scene-errors-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Checks that `text` is refused with an error at `line` naming `field`, whose message holds
/// `fragment`, both from `scene::parse` and from `quadplan solve` (exit 2, one line on stderr).
#[track_caller]
fn refused(name: &str, text: &str, line: usize, field: &str, fragment: &str) -> SceneError {
    let error = match scene::parse(text, "bad.toml") {
        Ok(_) => panic!("{name}: the scene was accepted"),
        Err(e) => e,
    };
    let shown = error.to_string();
    assert!(!shown.contains('\n'), "{name}: not one line: {shown}");
    assert!(
        shown.starts_with(&format!("bad.toml:{line}:")),
        "{name}: expected line {line}: {shown}"
    );
    assert!(
        shown.contains(&format!(": {field}: ")),
        "{name}: expected field {field}: {shown}"
    );
    assert!(
        shown.contains(fragment),
        "{name}: expected {fragment:?}: {shown}"
    );
    assert_eq!(error.field(), Some(field), "{name}");
    assert_eq!(error.location().map(|l| l.line), Some(line), "{name}");

    let dir = temp_dir(name);
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_quadplan"))
        .arg("solve")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: {stderr}");
    assert!(
        stderr.starts_with(&format!("{}:{line}:", path.display())),
        "{name}: {stderr}"
    );
    assert!(stderr.contains(&format!(": {field}: ")), "{name}: {stderr}");
    assert!(output.stdout.is_empty(), "{name}: wrote to stdout");
    let _ = std::fs::remove_dir_all(&dir);
    error
}

#[test]
fn base_scenes_are_valid() {
    scene::parse(BASE, "base.toml").unwrap();
    scene::parse(&free_base(), "free.toml").unwrap();
}

#[test]
fn malformed_toml() {
    let text = edit(BASE, "mass_kg = 0.5", "mass_kg = = 0.5");
    let e = refused(
        "malformed",
        &text,
        line_of(&text, "mass_kg"),
        "vehicle.mass_kg",
        "invalid TOML",
    );
    assert!(matches!(e, SceneError::Syntax { .. }));
    let text = edit(BASE, "[start]", "[start");
    refused(
        "unclosed",
        &text,
        line_of(&text, "[start"),
        "start",
        "invalid TOML",
    );
    let text = edit(BASE, "samples = 30", "samples = 30\nsamples = 31");
    refused(
        "duplicate",
        &text,
        line_of(&text, "samples = 31"),
        "solver.samples",
        "duplicate",
    );
}

#[test]
fn unknown_fields() {
    let text = edit(BASE, "name = ", "colour = \"red\"\nname = ");
    let e = refused("top", &text, 1, "colour", "unknown field `colour`");
    assert!(matches!(e, SceneError::Schema { .. }));
    let text = edit(BASE, "yaw_rad = 0.0", "yaw_radd = 0.0");
    refused(
        "pose",
        &text,
        line_of(&text, "yaw_radd"),
        "start.yaw_radd",
        "unknown field",
    );
    let text = edit(BASE, "samples = 30", "sample = 30");
    refused(
        "solver",
        &text,
        line_of(&text, "sample ="),
        "solver.sample",
        "unknown field",
    );
    let text = edit(BASE, "radius = 1.0", "radius = 1.0\ncolour = 1");
    refused(
        "obstacle",
        &text,
        line_of(&text, "colour"),
        "obstacles[1].colour",
        "unknown field",
    );
    let text = edit(BASE, "mass_kg = 0.5", "mass = 0.5");
    refused(
        "vehicle",
        &text,
        line_of(&text, "mass ="),
        "vehicle.mass",
        "unknown vehicle parameter",
    );
    // A key of another shape.
    let text = edit(BASE, "radius = 1.0", "radius = 1.0\nz_min = 0.0");
    let line = line_of(&text, "radius = 1.0\nz_min") + 1;
    refused(
        "shape key",
        &text,
        line,
        "obstacles[1].z_min",
        "not a key of a sphere",
    );
    // Keys of the other path mode.
    let text = edit(
        BASE,
        "mode = \"imposed\"",
        "mode = \"imposed\"\ncontrol_points = 6",
    );
    refused(
        "mode key",
        &text,
        line_of(&text, "control_points = 6"),
        "path.control_points",
        "only used with path.mode = \"free\"",
    );
}

#[test]
fn missing_required_fields() {
    let goal = "[goal]\nposition = [8.5, 8.5, 5.0]\nyaw_rad = 0.0\n";
    let text = edit(BASE, goal, "");
    refused("goal", &text, 1, "goal", "missing");
    let text = edit(BASE, "position = [1.5, 0.5, 5.0]\n", "");
    refused(
        "position",
        &text,
        line_of(&text, "[start]"),
        "start.position",
        "missing",
    );
    let text = edit(BASE, "shape = \"sphere\"\n", "");
    refused(
        "shape",
        &text,
        line_of(&text, "[[obstacles]]\ncenter"),
        "obstacles[1].shape",
        "missing",
    );
    let text = edit(BASE, "max = [5.0, 5.0, 14.0]\n", "");
    refused(
        "box max",
        &text,
        line_of(&text, "[[obstacles]]"),
        "obstacles[0].max",
        "needs `max`",
    );
    let text = edit(BASE, "max = [10.0, 10.0, 14.0]\n", "");
    refused(
        "workspace",
        &text,
        line_of(&text, "[workspace]"),
        "workspace.max",
        "missing",
    );
    let text = edit(
        BASE,
        "waypoints = [[1.5, 0.5, 5.0], [1.5, 8.5, 5.0], [8.5, 8.5, 5.0]]\n",
        "",
    );
    refused(
        "imposed path",
        &text,
        line_of(&text, "mode = \"imposed\""),
        "path.mode",
        "needs path.waypoints or path.spline",
    );
}

#[test]
fn non_finite_negative_and_zero_vehicle_parameters() {
    let cases = [
        (
            "mass_kg = 0.5",
            "mass_kg = nan",
            "vehicle.mass_kg",
            "got NaN",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = -0.5",
            "vehicle.mass_kg",
            "must be a finite positive number, got -0.5",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\nixx_kg_m2 = inf",
            "vehicle.ixx_kg_m2",
            "got inf",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\nizz_kg_m2 = -inf",
            "vehicle.izz_kg_m2",
            "got -inf",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\nthrust_coeff = 0",
            "vehicle.thrust_coeff",
            "got 0",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\ndrag_coeff = -2.35e-7",
            "vehicle.drag_coeff",
            "positive",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\ntorque_max_nm = 0.0",
            "vehicle.torque_max_nm",
            "positive",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\npitch_max_rad = nan",
            "vehicle.pitch_max_rad",
            "NaN",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\nroll_max_deg = -10",
            "vehicle.roll_max_deg",
            "positive",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = 0.5\nrotor_speed_min_radps = 0",
            "vehicle.rotor_speed_min_radps",
            "positive",
        ),
        (
            "mass_kg = 0.5",
            "mass_kg = \"heavy\"",
            "vehicle.mass_kg",
            "invalid type",
        ),
    ];
    for (i, (from, to, field, fragment)) in cases.iter().enumerate() {
        let text = edit(BASE, from, to);
        let key = field.trim_start_matches("vehicle.");
        let line = line_of(&text, &format!("{key} ="));
        refused(&format!("vehicle{i}"), &text, line, field, fragment);
    }
    let text = edit(BASE, "vehicle_radius_m = 0.3", "vehicle_radius_m = nan");
    refused("radius", &text, 3, "vehicle_radius_m", "finite");
    let text = edit(BASE, "vehicle_radius_m = 0.3", "vehicle_radius_m = -0.3");
    refused("negative radius", &text, 3, "vehicle_radius_m", "finite");
    let text = edit(
        BASE,
        "position = [1.5, 0.5, 5.0]",
        "position = [nan, 0.5, 5.0]",
    );
    refused(
        "position",
        &text,
        line_of(&text, "[nan"),
        "start.position",
        "finite",
    );
    let text = edit(BASE, "samples = 30", "samples = 30\ntime_limit_s = inf");
    refused(
        "time limit",
        &text,
        line_of(&text, "time_limit_s"),
        "solver.time_limit_s",
        "positive",
    );
    let text = edit(BASE, "samples = 30", "samples = 30\nverify_factor = 5");
    refused(
        "verify factor",
        &text,
        line_of(&text, "verify_factor"),
        "solver.verify_factor",
        "from 10",
    );
}

#[test]
fn vehicle_that_cannot_hover() {
    let text = edit(
        BASE,
        "rotor_speed_max_radps = 180.0",
        "rotor_speed_max_radps = 150.0",
    );
    refused(
        "hover",
        &text,
        line_of(&text, "rotor_speed_max_radps"),
        "vehicle.rotor_speed_max_radps",
        "hover needs 160.8 rad/s",
    );
    let text = edit(BASE, "mass_kg = 0.5", "mass_kg = 0.9");
    refused(
        "heavy",
        &text,
        line_of(&text, "rotor_speed_max_radps"),
        "vehicle.rotor_speed_max_radps",
        "cannot hover",
    );
    let text = edit(
        BASE,
        "mass_kg = 0.5",
        "mass_kg = 0.5\ntorque_max_nm = 0.006",
    );
    refused(
        "torque",
        &text,
        line_of(&text, "torque_max_nm"),
        "vehicle.torque_max_nm",
        "torque",
    );
}

#[test]
fn start_or_goal_outside_the_workspace() {
    let text = edit(
        BASE,
        "position = [1.5, 0.5, 5.0]",
        "position = [-1.5, 0.5, 5.0]",
    );
    refused(
        "start",
        &text,
        line_of(&text, "[-1.5"),
        "start.position",
        "outside the workspace",
    );
    let text = edit(
        BASE,
        "position = [8.5, 8.5, 5.0]",
        "position = [8.5, 10.5, 5.0]",
    );
    refused(
        "goal",
        &text,
        line_of(&text, "[8.5, 10.5"),
        "goal.position",
        "outside the workspace",
    );
}

#[test]
fn goal_at_the_start() {
    let text = edit(
        BASE,
        "position = [8.5, 8.5, 5.0]",
        "position = [1.5, 0.5, 5.0]",
    );
    refused(
        "same",
        &text,
        line_of(&text, "[goal]") + 1,
        "goal.position",
        "equals start.position",
    );
}

#[test]
fn start_or_goal_inside_an_obstacle() {
    // Inside the box.
    let text = edit(
        BASE,
        "position = [1.5, 0.5, 5.0]",
        "position = [4.0, 3.0, 5.0]",
    );
    refused(
        "start in box",
        &text,
        line_of(&text, "[4.0, 3.0"),
        "start.position",
        "obstacles[0]",
    );
    // Outside the sphere but closer than the vehicle radius.
    let text = edit(
        BASE,
        "position = [8.5, 8.5, 5.0]",
        "position = [8.0, 4.2, 5.0]",
    );
    refused(
        "goal near sphere",
        &text,
        line_of(&text, "[8.0, 4.2"),
        "goal.position",
        "less than vehicle_radius_m",
    );
    let text = edit(
        BASE,
        "position = [8.5, 8.5, 5.0]",
        "position = [6.0, 6.5, 5.0]",
    );
    refused(
        "goal in cylinder",
        &text,
        line_of(&text, "[6.0, 6.5"),
        "goal.position",
        "obstacles[2]",
    );
}

#[test]
fn too_few_path_control_points() {
    let text = edit(
        &free_base(),
        "control_points = 6\nyaw",
        "control_points = 3\nyaw",
    );
    refused(
        "np",
        &text,
        line_of(&text, "control_points = 3"),
        "path.control_points",
        "from 4",
    );
    let text = edit(
        &free_base(),
        "control_points = 6\nyaw",
        "control_points = -1\nyaw",
    );
    refused(
        "np negative",
        &text,
        line_of(&text, "control_points = -1"),
        "path.control_points",
        "got -1",
    );
    let text = edit(
        &free_base(),
        "yaw = \"free\"\n",
        "yaw = \"free\"\n[[path.points]]\nposition = [2.0, 1.0, 5.0]\n",
    );
    refused(
        "points",
        &text,
        line_of(&text, "[[path.points]]"),
        "path.points",
        "exactly path.control_points = 6",
    );
    let text = edit(
        BASE,
        "waypoints = [[1.5, 0.5, 5.0], [1.5, 8.5, 5.0], [8.5, 8.5, 5.0]]",
        "spline = [[1.5, 0.5, 5.0, 0.0], [8.5, 8.5, 5.0, 0.0]]",
    );
    refused(
        "spline",
        &text,
        line_of(&text, "spline"),
        "path.spline",
        "needs from 6 control points",
    );
}

#[test]
fn too_few_motion_control_points() {
    let text = edit(BASE, "control_points = 2", "control_points = 0");
    refused(
        "nm",
        &text,
        line_of(&text, "control_points = 0"),
        "motion.control_points",
        "from 1",
    );
}

#[test]
fn knot_grading_out_of_range() {
    for bad in ["0.95", "-0.1"] {
        let text = edit(
            BASE,
            "control_points = 2",
            &format!("control_points = 2\nknot_grading = {bad}"),
        );
        refused(
            "grading",
            &text,
            line_of(&text, "knot_grading"),
            "motion.knot_grading",
            "from 0 to 0.9",
        );
    }
}

#[test]
fn empty_workspace() {
    let text = edit(BASE, "max = [10.0, 10.0, 14.0]", "max = [10.0, 0.0, 14.0]");
    refused(
        "ws",
        &text,
        line_of(&text, "max = [10.0, 0.0"),
        "workspace.max",
        "must exceed workspace.min",
    );
    let text = edit(BASE, "min = [0.0, 0.0, 0.0]", "min = [0.0, 0.0, inf]");
    refused(
        "ws inf",
        &text,
        line_of(&text, "inf"),
        "workspace.min",
        "finite",
    );
}

#[test]
fn invalid_obstacle_geometry() {
    let text = edit(BASE, "max = [5.0, 5.0, 14.0]", "max = [2.0, 5.0, 14.0]");
    refused(
        "box",
        &text,
        line_of(&text, "[[obstacles]]"),
        "obstacles[0]",
        "must exceed min",
    );
    let text = edit(BASE, "radius = 1.0", "radius = -1.0");
    let line = line_of(&text, "shape = \"sphere\"") - 1;
    refused("sphere", &text, line, "obstacles[1]", "positive radius");
    let text = edit(BASE, "z_max = 14.0", "z_max = -1.0");
    let line = line_of(&text, "shape = \"cylinder\"") - 1;
    refused("cylinder", &text, line, "obstacles[2]", "z_min < z_max");
    let text = edit(BASE, "center = [8.0, 3.0, 5.0]", "center = [8.0, nan, 5.0]");
    refused(
        "sphere nan",
        &text,
        line_of(&text, "shape = \"sphere\"") - 1,
        "obstacles[1]",
        "finite",
    );
}

#[test]
fn fixed_altitude_mismatch() {
    let text = edit(
        BASE,
        "position = [1.5, 0.5, 5.0]",
        "position = [1.5, 0.5, 4.0]",
    );
    refused(
        "start",
        &text,
        line_of(&text, "[1.5, 0.5, 4.0]"),
        "start.position",
        "must equal fixed_altitude_m",
    );
    let text = edit(BASE, "fixed_altitude_m = 5.0", "fixed_altitude_m = 6.0");
    refused(
        "goal",
        &text,
        line_of(&text, "position = [1.5"),
        "start.position",
        "fixed_altitude_m = 6",
    );
    let text = edit(BASE, "fixed_altitude_m = 5.0", "fixed_altitude_m = 20.0");
    refused(
        "outside",
        &text,
        2,
        "fixed_altitude_m",
        "inside the workspace",
    );
    let text = edit(BASE, "[1.5, 8.5, 5.0]", "[1.5, 8.5, 5.5]");
    refused(
        "waypoint",
        &text,
        line_of(&text, "waypoints"),
        "path.waypoints[1]",
        "fixed_altitude_m",
    );
}

#[test]
fn imposed_path_must_start_and_end_at_start_and_goal() {
    let spline = "spline = [[1.5, 0.5, 5.0, 0.0], [2.0, 0.5, 5.0, 0.0], [3.0, 0.5, 5.0, 0.0], \
                  [1.5, 8.0, 5.0, 0.0], [5.0, 8.5, 5.0, 0.0], [8.0, 8.5, 5.0, 0.0]]";
    let text = edit(
        BASE,
        "waypoints = [[1.5, 0.5, 5.0], [1.5, 8.5, 5.0], [8.5, 8.5, 5.0]]",
        spline,
    );
    refused(
        "spline end",
        &text,
        line_of(&text, "spline"),
        "path.spline[5]",
        "must equal the goal",
    );
    let text = edit(&text, "[1.5, 0.5, 5.0, 0.0]", "[1.5, 0.5, 5.0, 0.1]");
    refused(
        "spline start yaw",
        &text,
        line_of(&text, "spline"),
        "path.spline[0]",
        "must equal the start",
    );
    let text = edit(
        BASE,
        "[[1.5, 0.5, 5.0], [1.5, 8.5",
        "[[1.5, 1.5, 5.0], [1.5, 8.5",
    );
    refused(
        "waypoints start",
        &text,
        line_of(&text, "waypoints"),
        "path.waypoints[0]",
        "must equal start.position",
    );
    let text = edit(BASE, "[8.5, 8.5, 5.0]]", "[8.5, 8.0, 5.0]]");
    refused(
        "waypoints goal",
        &text,
        line_of(&text, "waypoints"),
        "path.waypoints[2]",
        "must equal goal.position",
    );
    let text = edit(
        BASE,
        "[1.5, 8.5, 5.0], [8.5",
        "[1.5, 8.5, 5.0], [1.5, 8.5, 5.0], [8.5",
    );
    refused(
        "repeat",
        &text,
        line_of(&text, "waypoints"),
        "path.waypoints[2]",
        "repeats",
    );
}

#[test]
fn unknown_enum_values() {
    let text = edit(BASE, "mode = \"imposed\"", "mode = \"fre\"");
    refused(
        "mode",
        &text,
        line_of(&text, "\"fre\""),
        "path.mode",
        "unknown variant `fre`",
    );
    let text = edit(&free_base(), "yaw = \"free\"", "yaw = \"fixd\"");
    refused(
        "yaw",
        &text,
        line_of(&text, "fixd"),
        "path.yaw",
        "unknown variant `fixd`",
    );
    let text = edit(BASE, "shape = \"sphere\"", "shape = \"cone\"");
    refused(
        "shape",
        &text,
        line_of(&text, "cone"),
        "obstacles[1].shape",
        "unknown variant `cone`",
    );
}

#[test]
fn wrong_types_and_lengths() {
    let text = edit(BASE, "position = [1.5, 0.5, 5.0]", "position = [1.5, 0.5]");
    refused(
        "length",
        &text,
        line_of(&text, "[1.5, 0.5]\n"),
        "start.position",
        "length 3",
    );
    let text = edit(BASE, "samples = 30", "samples = 30.5");
    refused(
        "integer",
        &text,
        line_of(&text, "30.5"),
        "solver.samples",
        "invalid type",
    );
    let text = edit(BASE, "name = \"test scene\"", "name = 3");
    refused("name", &text, 1, "name", "invalid type");
}

#[test]
fn angles_in_degrees_only_through_deg_keys() {
    let text = edit(BASE, "yaw_rad = 0.0", "yaw_deg = 5.0");
    let scene = scene::parse(&text, "deg.toml").unwrap();
    let start = scene.problem().segments[0].path.control()[0];
    assert!((start[3] - 5f64.to_radians()).abs() < 1e-15);
    let text = edit(BASE, "yaw_rad = 0.0", "yaw_rad = 0.0\nyaw_deg = 0.0");
    refused(
        "both",
        &text,
        line_of(&text, "yaw_deg"),
        "start.yaw_deg",
        "not both",
    );
    let text = edit(BASE, "yaw_rad = 0.0", "yaw_deg = 20.0");
    refused(
        "yaw limit",
        &text,
        line_of(&text, "yaw_deg"),
        "start.yaw_deg",
        "yaw_max_rad",
    );
}

#[test]
fn unreadable_file() {
    let output = Command::new(env!("CARGO_BIN_EXE_quadplan"))
        .args(["solve", "no/such/scene.toml"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("no/such/scene.toml: cannot read"),
        "{stderr}"
    );
}

#[test]
fn solver_continuation_size() {
    let text = edit(
        BASE,
        "samples = 30",
        "samples = 30\ncoarse_motion_points = 0",
    );
    refused(
        "coarse motion points",
        &text,
        line_of(&text, "coarse_motion_points"),
        "solver.coarse_motion_points",
        "",
    );
    let text = edit(
        BASE,
        "samples = 30",
        "samples = 30\ncoarse_motion_points = 1",
    );
    let scene = scene::parse(&text, "ok.toml").unwrap();
    assert_eq!(scene.plan_settings().coarse_motion_points, Some(1));
}

#[test]
fn solver_bowed_starts_is_a_bool() {
    let text = edit(BASE, "samples = 30", "samples = 30\nbowed_starts = 1");
    refused(
        "bowed starts",
        &text,
        line_of(&text, "bowed_starts"),
        "solver.bowed_starts",
        "invalid type",
    );
    let plain = scene::parse(BASE, "ok.toml").unwrap();
    assert!(!plain.plan_settings().bowed_starts);
    let text = edit(BASE, "samples = 30", "samples = 30\nbowed_starts = true");
    let scene = scene::parse(&text, "ok.toml").unwrap();
    assert!(scene.plan_settings().bowed_starts);
}

/// Values that a hand-edited scene might hold in the wrong place: non-finite, negative, zero,
/// huge, tiny, and of the wrong type.
const MUTATIONS: [&str; 13] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "1e-300",
    "1000000",
    "\"x\"",
    "[]",
    "{}",
    "[1e308, 0, 0]",
];

#[test]
fn mutated_shipped_scenes_load_or_fail_with_a_one_line_located_error() {
    // Every line of every shipped scene deleted in turn, and every value replaced in turn by
    // each of MUTATIONS: the loader gives a scene or a one-line error naming the file, never a
    // panic, and a scene it gives saves to TOML that loads again.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("the scenes folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 9, "{files:?}");
    let (mut checked, mut loaded) = (0, 0);
    for file in &files {
        let text = std::fs::read_to_string(file).expect("a shipped scene");
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let mut variants = Vec::new();
            let mut deleted = lines.clone();
            deleted.remove(i);
            variants.push(("deleted".to_string(), deleted.join("\n")));
            if let Some(eq) = line
                .find('=')
                .filter(|_| !line.trim_start().starts_with('#'))
            {
                for value in MUTATIONS {
                    let replaced = format!("{}= {value}", &line[..eq]);
                    let mut changed = lines.clone();
                    changed[i] = &replaced;
                    variants.push((format!("= {value}"), changed.join("\n")));
                }
            }
            for (what, variant) in variants {
                let place = format!("{}:{} {what}", file.display(), i + 1);
                checked += 1;
                let parsed = std::panic::catch_unwind(|| scene::parse(&variant, "mutated.toml"));
                let Ok(parsed) = parsed else {
                    panic!("{place}: the loader panicked");
                };
                match parsed {
                    Ok(loaded_scene) => {
                        loaded += 1;
                        let saved = scene::to_toml(&loaded_scene);
                        if let Err(e) = scene::parse(&saved, "saved.toml") {
                            panic!("{place}: the saved scene does not load again: {e}");
                        }
                    }
                    Err(e) => {
                        let message = e.to_string();
                        assert!(message.starts_with("mutated.toml"), "{place}: {message}");
                        assert!(!message.contains('\n'), "{place}: {message}");
                    }
                }
            }
        }
    }
    // Most variants are refused; enough load (comments, values that stay valid) that the
    // round trip is exercised too.
    assert!(
        checked > 2000 && loaded > 200,
        "{checked} variants, {loaded} loaded"
    );
}
