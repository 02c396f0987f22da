//! A command's scene: the file loaded, the command line's values put in, validated, and
//! refused when the machine cannot hold the run ([`crate::backend::memory_estimate`] against
//! `MemAvailable` of `/proc/meminfo`). Every error is one line that starts with the file.

use crate::backend::memory_estimate;
use crate::config::{ConfigError, Scene};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A scene the machine cannot hold. `Display` is one line naming `mesh.n`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("mesh.n = {n} needs about {} GB, this machine has {} GB available", gb(*.needs), gb(*.available as f64))]
pub struct MemoryShortfall {
    pub n: usize,
    /// Bytes, [`memory_estimate`].
    pub needs: f64,
    /// Bytes (`MemAvailable`).
    pub available: u64,
}

/// Gigabytes (1e9 bytes) with two significant digits at least.
fn gb(bytes: f64) -> String {
    let g = bytes / 1e9;
    if g < 10.0 {
        format!("{g:.2}")
    } else {
        format!("{g:.0}")
    }
}

/// Why a command's scene cannot be run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneProblem {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Memory(#[from] MemoryShortfall),
}

/// A [`SceneProblem`] with the file it is in: `FILE: reason`, one line.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{}: {source}", path.display())]
pub struct SceneFileError {
    pub path: PathBuf,
    pub source: SceneProblem,
}

/// `MemAvailable` of `/proc/meminfo` in bytes (None where the file or the line is missing).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// Refuse a scene whose [`memory_estimate`] exceeds `available` bytes (`None`: unknown, nothing
/// refused).
pub fn check_memory(scene: &Scene, available: Option<u64>) -> Result<(), MemoryShortfall> {
    let needs = memory_estimate(scene);
    match available {
        Some(available) if needs > available as f64 => Err(MemoryShortfall {
            n: scene.mesh.n,
            needs,
            available,
        }),
        _ => Ok(()),
    }
}

/// Load the scene file at `path`, let `edit` put in the command line's values, validate it and
/// check that this machine can hold it.
pub fn load_scene(path: &Path, edit: impl FnOnce(&mut Scene)) -> Result<Scene, SceneFileError> {
    let at = |source: SceneProblem| SceneFileError {
        path: path.to_path_buf(),
        source,
    };
    let mut scene = Scene::load(path).map_err(|e| at(e.into()))?;
    edit(&mut scene);
    scene.validate().map_err(|e| at(e.into()))?;
    check_memory(&scene, available_memory()).map_err(|e| at(e.into()))?;
    Ok(scene)
}
