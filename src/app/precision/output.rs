//! The outputs of the work-precision benchmark: `precision.csv` (one row per variant) and
//! `precision.png` (the work-precision diagram).

use super::{meets_rule, published, VariantResult};
use crate::io::plots::{plot_work_precision, WorkPrecision};
use crate::io::{write_atomically, IoError};
use std::path::Path;

/// `precision.csv`: one row per variant; the ensemble columns `*_z` are the difference to the
/// first `published` variant ([`published`]) in units of the combined standard error, and `meets_rule` says
/// whether the variant meets the default-mode rule ([`meets_rule`]: yes, no, or empty
/// where it cannot be judged).
pub fn precision_csv(results: &[VariantResult]) -> String {
    let published = published(results);
    let mut out = String::from(
        "variant,s_per_step_median,s_per_step_q25,s_per_step_q75,peak_rss_mb,field_error_u,field_error_def,decision_agreement,non_tie_decisions,seeds,vertical_mean,vertical_se,vertical_z,horizontal_mean,horizontal_se,horizontal_z,diagonal_mean,diagonal_se,diagonal_z,n_dipole_mean,n_dipole_se,n_dipole_z,meets_rule\n",
    );
    let rule = meets_rule(results);
    for (r, meets) in results.iter().zip(rule) {
        let [med, q25, q75] = r.seconds_quantiles();
        let peak = r
            .peak_bytes
            .map_or(String::new(), |b| format!("{:.1}", b as f64 / 1e6));
        out.push_str(&format!(
            "{},{med:.6},{q25:.6},{q75:.6},{peak},{:e},{:e},{:.6},{},{}",
            r.label,
            r.field_error_u,
            r.field_error_def,
            r.agreement(),
            r.non_tie,
            r.finals.len()
        ));
        for k in 0..4 {
            let e = r.estimate(k);
            let z = published.map_or(f64::NAN, |p| e.z(&p.estimate(k)));
            out.push_str(&format!(",{},{},{z:.3}", e.mean, e.se));
        }
        out.push_str(match meets {
            Some(true) => ",yes\n",
            Some(false) => ",no\n",
            None => ",\n",
        });
    }
    out
}

/// The work-precision diagram: the vertex-u field error of each variant against its median
/// seconds per step, one curve per mode (the `converged` tolerances along one curve).
pub fn precision_plots(path: &Path, results: &[VariantResult]) -> Result<(), IoError> {
    let mut curves: Vec<WorkPrecision> = Vec::new();
    for r in results {
        let mode = r.mode.name().to_string();
        let point = (r.seconds_quantiles()[0], r.field_error_u);
        match curves.iter_mut().find(|c| c.label == mode) {
            Some(c) => c.points.push(point),
            None => curves.push(WorkPrecision {
                label: mode,
                points: vec![point],
            }),
        }
    }
    plot_work_precision(path, &curves, "max |u - u_ref| / max |u_ref|")
}

/// `precision.csv` and `precision.png` into `dir`.
pub fn write_outputs(dir: &Path, results: &[VariantResult]) -> Result<(), IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::io(dir, e))?;
    write_atomically(
        &dir.join("precision.csv"),
        precision_csv(results).as_bytes(),
    )?;
    precision_plots(&dir.join("precision.png"), results)
}
