//! The interactive editor (eframe): a 3D viewport with selection and dragging, the scene as
//! numbers, live re-planning on a background thread, plots, playback, undo, files (open, save,
//! recent, CSV and PNG export) and an unsaved-changes dialog.
//!
//! The layer is thin glue: numerics live in [`crate::planner`], drawing in [`crate::render`]
//! (through [`crate::draw`]); this module only moves data between them and the user.

mod dialogs;
pub mod document;
mod editor;
pub mod edits;
mod frame_timer;
pub mod picking;
mod plots;
pub mod recent;
mod scene_panel;
mod solve_state;
mod vehicle_panel;
mod viewport;
pub mod worker;

pub use dialogs::{PendingAction, UnsavedChoice};
pub use document::Document;
pub use editor::{EditorApp, EditorOptions, PLAYBACK_SPEEDS};
pub use picking::Pick;
pub use plots::{PlotKind, Plots};
pub use recent::RecentFiles;
pub use solve_state::SolveState;
pub use viewport::{Viewport, ViewportAction};
pub use worker::{Worker, WorkerEvent};

use crate::scene::Scene;

/// Opens the editor window on `scene` and runs until it is closed.
///
/// # Errors
/// When no window or GPU context can be created.
pub fn run(scene: Scene) -> Result<(), eframe::Error> {
    let title = format!("quadplan: {}", scene.display_name());
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title(title.clone()),
        renderer: eframe::Renderer::Wgpu,
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        &title,
        options,
        Box::new(move |cc| Ok(Box::new(EditorApp::new(cc, scene)))),
    )
}
