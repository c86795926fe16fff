//! The edited scene: a draft document, the last valid scene, and an undo history of documents.
//!
//! Every edit changes the draft; [`Document::commit`] re-validates it with
//! [`Scene::from_doc`]. A valid draft becomes the scene (the old document goes on the undo
//! stack); an invalid one keeps the previous scene and shows its error.

use crate::scene::schema::{PathDoc, PathMode, PointDoc, SceneDoc};
use crate::scene::{self, Scene, SceneError};
use toml::Spanned;

/// Most documents kept for undo.
const MAX_HISTORY: usize = 200;

/// Edits closer together than this (s) are one undo step (a drag is many small edits).
const MERGE_WINDOW_S: f64 = 0.5;

/// Shorthand: a value with no place in a file.
pub fn spanned<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

/// The scene being edited.
pub struct Document {
    scene: Scene,
    draft: SceneDoc,
    error: Option<String>,
    undo: Vec<SceneDoc>,
    redo: Vec<SceneDoc>,
    last_commit_s: Option<f64>,
    revision: u64,
}

impl Document {
    /// Starts editing `scene`.
    pub fn new(scene: Scene) -> Self {
        Self {
            draft: scene.doc().clone(),
            scene,
            error: None,
            undo: Vec::new(),
            redo: Vec::new(),
            last_commit_s: None,
            revision: 0,
        }
    }

    /// The last valid scene (what is planned and drawn).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The document being edited (may be invalid).
    pub fn draft_mut(&mut self) -> &mut SceneDoc {
        &mut self.draft
    }

    /// The document being edited.
    pub fn draft(&self) -> &SceneDoc {
        &self.draft
    }

    /// The error of the draft or of the last file opened, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Counts scene changes: it grows whenever a new scene must be planned.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Whether there is something to undo / redo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Checks the draft when it differs from the scene; `now_s` groups quick edits into one undo
    /// step. Returns true when the scene changed.
    pub fn commit(&mut self, now_s: f64) -> bool {
        if &self.draft == self.scene.doc() {
            return false;
        }
        match Scene::from_doc(self.draft.clone(), self.scene.source_name()) {
            Ok(new_scene) => {
                let merge = self
                    .last_commit_s
                    .is_some_and(|t| now_s - t < MERGE_WINDOW_S && !self.undo.is_empty());
                if !merge {
                    self.undo.push(self.scene.doc().clone());
                    if self.undo.len() > MAX_HISTORY {
                        self.undo.remove(0);
                    }
                }
                self.redo.clear();
                self.last_commit_s = Some(now_s);
                self.replace_scene(new_scene);
                true
            }
            Err(e) => {
                self.error = Some(e.without_location());
                false
            }
        }
    }

    /// Like [`Document::commit`], but never merged with the edit before (a structural edit such
    /// as adding or deleting a point or an obstacle is its own undo step).
    pub fn commit_step(&mut self, now_s: f64) -> bool {
        self.last_commit_s = None;
        let changed = self.commit(now_s);
        // The next quick edit must not merge into this one either.
        if changed {
            self.last_commit_s = None;
        }
        changed
    }

    /// Checks the draft and, when valid, folds it into the last undo step (the rest of a drag:
    /// however long it takes, a drag is one step). Returns true when the scene changed.
    pub fn commit_merged(&mut self) -> bool {
        if &self.draft == self.scene.doc() {
            return false;
        }
        match Scene::from_doc(self.draft.clone(), self.scene.source_name()) {
            Ok(new_scene) => {
                if self.undo.is_empty() {
                    self.undo.push(self.scene.doc().clone());
                }
                self.redo.clear();
                self.replace_scene(new_scene);
                true
            }
            Err(e) => {
                self.error = Some(e.without_location());
                false
            }
        }
    }

    /// Replaces the scene with `scene` (an undo step), e.g. a new scene from the default.
    pub fn replace(&mut self, scene: Scene) {
        self.undo.push(self.scene.doc().clone());
        self.redo.clear();
        self.last_commit_s = None;
        self.replace_scene(scene);
    }

    /// Goes back one edit. Returns true when the scene changed.
    pub fn undo(&mut self) -> bool {
        let Some(doc) = self.undo.pop() else {
            return false;
        };
        let current = self.scene.doc().clone();
        if self.restore(doc) {
            self.redo.push(current);
            true
        } else {
            false
        }
    }

    /// Goes forward one undone edit. Returns true when the scene changed.
    pub fn redo(&mut self) -> bool {
        let Some(doc) = self.redo.pop() else {
            return false;
        };
        let current = self.scene.doc().clone();
        if self.restore(doc) {
            self.undo.push(current);
            true
        } else {
            false
        }
    }

    /// Opens a scene file; on error the current scene stays and the error is shown.
    pub fn open(&mut self, path: &std::path::Path) -> Result<(), SceneError> {
        match scene::load(path) {
            Ok(new_scene) => {
                self.undo.push(self.scene.doc().clone());
                self.redo.clear();
                self.last_commit_s = None;
                self.replace_scene(new_scene);
                Ok(())
            }
            Err(e) => {
                self.error = Some(e.to_string());
                Err(e)
            }
        }
    }

    fn restore(&mut self, doc: SceneDoc) -> bool {
        match Scene::from_doc(doc, self.scene.source_name()) {
            Ok(scene) => {
                self.last_commit_s = None;
                self.replace_scene(scene);
                true
            }
            Err(e) => {
                self.error = Some(e.without_location());
                false
            }
        }
    }

    fn replace_scene(&mut self, scene: Scene) {
        self.draft = scene.doc().clone();
        self.scene = scene;
        self.error = None;
        self.revision += 1;
    }
}

/// The path's mode as written (free when absent).
pub fn path_mode(doc: &SceneDoc) -> PathMode {
    doc.path
        .as_ref()
        .and_then(|p| p.get_ref().mode.as_ref())
        .map(|m| *m.get_ref())
        .unwrap_or_default()
}

/// Switches between a free path and an imposed straight line from start to goal.
pub fn set_path_mode(doc: &mut SceneDoc, mode: PathMode, free_count: i64) {
    let start = *doc.start.get_ref().position.get_ref();
    let goal = *doc.goal.get_ref().position.get_ref();
    let path = match mode {
        PathMode::Free => PathDoc {
            mode: Some(spanned(PathMode::Free)),
            control_points: Some(spanned(free_count)),
            ..PathDoc::default()
        },
        PathMode::Imposed => PathDoc {
            mode: Some(spanned(PathMode::Imposed)),
            waypoints: Some(spanned(vec![spanned(start), spanned(goal)])),
            ..PathDoc::default()
        },
    };
    doc.path = Some(spanned(path));
}

/// Keeps an imposed polyline's (or spline's) ends on the start and goal after they moved.
pub fn sync_imposed_ends(doc: &mut SceneDoc) {
    let start = *doc.start.get_ref().position.get_ref();
    let goal = *doc.goal.get_ref().position.get_ref();
    let Some(path) = doc.path.as_mut().map(Spanned::get_mut) else {
        return;
    };
    if let Some(list) = path.waypoints.as_mut().map(Spanned::get_mut) {
        if let Some(first) = list.first_mut() {
            *first.get_mut() = start;
        }
        if let Some(last) = list.last_mut() {
            *last.get_mut() = goal;
        }
    }
    if let Some(list) = path.spline.as_mut().map(Spanned::get_mut) {
        if let Some(first) = list.first_mut() {
            let p = first.get_mut();
            p[..3].copy_from_slice(&start);
        }
        if let Some(last) = list.last_mut() {
            let p = last.get_mut();
            p[..3].copy_from_slice(&goal);
        }
    }
}

/// Writes the free path's interior control points into the document (from `control`, start and
/// goal included), so that each can be edited; pins already written are kept.
pub fn materialize_points(doc: &mut SceneDoc, control: &[[f64; 4]]) {
    if path_mode(doc) != PathMode::Free {
        return;
    }
    let path = doc
        .path
        .get_or_insert_with(|| spanned(PathDoc::default()))
        .get_mut();
    let expected = path
        .control_points
        .as_ref()
        .map(|n| *n.get_ref())
        .and_then(|n| usize::try_from(n).ok());
    // A polygon of another size belongs to an older scene (Np just changed): wait for the new one.
    if path.points.is_some()
        || control.len() < 3
        || expected.is_some_and(|n| n + 2 != control.len())
    {
        return;
    }
    let interior = &control[1..control.len() - 1];
    let points = interior
        .iter()
        .map(|c| {
            spanned(PointDoc {
                position: spanned([c[0], c[1], c[2]]),
                yaw_rad: Some(spanned(c[3])),
                yaw_deg: None,
                pinned: None,
            })
        })
        .collect();
    path.points = Some(spanned(points));
    if path.control_points.is_none() {
        path.control_points = Some(spanned(interior.len() as i64));
    }
}

/// Moves interior point `index` (0-based among the interior points) and pins it.
pub fn move_point(doc: &mut SceneDoc, index: usize, position: [f64; 3]) -> bool {
    let point = doc
        .path
        .as_mut()
        .and_then(|p| p.get_mut().points.as_mut())
        .and_then(|list| list.get_mut().get_mut(index));
    match point {
        Some(p) => {
            let p = p.get_mut();
            p.position = spanned(position);
            p.pinned = Some(spanned(true));
            true
        }
        None => false,
    }
}

/// Changes Np, dropping the listed points (their count must match).
pub fn set_free_count(doc: &mut SceneDoc, count: i64) {
    let path = doc
        .path
        .get_or_insert_with(|| spanned(PathDoc::default()))
        .get_mut();
    path.control_points = Some(spanned(count));
    path.points = None;
}
