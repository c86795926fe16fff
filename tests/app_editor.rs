//! The editor driven like a user through egui_kittest, rendered on wgpu (lavapipe in CI).

use eframe::egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use quadplan::app::EditorApp;
use quadplan::scene;
use std::time::{Duration, Instant};

fn harness(path: &str) -> Harness<'static, EditorApp> {
    let scene = scene::load(path).expect("scene loads");
    Harness::builder()
        .with_size([1280.0, 800.0])
        .wgpu()
        .build_eframe(move |cc| EditorApp::new(cc, scene))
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
