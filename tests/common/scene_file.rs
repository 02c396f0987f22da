//! Scene-file loading for the tests, until `abm_fenicsx::config::Scene::load` exists on main.
//! TODO: switch every caller to `Scene::load(path)` (INTERFACE.md "Scene file") once the config
//! work lands; this helper only maps the TOML tables onto the shared serde structs of
//! `src/config.rs` (unknown keys rejected, defaults filled in) and does no range checks.

use abm_fenicsx::config::{
    CellsCfg, MaterialCfg, MeshCfg, OutputCfg, RunCfg, Scene, SolventCfg, SolverCfg, StretchCfg,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    #[serde(default)]
    run: RunCfg,
    #[serde(default)]
    mesh: MeshCfg,
    #[serde(default)]
    material: MaterialCfg,
    solvent: Option<SolventCfg>,
    #[serde(default)]
    stretch: StretchCfg,
    #[serde(default)]
    cells: CellsCfg,
    #[serde(default)]
    solver: SolverCfg,
}

/// Parse a scene TOML (`stem` names the scene when the file has no `name`).
pub fn scene_from_toml_str(text: &str, stem: &str) -> Result<Scene, String> {
    // The top-level `output` key (a directory) and the `[output]` table share a name in
    // INTERFACE.md; TOML forbids both in one file, so tell them apart by type.
    let mut value: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let mut output_dir = None;
    let mut output_cfg = None;
    match value.remove("output") {
        None => {}
        Some(toml::Value::String(s)) => output_dir = Some(s),
        Some(t @ toml::Value::Table(_)) => {
            output_cfg = Some(
                t.try_into::<OutputCfg>()
                    .map_err(|e| format!("[output]: {e}"))?,
            )
        }
        Some(other) => return Err(format!("output: unexpected value {other}")),
    }
    let f: SceneFile = toml::Value::Table(value)
        .try_into()
        .map_err(|e| e.to_string())?;
    let name = f.name.unwrap_or_else(|| stem.to_string());
    let output_dir = PathBuf::from(output_dir.unwrap_or_else(|| format!("out/{name}")));
    Ok(Scene {
        name,
        output_dir,
        run: f.run,
        mesh: f.mesh,
        material: f.material,
        solvent: f.solvent,
        stretch: f.stretch,
        cells: f.cells,
        solver: f.solver,
        output: output_cfg.unwrap_or_default(),
    })
}

/// Read and parse a scene file.
pub fn load_scene(path: &Path) -> Scene {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    scene_from_toml_str(&text, &stem).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
