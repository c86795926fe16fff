//! Scene files: a hand-editable TOML description of a planning problem.
//!
//! A scene names the vehicle (Table I defaults), the workspace, start and goal, the path (free or
//! imposed), the motion profile, the obstacles and the solver settings. [`parse`] and [`load`]
//! check every value and refuse bad input with a one-line [`SceneError`]
//! (`FILE:LINE:COL: FIELD: what is wrong`); a [`Scene`] then gives the planner's
//! [`Problem`] and [`PlanSettings`]. The parsed document stays inside the scene so that an editor
//! can change it and write it back with [`to_toml`].
//!
//! The format is described key by key in `docs/scene-format.md`.

mod build;
mod error;
mod locate;
pub mod schema;

pub use build::{
    DEFAULT_MOTION_CONTROL_POINTS, DEFAULT_PATH_CONTROL_POINTS, DEFAULT_SAMPLES,
    DEFAULT_VEHICLE_RADIUS_M, LEG_CONTROL_POINTS, MAX_CONTROL_POINTS, MAX_SAMPLES, MAX_WAYPOINTS,
    MIN_PATH_CONTROL_POINTS,
};
pub use error::{Location, SceneError};
pub use schema::SceneDoc;

use crate::planner::{PlanSettings, Problem};
use error::Source;

/// The scene loaded when none is named: the paper's example 1 with a richer spline.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/example1-fine.toml");

/// Source name of [`DEFAULT_SCENE_TOML`] in error messages.
pub const DEFAULT_SCENE_NAME: &str = "scenes/example1-fine.toml";

/// A checked scene: its document as written and the problem it describes.
#[derive(Debug, Clone)]
pub struct Scene {
    source_name: String,
    doc: SceneDoc,
    problem: Problem,
    settings: PlanSettings,
}

impl Scene {
    /// Checks an edited document. It is written out and parsed again, so that an error names a
    /// line of the text [`to_toml`] would save.
    pub fn from_doc(doc: SceneDoc, source_name: &str) -> Result<Scene, SceneError> {
        parse(&doc_to_toml(&doc), source_name)
    }

    /// The document as parsed (comments are not kept).
    pub fn doc(&self) -> &SceneDoc {
        &self.doc
    }

    /// The document, to edit and check again with [`Scene::from_doc`].
    pub fn into_doc(self) -> SceneDoc {
        self.doc
    }

    /// The file name given when loading (used in error messages).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// The scene's `name`, or its file name when it has none.
    pub fn display_name(&self) -> &str {
        self.doc.name.as_deref().unwrap_or(&self.source_name)
    }

    /// The planning problem.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The planner settings from `[solver]` (defaults elsewhere).
    pub fn plan_settings(&self) -> &PlanSettings {
        &self.settings
    }
}

/// Parses and checks scene text; `source_name` (usually the file path) prefixes every error.
pub fn parse(text: &str, source_name: &str) -> Result<Scene, SceneError> {
    let src = Source {
        name: source_name,
        text,
    };
    if let Err(e) = toml::de::DeTable::parse(text) {
        return Err(locate::syntax_error(src, &e));
    }
    let doc: SceneDoc = toml::from_str(text).map_err(|e| locate::schema_error(src, &e))?;
    let (problem, settings) = build::build(&doc, src)?;
    Ok(Scene {
        source_name: source_name.to_string(),
        doc,
        problem,
        settings,
    })
}

/// Reads, parses and checks a scene file; errors name the path as given.
pub fn load(path: impl AsRef<std::path::Path>) -> Result<Scene, SceneError> {
    let path = path.as_ref();
    let source_name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
        source_name: source_name.clone(),
        message: e.to_string(),
    })?;
    parse(&text, &source_name)
}

/// The scene as TOML text; [`parse`] gives back the same problem and settings.
pub fn to_toml(scene: &Scene) -> String {
    doc_to_toml(&scene.doc)
}

fn doc_to_toml(doc: &SceneDoc) -> String {
    match toml::to_string(doc) {
        Ok(text) => text,
        // Every type in the schema serialises; keep the failure visible rather than panic.
        Err(e) => format!("# quadplan could not write this scene: {}\n", e),
    }
}

/// The built-in default scene ([`DEFAULT_SCENE_TOML`]).
pub fn default_scene() -> Scene {
    match parse(DEFAULT_SCENE_TOML, DEFAULT_SCENE_NAME) {
        Ok(scene) => scene,
        // A shipped file, checked by the test suite: failing here is a bug, not bad input.
        Err(e) => panic!("the built-in default scene is invalid: {e}"),
    }
}
