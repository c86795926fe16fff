//! Recently opened or saved scene files, newest first, kept in `recent.toml` in the user's
//! configuration folder (`$QUADPLAN_CONFIG_DIR`, else `$XDG_CONFIG_HOME/quadplan`, else
//! `~/.config/quadplan`). A missing or unreadable file is an empty list, never an error.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Most files remembered.
pub const MAX_RECENT: usize = 8;

/// The list file's name inside the configuration folder.
pub const RECENT_FILE_NAME: &str = "recent.toml";

/// The file as written.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecentDoc {
    #[serde(default)]
    files: Vec<String>,
}

/// The folder quadplan keeps its settings in, if one can be named.
pub fn config_dir() -> Option<PathBuf> {
    let from_env = |name: &str| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    from_env("QUADPLAN_CONFIG_DIR")
        .or_else(|| from_env("XDG_CONFIG_HOME").map(|d| d.join("quadplan")))
        .or_else(|| from_env("HOME").map(|d| d.join(".config").join("quadplan")))
}

/// Recently used scene files, newest first, without duplicates, at most [`MAX_RECENT`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecentFiles {
    paths: Vec<PathBuf>,
}

impl RecentFiles {
    /// The files, newest first.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }

    /// Puts `path` (made absolute) first, dropping an older entry of it and the oldest beyond
    /// [`MAX_RECENT`].
    pub fn push(&mut self, path: &Path) {
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        self.paths.retain(|p| p != &path);
        self.paths.insert(0, path);
        self.paths.truncate(MAX_RECENT);
    }

    /// Forgets `path` (e.g. after it failed to open).
    pub fn remove(&mut self, path: &Path) {
        self.paths.retain(|p| p != path);
    }

    /// The list as TOML.
    pub fn to_toml(&self) -> String {
        let doc = RecentDoc {
            files: self
                .paths
                .iter()
                .filter_map(|p| p.to_str().map(str::to_owned))
                .collect(),
        };
        toml::to_string(&doc).unwrap_or_default()
    }

    /// Parses the list; duplicates and entries beyond [`MAX_RECENT`] are dropped.
    ///
    /// # Errors
    /// When the text is not a recent-files list.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let doc: RecentDoc = toml::from_str(text).map_err(|e| e.message().to_owned())?;
        let mut list = Self::default();
        for file in doc.files.iter().rev() {
            list.push(Path::new(file));
        }
        Ok(list)
    }

    /// Reads `dir/recent.toml`. A missing file is an empty list; an unreadable or corrupt one
    /// is an empty list and a message saying so.
    pub fn load(dir: &Path) -> (Self, Option<String>) {
        let path = dir.join(RECENT_FILE_NAME);
        match std::fs::read_to_string(&path) {
            Ok(text) => match Self::from_toml(&text) {
                Ok(list) => (list, None),
                Err(e) => (
                    Self::default(),
                    Some(format!(
                        "ignored the recent-files list {}: {e}",
                        path.display()
                    )),
                ),
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Self::default(), None),
            Err(e) => (
                Self::default(),
                Some(format!("cannot read {}: {e}", path.display())),
            ),
        }
    }

    /// Writes `dir/recent.toml` atomically, creating `dir` when needed.
    ///
    /// # Errors
    /// When the folder or the file cannot be written.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        let path = dir.join(RECENT_FILE_NAME);
        std::fs::create_dir_all(dir)
            .and_then(|()| {
                crate::atomic::write_atomic(&path, |w| w.write_all(self.to_toml().as_bytes()))
            })
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("quadplan-recent-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn newest_first_without_duplicates_and_capped() {
        let mut list = RecentFiles::default();
        for i in 0..12 {
            list.push(Path::new(&format!("/s/{i}.toml")));
        }
        assert_eq!(list.paths().len(), MAX_RECENT);
        assert_eq!(list.paths()[0], Path::new("/s/11.toml"));
        assert_eq!(list.paths()[MAX_RECENT - 1], Path::new("/s/4.toml"));
        list.push(Path::new("/s/7.toml"));
        assert_eq!(list.paths()[0], Path::new("/s/7.toml"));
        assert_eq!(list.paths().len(), MAX_RECENT);
        assert_eq!(
            list.paths()
                .iter()
                .filter(|p| *p == Path::new("/s/7.toml"))
                .count(),
            1
        );
        list.remove(Path::new("/s/7.toml"));
        assert_eq!(list.paths()[0], Path::new("/s/11.toml"));
    }

    #[test]
    fn relative_paths_are_stored_absolute() {
        let mut list = RecentFiles::default();
        list.push(Path::new("a.toml"));
        list.push(&std::env::current_dir().unwrap().join("a.toml"));
        assert_eq!(list.paths().len(), 1);
        assert!(list.paths()[0].is_absolute());
    }

    #[test]
    fn persists_and_survives_missing_or_corrupt_files() {
        let dir = temp_dir("persist");
        let (empty, message) = RecentFiles::load(&dir);
        assert!(empty.paths().is_empty() && message.is_none());

        let mut list = RecentFiles::default();
        list.push(Path::new("/s/a.toml"));
        list.push(Path::new("/s/b.toml"));
        list.save(&dir).unwrap();
        let (loaded, message) = RecentFiles::load(&dir);
        assert_eq!(loaded, list);
        assert!(message.is_none());

        std::fs::write(dir.join(RECENT_FILE_NAME), "files = [1, 2").unwrap();
        let (corrupt, message) = RecentFiles::load(&dir);
        assert!(corrupt.paths().is_empty());
        assert!(message.unwrap().contains("ignored"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
