//! Helpers shared by the integration tests: where the published reference data is (read it with
//! `abm_fenicsx::io::{read_trajectory, read_vertex_u}`) and a cheap deterministic fake hydrogel
//! backend.
#![allow(dead_code)]

pub mod fake;
pub mod fuzz;
pub mod scene_file;
pub mod variants;

use std::path::PathBuf;

/// The published seed-30 elastic run (`tests/data/README.md`).
pub fn reference_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/abm_elastic_nh_plane_stress_seed30"
    ))
}
