//! The coupled cell model on the hydrogels against the published code's own runs: every cell
//! scene of `configs/paper/` with a solvent, 20 steps of seed 30 each, written by the published
//! legacy-FEniCS implementation (how, in tests/data/README.md; nothing in them came from this
//! project). Each folder `tests/data/abm_<scene>_seed30/` holds trajectory.jsonl, the ordered
//! cell lists of steps 0..=20, and vertex_u.csv, u at every vertex at steps 0, 1 and 20. All
//! are plane stress, n = 100, 500 cells, traction 1e-3, τ = 1e-3, substeps 2, Newton
//! atol = rtol = 1e-6 at most 50 iterations, C₀ = 1:
//! - `hydrogel_gent_ac`: Gent, Allen–Cahn (a solvent bath), the clamped edges held still
//!   (`run_hydro_gent_abm_AC.json`);
//! - `hydrogel_gent_ch`: Gent, Cahn–Hilliard (the solvent conserved, m = mob and n = 0 in
//!   MODEL.md §4; `run_hydro_gent_abm_CH.json`);
//! - `hydrogel_nh_ac`: neo-Hooke, Allen–Cahn (`run_hydro_NH_abm_AC.json`);
//! - `stretched_gent_ac` and `stretched_nh_ac`: as the Allen–Cahn ones, with the top edge's
//!   Dirichlet value (0, ε(t)) ramped to ε = 0.9 over t ∈ [0, 1] (MODEL.md §4; 0.018 at step
//!   20; `run_hydro_gent_stretched_AC_05.json`, `run_hydro_NH_stretched_AC_05.json`).
//!
//! The elastic recordings (`reference_abm_seed30.rs`, `reference_abm_plane_strain.rs`) do not
//! reach the solvent: here every solve is the mixed (u, η, c) implicit Euler step of MODEL.md §4
//! (energy §3), the cells' deformation criterion reads a sheet that swells and shrinks with c,
//! and the state carries c from step to step.
//!
//! `coupling::replay` over all 20 recorded steps on the native backend in `published` mode: our
//! seeding reproduces step 0, no acceptance decision differs from the recorded one (ties,
//! |def_new − def_old| ≤ 1e-12, are allowed), and max |Δu| ≤ 1e-10 at the steps vertex_u.csv
//! holds (u depends on c through J̄ = 1 + α(c − c̄), so c is checked with it). The published
//! Newton stops at |R| < 1e-6 or |R|/|R0| < 1e-6; agreement far below that is expected because
//! the native Newton takes the same iterates with the same stopping rule.

use abm_fenicsx::config::{Dynamics, Law};

mod common;

const TOL_U: f64 = 1e-10;

/// Replays `tests/data/abm_<scene>_seed30` and checks that it is the hydrogel it names.
fn replay(scene: &str, law: Law, dynamics: Dynamics, strain_max: f64) {
    let (sc, failures) = common::replay_published_on_native(&format!("abm_{scene}_seed30"), TOL_U);
    let solvent = sc.solvent.as_ref().expect("a hydrogel scene");
    assert_eq!(
        (sc.material.law, solvent.dynamics, sc.stretch.strain_max),
        (law, dynamics, strain_max),
        "{scene}"
    );
    assert_eq!((sc.mesh.n, sc.cells.count), (100, 500), "{scene}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn replay_of_the_published_gent_allen_cahn_run_agrees() {
    replay("hydrogel_gent_ac", Law::Gent, Dynamics::AllenCahn, 0.0);
}

#[test]
fn replay_of_the_published_gent_cahn_hilliard_run_agrees() {
    replay("hydrogel_gent_ch", Law::Gent, Dynamics::CahnHilliard, 0.0);
}

#[test]
fn replay_of_the_published_neo_hooke_allen_cahn_run_agrees() {
    replay("hydrogel_nh_ac", Law::NeoHooke, Dynamics::AllenCahn, 0.0);
}

#[test]
fn replay_of_the_published_stretched_gent_allen_cahn_run_agrees() {
    replay("stretched_gent_ac", Law::Gent, Dynamics::AllenCahn, 0.9);
}

#[test]
fn replay_of_the_published_stretched_neo_hooke_allen_cahn_run_agrees() {
    replay("stretched_nh_ac", Law::NeoHooke, Dynamics::AllenCahn, 0.9);
}
