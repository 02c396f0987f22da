//! The application layer: what the commands of `abm-fenicsx` do, joining the coupled loop
//! ([`crate::coupling`]), the backends and the output files ([`crate::io`]).
//!
//! - [`run`]: `run` and `resume`, the coupled loop into an output directory;
//! - [`sink`]: the run's output directory as a [`crate::coupling::StepSink`];
//! - [`scene`]: a command's scene file loaded, validated and checked against the memory there is;
//! - [`resume`]: the scene and resume point of an output directory, checked (`resume DIR`);
//! - [`plot`]: a run's plots drawn again from its checkpoint and timeseries (`plot DIR`);
//! - [`replay`]: following a recorded trajectory file and writing `replay.csv`;
//! - [`probe`]: the single- and two-cell probes (`probe`), on both cores where they are
//!   independent;
//! - [`singlecell`]: `run` of a `[singlecell]` scene, the refined single cell of Fig. 21;
//! - [`precision`]: the work-precision benchmark of the solver modes;
//! - [`ensemble`]: many runs (seeds × swept keys) as separate processes or a Slurm array, and
//!   their statistics over seeds;
//! - [`crosscheck`]: both backends through the same steps (with the `fenicsx` feature).

#[cfg(feature = "fenicsx")]
pub mod crosscheck;
pub mod ensemble;
pub mod plot;
pub mod precision;
pub mod probe;
pub mod replay;
pub mod resume;
pub mod run;
pub mod scene;
pub mod singlecell;
pub mod sink;

use crate::backend::mpi::World;
use crate::backend::native::Native;
use crate::backend::{Backend, SolveError};
use crate::config::{BackendKind, Scene};

/// Why a backend could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("this build has no fenicsx backend (rebuild with the default feature `fenicsx`)")]
    NotBuilt,
    #[error("{}", crate::backend::mpi::NATIVE_REFUSAL)]
    NativeUnderMpi,
}

/// The backend the scene asks for (`run.backend`); under `mpirun` with P > 1 only the fenicsx
/// one ([`crate::backend::mpi`]).
pub fn make_backend(scene: &Scene) -> Result<Box<dyn Backend>, BackendError> {
    if scene.run.backend == BackendKind::Native && World::current().parallel() {
        return Err(BackendError::NativeUnderMpi);
    }
    match scene.run.backend {
        BackendKind::Native => Ok(Box::new(Native::new(scene))),
        #[cfg(feature = "fenicsx")]
        BackendKind::Fenicsx => Ok(Box::new(crate::backend::fenicsx::Fenicsx::new(scene)?)),
        #[cfg(not(feature = "fenicsx"))]
        BackendKind::Fenicsx => Err(BackendError::NotBuilt),
    }
}
