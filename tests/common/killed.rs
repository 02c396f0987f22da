//! A run killed after a row: the output sink gets rows up to `kill_after`, then the loop fails
//! as a killed process would end it (no `finish`, so no last snapshot and no plots).

use abm_fenicsx::app::sink::OutputSink;
use abm_fenicsx::backend::Backend;
use abm_fenicsx::coupling::{CouplingError, StepRecord, StepSink};

/// Forwards rows to the output directory until `kill_after`, then fails like a killed run.
pub struct Killed<'a> {
    pub inner: &'a mut OutputSink,
    pub kill_after: usize,
}

impl StepSink for Killed<'_> {
    fn record(&mut self, rec: &StepRecord, b: &dyn Backend) -> Result<(), CouplingError> {
        if rec.step > self.kill_after {
            return Err(CouplingError::Sink("killed".into()));
        }
        self.inner.record(rec, b)
    }
}
