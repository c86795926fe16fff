//! The "unsaved changes" modal: shown before an action would lose edits (open another scene,
//! start from the default scene, close the window).

use eframe::egui;
use std::path::PathBuf;

/// An action that replaces or ends the current document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PendingAction {
    /// Open this scene file.
    Open(PathBuf),
    /// Start over from the built-in default scene.
    NewDefault,
    /// Close the window.
    Close,
}

impl PendingAction {
    fn describe(&self) -> String {
        match self {
            PendingAction::Open(path) => format!("opening {}", path.display()),
            PendingAction::NewDefault => "starting from the default scene".to_owned(),
            PendingAction::Close => "closing the window".to_owned(),
        }
    }
}

/// What the user chose in the dialog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnsavedChoice {
    /// Save the scene, then go on with the action.
    Save,
    /// Go on with the action, losing the edits.
    Discard,
    /// Keep editing; the action is dropped.
    Cancel,
}

/// Shows the modal for `action`; `save_target` is where Save writes (None: Save is disabled).
/// Returns the choice once one is made (Escape or a click outside is Cancel).
pub fn unsaved_changes_ui(
    ctx: &egui::Context,
    action: &PendingAction,
    save_target: Option<&std::path::Path>,
    error: Option<&str>,
) -> Option<UnsavedChoice> {
    let modal = egui::Modal::new(egui::Id::unique("quadplan unsaved changes")).show(ctx, |ui| {
        ui.heading("Unsaved changes");
        ui.label(format!(
            "The scene has changes that are not saved. Save them before {}?",
            action.describe()
        ));
        if let Some(error) = error {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        let mut choice = None;
        ui.horizontal(|ui| {
            let save = ui
                .add_enabled(save_target.is_some(), egui::Button::new("Save"))
                .on_hover_text(
                    save_target.map_or("the scene has no file yet: use save".to_owned(), |p| {
                        format!("write {}", p.display())
                    }),
                );
            if save.clicked() {
                choice = Some(UnsavedChoice::Save);
            }
            if ui.button("Discard").clicked() {
                choice = Some(UnsavedChoice::Discard);
            }
            if ui.button("Cancel").clicked() {
                choice = Some(UnsavedChoice::Cancel);
            }
        });
        choice
    });
    if modal.inner.is_none() && modal.should_close() {
        return Some(UnsavedChoice::Cancel);
    }
    modal.inner
}
