//! `abm-fenicsx plot DIR`: a run's `plots/` drawn again by this build, from the run's own
//! files: the final picture from the state of `DIR/checkpoint.bin` (the backend restored to it,
//! as a run's end does, no solve), the orientation counts or stress–strain curve from
//! `DIR/timeseries.csv` up to the checkpoint's step. For a run drawn by an older build, or
//! stopped before its plots were written. Nothing else in `DIR` is touched; the checks on the
//! scene and the checkpoint are those of `resume` ([`super::resume::resume_point`]).

use super::resume::{resume_point, ResumeError};
use super::sink::{draw_plots, FinalState};
use super::{make_backend, BackendError};
use crate::backend::SolveError;
use crate::fem::mesh::Mesh;
use crate::io::{read_timeseries, IoError, OutputDir};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a run's plots could not be drawn again.
#[derive(Debug, Error)]
pub enum PlotError {
    #[error(transparent)]
    Resume(Box<ResumeError>),
    #[error("{}: a [singlecell] run has no checkpoint to draw from; `run` draws its plots", path.display())]
    SingleCell { path: PathBuf },
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error("the state of {}: {source}", path.display())]
    State { path: PathBuf, source: SolveError },
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("{}: no row for step {step}, the checkpoint's", path.display())]
    NoRow { path: PathBuf, step: usize },
}

impl From<ResumeError> for PlotError {
    fn from(e: ResumeError) -> Self {
        PlotError::Resume(Box::new(e))
    }
}

/// What was drawn: the scene's name, the step of the final state and the files.
pub struct Plotted {
    pub scene: String,
    pub step: usize,
    pub files: Vec<PathBuf>,
}

/// Draw `dir/plots/` again (module doc).
pub fn plot_dir(dir: &Path) -> Result<Plotted, PlotError> {
    let (scene, at) = resume_point(dir, None)?;
    if scene.singlecell.is_some() {
        return Err(PlotError::SingleCell {
            path: dir.join("scene.toml"),
        });
    }
    let out = OutputDir::create(dir)?; // plots/ again if it was removed
    let mut rows = read_timeseries(out.timeseries_path())?;
    rows.retain(|r| r.step <= at.step);
    let t = match rows.last() {
        Some(r) if r.step == at.step => r.t,
        _ => {
            return Err(PlotError::NoRow {
                path: out.timeseries_path(),
                step: at.step,
            })
        }
    };
    let mut backend = make_backend(&scene)?;
    let state_err = |source| PlotError::State {
        path: dir.join("checkpoint.bin"),
        source,
    };
    backend.restore(&at.state).map_err(state_err)?;
    let fields = backend.vertex_fields().map_err(state_err)?;
    let last = FinalState {
        step: at.step,
        t,
        cells: &at.cells,
        fields: &fields,
    };
    let triangles = Mesh::unit_square(scene.mesh.n).triangles;
    let files = draw_plots(&out, &scene, &triangles, &rows, Some(last))?;
    Ok(Plotted {
        scene: scene.name.clone(),
        step: at.step,
        files,
    })
}
