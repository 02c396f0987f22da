//! Helpers shared by the integration tests: where the published reference data is (read it with
//! `abm_fenicsx::io::{read_trajectory, read_vertex_u}`, or [`csv_rows`] for its CSV tables) and a
//! cheap deterministic fake hydrogel backend.
#![allow(dead_code)]

pub mod fake;
pub mod fuzz;
pub mod scene_file;
pub mod variants;

use abm_fenicsx::io::TimeseriesRow;
use std::path::{Path, PathBuf};

/// What must be the same in two timeseries rows of one run's decisions: step, time, strain,
/// orientation counts, moves kept and reverted, Newton iterations, line searches, cutbacks.
pub type DecisionKey = (usize, u64, u64, [usize; 8]);

/// The [`DecisionKey`] of a row (time and strain by their bits).
pub fn decision_key(r: &TimeseriesRow) -> DecisionKey {
    (
        r.step,
        r.t.to_bits(),
        r.strain.to_bits(),
        [
            r.vertical,
            r.horizontal,
            r.diagonal,
            r.moved,
            r.reverted,
            r.newton_iterations,
            r.line_searches,
            r.cutbacks,
        ],
    )
}

/// The published seed-30 elastic run (`tests/data/README.md`).
pub fn reference_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/abm_elastic_nh_plane_stress_seed30"
    ))
}

/// The rows of a comma-separated reference file below its header line, which must be `header`,
/// each split into its fields (blank lines skipped); panics naming the file and row otherwise.
pub fn csv_rows(path: &Path, header: &str) -> Vec<Vec<String>> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut lines = text.lines();
    assert_eq!(
        lines.next().map(str::trim),
        Some(header),
        "{}",
        path.display()
    );
    let columns = header.split(',').count();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<String> = l.trim().split(',').map(str::to_owned).collect();
            assert_eq!(f.len(), columns, "{}: row {l:?}", path.display());
            f
        })
        .collect()
}
