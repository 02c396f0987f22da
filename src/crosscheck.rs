//! `abm-fenicsx crosscheck`: both backends from the same state through the same steps
//! (INTERFACE.md). Filled in with the fenicsx backend.

use crate::config::Scene;
use std::path::Path;

/// Per-step agreement of the two backends.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CrosscheckStep {
    pub step: usize,
    pub max_du: f64,
    pub max_dc: Option<f64>,
    pub rel_energy: f64,
    pub rel_stress: f64,
    pub decisions_agree: bool,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct CrosscheckReport {
    pub steps: Vec<CrosscheckStep>,
    pub passed: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum CrosscheckError {
    #[error("{0}")]
    Failed(String),
}

/// Runs the scene for `steps` steps on both backends and compares them.
pub fn crosscheck(
    _scene: &Scene,
    _steps: usize,
    _out: Option<&Path>,
) -> Result<CrosscheckReport, CrosscheckError> {
    Err(CrosscheckError::Failed(
        "crosscheck needs the fenicsx backend, which this build does not have yet".into(),
    ))
}
