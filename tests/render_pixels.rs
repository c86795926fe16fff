//! Facts checked in the pixels of rendered images (run with WGPU_BACKEND=vulkan and =gl).

mod render_support;

use glam::Vec3;
use quadplan::render::{
    linear_to_srgb8, path_color, rotor_centers, DrawObstacle, RenderStyle, VehicleGeometry,
    VehiclePose,
};
use render_support::*;

#[test]
fn reports_the_adapter_and_renders_a_non_blank_image() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    println!(
        "adapter: {} | backend {:?} | MSAA x{}",
        offscreen.adapter_info().name,
        offscreen.adapter_info().backend,
        offscreen.renderer().sample_count()
    );
    let scene = small_scene();
    let image = render(&mut offscreen, &scene, &camera_for(&scene));
    maybe_save(&image, "small_scene");
    assert_eq!((image.width(), image.height()), (WIDTH, HEIGHT));
    assert!(image.pixels().any(|p| p != [0; 4]), "all-zero image");
    assert!(
        image.pixels().all(|p| p[3] == 255),
        "the picture must be opaque"
    );
    let mut colours: Vec<[u8; 4]> = image.pixels().collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 50,
        "only {} distinct colours",
        colours.len()
    );
}

#[test]
fn background_where_nothing_is() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = small_scene();
    let image = render(&mut offscreen, &scene, &camera_for(&scene));
    let expected = linear_to_srgb8(RenderStyle::default().background);
    // The framed workspace leaves the image corners empty.
    for (x, y) in [
        (1, 1),
        (WIDTH - 2, 1),
        (1, HEIGHT - 2),
        (WIDTH - 2, HEIGHT - 2),
    ] {
        let p = image.pixel(x, y).unwrap_or_default();
        assert!(
            rgb_distance(p, expected) <= 1,
            "({x},{y}) = {p:?}, expected {expected:?}"
        );
    }
}

#[test]
fn obstacle_colour_inside_its_outline() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = small_scene();
    let camera = camera_for(&scene);
    let image = render(&mut offscreen, &scene, &camera);
    let mut empty = scene.clone();
    empty.obstacles.clear();
    let without = render(&mut offscreen, &empty, &camera);
    let center = scene.obstacles[0].center();
    let p = camera.project(center, size());
    assert!(p.is_some(), "obstacle centre behind the camera");
    let p = p.unwrap_or_default();
    // Most pixels around the projected centre are the translucent blue over what is behind.
    let near = pixels_near(&image, p, 3);
    let behind = pixels_near(&without, p, 3);
    let bluish = near
        .iter()
        .zip(&behind)
        .filter(|(c, b)| {
            c[2] as i32 > c[0] as i32 + 25 && c[2] >= c[1] && rgb_distance(**c, **b) > 15
        })
        .count();
    assert!(
        bluish * 10 >= near.len() * 8,
        "{bluish}/{} bluish near {p}: {near:?}",
        near.len()
    );
}

#[test]
fn path_pixels_near_projected_points() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = small_scene();
    let camera = camera_for(&scene);
    let image = render(&mut offscreen, &scene, &camera);
    // Skip the ends (markers) and the highlighted handle in the middle.
    for vertex in scene
        .path
        .iter()
        .filter(|v| (0.12..0.4).contains(&v.value) || (0.6..0.88).contains(&v.value))
    {
        let p = camera.project(vertex.position, size()).unwrap_or_default();
        let expected = linear_to_srgb8(path_color(vertex.value));
        let best = pixels_near(&image, p, 2)
            .into_iter()
            .map(|c| rgb_distance(c, expected))
            .min()
            .unwrap_or(255);
        assert!(
            best <= 24,
            "path at {} (value {}) -> {p}: closest colour off by {best}",
            vertex.position,
            vertex.value
        );
    }
}

#[test]
fn start_and_goal_marker_colours() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = small_scene();
    let camera = camera_for(&scene);
    let image = render(&mut offscreen, &scene, &camera);
    let start = pixel_at(
        &image,
        camera.project(scene.start, size()).unwrap_or_default(),
    );
    let goal = pixel_at(
        &image,
        camera.project(scene.goal, size()).unwrap_or_default(),
    );
    let (r, g, b) = (start[0] as i32, start[1] as i32, start[2] as i32);
    assert!(
        g > r + 40 && g > b + 40,
        "start marker is not green: {start:?}"
    );
    let (r, g, b) = (goal[0] as i32, goal[1] as i32, goal[2] as i32);
    assert!(
        r > g + 60 && b > g + 30,
        "goal marker is not magenta: {goal:?}"
    );
}

#[test]
fn identical_when_nothing_changes_and_different_when_an_obstacle_moves() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let scene = small_scene();
    let camera = camera_for(&scene);
    let first = render(&mut offscreen, &scene, &camera);
    let second = render(&mut offscreen, &scene, &camera);
    assert_eq!(
        differing_pixels(&first, &second, 1),
        0,
        "same scene, different image"
    );
    let mut moved = scene.clone();
    moved.obstacles[0] = DrawObstacle::aabb(Vec3::new(1.0, 1.0, 0.0), Vec3::new(3.0, 3.0, 4.0));
    let third = render(&mut offscreen, &moved, &camera);
    let changed = differing_pixels(&first, &third, 8);
    assert!(
        changed > 500,
        "moving the obstacle changed only {changed} pixels"
    );
}

#[test]
fn rotor_discs_are_coloured_by_load_and_posed() {
    let Some(mut offscreen) = offscreen(WIDTH, HEIGHT) else {
        return;
    };
    let mut scene = small_scene();
    scene.obstacles.clear();
    scene.control_points.clear();
    scene.path.clear();
    let pose = VehiclePose {
        position: Vec3::new(5.0, 5.0, 2.0),
        yaw: 0.4,
        pitch: 0.2,
        roll: -0.1,
        rotor_fraction: [1.0, 0.0, 0.0, 0.0],
    };
    scene.vehicle = Some(pose);
    scene.vehicle_geometry = VehicleGeometry {
        display_scale: 10.0,
        ..VehicleGeometry::default()
    };
    let mut camera = camera_for(&scene);
    camera.elevation = 1.2; // from above, so all four discs show
    camera.frame_bounds(
        scene.workspace_min,
        scene.workspace_max,
        WIDTH as f32 / HEIGHT as f32,
    );
    let image = render(&mut offscreen, &scene, &camera);
    maybe_save(&image, "rotors");
    let centers = rotor_centers(&pose, &scene.vehicle_geometry);
    for (i, center) in centers.iter().enumerate() {
        // Sample the disc between its centre and its rim (the hub sits on the centre).
        let rim = *center
            + Vec3::Z.cross(*center - pose.position).normalize()
                * 0.6
                * scene.vehicle_geometry.rotor_radius
                * scene.vehicle_geometry.display_scale;
        let p = pixel_at(&image, camera.project(rim, size()).unwrap_or_default());
        let (r, g) = (p[0] as i32, p[1] as i32);
        if i == 0 {
            assert!(r > g + 60, "rotor 1 at full load should be red: {p:?}");
        } else {
            assert!(
                g > r + 40,
                "rotor {} at no load should be green: {p:?}",
                i + 1
            );
        }
    }
}
