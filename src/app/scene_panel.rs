//! The side panel: the scene document as numbers. Every widget edits the draft document; the
//! editor re-validates and re-plans when it changed.

use super::document::{
    materialize_points, path_mode, set_free_count, set_path_mode, spanned, sync_imposed_ends,
};
use super::edits::set_box_size;
use super::picking::Pick;
use super::vehicle_panel::vehicle_ui;
use crate::planner::trajectory::MAX_KNOT_GRADING;
use crate::scene::schema::{
    MotionDoc, ObstacleDoc, PathMode, PoseDoc, SceneDoc, ShapeKind, SolverDoc,
};
use crate::scene::{DEFAULT_MOTION_CONTROL_POINTS, DEFAULT_PATH_CONTROL_POINTS, DEFAULT_SAMPLES};
use eframe::egui;
use toml::Spanned;

/// Drag speed of positions (m per point dragged).
const POSITION_SPEED: f64 = 0.02;

/// Most constraint samples the side panel offers (a scene file may set up to
/// [`crate::scene::MAX_SAMPLES`]): beyond it a re-plan takes seconds.
const MAX_EDITED_SAMPLES: i64 = 1000;

/// Drag speed of angles (rad per point dragged).
const ANGLE_SPEED: f64 = 0.005;

/// Gives a number widget's `response` the accessible name `name` (so tests and screen readers
/// find it) and that name as its hover text.
pub(super) fn named(response: egui::Response, name: &str, value: f64) -> egui::Response {
    let response = response.on_hover_text(name);
    response.widget_info(|| {
        let mut info = egui::WidgetInfo::drag_value(true, value);
        info.label = Some(name.to_owned());
        info
    });
    response
}

/// A `DragValue` named `name` (see [`named`]).
fn number_ui(ui: &mut egui::Ui, name: &str, value: &mut f64, speed: f64) -> bool {
    let response = ui.add(egui::DragValue::new(value).speed(speed).max_decimals(3));
    named(response, name, *value).changed()
}

/// Three number fields named `{name} x`, `{name} y` and `{name} z`.
pub(super) fn vec3_ui(ui: &mut egui::Ui, name: &str, v: &mut [f64; 3]) -> bool {
    let mut changed = false;
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        changed |= number_ui(ui, &format!("{name} {axis}"), &mut v[c], POSITION_SPEED);
    }
    changed
}

fn pose_ui(ui: &mut egui::Ui, name: &str, pose: &mut Spanned<PoseDoc>) -> bool {
    let pose = pose.get_mut();
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label(name);
        changed |= vec3_ui(ui, name, pose.position.get_mut());
        let mut yaw = pose
            .yaw_rad
            .as_ref()
            .map(|y| *y.get_ref())
            .or_else(|| pose.yaw_deg.as_ref().map(|d| d.get_ref().to_radians()))
            .unwrap_or(0.0);
        if number_ui(ui, &format!("{name} yaw"), &mut yaw, ANGLE_SPEED) {
            pose.yaw_rad = Some(spanned(yaw));
            pose.yaw_deg = None;
            changed = true;
        }
    });
    changed
}

/// Shows the scene's numbers; returns true when the draft changed.
///
/// `control` is the first segment's current path control polygon (start and goal included),
/// used to list a free path's points when the file does not. Clicking a point's or an
/// obstacle's name selects it.
pub fn scene_ui(
    ui: &mut egui::Ui,
    doc: &mut SceneDoc,
    control: &[[f64; 4]],
    selection: &mut Option<Pick>,
) -> bool {
    let mut changed = false;
    egui::CollapsingHeader::new("start and goal")
        .default_open(true)
        .show(ui, |ui| {
            let mut moved = pose_ui(ui, "start", &mut doc.start);
            moved |= pose_ui(ui, "goal", &mut doc.goal);
            if moved {
                sync_imposed_ends(doc);
                changed = true;
            }
        });
    egui::CollapsingHeader::new("path")
        .default_open(true)
        .show(ui, |ui| changed |= path_ui(ui, doc, control, selection));
    egui::CollapsingHeader::new(format!("obstacles ({})", doc.obstacles.len()))
        .default_open(true)
        .show(ui, |ui| {
            for (i, obstacle) in doc.obstacles.iter_mut().enumerate() {
                changed |= obstacle_ui(ui, i, obstacle.get_mut(), selection);
            }
        });
    changed |= vehicle_ui(ui, doc);
    changed
}

/// A labelled integer field. A value from a file outside `range` is shown as it is and clamped
/// only when edited.
fn count_ui(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut i64,
    range: std::ops::RangeInclusive<i64>,
    hover: Option<&str>,
) -> bool {
    ui.horizontal(|ui| {
        let label = ui.label(label);
        let response = ui
            .add(
                egui::DragValue::new(value)
                    .range(range)
                    .clamp_existing_to_range(false),
            )
            .labelled_by(label.id);
        match hover {
            Some(text) => response.on_hover_text(text),
            None => response,
        }
        .changed()
    })
    .inner
}

fn path_ui(
    ui: &mut egui::Ui,
    doc: &mut SceneDoc,
    control: &[[f64; 4]],
    selection: &mut Option<Pick>,
) -> bool {
    let mut changed = false;
    let mode = path_mode(doc);
    let free_count = doc
        .path
        .as_ref()
        .and_then(|p| p.get_ref().control_points.as_ref())
        .map_or(DEFAULT_PATH_CONTROL_POINTS as i64, |n| *n.get_ref());
    ui.horizontal(|ui| {
        let mut new_mode = mode;
        ui.selectable_value(&mut new_mode, PathMode::Free, "free");
        ui.selectable_value(&mut new_mode, PathMode::Imposed, "imposed");
        if new_mode != mode {
            set_path_mode(doc, new_mode, free_count);
            changed = true;
        }
    });
    if mode == PathMode::Free {
        let mut n = free_count;
        if count_ui(ui, "Np", &mut n, 1..=60, None) {
            set_free_count(doc, n);
            changed = true;
        }
    }
    let motion = doc
        .motion
        .get_or_insert_with(|| spanned(MotionDoc::default()))
        .get_mut();
    let mut n = motion
        .control_points
        .as_ref()
        .map_or(DEFAULT_MOTION_CONTROL_POINTS as i64, |n| *n.get_ref());
    if count_ui(ui, "Nm", &mut n, 1..=60, None) {
        motion.control_points = Some(spanned(n));
        changed = true;
    }
    ui.horizontal(|ui| {
        let label = ui.label("knot grading");
        let mut g = motion.knot_grading.as_ref().map_or(0.0, |g| *g.get_ref());
        if ui
            .add(
                egui::DragValue::new(&mut g)
                    .range(0.0..=MAX_KNOT_GRADING)
                    .speed(0.01)
                    .fixed_decimals(2),
            )
            .labelled_by(label.id)
            .on_hover_text("motion knots crowded towards both ends: 0 uniform")
            .changed()
        {
            motion.knot_grading = Some(spanned(g));
            changed = true;
        }
    });
    let mut n = doc
        .solver
        .as_ref()
        .and_then(|s| s.get_ref().samples.as_ref())
        .map_or(DEFAULT_SAMPLES as i64, |n| *n.get_ref());
    let hover = "constraint samples per leg on the optimisation grid";
    if count_ui(ui, "samples", &mut n, 2..=MAX_EDITED_SAMPLES, Some(hover)) {
        doc.solver
            .get_or_insert_with(|| spanned(SolverDoc::default()))
            .get_mut()
            .samples = Some(spanned(n));
        changed = true;
    }
    if mode != PathMode::Free {
        return changed;
    }
    let listed = doc
        .path
        .as_ref()
        .is_some_and(|p| p.get_ref().points.is_some());
    if !listed {
        if ui
            .button("edit control points")
            .on_hover_text("write the current control points into the scene")
            .clicked()
        {
            materialize_points(doc, control);
            changed = true;
        }
        return changed;
    }
    let Some(points) = doc.path.as_mut().and_then(|p| p.get_mut().points.as_mut()) else {
        return changed;
    };
    egui::Grid::new("quadplan control points")
        .striped(true)
        .show(ui, |ui| {
            for (i, point) in points.get_mut().iter_mut().enumerate() {
                let point = point.get_mut();
                let name = format!("point {}", i + 1);
                let pick = Pick::Point(i + 1);
                if ui
                    .selectable_label(*selection == Some(pick), &name)
                    .on_hover_text("select")
                    .clicked()
                {
                    *selection = Some(pick);
                }
                changed |= vec3_ui(ui, &name, point.position.get_mut());
                let mut yaw = point
                    .yaw_rad
                    .as_ref()
                    .map(|y| *y.get_ref())
                    .or_else(|| point.yaw_deg.as_ref().map(|d| d.get_ref().to_radians()))
                    .unwrap_or(0.0);
                if number_ui(ui, &format!("{name} yaw"), &mut yaw, ANGLE_SPEED) {
                    point.yaw_rad = Some(spanned(yaw));
                    point.yaw_deg = None;
                    changed = true;
                }
                let mut pinned = point.pinned.as_ref().is_some_and(|p| *p.get_ref());
                if ui.checkbox(&mut pinned, "pinned").changed() {
                    point.pinned = Some(spanned(pinned));
                    changed = true;
                }
                ui.end_row();
            }
        });
    changed
}

fn obstacle_ui(
    ui: &mut egui::Ui,
    index: usize,
    obstacle: &mut ObstacleDoc,
    selection: &mut Option<Pick>,
) -> bool {
    let name = format!(
        "obstacle {} ({})",
        index + 1,
        obstacle.shape.get_ref().name()
    );
    let mut changed = false;
    let pick = Pick::Obstacle(index);
    if ui
        .selectable_label(*selection == Some(pick), &name)
        .on_hover_text("select")
        .clicked()
    {
        *selection = Some(pick);
    }
    if *obstacle.shape.get_ref() == ShapeKind::Box {
        let size = match (obstacle.min.as_ref(), obstacle.max.as_ref()) {
            (Some(a), Some(b)) => {
                let (a, b) = (a.get_ref(), b.get_ref());
                Some([0, 1, 2].map(|c| (b[c] - a[c]).abs()))
            }
            _ => None,
        };
        if let Some(mut size) = size {
            let short = format!("obstacle {}", index + 1);
            let mut resized = false;
            ui.horizontal(|ui| {
                ui.label("size");
                resized = vec3_ui(ui, &format!("{short} size"), &mut size);
            });
            if resized && set_box_size(obstacle, size) {
                changed = true;
            }
        }
    }
    ui.horizontal_wrapped(|ui| {
        let short = format!("obstacle {}", index + 1);
        for (key, value) in [
            ("min", obstacle.min.as_mut()),
            ("max", obstacle.max.as_mut()),
            ("center", obstacle.center.as_mut()),
        ] {
            if let Some(v) = value {
                ui.label(key);
                changed |= vec3_ui(ui, &format!("{short} {key}"), v.get_mut());
            }
        }
        if let Some(c) = obstacle.center_xy.as_mut() {
            ui.label("center");
            let c = c.get_mut();
            changed |= number_ui(ui, &format!("{short} center x"), &mut c[0], POSITION_SPEED);
            changed |= number_ui(ui, &format!("{short} center y"), &mut c[1], POSITION_SPEED);
        }
        for (key, value) in [
            ("radius", obstacle.radius.as_mut()),
            ("z min", obstacle.z_min.as_mut()),
            ("z max", obstacle.z_max.as_mut()),
            ("yaw", obstacle.yaw_rad.as_mut()),
        ] {
            if let Some(v) = value {
                ui.label(key);
                changed |= number_ui(ui, &format!("{short} {key}"), v.get_mut(), POSITION_SPEED);
            }
        }
    });
    changed
}
