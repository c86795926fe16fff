//! What the developer tools share.

use quadplan::scene::Scene;

/// The scene in `path`; on a bad file its error on stderr and exit status 2, as the CLI does.
pub fn load_or_exit(path: &str) -> Scene {
    match quadplan::scene::load(path) {
        Ok(scene) => scene,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
}
