//! The editor window: thin glue between the document, the worker, the viewport and the panels.

use super::document::{materialize_points, move_point, Document};
use super::frame_timer::FrameTimer;
use super::plots::{plots_ui, PlotKind};
use super::scene_panel::scene_ui;
use super::solve_state::SolveState;
use super::viewport::{Viewport, ViewportAction};
use super::worker::Worker;
use crate::draw::{draw_scene, DrawOptions};
use crate::scene::Scene;
use eframe::egui;

/// Playback of the planned trajectory.
#[derive(Debug, Clone, Copy, Default)]
struct Playback {
    t_s: f64,
    playing: bool,
}

/// The interactive editor (an [`eframe::App`]).
pub struct EditorApp {
    document: Document,
    worker: Worker,
    solve: SolveState,
    viewport: Viewport,
    planned_revision: Option<u64>,
    playback: Playback,
    plot_kind: PlotKind,
    open_path: String,
    frame_timer: FrameTimer,
    saved_revision: u64,
    file_message: Option<String>,
}

impl EditorApp {
    /// Opens the editor on `scene`; the first solve starts on the first frame.
    pub fn new(cc: &eframe::CreationContext<'_>, scene: Scene) -> Self {
        let ctx = cc.egui_ctx.clone();
        let worker = Worker::new(Some(Box::new(move || ctx.request_repaint())));
        Self {
            open_path: scene.source_name().to_owned(),
            document: Document::new(scene),
            worker,
            solve: SolveState::default(),
            viewport: Viewport::new(),
            planned_revision: None,
            playback: Playback::default(),
            plot_kind: PlotKind::default(),
            frame_timer: FrameTimer::default(),
            saved_revision: 0,
            file_message: None,
        }
    }

    /// The status line (iteration, T, violation, solve time, outcome).
    pub fn status_text(&self) -> String {
        self.solve.status_text()
    }

    /// The edited scene.
    pub fn document(&self) -> &Document {
        &self.document
    }

    /// What is known about planning.
    pub fn solve_state(&self) -> &SolveState {
        &self.solve
    }

    /// Whether a solve is requested or running for the current scene.
    pub fn is_solving(&self) -> bool {
        self.solve.running || self.planned_revision != Some(self.document.revision())
    }

    /// Opens a scene file; an invalid one leaves the current scene and shows the error.
    pub fn open(&mut self, path: &std::path::Path) {
        if self.document.open(path).is_ok() {
            self.viewport.reframe();
            self.solve = SolveState::default();
            self.saved_revision = self.document.revision();
        }
    }

    /// Whether the scene changed since it was opened or saved.
    pub fn has_unsaved_changes(&self) -> bool {
        self.document.revision() != self.saved_revision
    }

    /// Saves the current (valid) scene as TOML to `path`, atomically.
    ///
    /// # Errors
    /// When the file cannot be written; the previous file is then untouched.
    pub fn save(&mut self, path: &std::path::Path) -> Result<(), String> {
        let text = crate::scene::to_toml(self.document.scene());
        let result = crate::atomic::write_atomic(path, |w| w.write_all(text.as_bytes()))
            .map_err(|e| format!("cannot save {}: {e}", path.display()));
        match &result {
            Ok(()) => {
                self.saved_revision = self.document.revision();
                self.file_message = Some(format!("saved {}", path.display()));
            }
            Err(e) => self.file_message = Some(e.clone()),
        }
        result
    }

    /// Writes the current trajectory as the planner's CSV (every 10 ms) to `path`, atomically.
    ///
    /// # Errors
    /// When there is no trajectory yet or the file cannot be written.
    pub fn export_csv(&mut self, path: &std::path::Path) -> Result<usize, String> {
        let result = match self.solve.trajectory() {
            Some(trajectory) => {
                crate::cli::write_csv_atomic(path, trajectory, 0.01).map_err(|e| format!("{e:#}"))
            }
            None => Err("no trajectory to export yet".to_owned()),
        };
        self.file_message = Some(match &result {
            Ok(rows) => format!("wrote {rows} rows to {}", path.display()),
            Err(e) => e.clone(),
        });
        result
    }

    /// Undoes the last edit (Ctrl+Z); the scene is re-planned.
    pub fn undo(&mut self) {
        self.document.undo();
    }

    /// Redoes an undone edit (Ctrl+Shift+Z); the scene is re-planned.
    pub fn redo(&mut self) {
        self.document.redo();
    }

    fn poll_worker(&mut self) {
        let vehicle = self.document.scene().problem().vehicle;
        for event in self.worker.poll() {
            self.solve.apply(event, &vehicle);
        }
    }

    fn replan_if_changed(&mut self) {
        let revision = self.document.revision();
        if self.planned_revision == Some(revision) {
            return;
        }
        let scene = self.document.scene();
        let warm = self.solve.warm_start();
        self.worker.request(
            scene.problem().clone(),
            scene.plan_settings().clone(),
            warm.clone(),
        );
        self.solve.restart(warm);
        self.planned_revision = Some(revision);
    }

    fn shortcuts(&mut self, ui: &egui::Ui) {
        let redo = egui::KeyboardShortcut::new(
            egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
            egui::Key::Z,
        );
        let undo = egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z);
        if ui.input_mut(|i| i.consume_shortcut(&redo)) {
            self.document.redo();
        } else if ui.input_mut(|i| i.consume_shortcut(&undo)) {
            self.document.undo();
        }
    }

    fn top_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = ui.label("scene file");
            ui.add(egui::TextEdit::singleline(&mut self.open_path).desired_width(260.0))
                .labelled_by(label.id);
            if ui.button("open").clicked() {
                let path = std::path::PathBuf::from(self.open_path.trim());
                self.open(&path);
            }
            let save_label = if self.has_unsaved_changes() {
                "save*"
            } else {
                "save"
            };
            if ui
                .button(save_label)
                .on_hover_text("write the scene (TOML) to the file named on the left")
                .clicked()
            {
                let path = std::path::PathBuf::from(self.open_path.trim());
                // The outcome is shown in the top bar.
                let _ = self.save(&path);
            }
            if ui
                .button("export CSV")
                .on_hover_text("the trajectory every 10 ms, next to the scene file")
                .clicked()
            {
                let path = std::path::PathBuf::from(self.open_path.trim()).with_extension("csv");
                let _ = self.export_csv(&path);
            }
            ui.separator();
            if ui
                .add_enabled(self.document.can_undo(), egui::Button::new("undo"))
                .clicked()
            {
                self.document.undo();
            }
            if ui
                .add_enabled(self.document.can_redo(), egui::Button::new("redo"))
                .clicked()
            {
                self.document.redo();
            }
            ui.separator();
            ui.label(self.document.scene().display_name().to_owned());
            ui.separator();
            ui.weak(self.frame_timer.text());
        });
        ui.label(self.solve.status_text());
        if let Some(message) = &self.file_message {
            ui.weak(message.clone());
        }
        if let Some(error) = self.document.error() {
            ui.colored_label(ui.visuals().error_fg_color, format!("error: {error}"));
        }
        if let Some(error) = self.viewport.error() {
            ui.colored_label(ui.visuals().error_fg_color, error.to_owned());
        }
    }

    fn playback_ui(&mut self, ui: &mut egui::Ui, total_s: f64) {
        ui.horizontal(|ui| {
            let text = if self.playback.playing {
                "pause"
            } else {
                "play"
            };
            if ui.button(text).clicked() {
                self.playback.playing = !self.playback.playing;
            }
            self.playback.t_s = self.playback.t_s.clamp(0.0, total_s.max(0.0));
            ui.add(
                egui::Slider::new(&mut self.playback.t_s, 0.0..=total_s.max(1e-3))
                    .text("t (s)")
                    .max_decimals(2),
            );
        });
        if self.playback.playing {
            let dt = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
            self.playback.t_s += dt;
            if self.playback.t_s > total_s {
                self.playback.t_s = 0.0;
            }
            ui.ctx().request_repaint();
        }
    }

    fn apply_viewport_action(&mut self, action: ViewportAction, now_s: f64) {
        match action {
            ViewportAction::MovePoint { index, position } => {
                let control: Vec<[f64; 4]> = self
                    .solve
                    .trajectory()
                    .and_then(|t| t.segments.first())
                    .map(|s| s.path.control().to_vec())
                    .unwrap_or_default();
                let draft = self.document.draft_mut();
                materialize_points(draft, &control);
                // Index 0 is the start: interior point k is handle k + 1.
                if index > 0 && move_point(draft, index - 1, position) {
                    self.document.commit(now_s);
                }
            }
        }
    }
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = std::time::Instant::now();
        self.poll_worker();
        self.shortcuts(ui);
        let now_s = ui.input(|i| i.time);

        egui::Panel::top("quadplan top").show(ui, |ui| self.top_ui(ui));

        let control: Vec<[f64; 4]> = self
            .solve
            .trajectory()
            .and_then(|t| t.segments.first())
            .map(|s| s.path.control().to_vec())
            .or_else(|| {
                self.document
                    .scene()
                    .problem()
                    .segments
                    .first()
                    .map(|s| s.path.control().to_vec())
            })
            .unwrap_or_default();
        egui::Panel::left("quadplan scene")
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    if scene_ui(ui, self.document.draft_mut(), &control) {
                        self.document.commit(now_s);
                    }
                });
            });

        let total_s = self.solve.trajectory().map_or(0.0, |t| t.duration_s());
        egui::Panel::bottom("quadplan plots")
            .default_size(220.0)
            .show(ui, |ui| {
                self.playback_ui(ui, total_s);
                plots_ui(
                    ui,
                    &mut self.plot_kind,
                    self.solve.trajectory(),
                    &self.solve.history,
                    self.playback.t_s,
                );
            });

        let options = DrawOptions {
            vehicle_time_s: Some(self.playback.t_s),
            highlighted_control_point: self.viewport.hovered_point,
            ..DrawOptions::default()
        };
        let draw = draw_scene(
            self.document.scene().problem(),
            self.solve.trajectory(),
            &options,
        );
        let action = egui::CentralPanel::default()
            .show(ui, |ui| {
                self.viewport
                    .viewport_ui(ui, frame.wgpu_render_state(), &draw)
            })
            .inner;
        if let Some(action) = action {
            self.apply_viewport_action(action, now_s);
        }

        self.replan_if_changed();
        if self.solve.running {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        self.frame_timer.record(started);
    }
}
