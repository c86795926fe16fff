//! The shipped scenes: each parses, describes the paper's example it names, and survives a
//! `to_toml` → `parse` round trip unchanged.

use quadplan::planner::obstacles::Obstacle;
use quadplan::scene::{self, Scene};

const SCENES: [&str; 10] = [
    "example1.toml",
    "example1-fine.toml",
    "example1-quick.toml",
    "example2.toml",
    "example2-fine.toml",
    "example3-free.toml",
    "example3-free-fine.toml",
    "example3-shortest.toml",
    "example3-shortest-fine.toml",
    "torque-limited.toml",
];

fn load(name: &str) -> Scene {
    let path = format!("{}/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    match scene::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn every_shipped_scene_is_listed_and_round_trips() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    let mut shipped: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    shipped.sort();
    let mut listed: Vec<String> = SCENES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(
        shipped, listed,
        "a new scene file should be added to SCENES"
    );
    for name in SCENES {
        let scene = load(name);
        let text = scene::to_toml(&scene);
        let again = match scene::parse(&text, name) {
            Ok(s) => s,
            Err(e) => panic!("{name}: {e}\n{text}"),
        };
        assert_eq!(scene.problem(), again.problem(), "{name}");
        assert_eq!(scene.plan_settings(), again.plan_settings(), "{name}");
        assert_eq!(scene.doc(), again.doc(), "{name}");
        // And once more through an edited document.
        let rebuilt = Scene::from_doc(again.into_doc(), name).unwrap();
        assert_eq!(scene.problem(), rebuilt.problem(), "{name}");
    }
}

#[test]
fn default_scene_is_example1_fine() {
    let scene = scene::default_scene();
    assert_eq!(scene.problem(), load("example1-fine.toml").problem());
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/example1-fine.toml"
    ))
    .unwrap();
    assert_eq!(scene::DEFAULT_SCENE_TOML, text);
}

#[test]
fn example1_is_a_free_path_with_np_9_and_nm_2() {
    let scene = load("example1.toml");
    let p = scene.problem();
    assert_eq!(p.segments.len(), 1);
    let s = &p.segments[0];
    assert!(!s.imposed && s.yaw_free);
    assert_eq!(s.path.control().len(), 9 + 2);
    assert_eq!(s.motion_free, 2);
    assert_eq!(s.pinned.len(), 11);
    assert!(s.pinned[0] && s.pinned[10]);
    assert!(s.pinned[1..10].iter().all(|p| !p));
    assert_eq!(s.path.control()[0], [1.0, 1.0, 0.0, 0.0]);
    assert_eq!(s.path.control()[10], [12.0, 6.0, 9.0, 0.0]);
    assert_eq!(p.samples, 60);
    assert_eq!(p.workspace.max, [14.0; 3]);
    assert!(p.obstacles.is_empty() && p.fixed_altitude_m.is_none());
    assert_eq!(p.vehicle, quadplan::planner::Vehicle::default());
    assert_eq!(p.vehicle_radius_m, 0.3);
}

#[test]
fn example2_is_one_imposed_straight_segment() {
    let p = load("example2.toml").problem().clone();
    assert_eq!(p.segments.len(), 1);
    let s = &p.segments[0];
    assert!(s.imposed);
    assert_eq!(s.motion_free, 2);
    let straight =
        quadplan::planner::Path::straight([1.0, 1.0, 0.0, 0.0], [12.0, 6.0, 9.0, 0.0], 6).unwrap();
    assert_eq!(s.path, straight);
}

#[test]
fn example3_scenes_are_planar_with_three_boxes() {
    for name in [
        "example3-free.toml",
        "example3-shortest.toml",
        "example3-free-fine.toml",
        "example3-shortest-fine.toml",
    ] {
        let p = load(name).problem().clone();
        assert_eq!(p.fixed_altitude_m, Some(5.0), "{name}");
        assert_eq!(p.obstacles.len(), 3, "{name}");
        assert!(matches!(
            p.obstacles[1],
            Obstacle::Box {
                min: [5.0, 2.0, 0.0],
                max: [8.0, 3.0, 14.0],
                ..
            }
        ));
        for s in &p.segments {
            assert!(s.path.control().iter().all(|c| c[2] == 5.0), "{name}");
        }
    }
    let free = load("example3-free.toml").problem().clone();
    assert_eq!(free.segments[0].path.control().len(), 14);
    assert_eq!(free.segments[0].motion_free, 6);
    let shortest = load("example3-shortest.toml").problem().clone();
    assert_eq!(shortest.segments.len(), 4);
    assert!(shortest
        .segments
        .iter()
        .all(|s| s.imposed && s.motion_free == 6));
    // Legs join at the corners.
    for w in shortest.segments.windows(2) {
        assert_eq!(w[0].path.control().last(), w[1].path.control().first());
    }
}

#[test]
fn polyline_yaw_is_spread_by_arc_length() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/example2.toml"))
            .unwrap()
            .replace(
                "waypoints = [[1.0, 1.0, 0.0], [12.0, 6.0, 9.0]]",
                "waypoints = [[1.0, 1.0, 0.0], [4.0, 1.0, 0.0], [4.0, 2.0, 0.0], [12.0, 6.0, 9.0]]",
            )
            .replacen("yaw_rad = 0.0", "yaw_rad = -0.1", 1)
            .replacen("yaw_rad = 0.0", "yaw_rad = 0.1", 1);
    let scene = scene::parse(&text, "yaw.toml").unwrap();
    let segments = &scene.problem().segments;
    assert_eq!(segments.len(), 3);
    let total = 3.0 + 1.0 + (64.0f64 + 16.0 + 81.0).sqrt();
    let yaw_at_corner = |i: usize| segments[i].path.control()[0][3];
    assert_eq!(yaw_at_corner(0), -0.1);
    assert!((yaw_at_corner(1) - (-0.1 + 0.2 * 3.0 / total)).abs() < 1e-12);
    assert!((yaw_at_corner(2) - (-0.1 + 0.2 * 4.0 / total)).abs() < 1e-12);
    assert_eq!(segments[2].path.control()[5][3], 0.1);
}

#[test]
fn free_path_points_set_the_initial_guess_and_pins() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/example1.toml"))
            .unwrap()
            .replace("control_points = 9 ", "control_points = 4 ");
    let points = "\n[[path.points]]\nposition = [2.0, 2.0, 1.0]\n\
                  [[path.points]]\nposition = [4.0, 2.0, 3.0]\nyaw_rad = 0.05\npinned = true\n\
                  [[path.points]]\nposition = [8.0, 4.0, 6.0]\n\
                  [[path.points]]\nposition = [11.0, 5.0, 8.0]\nyaw_deg = -2.0\n";
    let text = text.replace("yaw = \"free\"\n", &format!("yaw = \"free\"\n{points}"));
    let scene = scene::parse(&text, "points.toml").unwrap();
    let s = &scene.problem().segments[0];
    assert_eq!(s.path.control().len(), 6);
    assert_eq!(s.pinned, vec![true, false, true, false, false, true]);
    assert_eq!(s.path.control()[2], [4.0, 2.0, 3.0, 0.05]);
    assert_eq!(s.path.control()[1][3], 0.0);
    assert!((s.path.control()[4][3] + 2f64.to_radians()).abs() < 1e-15);
    let text = scene::to_toml(&scene);
    assert_eq!(
        scene::parse(&text, "again").unwrap().problem(),
        scene.problem()
    );
}
