//! Runs `coupling::replay` over the published seed-30 recording
//! (`tests/data/abm_elastic_nh_plane_stress_seed30/`: trajectory.jsonl, vertex_u.csv,
//! scene n = 100, 500 cells, 20 steps) with the fake backend of `tests/common/fake.rs`. With the
//! fake hydrogel the decisions themselves are meaningless; what is checked is that the machinery
//! follows the real recording end to end: our seeding matches step 0, every step's recorded list
//! follows from our proposals (else replay fails with a recording error), one decision per
//! proposed move, and `max_du` is reported exactly at the steps vertex_u.csv holds (0, 1, 20).
//! With the real FEM backend the expectation is differ = 0 (ties allowed, MODEL.md §6 quirk).

use abm_fenicsx::abm::{propose, Population, PyRandom};
use abm_fenicsx::config::Scene;
use abm_fenicsx::coupling::replay;
use abm_fenicsx::io::{read_trajectory, read_vertex_u};
use std::sync::atomic::AtomicBool;

mod common;

#[test]
fn replay_follows_the_published_recording() {
    let dir = common::reference_dir();
    let traj = read_trajectory(dir.join("trajectory.jsonl")).expect("reading trajectory.jsonl");
    let lists: Vec<_> = traj.into_iter().map(|(_, c)| c).collect();
    let vu = read_vertex_u(dir.join("vertex_u.csv"), 100, 20).expect("reading vertex_u.csv");
    let mut sc = Scene::default();
    sc.mesh.n = 100;
    sc.cells.count = 500;
    sc.run.steps = 20;
    let mut b = common::fake::FakeBackend::new(100);
    let rep = replay(&sc, &mut b, &lists, Some(&vu), &AtomicBool::new(false)).unwrap();
    assert!(rep.seeding_matches);
    assert_eq!(rep.step_count(), 20);
    // Each step compares exactly the moves proposed from the recorded list before it, counted
    // here independently (the stream kept in step as in tests/reference_proposals.rs), and
    // files each decision under one outcome.
    let mut rng = PyRandom::new(30);
    Population::seed(100, 500, &mut rng).unwrap();
    for k in 1..=20 {
        let mut pop = Population::from_triples(100, &lists[k - 1]).unwrap();
        let moves = propose(&mut pop, &mut rng).unwrap();
        let row = &rep.steps[k];
        assert_eq!(row.step, k);
        assert_eq!(row.decisions, moves.len(), "step {k}");
        assert_eq!(row.agree + row.differ + row.ties, moves.len(), "step {k}");
    }
    assert!(rep.decisions() > 20 * 300);
    let with_du: Vec<usize> = rep
        .steps
        .iter()
        .filter(|s| s.max_du.is_some())
        .map(|s| s.step)
        .collect();
    assert_eq!(with_du, vec![0, 1, 20]);
    eprintln!("{}", rep.summary_line());
}
