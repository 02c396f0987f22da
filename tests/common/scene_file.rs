//! Scene-file loading for the tests: the library's own loader and validation
//! (`Scene::load` + `Scene::validate`, INTERFACE.md "Scene file").

use abm_fenicsx::config::Scene;
use std::path::Path;

/// Loads and validates a scene file; panics with the loader's one-line message otherwise.
pub fn load_scene(path: &Path) -> Scene {
    let scene = Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    scene
        .validate()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    scene
}

/// [`load_scene`] of a scene of the published code's runs (`tests/data` copies of the
/// handed-over scenes, which leave `solver.mode` to the default): pinned to the published
/// Newton, the mode whose iterates the published data are.
pub fn load_published_scene(path: &Path) -> Scene {
    let mut scene = load_scene(path);
    scene.solver.mode = abm_fenicsx::config::SolverMode::Published;
    scene
}

/// Parses a scene from text (the name defaults to `stem`), as `Scene::from_toml_str`.
pub fn scene_from_toml_str(text: &str, stem: &str) -> Result<Scene, String> {
    Scene::from_toml_str(text, stem).map_err(|e| e.to_string())
}
