//! `ensemble.csv` of `abm-fenicsx ensemble` (INTERFACE.md, "Ensembles"): one row per
//! combination of swept values and step, with the number of seeds `n` and, for every
//! timeseries column `c` but `step`, `c_mean`, `c_sd` (sample standard deviation) and `c_se`
//! (standard error). An undefined sd or se (one seed) is an empty field.

use super::{fmt_f64, write_atomically, IoError};
use std::path::Path;

/// Mean, sample standard deviation and standard error of one column over the seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    pub mean: f64,
    pub sd: Option<f64>,
    pub se: Option<f64>,
}

/// One row of `ensemble.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleRow {
    /// `key=value` pairs joined by `;` (empty without a sweep).
    pub combination: String,
    pub step: usize,
    /// Seeds with this step.
    pub n: usize,
    /// One per aggregated column, in the order of the header.
    pub stats: Vec<Moments>,
}

/// Write `rows` to `path` (atomically); `columns` are the aggregated timeseries columns.
pub fn write_ensemble_csv(
    path: &Path,
    columns: &[&str],
    rows: &[EnsembleRow],
) -> Result<(), IoError> {
    let mut text = String::from("combination,step,n");
    for c in columns {
        text.push_str(&format!(",{c}_mean,{c}_sd,{c}_se"));
    }
    text.push('\n');
    let opt = |x: Option<f64>| x.map(fmt_f64).unwrap_or_default();
    for r in rows {
        if r.stats.len() != columns.len() {
            return Err(IoError::Data(format!(
                "ensemble row with {} statistics for {} columns",
                r.stats.len(),
                columns.len()
            )));
        }
        if r.stats.iter().any(|m| !m.mean.is_finite()) {
            return Err(IoError::Data(format!(
                "non-finite mean in the ensemble row of {} at step {}",
                r.combination, r.step
            )));
        }
        text.push_str(&format!("{},{},{}", r.combination, r.step, r.n));
        for m in &r.stats {
            text.push_str(&format!(",{},{},{}", fmt_f64(m.mean), opt(m.sd), opt(m.se)));
        }
        text.push('\n');
    }
    write_atomically(path, text.as_bytes())
}
