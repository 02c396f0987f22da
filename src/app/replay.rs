//! `abm-fenicsx replay SCENE TRAJECTORY`: the recorded cell lists of a `trajectory.jsonl` (ours,
//! or the published code's) and, when a `vertex_u.csv` lies beside it, the recorded vertex
//! displacements; [`crate::coupling::replay()`] over them; `replay.csv` with one row per step.

use super::{make_backend, BackendError};
use crate::config::Scene;
use crate::coupling::{self, CouplingError, ReplayReport};
use crate::io::{read_trajectory, read_vertex_u, write_atomically, IoError};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use thiserror::Error;

/// Why a replay could not be completed (differing decisions are a result, not an error).
#[derive(Debug, Error)]
pub enum ReplayError {
    #[error(transparent)]
    Read(#[from] IoError),
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Replay(#[from] CouplingError),
}

/// `replay.csv`: `step,decisions,agree,differ,ties,max_du` (max_du empty where no recorded
/// field exists).
fn replay_csv(report: &ReplayReport) -> String {
    let mut csv = String::from("step,decisions,agree,differ,ties,max_du\n");
    for s in &report.steps {
        let du = s.max_du.map(|v| format!("{v:e}")).unwrap_or_default();
        csv.push_str(&format!(
            "{},{},{},{},{},{du}\n",
            s.step, s.decisions, s.agree, s.differ, s.ties
        ));
    }
    csv
}

/// Replay `trajectory` with the scene's backend, writing `replay.csv` into the scene's output
/// directory.
pub fn replay_file(
    scene: &Scene,
    trajectory: &Path,
    stop: &AtomicBool,
) -> Result<ReplayReport, ReplayError> {
    let recorded: Vec<Vec<(usize, usize, u8)>> = read_trajectory(trajectory)?
        .into_iter()
        .map(|(_, cells)| cells)
        .collect();
    let vertex_u = trajectory.with_file_name("vertex_u.csv");
    let reference_u = if vertex_u.exists() {
        Some(read_vertex_u(&vertex_u, scene.mesh.n)?)
    } else {
        None
    };
    let mut backend = make_backend(scene)?;
    let report = coupling::replay(
        scene,
        backend.as_mut(),
        &recorded,
        reference_u.as_ref(),
        stop,
    )?;
    let dir = &scene.output_dir;
    std::fs::create_dir_all(dir).map_err(|e| IoError::io(dir, e))?;
    write_atomically(&dir.join("replay.csv"), replay_csv(&report).as_bytes())?;
    Ok(report)
}
