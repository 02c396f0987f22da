//! The ensemble over seeds: for every combination of swept values and every step, the mean,
//! the sample standard deviation (n − 1 in the denominator) and the standard error sd/√n of
//! every column of the runs' `timeseries.csv` (besides `step`), over the seeds that have that
//! step (a run that stopped early counts up to its last row; `n` says how many seeds there
//! were). With one seed, sd and se are left empty (not defined), never NaN.
//!
//! Written as `DIR/ensemble.csv` ([`crate::io::write_ensemble_csv`]) and drawn as
//! `DIR/plots/ensemble.png` ([`crate::io::plot_ensemble`]).

use super::{combination_label, EnsembleError, Plan};
use crate::io::{
    plot_ensemble, read_timeseries, write_ensemble_csv, EnsembleRow, Moments, TIMESERIES_HEADER,
};
use std::collections::BTreeMap;
use std::path::Path;

/// Step → for each aggregated column, its values over the seeds that have the step.
type Steps = BTreeMap<usize, Vec<Vec<f64>>>;

/// The columns aggregated: every timeseries column but `step`.
pub fn columns() -> Vec<&'static str> {
    TIMESERIES_HEADER.split(',').skip(1).collect()
}

/// Mean, sample standard deviation and standard error of `x` (sd and se `None` for n < 2).
pub fn moments(x: &[f64]) -> Moments {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let (sd, se) = if n >= 2 {
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        (Some(sd), Some(sd / (n as f64).sqrt()))
    } else {
        (None, None)
    };
    Moments { mean, sd, se }
}

/// The rows of `ensemble.csv` for the runs of `plan`: per combination (in plan order) and step.
/// Runs without a timeseries yet are left out; a timeseries that cannot be read is an error.
pub fn aggregate(plan: &Plan) -> Result<Vec<EnsembleRow>, EnsembleError> {
    let ncol = columns().len();
    // combination label → (its first index in the plan, step → per-column values over seeds)
    let mut groups: BTreeMap<String, (usize, Steps)> = BTreeMap::new();
    for (k, run) in plan.runs.iter().enumerate() {
        let label = combination_label(&run.combination);
        let group = groups.entry(label).or_insert_with(|| (k, BTreeMap::new()));
        let path = run.dir.join("timeseries.csv");
        if !path.exists() {
            continue;
        }
        for row in read_timeseries(&path)? {
            let values: Vec<f64> = row
                .to_csv()
                .split(',')
                .skip(1)
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            let at = group
                .1
                .entry(row.step)
                .or_insert_with(|| vec![Vec::new(); ncol]);
            for (c, v) in values.into_iter().enumerate() {
                at[c].push(v);
            }
        }
    }
    let mut ordered: Vec<_> = groups.into_iter().collect();
    ordered.sort_by_key(|(_, (first, _))| *first);
    let mut rows = Vec::new();
    for (label, (_, steps)) in ordered {
        for (step, cols) in steps {
            rows.push(EnsembleRow {
                combination: label.clone(),
                step,
                n: cols.first().map_or(0, Vec::len),
                stats: cols.iter().map(|x| moments(x)).collect(),
            });
        }
    }
    Ok(rows)
}

/// Aggregate the ensemble in `dir` (its plan file): write `ensemble.csv` and the plot; returns
/// the number of rows.
pub fn aggregate_dir(dir: &Path, plan: &Plan) -> Result<usize, EnsembleError> {
    let rows = aggregate(plan)?;
    write_ensemble_csv(&dir.join("ensemble.csv"), &columns(), &rows)?;
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(|e| crate::io::IoError::io(&plots, e))?;
    plot_ensemble(&plots.join("ensemble.png"), &columns(), &rows)?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_a_known_sample() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sample variance 32/7
        let m = moments(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m.mean, 5.0);
        let sd = (32.0f64 / 7.0).sqrt();
        assert!((m.sd.unwrap() - sd).abs() < 1e-15);
        assert!((m.se.unwrap() - sd / 8f64.sqrt()).abs() < 1e-15);
        let one = moments(&[3.0]);
        assert_eq!((one.mean, one.sd, one.se), (3.0, None, None));
    }
}
