//! def₁ of the single-cell probe (MODEL.md §9) against the published code.
//!
//! Where the expected values come from: `tests/data/probe_nh_{stress,strain}_*/def1.csv`, written by the
//! paper authors' own `abm_interaction/main_interaction.py` (andreerhardt/hydrogel_abm) on legacy
//! FEniCS 2019.2.0 (Debian 12's `python3-dolfin`), restricted to x, y ∈ {0.02, 0.26, 0.5}
//! (9 positions × orientations 1–4 in its loop order) and printing def₁ with `repr`; the patch,
//! the commands and the versions are in `tests/data/probe_published_code/`, the script's log in
//! each folder (tests/data/README.md). Nothing in them came from this project.
//!
//! What is checked, for each folder: this project's probe of the folder's `scene.toml` (native
//! backend, `solver.mode = "published"`: Newton with atol = rtol = 1e-6 on ‖R‖, at most 50
//! iterations; `probe.start = "previous"`: each probe from the previous probe's result, as the
//! script's loop; the same positions and order) gives
//! - the published cells in the published order: (x, y) = (i/100, j/100) equal to the script's
//!   2-digit rounded coordinates, the same orientation codes;
//! - the published number of Newton iterations of every probe;
//! - def₁ within [`TOL_REL`] relative of the published value.
//!
//! The tolerance: both codes stop a probe when ‖R‖ < 1e-6; the published log has the last ‖R‖
//! of every probe at 2e-9–5e-8 after two iterations (‖R‖/‖R₀‖ ≤ 2.4e-5), which estimates each
//! state's relative distance from the exact discrete equilibrium, so two codes stopping by that
//! rule on different iterates could differ by about 2e-5 in def₁. Ours takes the published
//! iterates (same loads, equations, start and stopping rule), so it is held to 1e-6, the rule's
//! own tolerance and 20× below that estimate. Reached: 5.7e-15 on the unloaded sheet
//! (`probe_nh_stress_single`, the published `run_nh_stress.json`: the same iterates to
//! roundoff) and 4.5e-11 after the pre-stretch to ε = 0.05 (`probe_nh_stress_shortpull`,
//! `run_nh_stress_shortpull.json`), whose load steps the two codes solve from different
//! predictors (the scene's comment), so the first probe starts from states that differ within
//! the pre-stretch's Newton tolerance; its two iterations shrink that to 4.5e-11, the probes
//! after it agree to 7e-13.
//!
//! Plane strain (`probe_nh_strain_single`, `run_nh_strain.json`): the u–p saddle point by LDLᵀ
//! here, by UMFPACK's LU in the published code; the same iterates, reached 9.8e-15.
//!
//! `the_stretched_sheet_matches_the_published_code` (`run_nh_stress_stretched.json`, ε = 0.9,
//! Fig. 19 left) is ignored by default: its 105-step pre-stretch takes most of a minute of CPU
//! (`cargo test --release --test probe_published -- --ignored`). Reached: 5.8e-13 (the
//! published pre-stretch ends with ‖R‖ = 3.2e-11).

use abm_fenicsx::app::probe::{probe_scene, ProbeHooks};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

mod common;

/// def₁ relative to the published value, at most (module docs).
const TOL_REL: f64 = 1e-6;

/// One row of def1.csv.
#[derive(Debug, Clone, Copy)]
struct Published {
    x: f64,
    y: f64,
    orientation: u8,
    def: f64,
    iterations: usize,
}

fn folder(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read_def1(path: &Path) -> Vec<Published> {
    let header = "x,y,orientation,def,newton_iterations,residual_abs,residual_rel";
    common::csv_rows(path, header)
        .iter()
        .map(|f| Published {
            x: f[0].parse().unwrap(),
            y: f[1].parse().unwrap(),
            orientation: f[2].parse().unwrap(),
            def: f[3].parse().unwrap(),
            iterations: f[4].parse().unwrap(),
        })
        .collect()
}

/// Probes the folder's scene and compares with its def1.csv; returns the worst relative
/// difference of def₁.
fn compare(name: &str) -> f64 {
    let dir = folder(name);
    let scene = common::scene_file::load_scene(&dir.join("scene.toml"));
    let published = read_def1(&dir.join("def1.csv"));
    assert_eq!(published.len(), 36, "{name}: 9 positions × 4 orientations");
    let nothing = |_: usize| {};
    let hooks = ProbeHooks {
        total: &nothing,
        stretch_step: &nothing,
        probe: &|| {},
    };
    let started = Instant::now();
    let end = probe_scene(&scene, 1, &hooks, &AtomicBool::new(false)).unwrap();
    println!(
        "{name}: base {:.1} s, {} probes {:.1} s ({:.1} s wall in all)",
        end.base_seconds,
        end.values.len(),
        end.probe_seconds,
        started.elapsed().as_secs_f64()
    );
    assert_eq!(end.values.len(), published.len(), "{name}");
    let n = scene.mesh.n as f64;
    let mut worst: f64 = 0.0;
    for (ours, theirs) in end.values.iter().zip(&published) {
        let c = ours.cell;
        assert_eq!(
            (c.i as f64 / n, c.j as f64 / n, c.orient.code()),
            (theirs.x, theirs.y, theirs.orientation),
            "{name}: probe order"
        );
        let rel = (ours.def - theirs.def).abs() / theirs.def;
        println!(
            "{name}: ({}, {}) orientation {}: published {:.16e}, ours {:.16e}, rel {rel:.1e}, \
             iterations {} / {}",
            theirs.x,
            theirs.y,
            theirs.orientation,
            theirs.def,
            ours.def,
            theirs.iterations,
            ours.iterations
        );
        assert_eq!(ours.iterations, theirs.iterations, "{name}: {theirs:?}");
        assert!(
            rel <= TOL_REL,
            "{name}: {theirs:?}: ours {}, rel {rel:e}",
            ours.def
        );
        worst = worst.max(rel);
    }
    println!("{name}: worst relative difference of def1 {worst:.2e}");
    worst
}

#[test]
fn the_unstretched_sheet_matches_the_published_code() {
    compare("probe_nh_stress_single");
}

#[test]
fn the_prestretched_sheet_matches_the_published_code() {
    compare("probe_nh_stress_shortpull");
}

#[test]
#[ignore = "105 pre-stretch load steps, about a minute of CPU; run with --ignored"]
fn the_stretched_sheet_matches_the_published_code() {
    compare("probe_nh_stress_stretched");
}

/// Plane strain (`run_nh_strain.json`, Fig. 17 right): the u–p saddle point, solved by LDLᵀ
/// here and by UMFPACK's LU in the published code.
#[test]
fn the_unstretched_plane_strain_sheet_matches_the_published_code() {
    compare("probe_nh_strain_single");
}
