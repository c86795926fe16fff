//! Scene errors: one line each, `FILE:LINE:COL: FIELD: what is wrong`.

use std::ops::Range;

/// A place in a scene file (1-based line and column; columns count characters).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file name as given by the caller.
    pub source_name: String,
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.source_name, self.line, self.column)
    }
}

/// Why a scene could not be loaded. Every variant displays as a single line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{source_name}: cannot read the scene file: {message}")]
    Read {
        /// The file name as given.
        source_name: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("{at}: {field}: invalid TOML: {message}")]
    Syntax {
        /// Where the parser stopped.
        at: Location,
        /// The key on that line, as far as it can be told (`toml` when it cannot).
        field: String,
        /// The parser's reason.
        message: String,
    },
    /// Valid TOML that does not have the scene's shape: an unknown or missing key, a value of
    /// the wrong type, an unknown enum value.
    #[error("{at}: {field}: {message}")]
    Schema {
        /// Where.
        at: Location,
        /// Dotted key path, e.g. `path.mode` or `obstacles[1].radius`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Well-formed values that do not describe a plannable scene.
    #[error("{at}: {field}: {message}")]
    Invalid {
        /// Where.
        at: Location,
        /// Dotted key path.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl SceneError {
    /// Where the error is, when it is inside the file.
    pub fn location(&self) -> Option<&Location> {
        match self {
            SceneError::Read { .. } => None,
            SceneError::Syntax { at, .. }
            | SceneError::Schema { at, .. }
            | SceneError::Invalid { at, .. } => Some(at),
        }
    }

    /// The key path the error is about, when known.
    pub fn field(&self) -> Option<&str> {
        match self {
            SceneError::Read { .. } => None,
            SceneError::Syntax { field, .. }
            | SceneError::Schema { field, .. }
            | SceneError::Invalid { field, .. } => Some(field),
        }
    }

    /// `FIELD: what is wrong`, without the location: for a scene edited in memory, whose lines
    /// are those of no file.
    pub fn without_location(&self) -> String {
        match self {
            SceneError::Read { .. } => self.to_string(),
            SceneError::Syntax { field, message, .. } => {
                format!("{field}: invalid TOML: {message}")
            }
            SceneError::Schema { field, message, .. }
            | SceneError::Invalid { field, message, .. } => {
                format!("{field}: {message}")
            }
        }
    }
}

/// The text of a scene and its name, to turn byte offsets into locations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Source<'a> {
    pub(crate) name: &'a str,
    pub(crate) text: &'a str,
}

impl Source<'_> {
    /// The location of byte offset `offset` (clamped to the text).
    pub(crate) fn location(&self, offset: usize) -> Location {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Location {
            source_name: self.name.to_string(),
            line,
            column,
        }
    }

    /// A semantic error at `span`.
    pub(crate) fn invalid(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        SceneError::Invalid {
            at: self.location(span.start),
            field: field.into(),
            message: one_line(&message.into()),
        }
    }
}

/// Collapses any line breaks so that an error stays on one line.
pub(crate) fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edited_scene_error_names_the_field_without_a_location() {
        let source = Source {
            name: "a.toml",
            text: "[vehicle]\nmass_kg = -1.0\n",
        };
        let error = source.invalid(20..24, "vehicle.mass_kg", "must be positive");
        assert_eq!(
            error.to_string(),
            "a.toml:2:11: vehicle.mass_kg: must be positive"
        );
        assert_eq!(
            error.without_location(),
            "vehicle.mass_kg: must be positive"
        );
    }

    #[test]
    fn offsets_map_to_lines_and_character_columns() {
        let source = Source {
            name: "a.toml",
            text: "x = 1\nname = \"é\" # c\n",
        };
        let at = source.location(0);
        assert_eq!((at.line, at.column), (1, 1));
        let at = source.location(6);
        assert_eq!((at.line, at.column), (2, 1));
        // After the two-byte é.
        let at = source.location(6 + 10);
        assert_eq!((at.line, at.column), (2, 10));
        let at = source.location(10_000);
        assert_eq!(at.line, 3);
        assert_eq!(at.to_string(), "a.toml:3:1");
    }
}
