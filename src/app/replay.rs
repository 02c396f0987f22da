//! `abm-fenicsx replay SCENE TRAJECTORY`: the recorded cell lists of a `trajectory.jsonl` (ours,
//! or the published code's) and, when a `vertex_u.csv` lies beside it, the recorded vertex
//! displacements; [`crate::coupling::replay()`] over them; `replay.csv` with one row per step.
//!
//! The recording is checked line by line before any solve: the steps 0, 1, 2, … in order,
//! every cell list a valid population of the scene's lattice (positions on it, off the corners,
//! one cell a position, orientation codes 1–4 and aligned on the boundary), and as many cells on
//! every line as on the first. Each error names the file and the line, also one found while
//! replaying (a recorded list that the step's proposals cannot explain).

use super::{make_backend, BackendError};
use crate::abm::Population;
use crate::config::Scene;
use crate::coupling::{self, CouplingError, ReplayReport};
use crate::io::{read_trajectory_lines, read_vertex_u, write_atomically, IoError, LatticeCell};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use thiserror::Error;

/// Why a replay could not be completed (differing decisions are a result, not an error).
#[derive(Debug, Error)]
pub enum ReplayError {
    #[error(transparent)]
    Read(#[from] IoError),
    #[error("{}: no recorded step (an empty trajectory)", path.display())]
    Empty { path: std::path::PathBuf },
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

/// The cell lists of the recording at `path` and the line of each, checked against `scene`
/// (module doc).
pub fn read_recording(
    scene: &Scene,
    path: &Path,
) -> Result<(Vec<usize>, Vec<Vec<LatticeCell>>), ReplayError> {
    let records = read_trajectory_lines(path)?;
    let Some((_, (_, first))) = records.first() else {
        return Err(ReplayError::Empty {
            path: path.to_path_buf(),
        });
    };
    let count = first.len();
    let mut lines = Vec::with_capacity(records.len());
    let mut lists = Vec::with_capacity(records.len());
    for (k, (line, (step, cells))) in records.into_iter().enumerate() {
        let bad = |reason: String| IoError::Parse {
            path: path.to_path_buf(),
            line,
            reason,
        };
        if step != k {
            return Err(bad(format!(
                "step {step}, expected {k} (a replay needs every step from 0 in order)"
            ))
            .into());
        }
        if cells.len() != count {
            return Err(bad(format!(
                "{} cells, the first line has {count} (cells are neither made nor lost)",
                cells.len()
            ))
            .into());
        }
        Population::from_triples(scene.mesh.n, &cells).map_err(|e| bad(e.to_string()))?;
        lines.push(line);
        lists.push(cells);
    }
    Ok((lines, lists))
}

/// Replay `trajectory` with the scene's backend, writing `replay.csv` into the scene's output
/// directory.
pub fn replay_file(
    scene: &Scene,
    trajectory: &Path,
    stop: &AtomicBool,
) -> Result<ReplayReport, ReplayError> {
    let (lines, recorded) = read_recording(scene, trajectory)?;
    let vertex_u = trajectory.with_file_name("vertex_u.csv");
    let reference_u = if vertex_u.exists() {
        Some(read_vertex_u(
            &vertex_u,
            scene.mesh.n,
            recorded.len().saturating_sub(1),
        )?)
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
    )
    .map_err(|e| match e {
        CouplingError::Recording { step, source } => match lines.get(step) {
            Some(&line) => ReplayError::Read(IoError::Parse {
                path: trajectory.to_path_buf(),
                line,
                reason: format!("step {step}: {source}"),
            }),
            None => CouplingError::Recording { step, source }.into(),
        },
        other => other.into(),
    })?;
    let dir = &scene.output_dir;
    std::fs::create_dir_all(dir).map_err(|e| IoError::io(dir, e))?;
    write_atomically(&dir.join("replay.csv"), replay_csv(&report).as_bytes())?;
    Ok(report)
}
