//! The editor window: thin glue between the document, the worker, the viewport and the panels.

use super::dialogs::{unsaved_changes_ui, PendingAction, UnsavedChoice};
use super::document::{materialize_points, move_point, path_mode, sync_imposed_ends, Document};
use super::edits::{
    add_obstacle, delete_obstacle, delete_point, insert_point_after, new_obstacle, scale_obstacle,
    set_obstacle_center,
};
use super::frame_timer::FrameTimer;
use super::picking::Pick;
use super::plots::Plots;
use super::recent::{config_dir, RecentFiles};
use super::scene_panel::scene_ui;
use super::solve_state::SolveState;
use super::viewport::{Viewport, ViewportAction};
use super::worker::Worker;
use crate::draw::{draw_scene, vehicle_pose, DrawOptions};
use crate::render::DrawScene;
use crate::scene::schema::{PathMode, ShapeKind};
use crate::scene::{Scene, DEFAULT_SCENE_NAME};
use eframe::egui;
use eframe::egui_wgpu;
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Playback speeds offered (multiples of real time).
pub const PLAYBACK_SPEEDS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// Most ghost poses offered.
const MAX_GHOSTS: usize = 30;

/// Side of a new obstacle (m).
const NEW_OBSTACLE_SIZE_M: f64 = 1.5;

/// Playback of the planned trajectory.
#[derive(Debug, Clone, Copy)]
struct Playback {
    t_s: f64,
    playing: bool,
    speed: f64,
    ghosts: bool,
    ghost_count: usize,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            t_s: 0.0,
            playing: false,
            speed: 1.0,
            ghosts: false,
            ghost_count: 8,
        }
    }
}

/// What is drawn, kept until the scene, the trajectory or the ghosts change; the vehicle and the
/// highlights are set on it every frame.
struct DrawCache {
    key: (u64, u64, usize),
    scene: DrawScene,
}

/// Where the editor keeps things outside the scene.
#[derive(Debug, Clone, Default)]
pub struct EditorOptions {
    /// The file the scene was read from (Save in the unsaved-changes dialog writes it); `None`
    /// for the built-in scene.
    pub scene_path: Option<PathBuf>,
    /// The folder of `recent.toml`; `None` keeps no recent-files list on disk.
    pub config_dir: Option<PathBuf>,
}

impl EditorOptions {
    /// The scene's own file (unless it is the built-in scene) and the user's config folder.
    pub fn for_scene(scene: &Scene) -> Self {
        let name = scene.source_name();
        Self {
            scene_path: (name != DEFAULT_SCENE_NAME).then(|| PathBuf::from(name)),
            config_dir: config_dir(),
        }
    }
}

/// The interactive editor (an [`eframe::App`]).
pub struct EditorApp {
    ctx: egui::Context,
    render_state: Option<egui_wgpu::RenderState>,
    document: Document,
    worker: Worker,
    solve: SolveState,
    viewport: Viewport,
    planned_revision: Option<u64>,
    playback: Playback,
    plots: Plots,
    open_path: String,
    scene_path: Option<PathBuf>,
    frame_timer: FrameTimer,
    saved_revision: u64,
    file_message: Option<String>,
    pending: Option<PendingAction>,
    dialog_error: Option<String>,
    allow_close: bool,
    recent: RecentFiles,
    config_dir: Option<PathBuf>,
    selection: Option<Pick>,
    draw_cache: Option<DrawCache>,
    /// The window title last sent.
    title: String,
    /// Whether the running drag already made its undo step.
    drag_step_open: bool,
    /// Print frame-work statistics to stderr once a second (`QUADPLAN_FRAME_STATS`).
    frame_stats: bool,
}

impl EditorApp {
    /// Opens the editor on `scene`; the first solve starts on the first frame.
    pub fn new(cc: &eframe::CreationContext<'_>, scene: Scene) -> Self {
        let options = EditorOptions::for_scene(&scene);
        Self::with_options(cc, scene, options)
    }

    /// Like [`EditorApp::new`] with explicit options (tests use a temporary config folder).
    pub fn with_options(
        cc: &eframe::CreationContext<'_>,
        scene: Scene,
        options: EditorOptions,
    ) -> Self {
        let ctx = cc.egui_ctx.clone();
        let waker_ctx = ctx.clone();
        let worker = Worker::new(Some(Box::new(move || waker_ctx.request_repaint())));
        let (recent, message) = match &options.config_dir {
            Some(dir) => RecentFiles::load(dir),
            None => (RecentFiles::default(), None),
        };
        if let Some(message) = &message {
            log::warn!("{message}");
        }
        Self {
            ctx,
            render_state: cc.wgpu_render_state.clone(),
            open_path: scene.source_name().to_owned(),
            document: Document::new(scene),
            worker,
            solve: SolveState::default(),
            viewport: Viewport::new(),
            planned_revision: None,
            playback: Playback::default(),
            plots: Plots::default(),
            scene_path: options.scene_path,
            frame_timer: FrameTimer::default(),
            saved_revision: 0,
            file_message: message,
            pending: None,
            dialog_error: None,
            allow_close: false,
            recent,
            config_dir: options.config_dir,
            selection: None,
            draw_cache: None,
            drag_step_open: false,
            title: String::new(),
            frame_stats: std::env::var_os("QUADPLAN_FRAME_STATS").is_some(),
        }
    }

    /// The status line (iteration, T, violation, solve time, outcome).
    pub fn status_text(&self) -> String {
        self.solve.status_text()
    }

    /// The last message about files (saved, exported, or why not).
    pub fn file_message(&self) -> Option<&str> {
        self.file_message.as_deref()
    }

    /// The edited scene.
    pub fn document(&self) -> &Document {
        &self.document
    }

    /// What is known about planning.
    pub fn solve_state(&self) -> &SolveState {
        &self.solve
    }

    /// The 3D view (its camera and where it is on screen).
    pub fn viewport(&self) -> &Viewport {
        &self.viewport
    }

    /// The plots panel.
    pub fn plots(&self) -> &Plots {
        &self.plots
    }

    /// Whether a solve is requested or running for the current scene.
    pub fn is_solving(&self) -> bool {
        self.solve.running || self.planned_revision != Some(self.document.revision())
    }

    /// The selected control point, marker or obstacle.
    pub fn selection(&self) -> Option<Pick> {
        self.selection
    }

    /// Selects something (or nothing).
    pub fn select(&mut self, pick: Option<Pick>) {
        self.selection = pick;
    }

    /// The recently opened or saved scene files.
    pub fn recent_files(&self) -> &RecentFiles {
        &self.recent
    }

    /// The action waiting for the unsaved-changes dialog, if any.
    pub fn pending_action(&self) -> Option<&PendingAction> {
        self.pending.as_ref()
    }

    /// Whether the window may close now (after Save or Discard in the dialog).
    pub fn close_allowed(&self) -> bool {
        self.allow_close
    }

    /// Opens a scene file; an invalid one leaves the current scene and shows the error. Unsaved
    /// changes are lost: see [`EditorApp::request_open`].
    pub fn open(&mut self, path: &Path) {
        match self.document.open(path) {
            Ok(()) => {
                self.after_replace(Some(path.to_path_buf()));
                self.file_message = Some(format!("opened {}", path.display()));
                self.remember(path);
            }
            Err(e) => {
                self.file_message = Some(format!("not opened: {e}"));
                // A recent file that is gone leaves the list.
                if !path.exists() {
                    if let Ok(absolute) = std::path::absolute(path) {
                        self.recent.remove(&absolute);
                        self.save_recent();
                    }
                }
            }
        }
    }

    /// Opens `path`, first asking about unsaved changes.
    pub fn request_open(&mut self, path: &Path) {
        self.request(PendingAction::Open(path.to_path_buf()));
    }

    /// Starts over from the built-in default scene, first asking about unsaved changes.
    pub fn request_new_default(&mut self) {
        self.request(PendingAction::NewDefault);
    }

    /// Answers the unsaved-changes dialog.
    pub fn resolve_pending(&mut self, choice: UnsavedChoice) {
        let Some(action) = self.pending.clone() else {
            return;
        };
        match choice {
            UnsavedChoice::Cancel => {
                self.pending = None;
                self.dialog_error = None;
            }
            UnsavedChoice::Discard => {
                self.pending = None;
                self.dialog_error = None;
                self.perform(action);
            }
            UnsavedChoice::Save => {
                let Some(path) = self.scene_path.clone() else {
                    self.dialog_error = Some("the scene has no file yet".to_owned());
                    return;
                };
                match self.save(&path) {
                    Ok(()) => {
                        self.pending = None;
                        self.dialog_error = None;
                        self.perform(action);
                    }
                    Err(e) => self.dialog_error = Some(e),
                }
            }
        }
    }

    fn request(&mut self, action: PendingAction) {
        if self.has_unsaved_changes() {
            self.pending = Some(action);
            self.dialog_error = None;
        } else {
            self.perform(action);
        }
    }

    fn perform(&mut self, action: PendingAction) {
        match action {
            PendingAction::Open(path) => self.open(&path),
            PendingAction::NewDefault => {
                self.document.replace(crate::scene::default_scene());
                self.after_replace(None);
                self.open_path = DEFAULT_SCENE_NAME.to_owned();
                self.file_message = Some("started from the default scene".to_owned());
            }
            PendingAction::Close => {
                self.allow_close = true;
                self.ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }

    fn after_replace(&mut self, path: Option<PathBuf>) {
        self.viewport.reframe();
        self.solve.reset();
        self.selection = None;
        self.saved_revision = self.document.revision();
        if let Some(path) = &path {
            self.open_path = path.display().to_string();
        }
        self.scene_path = path;
    }

    fn remember(&mut self, path: &Path) {
        self.recent.push(path);
        self.save_recent();
    }

    fn save_recent(&self) {
        if let Some(dir) = &self.config_dir {
            if let Err(e) = self.recent.save(dir) {
                log::warn!("{e}");
            }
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
    pub fn save(&mut self, path: &Path) -> Result<(), String> {
        let text = crate::scene::to_toml(self.document.scene());
        let result = crate::atomic::write_atomic(path, |w| w.write_all(text.as_bytes()))
            .map_err(|e| format!("cannot save {}: {e}", path.display()));
        match &result {
            Ok(()) => {
                self.saved_revision = self.document.revision();
                self.scene_path = Some(path.to_path_buf());
                self.file_message = Some(format!("saved {}", path.display()));
                self.remember(path);
            }
            Err(e) => self.file_message = Some(e.clone()),
        }
        result
    }

    /// Writes the current trajectory as the planner's CSV (every 10 ms) to `path`, atomically.
    ///
    /// # Errors
    /// When there is no trajectory yet or the file cannot be written.
    pub fn export_csv(&mut self, path: &Path) -> Result<usize, String> {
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

    /// Writes the 3D view as it is on screen (size, camera, vehicle) to `path` as a PNG,
    /// atomically. Returns the picture's size in pixels.
    ///
    /// # Errors
    /// Without a GPU, before the view was shown, or when the file cannot be written.
    pub fn export_png(&mut self, path: &Path) -> Result<[u32; 2], String> {
        let result = self.capture_png(path);
        self.file_message = Some(match &result {
            Ok([w, h]) => format!("wrote a {w}x{h} picture to {}", path.display()),
            Err(e) => e.clone(),
        });
        result
    }

    fn capture_png(&mut self, path: &Path) -> Result<[u32; 2], String> {
        let Some(rs) = self.render_state.clone() else {
            return Err("no GPU: cannot export a picture".to_owned());
        };
        let Some(cache) = &self.draw_cache else {
            return Err("the 3D view has not been shown yet".to_owned());
        };
        let image = self.viewport.capture(&rs, &cache.scene)?;
        image.write_png(path).map_err(|e| e.to_string())?;
        Ok([image.width(), image.height()])
    }

    /// Undoes the last edit (Ctrl+Z); the scene is re-planned.
    pub fn undo(&mut self) {
        self.document.undo();
    }

    /// Redoes an undone edit (Ctrl+Shift+Z); the scene is re-planned.
    pub fn redo(&mut self) {
        self.document.redo();
    }

    /// Sets the playback speed (clamped to 0.25x..4x).
    pub fn set_playback_speed(&mut self, speed: f64) {
        self.playback.speed = speed.clamp(PLAYBACK_SPEEDS[0], PLAYBACK_SPEEDS[4]);
    }

    /// The playback time (s).
    pub fn playback_time_s(&self) -> f64 {
        self.playback.t_s
    }

    /// The number of ghost poses drawn (0 when hidden).
    pub fn ghost_count(&self) -> usize {
        if self.playback.ghosts {
            self.playback.ghost_count
        } else {
            0
        }
    }

    /// Shows `count` ghost poses (0 hides them).
    pub fn set_ghosts(&mut self, count: usize) {
        self.playback.ghosts = count > 0;
        if count > 0 {
            self.playback.ghost_count = count.min(MAX_GHOSTS);
        }
    }

    /// The first segment's current path control polygon (start and goal included): the latest
    /// iterate's, or the scene's own while the iterates still have another size (Np changed).
    fn control_polygon(&self) -> Vec<[f64; 4]> {
        let spec = self
            .document
            .scene()
            .problem()
            .segments
            .first()
            .map(|s| s.path.control());
        let live = self
            .solve
            .trajectory()
            .and_then(|t| t.segments.first())
            .map(|s| s.path.control())
            .filter(|c| spec.is_none_or(|s| s.len() == c.len()));
        live.or(spec).map(<[_]>::to_vec).unwrap_or_default()
    }

    /// Inserts a control point after the selected one (or after the start), selects it.
    pub fn insert_point(&mut self, now_s: f64) {
        let handle = match self.selection {
            Some(Pick::Point(k)) => k,
            _ => 0,
        };
        let control = self.control_polygon();
        let draft = self.document.draft_mut();
        materialize_points(draft, &control);
        match insert_point_after(draft, handle) {
            Ok(()) => {
                if self.document.commit_step(now_s) {
                    self.selection = Some(Pick::Point(handle + 1));
                }
            }
            Err(e) => self.file_message = Some(e),
        }
    }

    /// Deletes the selected control point or obstacle.
    pub fn delete_selection(&mut self, now_s: f64) {
        match self.selection {
            Some(Pick::Point(k)) if k > 0 => {
                let control = self.control_polygon();
                let draft = self.document.draft_mut();
                materialize_points(draft, &control);
                match delete_point(draft, k - 1) {
                    Ok(()) => {
                        if self.document.commit_step(now_s) {
                            self.selection = None;
                        }
                    }
                    Err(e) => self.file_message = Some(e),
                }
            }
            Some(Pick::Obstacle(i)) => {
                let deleted = delete_obstacle(self.document.draft_mut(), i)
                    && self.document.commit_step(now_s);
                if deleted {
                    self.selection = None;
                }
            }
            Some(Pick::Start | Pick::Goal) => {
                self.file_message = Some("the start and the goal cannot be deleted".to_owned());
            }
            _ => {}
        }
    }

    /// Adds an obstacle of `kind` at the centre of the view (inside the workspace), selects it.
    pub fn add_obstacle(&mut self, kind: ShapeKind, now_s: f64) {
        let ws = self.document.scene().problem().workspace;
        let target = self.viewport.camera.target;
        let center = [0, 1, 2].map(|c| {
            let half = 0.5 * NEW_OBSTACLE_SIZE_M;
            let lo = ws.min[c] + half;
            let hi = (ws.max[c] - half).max(lo);
            f64::from(target[c]).clamp(lo, hi)
        });
        let index = add_obstacle(
            self.document.draft_mut(),
            new_obstacle(kind, center, NEW_OBSTACLE_SIZE_M),
        );
        if self.document.commit_step(now_s) {
            self.selection = Some(Pick::Obstacle(index));
        }
    }

    /// Scales the selected obstacle by `factor` about its centre.
    pub fn scale_selected_obstacle(&mut self, factor: f64, now_s: f64) {
        if let Some(Pick::Obstacle(i)) = self.selection {
            if scale_obstacle(self.document.draft_mut(), i, factor) {
                self.document.commit(now_s);
            }
        }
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

    fn shortcuts(&mut self, ui: &egui::Ui, now_s: f64) {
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
        let typing = ui.ctx().text_edit_focused();
        if !typing && ui.input(|i| i.key_pressed(egui::Key::Delete)) {
            self.delete_selection(now_s);
        }
        if !typing && ui.input(|i| i.key_pressed(egui::Key::Insert)) {
            self.insert_point(now_s);
        }
    }

    fn menu_ui(&mut self, ui: &mut egui::Ui, now_s: f64) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New from the default scene").clicked() {
                    self.request_new_default();
                }
                if ui.button("Open the file named below").clicked() {
                    let path = PathBuf::from(self.open_path.trim());
                    self.request_open(&path);
                }
                ui.menu_button("Open recent", |ui| {
                    if self.recent.paths().is_empty() {
                        ui.weak("no recent files");
                    }
                    let mut chosen = None;
                    for path in self.recent.paths() {
                        if ui.button(path.display().to_string()).clicked() {
                            chosen = Some(path.clone());
                        }
                    }
                    if let Some(path) = chosen {
                        self.request_open(&path);
                    }
                });
                ui.separator();
                if ui.button("Save").clicked() {
                    let path = PathBuf::from(self.open_path.trim());
                    let _ = self.save(&path);
                }
                if ui.button("Export trajectory CSV").clicked() {
                    let path = PathBuf::from(self.open_path.trim()).with_extension("csv");
                    let _ = self.export_csv(&path);
                }
                if ui.button("Export view PNG").clicked() {
                    let path = PathBuf::from(self.open_path.trim()).with_extension("png");
                    let _ = self.export_png(&path);
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.document.can_undo(), egui::Button::new("Undo"))
                    .clicked()
                {
                    self.document.undo();
                }
                if ui
                    .add_enabled(self.document.can_redo(), egui::Button::new("Redo"))
                    .clicked()
                {
                    self.document.redo();
                }
                ui.separator();
                self.edit_buttons(ui, now_s);
            });
            ui.separator();
            ui.weak(self.frame_timer.text());
        });
    }

    /// Buttons that add or delete things (the Edit menu and the side panel's selection section).
    fn edit_buttons(&mut self, ui: &mut egui::Ui, now_s: f64) {
        let free = path_mode(self.document.draft()) == PathMode::Free;
        if ui
            .add_enabled(free, egui::Button::new("insert control point"))
            .on_hover_text("a new free point halfway after the selected one (Insert)")
            .clicked()
        {
            self.insert_point(now_s);
        }
        let deletable = matches!(self.selection, Some(Pick::Point(_) | Pick::Obstacle(_)));
        if ui
            .add_enabled(deletable, egui::Button::new("delete selected"))
            .on_hover_text("the selected control point or obstacle (Delete)")
            .clicked()
        {
            self.delete_selection(now_s);
        }
        for kind in [ShapeKind::Box, ShapeKind::Sphere, ShapeKind::Cylinder] {
            if ui
                .button(format!("add {}", kind.name()))
                .on_hover_text("at the centre of the view")
                .clicked()
            {
                self.add_obstacle(kind, now_s);
            }
        }
    }

    fn top_ui(&mut self, ui: &mut egui::Ui, now_s: f64) {
        self.menu_ui(ui, now_s);
        ui.horizontal(|ui| {
            let label = ui.label("scene file");
            ui.add(egui::TextEdit::singleline(&mut self.open_path).desired_width(260.0))
                .labelled_by(label.id);
            if ui.button("open").clicked() {
                let path = PathBuf::from(self.open_path.trim());
                self.request_open(&path);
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
                let path = PathBuf::from(self.open_path.trim());
                // The outcome is shown in the top bar.
                let _ = self.save(&path);
            }
            if ui
                .button("export CSV")
                .on_hover_text("the trajectory every 10 ms, next to the scene file")
                .clicked()
            {
                let path = PathBuf::from(self.open_path.trim()).with_extension("csv");
                let _ = self.export_csv(&path);
            }
            if ui
                .button("export PNG")
                .on_hover_text("the 3D view as shown, next to the scene file")
                .clicked()
            {
                let path = PathBuf::from(self.open_path.trim()).with_extension("png");
                let _ = self.export_png(&path);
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

    fn selection_ui(&mut self, ui: &mut egui::Ui, now_s: f64) {
        egui::CollapsingHeader::new("selection")
            .default_open(true)
            .show(ui, |ui| {
                let text = match self.selection {
                    None => "nothing: click a point, the start, the goal or an obstacle".to_owned(),
                    Some(Pick::Point(k)) => format!("control point {k}"),
                    Some(Pick::Start) => "the start".to_owned(),
                    Some(Pick::Goal) => "the goal".to_owned(),
                    Some(Pick::Obstacle(i)) => {
                        let kind = self
                            .document
                            .draft()
                            .obstacles
                            .get(i)
                            .map_or("?", |o| o.get_ref().shape.get_ref().name());
                        format!("obstacle {} ({kind})", i + 1)
                    }
                };
                ui.label(format!("selected: {text}"));
                ui.horizontal_wrapped(|ui| self.edit_buttons(ui, now_s));
                if let Some(Pick::Obstacle(_)) = self.selection {
                    ui.horizontal(|ui| {
                        if ui.button("smaller").clicked() {
                            self.scale_selected_obstacle(1.0 / 1.2, now_s);
                        }
                        if ui.button("larger").clicked() {
                            self.scale_selected_obstacle(1.2, now_s);
                        }
                        ui.weak("or Shift+wheel in the view");
                    });
                }
            });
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
            ui.label("speed");
            for speed in PLAYBACK_SPEEDS {
                ui.selectable_value(&mut self.playback.speed, speed, format!("{speed}x"));
            }
            ui.separator();
            ui.checkbox(&mut self.playback.ghosts, "ghosts");
            let label = ui.label("count");
            ui.add_enabled(
                self.playback.ghosts,
                egui::DragValue::new(&mut self.playback.ghost_count).range(1..=MAX_GHOSTS),
            )
            .labelled_by(label.id);
        });
        if self.playback.playing {
            let dt = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
            self.playback.t_s += dt * self.playback.speed;
            if self.playback.t_s > total_s {
                self.playback.t_s = 0.0;
            }
            ui.ctx().request_repaint();
        }
    }

    fn apply_viewport_action(&mut self, action: ViewportAction, now_s: f64) {
        match action {
            ViewportAction::Select(pick) => self.selection = pick,
            ViewportAction::Move { pick, position } => {
                self.selection = Some(pick);
                let control = self.control_polygon();
                let draft = self.document.draft_mut();
                let mut position = position;
                // A planar scene's points, start and goal stay at its altitude.
                if let (Some(z), false) = (
                    draft.fixed_altitude_m.as_ref(),
                    matches!(pick, Pick::Obstacle(_)),
                ) {
                    position[2] = *z.get_ref();
                }
                let changed = match pick {
                    Pick::Point(k) => {
                        materialize_points(draft, &control);
                        // Handle 0 is the start: interior point k is handle k.
                        k > 0 && move_point(draft, k - 1, position)
                    }
                    Pick::Start | Pick::Goal => {
                        let pose = if pick == Pick::Start {
                            &mut draft.start
                        } else {
                            &mut draft.goal
                        };
                        *pose.get_mut().position.get_mut() = position;
                        sync_imposed_ends(draft);
                        true
                    }
                    Pick::Obstacle(i) => set_obstacle_center(draft, i, position),
                };
                if changed {
                    if self.drag_step_open {
                        self.document.commit_merged();
                    } else {
                        self.drag_step_open = self.document.commit_step(now_s);
                    }
                }
            }
            ViewportAction::ScaleObstacle { index, factor } => {
                self.selection = Some(Pick::Obstacle(index));
                self.scale_selected_obstacle(factor, now_s);
            }
        }
    }

    /// Updates what to draw this frame: rebuilt when the scene, trajectory or ghosts changed;
    /// the vehicle and the highlights are set every frame.
    fn refresh_draw_scene(&mut self) {
        let ghosts = if self.playback.ghosts {
            self.playback.ghost_count
        } else {
            0
        };
        let key = (self.document.revision(), self.solve.version, ghosts);
        if self.draw_cache.as_ref().is_none_or(|c| c.key != key) {
            let options = DrawOptions {
                ghosts,
                ..DrawOptions::default()
            };
            let problem = self.document.scene().problem();
            let mut scene = draw_scene(problem, self.solve.trajectory(), &options);
            // Pinned points are where the scene says at once (the iterates catch up later).
            if let Some(spec) = problem.segments.first() {
                let control = spec.path.control();
                if control.len() == scene.control_points.len() {
                    for ((handle, c), pinned) in scene
                        .control_points
                        .iter_mut()
                        .zip(control)
                        .zip(&spec.pinned)
                    {
                        if *pinned {
                            handle.position = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
                        }
                    }
                }
            }
            self.draw_cache = Some(DrawCache { key, scene });
        }
        // An undo can take away what was selected.
        let problem = self.document.scene().problem();
        let last = problem
            .segments
            .first()
            .map_or(0, |s| s.path.control().len().saturating_sub(1));
        let exists = match self.selection {
            Some(Pick::Point(k)) => k > 0 && k < last,
            Some(Pick::Obstacle(i)) => i < problem.obstacles.len(),
            _ => true,
        };
        if !exists {
            self.selection = None;
        }
        let t_s = self.playback.t_s;
        let vehicle = self.solve.trajectory().map(|t| vehicle_pose(t, t_s));
        let selection = self.selection;
        let hovered = self.viewport.hovered;
        let Some(cache) = self.draw_cache.as_mut() else {
            return;
        };
        let scene = &mut cache.scene;
        scene.vehicle = vehicle;
        let lit = |p: Pick| hovered == Some(p) || selection == Some(p);
        for (i, handle) in scene.control_points.iter_mut().enumerate() {
            handle.highlighted = lit(Pick::Point(i));
        }
        for (i, obstacle) in scene.obstacles.iter_mut().enumerate() {
            *obstacle = obstacle.with_highlight(lit(Pick::Obstacle(i)));
        }
    }
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = std::time::Instant::now();
        if self.frame_stats {
            self.frame_timer.begin(started);
        }
        self.poll_worker();
        self.frame_timer.section("poll");
        let now_s = ui.input(|i| i.time);
        if ui.input(|i| i.viewport().close_requested())
            && !self.allow_close
            && self.has_unsaved_changes()
        {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.pending = Some(PendingAction::Close);
        }
        if self.pending.is_none() {
            self.shortcuts(ui, now_s);
        }

        egui::Panel::top("quadplan top").show(ui, |ui| self.top_ui(ui, now_s));
        self.frame_timer.section("top");

        let control = self.control_polygon();
        egui::Panel::left("quadplan scene")
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.selection_ui(ui, now_s);
                    if scene_ui(ui, self.document.draft_mut(), &control, &mut self.selection) {
                        self.document.commit(now_s);
                    }
                });
            });

        self.frame_timer.section("side");
        let total_s = self.solve.trajectory().map_or(0.0, |t| t.duration_s());
        egui::Panel::bottom("quadplan plots")
            .default_size(220.0)
            .show(ui, |ui| {
                self.playback_ui(ui, total_s);
                self.plots.ui(
                    ui,
                    self.solve.version,
                    self.solve.trajectory(),
                    &self.solve.history,
                    self.playback.t_s,
                );
            });

        self.frame_timer.section("plots");
        let points_editable = path_mode(self.document.draft()) == PathMode::Free;
        let selection = self.selection;
        self.refresh_draw_scene();
        self.frame_timer.section("draw");
        let action = egui::CentralPanel::default()
            .show(ui, |ui| {
                let scene = self.draw_cache.as_ref().map(|c| &c.scene);
                match scene {
                    Some(scene) => self.viewport.viewport_ui(
                        ui,
                        frame.wgpu_render_state(),
                        scene,
                        selection,
                        points_editable,
                    ),
                    None => None,
                }
            })
            .inner;
        self.frame_timer.section("view");
        let [prepare, encode, submit] = self.viewport.render_ms;
        self.frame_timer.add_section("view prepare", prepare);
        self.frame_timer.add_section("view encode", encode);
        self.frame_timer.add_section("view submit", submit);
        if let Some(action) = action {
            self.apply_viewport_action(action, now_s);
        }
        if !self.viewport.is_dragging() {
            self.drag_step_open = false;
        }

        if let Some(action) = self.pending.clone() {
            let target = self.scene_path.clone();
            if let Some(choice) = unsaved_changes_ui(
                ui.ctx(),
                &action,
                target.as_deref(),
                self.dialog_error.as_deref(),
            ) {
                self.resolve_pending(choice);
            }
        }

        self.replan_if_changed();
        let unsaved = if self.has_unsaved_changes() { " *" } else { "" };
        let title = format!(
            "quadplan: {}{unsaved}",
            self.document.scene().display_name()
        );
        if title != self.title {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        self.frame_timer.section("rest");
        if self.solve.running {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        self.frame_timer.record(started);
        if self.frame_stats {
            let note = if self.solve.running { " (solving)" } else { "" };
            if let Some(line) = self.frame_timer.report(note) {
                eprintln!("{line}");
            }
        }
    }
}
