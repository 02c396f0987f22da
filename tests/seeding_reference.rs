//! Checks seeding (MODEL.md §7) against the published code: `Population::seed(100, 500, seed 30)`
//! must reproduce the step-0 line of
//! `tests/data/abm_elastic_nh_plane_stress_seed30/trajectory.jsonl` exactly (ordered
//! cell list with orientation codes), produced by the paper authors' implementation (see
//! `tests/data/README.md`).

use abm_fenicsx::abm::{Population, PyRandom};
use abm_fenicsx::io::read_trajectory;

mod common;

#[test]
fn seed_30_reproduces_published_step_0() {
    let traj = read_trajectory(common::reference_dir().join("trajectory.jsonl"))
        .expect("reading trajectory.jsonl");
    let (step, want) = &traj[0];
    assert_eq!(*step, 0);
    assert_eq!(want.len(), 500);
    let mut rng = PyRandom::new(30);
    let pop = Population::seed(100, 500, &mut rng).expect("seeding");
    assert_eq!(&pop.triples(), want);
}
