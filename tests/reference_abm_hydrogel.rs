//! The coupled cell model on a hydrogel against the published code's own run
//! (`tests/data/abm_hydrogel_gent_ac_seed30/`: Gent hydrogel, Allen–Cahn solvent, plane stress,
//! the published `run_hydro_gent_abm_AC.json` for 20 steps, seed 30, n = 100, 500 cells,
//! traction 1e-3, substeps 2, Newton atol = rtol = 1e-6 at most 50 iterations; trajectory.jsonl
//! with the ordered cell lists of steps 0..=20 and vertex_u.csv with the vertex displacements
//! at steps 0, 1, 20, written by the published legacy-FEniCS implementation; how, in
//! tests/data/README.md). The elastic recordings (`reference_abm_seed30.rs`,
//! `reference_abm_plane_strain.rs`) do not reach the solvent: here every solve is the mixed
//! (u, η, c) implicit Euler step of MODEL.md §4 (energy §3), the cells' deformation criterion reads a sheet
//! that swells and shrinks with c, and the state carries c from step to step.
//!
//! `coupling::replay` over all 20 recorded steps on the native backend in `published` mode: our
//! seeding reproduces step 0, no acceptance decision differs from the recorded one (ties,
//! |def_new − def_old| ≤ 1e-12, are allowed), and max |Δu| ≤ 1e-10 at the steps vertex_u.csv
//! holds (u depends on c through J̄ = 1 + α(c − c̄), so c is checked with it). The published
//! Newton stops at |R| < 1e-6 or |R|/|R0| < 1e-6; agreement far below that is expected because
//! the native Newton takes the same iterates with the same stopping rule.

mod common;

const N: usize = 100;
const TOL_U: f64 = 1e-10;

#[test]
fn replay_of_the_published_gent_allen_cahn_run_agrees() {
    let (sc, failures) = common::replay_published_on_native("abm_hydrogel_gent_ac_seed30", TOL_U);
    assert!(sc.solvent.is_some(), "a hydrogel scene");
    assert_eq!((sc.mesh.n, sc.cells.count), (N, 500));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
