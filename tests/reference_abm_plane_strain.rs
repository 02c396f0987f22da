//! The coupled cell model in plane strain against the published code's own run
//! (`tests/data/abm_elastic_nh_plane_strain_seed30/`: elastic neo-Hooke plane strain, the
//! published `run_elastic_NH_abm_plane_strain.json` for 20 steps, seed 30, n = 100, 500 cells,
//! traction 1e-3, substeps 2, Newton atol = rtol = 1e-6 at most 50 iterations; trajectory.jsonl
//! with the ordered cell lists of steps 0..=20 and vertex_u.csv with the vertex displacements
//! at steps 0, 1, 20, written by the published legacy-FEniCS implementation; how, in
//! tests/data/README.md). Plane strain solves the mixed (u, p) system, a saddle point, which the
//! plane-stress recording (`reference_abm_seed30.rs`) does not reach.
//!
//! `coupling::replay` over all 20 recorded steps on the native backend in `published` mode: our
//! seeding reproduces step 0, no acceptance decision differs from the recorded one (ties,
//! |def_new − def_old| ≤ 1e-12, are allowed), and max |Δu| ≤ 1e-10 at the steps vertex_u.csv
//! holds. The published Newton stops at |R| < 1e-6 or |R|/|R0| < 1e-6; agreement far below that
//! is expected because the native Newton takes the same iterates with the same stopping rule.

mod common;

const N: usize = 100;
const TOL_U: f64 = 1e-10;

#[test]
fn replay_of_the_published_plane_strain_run_agrees() {
    let (sc, failures) =
        common::replay_published_on_native("abm_elastic_nh_plane_strain_seed30", TOL_U);
    assert_eq!(
        sc.material.kinematics,
        abm_fenicsx::model::Kinematics::PlaneStrain
    );
    assert_eq!((sc.mesh.n, sc.cells.count), (N, 500));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
