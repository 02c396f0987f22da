//! `abm-fenicsx run` and `resume`: the coupled loop into an output directory. The caller sees
//! every finished row (for a progress bar) and gets back how the loop ended, how the outputs
//! were finished, and the backend's notes, also when the loop failed (the outputs then hold
//! every row up to the last good step). Under `mpirun` with P > 1 rank 0 writes the outputs and
//! the other ranks follow its backend calls without writing ([`super::sink`]).

use super::sink::{FollowerSink, OutputSink, SinkError};
use super::{make_backend, BackendError};
use crate::backend::mpi::World;
use crate::backend::Backend;
use crate::config::Scene;
use crate::coupling::{self, CouplingError, ResumePoint, RunSummary, StepRecord, StepSink};
use crate::io::IoError;
use std::sync::atomic::AtomicBool;
use thiserror::Error;

/// Why a run could not start.
#[derive(Debug, Error)]
pub enum StartError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Output(#[from] IoError),
}

/// How a run that started ended.
#[derive(Debug)]
pub struct RunEnd {
    /// The coupled loop's result.
    pub result: Result<RunSummary, CouplingError>,
    /// Writing the last snapshot and the plots.
    pub finish: Result<(), SinkError>,
    /// What the backend reported of its solves after the last recorded row
    /// (`Backend::take_notes`; the earlier ones went out as [`RunEvent::Note`]), and the
    /// recovery's summary.
    pub notes: Vec<String>,
}

/// What a run tells its caller while it goes: every finished row, and every note of the
/// backend (a change of linear solver and its reason) as soon as the row it happened in is
/// recorded.
pub enum RunEvent<'a> {
    Row(&'a StepRecord),
    Note(&'a str),
}

/// Rank 0's (or the only process's) output directory, or another rank's follower.
enum Sink {
    Files(Box<OutputSink>),
    Follower(FollowerSink),
}

impl Sink {
    fn finish(&mut self, backend: &mut dyn Backend) -> Result<(), SinkError> {
        match self {
            Sink::Files(s) => s.finish(backend),
            Sink::Follower(s) => s.finish(backend),
        }
    }
}

impl StepSink for Sink {
    fn record(&mut self, rec: &StepRecord, backend: &dyn Backend) -> Result<(), CouplingError> {
        match self {
            Sink::Files(s) => s.record(rec, backend),
            Sink::Follower(s) => s.record(rec, backend),
        }
    }
}

/// The output sink, and every row and note handed to the caller too; the rows' recovery counted
/// (for the end-of-run note, also when the loop fails).
struct Tee<'a> {
    out: &'a mut Sink,
    on_event: &'a mut dyn FnMut(RunEvent),
    seen: RunSummary,
}

impl StepSink for Tee<'_> {
    fn record(&mut self, rec: &StepRecord, backend: &dyn Backend) -> Result<(), CouplingError> {
        self.out.record(rec, backend)?;
        self.seen.add(rec);
        for note in backend.take_notes() {
            (self.on_event)(RunEvent::Note(&note));
        }
        (self.on_event)(RunEvent::Row(rec));
        Ok(())
    }
}

/// Run `scene` into its output directory from the start (`from = None`) or from a resume point
/// (`resume DIR`: [`super::resume::resume_point`] gives the scene and the point; the directory's
/// rows are kept up to it).
pub fn run_in_dir(
    scene: &Scene,
    from: Option<&ResumePoint>,
    on_event: &mut dyn FnMut(RunEvent),
    stop: &AtomicBool,
) -> Result<RunEnd, StartError> {
    let mut backend = make_backend(scene)?;
    let mut out = match from {
        _ if !World::current().is_lead() => Sink::Follower(FollowerSink::new(scene)),
        None => Sink::Files(Box::new(OutputSink::create(scene)?)),
        Some(at) => Sink::Files(Box::new(OutputSink::resume(scene, at.step)?)),
    };
    let mut tee = Tee {
        out: &mut out,
        on_event,
        seen: RunSummary::default(),
    };
    let result = match from {
        None => coupling::run(scene, backend.as_mut(), &mut tee, stop),
        Some(at) => coupling::resume(scene, backend.as_mut(), &mut tee, stop, at),
    };
    // the notes not yet handed out (a failure after the last recorded row), and the recovery
    let mut notes = backend.take_notes();
    notes.extend(tee.seen.recovery_note());
    let finish = out.finish(backend.as_mut());
    Ok(RunEnd {
        result,
        finish,
        notes,
    })
}
