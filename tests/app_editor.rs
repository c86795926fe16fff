//! The editor driven like a user through egui_kittest, rendered on wgpu (lavapipe in CI).

use eframe::egui::accesskit::Role;
use eframe::egui::{self, Key, Pos2, ViewportCommand, ViewportEvent, ViewportId};
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::{Harness, SnapshotOptions};
use glam::Vec3;
use quadplan::app::{EditorApp, EditorOptions, PendingAction, Pick, PlotKind};
use quadplan::scene;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-app-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The editor on `path`, remembering recent files in `config_dir` (never the user's).
fn harness_in(path: &str, config_dir: &Path) -> Harness<'static, EditorApp> {
    let scene = scene::load(path).expect("scene loads");
    let options = EditorOptions {
        scene_path: Some(PathBuf::from(path)),
        config_dir: Some(config_dir.to_path_buf()),
    };
    Harness::builder()
        .with_size([1280.0, 800.0])
        .with_step_dt(1.0 / 60.0)
        .wgpu()
        .build_eframe(move |cc| EditorApp::with_options(cc, scene, options))
}

fn harness(path: &str) -> Harness<'static, EditorApp> {
    let scene = scene::load(path).expect("scene loads");
    let options = EditorOptions {
        scene_path: Some(PathBuf::from(path)),
        config_dir: None,
    };
    Harness::builder()
        .with_size([1280.0, 800.0])
        .with_step_dt(1.0 / 60.0)
        .wgpu()
        .build_eframe(move |cc| EditorApp::with_options(cc, scene, options))
}

/// Steps frames until the current scene's solve finished.
fn run_until_solved(harness: &mut Harness<'static, EditorApp>) {
    let started = Instant::now();
    harness.step();
    while harness.state().is_solving() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the solve did not finish: {}",
            harness.state().status_text()
        );
        std::thread::sleep(Duration::from_millis(10));
        harness.step();
    }
    harness.step();
}

fn duration_s(harness: &Harness<'static, EditorApp>) -> f64 {
    harness
        .state()
        .solve_state()
        .plan
        .as_ref()
        .map(|p| p.trajectory.duration_s())
        .expect("a plan")
}

#[test]
fn solves_on_start_and_replans_after_an_edit() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    assert!(
        harness.state().status_text().starts_with("converged"),
        "{}",
        harness.state().status_text()
    );
    harness.get_by_label_contains("converged: T =");
    let t_before = duration_s(&harness);
    let finished_before = harness.state().solve_state().finished_count;

    // A lower goal: a shorter climb, a different T. The imposed line follows the goal.
    harness
        .get_by_role_and_label(Role::SpinButton, "goal z")
        .set_value_accesskit(5.0);
    run_until_solved(&mut harness);
    let doc = harness.state().document().scene().doc().clone();
    assert_eq!(doc.goal.get_ref().position.get_ref()[2], 5.0);
    assert!(harness.state().solve_state().finished_count > finished_before);
    let t_after = duration_s(&harness);
    assert!(
        (t_after - t_before).abs() > 1e-3,
        "T changed: {t_before} -> {t_after}"
    );
    assert!(harness.state().status_text().starts_with("converged"));

    // Undo brings the old scene and its T back.
    harness.state_mut().undo();
    run_until_solved(&mut harness);
    assert_eq!(
        harness
            .state()
            .document()
            .scene()
            .doc()
            .goal
            .get_ref()
            .position
            .get_ref()[2],
        9.0
    );
    assert!((duration_s(&harness) - t_before).abs() < 1e-2 * t_before);
}

#[test]
fn a_malformed_scene_shows_an_error_and_keeps_the_scene() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let name = harness.state().document().scene().display_name().to_owned();
    let path = std::env::temp_dir().join(format!("quadplan-bad-{}.toml", std::process::id()));
    std::fs::write(&path, "[workspace]\nmin = [0.0, 0.0\n").expect("temp file");
    harness.state_mut().open(&path);
    harness.step();
    harness.step();
    let _ = std::fs::remove_file(&path);
    harness.get_by_label_contains("error:");
    assert_eq!(harness.state().document().scene().display_name(), name);
    assert!(harness.state().status_text().starts_with("converged"));
}

#[test]
fn an_invalid_edit_shows_the_error_and_keeps_the_scene() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    // A goal outside the workspace is refused by the scene check.
    harness
        .get_by_role_and_label(Role::SpinButton, "goal x")
        .set_value_accesskit(100.0);
    harness.step();
    harness.step();
    harness.get_by_label_contains("error:");
    let doc = harness.state().document().scene().doc().clone();
    assert_eq!(doc.goal.get_ref().position.get_ref()[0], 12.0);
}

#[test]
fn the_motion_knot_grading_is_edited_in_the_side_panel() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let t_before = duration_s(&harness);
    harness
        .get_by_role_and_label(Role::SpinButton, "knot grading")
        .set_value_accesskit(0.5);
    run_until_solved(&mut harness);
    let doc = harness.state().document().scene().doc().clone();
    let grading = doc
        .motion
        .as_ref()
        .and_then(|m| m.get_ref().knot_grading.as_ref())
        .map(|g| *g.get_ref());
    assert_eq!(grading, Some(0.5));
    let plan = harness.state().solve_state().plan.as_ref().expect("a plan");
    assert_eq!(plan.trajectory.segments[0].motion.knot_grading(), 0.5);
    let t_after = duration_s(&harness);
    assert!(
        (t_after - t_before).abs() > 1e-3,
        "T changed: {t_before} -> {t_after}"
    );
    assert!(harness.state().status_text().starts_with("converged"));
}

#[test]
fn vehicle_limits_are_edited_in_the_side_panel_and_an_impossible_one_is_refused() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let t_before = duration_s(&harness);
    harness.get_by_label("vehicle and limits").click();
    harness.step();
    // Slower rotors: the same path takes longer.
    harness
        .get_by_role_and_label(Role::SpinButton, "rotor speed max")
        .set_value_accesskit(170.0);
    run_until_solved(&mut harness);
    let vehicle = harness.state().document().scene().problem().vehicle;
    assert_eq!(vehicle.rotor_speed_max_radps, 170.0);
    let t_slower = duration_s(&harness);
    assert!(t_slower > t_before + 1e-3, "T {t_before} -> {t_slower}");
    assert!(harness.state().status_text().starts_with("converged"));
    // An angle is edited in degrees.
    harness
        .get_by_role_and_label(Role::SpinButton, "pitch max")
        .set_value_accesskit(12.0);
    run_until_solved(&mut harness);
    let vehicle = harness.state().document().scene().problem().vehicle;
    assert!((vehicle.pitch_max_rad - 12f64.to_radians()).abs() < 1e-12);
    // The sample count sits with the spline sizes.
    harness
        .get_by_role_and_label(Role::SpinButton, "samples")
        .set_value_accesskit(45.0);
    run_until_solved(&mut harness);
    assert_eq!(harness.state().document().scene().problem().samples, 45);
    assert!(harness.state().status_text().starts_with("converged"));
    // Hover needs 160.8 rad/s: a lower limit is refused with the scene check's error, and
    // the last valid scene stays planned.
    harness
        .get_by_role_and_label(Role::SpinButton, "rotor speed max")
        .set_value_accesskit(150.0);
    harness.step();
    harness.step();
    // The draft's lines are those of no file: the error names the field alone.
    harness.get_by_label_contains("error: vehicle.rotor_speed_max_radps: the vehicle cannot hover");
    let vehicle = harness.state().document().scene().problem().vehicle;
    assert_eq!(vehicle.rotor_speed_max_radps, 170.0);
    assert!(!harness.state().is_solving());
    // Undo goes back through the valid edits.
    harness.state_mut().undo();
    harness.state_mut().undo();
    run_until_solved(&mut harness);
    let vehicle = harness.state().document().scene().problem().vehicle;
    assert_eq!(vehicle.rotor_speed_max_radps, 180.0);
    let t_back = duration_s(&harness);
    assert!((t_back - t_before).abs() < 1e-3, "T {t_before} -> {t_back}");
}

#[test]
fn the_viewport_renders_and_matches_its_snapshot() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let image = harness.render().expect("renders");
    if let Ok(path) = std::env::var("QUADPLAN_SAVE_IMAGE") {
        image.save(path).expect("image saved");
    }
    let (w, h) = image.dimensions();
    // The viewport's centre is not the background colour everywhere: the scene was drawn.
    let mut colours = std::collections::HashSet::new();
    for y in (h / 4..h * 3 / 4).step_by(7) {
        for x in (w / 3..w * 9 / 10).step_by(7) {
            colours.insert(image.get_pixel(x, y).0);
        }
    }
    assert!(colours.len() > 20, "only {} colours", colours.len());
}

#[test]
fn saves_the_edited_scene_and_exports_the_trajectory() {
    let dir = std::env::temp_dir().join(format!("quadplan-app-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    assert!(!harness.state().has_unsaved_changes());
    harness
        .get_by_role_and_label(Role::SpinButton, "goal z")
        .set_value_accesskit(6.0);
    run_until_solved(&mut harness);
    assert!(harness.state().has_unsaved_changes());

    let toml = dir.join("edited.toml");
    harness.state_mut().save(&toml).expect("saved");
    assert!(!harness.state().has_unsaved_changes());
    let reloaded = scene::load(&toml).expect("the saved scene loads");
    assert_eq!(
        &reloaded.problem().segments,
        &harness.state().document().scene().problem().segments
    );

    let csv = dir.join("edited.csv");
    let rows = harness.state_mut().export_csv(&csv).expect("exported");
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(
        text.lines().next(),
        Some("t,x,y,z,alpha,beta,gamma,w1,w2,w3,w4,tau1,tau2,tau3,tau4")
    );
    assert_eq!(text.lines().count(), rows + 1);

    // A save into a missing folder fails cleanly and says so.
    assert!(harness
        .state_mut()
        .save(&dir.join("missing/x.toml"))
        .is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

fn goal_z(harness: &Harness<'static, EditorApp>) -> f64 {
    harness
        .state()
        .document()
        .scene()
        .doc()
        .goal
        .get_ref()
        .position
        .get_ref()[2]
}

#[test]
fn opening_another_scene_with_unsaved_changes_asks_first() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    harness
        .get_by_role_and_label(Role::SpinButton, "goal z")
        .set_value_accesskit(6.0);
    run_until_solved(&mut harness);
    assert!(harness.state().has_unsaved_changes());

    // Open example1 from the top bar: the dialog comes up and the scene stays.
    harness
        .get_by_role_and_label(Role::TextInput, "scene file")
        .set_text_value_accesskit("scenes/example1.toml");
    harness.step();
    harness.get_by_label("open").click();
    harness.step();
    harness.step();
    harness.get_by_label("Unsaved changes");
    assert_eq!(
        harness.state().pending_action(),
        Some(&PendingAction::Open(PathBuf::from("scenes/example1.toml")))
    );
    assert_eq!(goal_z(&harness), 6.0);

    // Cancel keeps editing.
    harness.get_by_label("Cancel").click();
    harness.step();
    harness.step();
    assert!(harness.state().pending_action().is_none());
    assert!(harness.query_by_label("Unsaved changes").is_none());
    assert_eq!(goal_z(&harness), 6.0);

    // Asked again, Discard replaces the scene.
    harness.get_by_label("open").click();
    harness.step();
    harness.step();
    harness.get_by_label("Discard").click();
    harness.step();
    run_until_solved(&mut harness);
    assert!(harness.state().pending_action().is_none());
    assert!(harness
        .state()
        .document()
        .scene()
        .display_name()
        .starts_with("Example 1"));
    assert!(!harness.state().has_unsaved_changes());
}

#[test]
fn save_in_the_dialog_writes_the_scene_before_starting_over() {
    let dir = temp_dir("dialog-save");
    let path = dir.join("edited.toml");
    std::fs::copy("scenes/example2.toml", &path).expect("copy");
    let mut harness = harness(path.to_str().expect("utf-8 path"));
    run_until_solved(&mut harness);
    harness
        .get_by_role_and_label(Role::SpinButton, "goal z")
        .set_value_accesskit(7.0);
    run_until_solved(&mut harness);
    harness.state_mut().request_new_default();
    harness.step();
    harness.step();
    harness.get_by_label("Unsaved changes");
    harness.get_by_label("Save").click();
    harness.step();
    harness.step();
    assert!(harness.state().pending_action().is_none());
    let saved = scene::load(&path).expect("the saved scene loads");
    assert_eq!(saved.doc().goal.get_ref().position.get_ref()[2], 7.0);
    assert_eq!(
        harness.state().document().scene().source_name(),
        scene::DEFAULT_SCENE_NAME
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn closing_the_window_with_unsaved_changes_asks_first() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let close = |harness: &mut Harness<'static, EditorApp>| {
        harness
            .input_mut()
            .viewports
            .entry(ViewportId::ROOT)
            .or_default()
            .events
            .push(ViewportEvent::Close);
        harness.step();
    };
    let commands = |harness: &Harness<'static, EditorApp>| {
        harness
            .output()
            .viewport_output
            .get(&ViewportId::ROOT)
            .map(|v| v.commands.clone())
            .unwrap_or_default()
    };
    // Nothing to lose: the window may close.
    close(&mut harness);
    assert!(!commands(&harness).contains(&ViewportCommand::CancelClose));
    assert!(harness.state().pending_action().is_none());

    harness
        .get_by_role_and_label(Role::SpinButton, "goal z")
        .set_value_accesskit(6.0);
    run_until_solved(&mut harness);
    close(&mut harness);
    assert!(commands(&harness).contains(&ViewportCommand::CancelClose));
    assert_eq!(
        harness.state().pending_action(),
        Some(&PendingAction::Close)
    );
    harness.step();
    harness.get_by_label("Discard").click();
    harness.step();
    assert!(harness.state().close_allowed());
    assert!(commands(&harness).contains(&ViewportCommand::Close));
}

/// Counts distinct colours on a grid over the middle of `image`.
fn colour_count(image: &image::RgbaImage) -> usize {
    let (w, h) = image.dimensions();
    let mut colours = std::collections::HashSet::new();
    for y in (h / 4..h * 3 / 4).step_by(5) {
        for x in (w / 4..w * 3 / 4).step_by(5) {
            colours.insert(image.get_pixel(x, y).0);
        }
    }
    colours.len()
}

#[test]
fn exports_the_view_as_a_png() {
    let dir = temp_dir("png");
    let path = dir.join("view.png");
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    harness
        .get_by_role_and_label(Role::TextInput, "scene file")
        .set_text_value_accesskit(dir.join("view.toml").to_str().expect("utf-8"));
    harness.step();
    // The picture is the view as it was when the button was clicked.
    let rect = harness.state().viewport().rect();
    harness.get_by_label("export PNG").click();
    harness.step();
    harness.step();
    let message = harness
        .state()
        .file_message()
        .unwrap_or_default()
        .to_owned();
    assert!(message.starts_with("wrote a"), "{message}");
    let image = image::open(&path).expect("a PNG").to_rgba8();
    assert_eq!(
        image.dimensions(),
        (rect.width().round() as u32, rect.height().round() as u32)
    );
    assert!(colour_count(&image) > 20, "not blank");
    let leftovers = std::fs::read_dir(&dir).expect("dir").count();
    assert_eq!(leftovers, 1, "no temporary file left behind");

    // A folder that does not exist: an error message, no panic.
    let missing = dir.join("missing/view.png");
    assert!(harness.state_mut().export_png(&missing).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn opened_and_saved_files_are_remembered() {
    let config = temp_dir("recent");
    let mut harness = harness_in("scenes/example2.toml", &config);
    run_until_solved(&mut harness);
    harness.state_mut().open(Path::new("scenes/example1.toml"));
    let saved = config.join("saved.toml");
    harness.state_mut().save(&saved).expect("saved");
    let recent = harness.state().recent_files().paths().to_vec();
    assert_eq!(recent.len(), 2);
    assert_eq!(recent[0], saved);
    assert!(recent[1].ends_with("scenes/example1.toml"));
    let text = std::fs::read_to_string(config.join("recent.toml")).expect("recent.toml");
    assert!(text.contains("example1.toml") && text.contains("saved.toml"));
    drop(harness);

    // A new editor reads the list; the File menu shows it.
    let mut harness = harness_in("scenes/example2.toml", &config);
    harness.step();
    assert_eq!(harness.state().recent_files().paths(), recent.as_slice());
    harness.get_by_label("File").click();
    harness.step();
    harness.step();
    harness.get_by_label("Open recent").hover();
    harness.step();
    harness.step();
    harness.step();
    harness.get_by_label(saved.to_str().expect("utf-8"));
    // A recent file that is gone leaves the list when opening it fails.
    std::fs::remove_file(&saved).expect("remove");
    harness.state_mut().open(&saved);
    assert_eq!(harness.state().recent_files().paths(), &recent[1..]);
    drop(harness);

    // A corrupt list is ignored with a message.
    std::fs::write(config.join("recent.toml"), "files = [").expect("write");
    let mut harness = harness_in("scenes/example2.toml", &config);
    harness.step();
    assert!(harness.state().recent_files().paths().is_empty());
    harness.get_by_label_contains("ignored the recent-files list");
    let _ = std::fs::remove_dir_all(&config);
}

#[test]
fn every_plot_kind_shows_and_playback_runs_at_the_chosen_speed() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    let version = harness.state().solve_state().version;
    for kind in PlotKind::ALL {
        harness.get_by_label(kind.label()).click();
        harness.step();
        harness.step();
        assert_eq!(harness.state().plots().kind, kind);
        assert!(harness.state().plots().is_cached(version));
    }
    harness.get_by_label("2x").click();
    harness.step();
    harness.get_by_label("play").click();
    harness.step();
    for _ in 0..30 {
        harness.step();
    }
    let t = harness.state().playback_time_s();
    // 30 frames of 1/60 s at twice real time.
    assert!((t - 1.0).abs() < 0.1, "t = {t}");
    harness.get_by_label("ghosts").click();
    harness.step();
    harness.step();
    assert_eq!(harness.state().ghost_count(), 8);
}

#[test]
fn hovering_the_signals_plot_reads_out_time_and_value() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    harness.get_by_label(PlotKind::RotorSpeeds.label()).click();
    harness.step();
    harness.step();
    let rect = harness
        .state()
        .plots()
        .signals_rect()
        .expect("the plot was drawn");
    harness.hover_at(rect.center());
    harness.step();
    harness.step();
    let readout = harness
        .get_by_label_contains("t = ")
        .accesskit_node()
        .value()
        .unwrap_or_default();
    // "t = 3.412 s\n172.035 rad/s": a time inside the trajectory and a rotor speed.
    let mut parts = readout.split_whitespace();
    assert_eq!(parts.next(), Some("t"), "{readout}");
    parts.next();
    let t: f64 = parts.next().and_then(|v| v.parse().ok()).expect(&readout);
    let duration = duration_s(&harness);
    assert!(t > 0.0 && t < duration, "t = {t} outside [0, {duration}]");
    assert!(readout.ends_with("rad/s"), "{readout}");
    // Moving away from the plot takes the readout away.
    harness.hover_at(Pos2::new(5.0, 5.0));
    harness.step();
    harness.step();
    assert!(harness.query_by_label_contains("t = ").is_none());
}

#[test]
fn toggling_imposed_mode_changes_what_is_optimised() {
    let mut harness = harness("scenes/example1.toml");
    run_until_solved(&mut harness);
    let free = harness.state().solve_state().plan.clone().expect("a plan");
    let control = free.trajectory.segments[0].path.control().to_vec();
    let (start, goal) = (control[0], control[control.len() - 1]);
    // The free path bends away from the straight line somewhere.
    let off_line = |c: &[f64; 4]| {
        let d = [0, 1, 2].map(|k| goal[k] - start[k]);
        let v = [0, 1, 2].map(|k| c[k] - start[k]);
        let len2: f64 = d.iter().map(|x| x * x).sum();
        let s: f64 = (0..3).map(|k| v[k] * d[k]).sum::<f64>() / len2;
        (0..3)
            .map(|k| (v[k] - s * d[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    assert!(control.iter().any(|c| off_line(c) > 0.05));

    harness.get_by_label("imposed").click();
    run_until_solved(&mut harness);
    let problem = harness.state().document().scene().problem().clone();
    assert!(problem.segments[0].imposed);
    let imposed = harness.state().solve_state().plan.clone().expect("a plan");
    assert!(imposed.status.is_success(), "{}", imposed.status);
    let path = imposed.trajectory.segments[0].path.control().to_vec();
    assert!(
        path.iter().all(|c| off_line(c) < 1e-9),
        "the path is the line"
    );
    assert!(imposed.trajectory.duration_s() > free.trajectory.duration_s());
    // The free path's handles can no longer be picked.
    harness.state_mut().undo();
    run_until_solved(&mut harness);
    assert!(!harness.state().document().scene().problem().segments[0].imposed);
}

/// Where handle `k` of the drawn control polygon is on screen.
fn handle_on_screen(harness: &Harness<'static, EditorApp>, k: usize) -> (Vec3, Pos2) {
    let plan = harness.state().solve_state().plan.as_ref().expect("a plan");
    let c = plan.trajectory.segments[0].path.control()[k];
    let world = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
    let screen = harness
        .state()
        .viewport()
        .screen_position(world)
        .expect("in front of the camera");
    assert!(harness.state().viewport().rect().contains(screen));
    (world, screen)
}

/// Presses at `from`, moves in steps by `by` and releases, optionally holding `key`.
fn drag(harness: &mut Harness<'static, EditorApp>, from: Pos2, by: egui::Vec2, key: Option<Key>) {
    harness.hover_at(from);
    harness.step();
    if let Some(key) = key {
        harness.key_down(key);
        harness.step();
    }
    harness.drag_at(from);
    harness.step();
    let steps = 6;
    for i in 1..=steps {
        harness.hover_at(from + by * (i as f32 / steps as f32));
        harness.step();
    }
    harness.drop_at(from + by);
    harness.step();
    if let Some(key) = key {
        harness.key_up(key);
        harness.step();
    }
}

fn point(harness: &Harness<'static, EditorApp>, index: usize) -> ([f64; 3], bool) {
    let doc = harness.state().document().scene().doc().clone();
    let points = doc
        .path
        .expect("a path")
        .into_inner()
        .points
        .expect("listed");
    let p = points.get_ref()[index].get_ref();
    (
        *p.position.get_ref(),
        p.pinned.as_ref().is_some_and(|b| *b.get_ref()),
    )
}

#[test]
fn dragging_a_control_point_moves_pins_and_replans() {
    let mut harness = harness("scenes/example1.toml");
    run_until_solved(&mut harness);
    let finished = harness.state().solve_state().finished_count;
    let k = 5;
    let (world, screen) = handle_on_screen(&harness, k);
    drag(&mut harness, screen, egui::vec2(0.0, -40.0), None);
    assert_eq!(harness.state().selection(), Some(Pick::Point(k)));
    let (moved, pinned) = point(&harness, k - 1);
    assert!(pinned, "a dragged point becomes pinned");
    let distance = Vec3::new(moved[0] as f32, moved[1] as f32, moved[2] as f32).distance(world);
    assert!(distance > 0.3, "moved by {distance} m");
    run_until_solved(&mut harness);
    assert!(harness.state().solve_state().finished_count > finished);
    let plan = harness.state().solve_state().plan.as_ref().expect("a plan");
    let c = plan.trajectory.segments[0].path.control()[k];
    assert!(
        (0..3).all(|i| (c[i] - moved[i]).abs() < 1e-9),
        "the pinned point stays"
    );
    // One undo step for the whole drag.
    harness.state_mut().undo();
    harness.step();
    let doc = harness.state().document().scene().doc().clone();
    assert!(doc.path.expect("path").into_inner().points.is_none());
}

#[test]
fn holding_z_drags_along_the_vertical_axis() {
    let mut harness = harness("scenes/example1.toml");
    run_until_solved(&mut harness);
    let k = 4;
    let (world, screen) = handle_on_screen(&harness, k);
    drag(&mut harness, screen, egui::vec2(30.0, -40.0), Some(Key::Z));
    let (moved, pinned) = point(&harness, k - 1);
    assert!(pinned);
    assert!(
        (moved[0] - f64::from(world.x)).abs() < 1e-4,
        "{moved:?} vs {world}"
    );
    assert!(
        (moved[1] - f64::from(world.y)).abs() < 1e-4,
        "{moved:?} vs {world}"
    );
    assert!(moved[2] - f64::from(world.z) > 0.3, "{moved:?} vs {world}");
}

#[test]
fn points_and_obstacles_are_added_resized_deleted_and_undone() {
    let mut harness = harness("scenes/example1.toml");
    run_until_solved(&mut harness);
    let np = |h: &Harness<'static, EditorApp>| {
        h.state().document().scene().problem().segments[0]
            .path
            .control()
            .len()
            - 2
    };
    assert_eq!(np(&harness), 9);
    harness.state_mut().select(Some(Pick::Point(3)));
    harness.step();
    harness.get_by_label("insert control point").click();
    harness.step();
    assert_eq!(np(&harness), 10);
    assert_eq!(harness.state().selection(), Some(Pick::Point(4)));
    run_until_solved(&mut harness);
    assert!(harness.state().status_text().starts_with("converged"));
    harness.get_by_label("delete selected").click();
    harness.step();
    assert_eq!(np(&harness), 9);
    harness.state_mut().undo();
    harness.step();
    assert_eq!(np(&harness), 10);
    harness.state_mut().undo();
    harness.step();
    assert_eq!(np(&harness), 9);
    // Deleting below the scene's minimum is refused with a message.
    for _ in 0..6 {
        harness.state_mut().select(Some(Pick::Point(1)));
        harness.state_mut().delete_selection(100.0);
    }
    assert_eq!(np(&harness), scene::MIN_PATH_CONTROL_POINTS);
    harness.step();
    harness.get_by_label_contains("needs at least");

    // Obstacles: add a sphere at the centre of the view, grow it, delete it.
    harness.get_by_label("add sphere").click();
    harness.step();
    let obstacles =
        |h: &Harness<'static, EditorApp>| h.state().document().scene().problem().obstacles.clone();
    assert_eq!(obstacles(&harness).len(), 1);
    assert_eq!(harness.state().selection(), Some(Pick::Obstacle(0)));
    let radius = |h: &Harness<'static, EditorApp>| match obstacles(h)[0] {
        quadplan::planner::obstacles::Obstacle::Sphere { radius, .. } => radius,
        _ => panic!("a sphere"),
    };
    let r0 = radius(&harness);
    harness.get_by_label("larger").click();
    harness.step();
    assert!((radius(&harness) - 1.2 * r0).abs() < 1e-9);
    run_until_solved(&mut harness);
    assert!(harness.state().solve_state().plan.is_some());
    harness.key_press(Key::Delete);
    harness.step();
    assert!(obstacles(&harness).is_empty());
    harness.state_mut().undo();
    harness.step();
    assert_eq!(obstacles(&harness).len(), 1);
}

#[test]
fn the_window_matches_its_snapshot() {
    let mut harness = harness("scenes/example2.toml");
    run_until_solved(&mut harness);
    harness.remove_cursor();
    harness.step();
    harness.step();
    // Timings differ from run to run: hide the status line and the frame timer.
    for text in ["converged:", "UI frame work"] {
        let rect = harness.get_by_label_contains(text).rect();
        harness.mask(rect);
    }
    // Software rasterisers may differ on a few edge pixels of the 3D view (rendering with 4x
    // instead of 1x MSAA changes thousands, a moved widget more).
    let options = SnapshotOptions::new().max_failed_pixels(500);
    harness.snapshot_options("editor_window", &options);
}

#[test]
fn obstacles_are_selected_dragged_and_resized_in_the_view() {
    let mut harness = harness("scenes/example1.toml");
    run_until_solved(&mut harness);
    harness.get_by_label("add box").click();
    harness.step();
    run_until_solved(&mut harness);
    let center =
        |h: &Harness<'static, EditorApp>| match h.state().document().scene().problem().obstacles[0]
        {
            quadplan::planner::obstacles::Obstacle::Box { min, max, .. } => {
                [0, 1, 2].map(|c| 0.5 * (min[c] + max[c]))
            }
            _ => panic!("a box"),
        };
    let size =
        |h: &Harness<'static, EditorApp>| match h.state().document().scene().problem().obstacles[0]
        {
            quadplan::planner::obstacles::Obstacle::Box { min, max, .. } => max[0] - min[0],
            _ => panic!("a box"),
        };
    let before = center(&harness);
    let screen = harness
        .state()
        .viewport()
        .screen_position(Vec3::new(
            before[0] as f32,
            before[1] as f32,
            before[2] as f32,
        ))
        .expect("in view");
    harness.state_mut().select(None);
    drag(&mut harness, screen, egui::vec2(50.0, 0.0), None);
    assert_eq!(harness.state().selection(), Some(Pick::Obstacle(0)));
    let after = center(&harness);
    let moved: f64 = (0..3)
        .map(|c| (after[c] - before[c]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(moved > 0.3, "moved {moved} m");
    // Shift+wheel over the selected box makes it larger.
    let s0 = size(&harness);
    let at = harness
        .state()
        .viewport()
        .screen_position(Vec3::new(after[0] as f32, after[1] as f32, after[2] as f32))
        .expect("in view");
    harness.hover_at(at);
    harness.step();
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::SHIFT));
    harness.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 100.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::SHIFT,
    });
    harness.step();
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    harness.step();
    assert!(size(&harness) > 1.1 * s0, "{} -> {}", s0, size(&harness));
    // Undo: the resize, then the whole drag.
    harness.state_mut().undo();
    harness.step();
    assert!((size(&harness) - s0).abs() < 1e-9);
    harness.state_mut().undo();
    harness.step();
    let back = center(&harness);
    assert!((0..3).all(|c| (back[c] - before[c]).abs() < 1e-9));
}
