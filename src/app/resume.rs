//! `abm-fenicsx resume DIR`: the scene and the [`ResumePoint`] of an output directory, checked
//! against each other. `DIR/scene.toml` (the scene as run, possibly edited) must be the scene
//! stored in `DIR/checkpoint.bin` except for `run.steps`, `[solver]` (e.g. more Newton
//! iterations after a solve that did not converge) and `[output]`; the checkpoint must come from
//! the scene's backend and mesh, and hold a valid random stream.

use super::scene::{available_memory, check_memory, MemoryShortfall};
use crate::abm::PyRandom;
use crate::config::{ConfigError, Scene};
use crate::coupling::ResumePoint;
use crate::io::{Checkpoint, IoError};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why an output directory cannot be resumed. `Display` is one line naming the file.
#[derive(Debug, Error)]
pub enum ResumeError {
    #[error("{}: {source}", path.display())]
    Scene { path: PathBuf, source: ConfigError },
    #[error("{}: {source}", path.display())]
    Memory {
        path: PathBuf,
        source: MemoryShortfall,
    },
    #[error("{}: no checkpoint (is {} the output directory of a run?)", path.display(), dir.display())]
    NoCheckpoint { path: PathBuf, dir: PathBuf },
    #[error(transparent)]
    Checkpoint(#[from] IoError),
    #[error("{}: stored scene: {source}", path.display())]
    StoredScene { path: PathBuf, source: ConfigError },
    #[error("{}: `{key}` differs from the scene the run was started with (on resume only run.steps, [solver] and [output] may change)", path.display())]
    SceneChanged { path: PathBuf, key: String },
    #[error("{}: the run is already at step {at}; --steps must be at least that", dir.display())]
    PastEnd { dir: PathBuf, at: usize },
    #[error("{}: written by the {found} backend at n = {found_n}, the scene asks for {backend} at n = {n}", path.display())]
    Backend {
        path: PathBuf,
        found: String,
        found_n: usize,
        backend: &'static str,
        n: usize,
    },
    #[error("{}: malformed random-stream state", path.display())]
    RandomStream { path: PathBuf },
}

/// The dotted key of the first value that differs between two scenes (as TOML tables).
pub fn first_difference(a: &Scene, b: &Scene) -> Option<String> {
    fn walk(a: &toml::Table, b: &toml::Table, prefix: &str) -> Option<String> {
        let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
        for k in keys {
            let path = format!("{prefix}{k}");
            match (a.get(k), b.get(k)) {
                (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                    if let Some(p) = walk(x, y, &format!("{path}.")) {
                        return Some(p);
                    }
                }
                (x, y) if x != y => return Some(path),
                _ => {}
            }
        }
        None
    }
    let table = |s: &Scene| s.to_toml().ok()?.parse::<toml::Table>().ok();
    walk(&table(a)?, &table(b)?, "")
}

/// The scene (`DIR/scene.toml` with the output directory `dir` and, when given, `steps` total
/// steps; validated) and the point the run continues from.
pub fn resume_point(dir: &Path, steps: Option<usize>) -> Result<(Scene, ResumePoint), ResumeError> {
    let scene_path = dir.join("scene.toml");
    let scene_err = |source| ResumeError::Scene {
        path: scene_path.clone(),
        source,
    };
    let mut scene = Scene::load(&scene_path).map_err(scene_err)?;
    scene.output_dir = dir.to_path_buf();
    if let Some(s) = steps {
        scene.run.steps = s;
    }
    scene.validate().map_err(scene_err)?;
    check_memory(&scene, available_memory()).map_err(|source| ResumeError::Memory {
        path: scene_path.clone(),
        source,
    })?;
    let ck_path = dir.join("checkpoint.bin");
    if !ck_path.exists() {
        return Err(ResumeError::NoCheckpoint {
            path: ck_path,
            dir: dir.to_path_buf(),
        });
    }
    let ck = Checkpoint::read(&ck_path)?;
    let mut stored = Scene::from_toml_str(&ck.scene_toml, &scene.name).map_err(|source| {
        ResumeError::StoredScene {
            path: ck_path.clone(),
            source,
        }
    })?;
    // What may change on resume: how long, what is written, and the Newton settings. The
    // model itself may not.
    stored.output_dir = scene.output_dir.clone();
    stored.run.steps = scene.run.steps;
    stored.output = scene.output.clone();
    stored.solver = scene.solver.clone();
    if stored != scene {
        let key = first_difference(&stored, &scene).unwrap_or_else(|| "?".into());
        return Err(ResumeError::SceneChanged {
            path: scene_path,
            key,
        });
    }
    if ck.step > scene.run.steps {
        return Err(ResumeError::PastEnd {
            dir: dir.to_path_buf(),
            at: ck.step,
        });
    }
    let backend = scene.run.backend.name();
    if ck.backend != backend || ck.n != scene.mesh.n {
        return Err(ResumeError::Backend {
            path: ck_path,
            found: ck.backend,
            found_n: ck.n,
            backend,
            n: scene.mesh.n,
        });
    }
    let rng = match &ck.rng {
        Some((words, index)) => Some(
            PyRandom::from_state(words, *index)
                .ok_or(ResumeError::RandomStream { path: ck_path })?,
        ),
        None => None,
    };
    let at = ResumePoint {
        step: ck.step,
        state: ck.state,
        cells: ck.cells,
        rng,
        base: ck.base,
    };
    Ok((scene, at))
}
