//! Helpers shared by the integration tests: reading the published reference data and a cheap
//! deterministic fake hydrogel backend.
#![allow(dead_code)]

pub mod fake;
pub mod scene_file;
pub mod variants;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The published seed-30 elastic run (`tests/data/README.md`).
pub fn reference_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/abm_elastic_nh_plane_stress_seed30"
    ))
}

/// One recorded cell list: `(i, j, code)` in list order.
pub type Triples = Vec<(usize, usize, u8)>;

/// trajectory.jsonl → [(step, cells)].
pub fn read_trajectory(path: &Path) -> Vec<(usize, Triples)> {
    let text = std::fs::read_to_string(path).expect("reading trajectory.jsonl");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("JSON line");
            let step = v["step"].as_u64().expect("step") as usize;
            let cells = v["cells"]
                .as_array()
                .expect("cells")
                .iter()
                .map(|c| {
                    let c = c.as_array().expect("[i, j, o]");
                    (
                        c[0].as_u64().unwrap() as usize,
                        c[1].as_u64().unwrap() as usize,
                        c[2].as_u64().unwrap() as u8,
                    )
                })
                .collect();
            (step, cells)
        })
        .collect()
}

/// vertex_u.csv → step → vertex values indexed k = j(n+1) + i.
pub fn read_vertex_u(path: &Path, n: usize) -> BTreeMap<usize, Vec<[f64; 2]>> {
    let text = std::fs::read_to_string(path).expect("reading vertex_u.csv");
    let mut out: BTreeMap<usize, Vec<[f64; 2]>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 5 {
            continue;
        }
        let step: usize = f[0].parse().unwrap();
        let i: usize = f[1].parse().unwrap();
        let j: usize = f[2].parse().unwrap();
        let u = [f[3].parse::<f64>().unwrap(), f[4].parse::<f64>().unwrap()];
        let v = out
            .entry(step)
            .or_insert_with(|| vec![[f64::NAN; 2]; (n + 1) * (n + 1)]);
        v[j * (n + 1) + i] = u;
    }
    out
}
