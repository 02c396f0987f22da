//! Checks the move proposals (MODEL.md §6 step 1), the random stream across steps, and the
//! derivation of recorded acceptance decisions used by replay (`abm::recorded_reverts`) against
//! the published seed-30 run in `tests/data/abm_elastic_nh_plane_stress_seed30/`.
//!
//! Expected values: `trajectory.jsonl` (ordered cell lists after seeding and after each of the 20
//! steps, written by the paper authors' code). For each step k the proposals are run from the
//! recorded list k−1 with the stream kept in step (seeded with 30, draws depend only on the lists);
//! the recorded list k must then be exactly "stayers in order, kept moves in order, reverted cells
//! in order" for some set of reverts — `recorded_reverts` finds it or fails. The decisions
//! themselves need the tentative field q*, which is not published (that is the replay's job).

use abm_fenicsx::abm::{propose, recorded_reverts, Population, PyRandom};
use abm_fenicsx::io::read_trajectory;

mod common;

#[test]
fn proposals_of_all_published_steps_are_reproduced() {
    let n = 100;
    let traj = read_trajectory(common::reference_dir().join("trajectory.jsonl"))
        .expect("reading trajectory.jsonl");
    assert_eq!(traj.len(), 21);
    let mut rng = PyRandom::new(30);
    let seeded = Population::seed(n, 500, &mut rng).unwrap();
    assert_eq!(seeded.triples(), traj[0].1);
    let mut total_reverts = 0;
    for k in 1..traj.len() {
        assert_eq!(traj[k].0, k);
        let mut pop = Population::from_triples(n, &traj[k - 1].1).unwrap();
        let moves = propose(&mut pop, &mut rng).unwrap();
        let next = Population::from_triples(n, &traj[k].1).unwrap();
        let reverts =
            recorded_reverts(&pop, &moves, &next).unwrap_or_else(|e| panic!("step {k}: {e}"));
        let r = reverts.iter().filter(|&&r| r).count();
        total_reverts += r;
        assert!(moves.len() > 300, "step {k}: {} moves", moves.len());
        assert!(r > 0 && r < moves.len());
    }
    assert!(total_reverts > 0);
}

#[test]
fn a_wrong_record_is_detected() {
    let n = 100;
    let traj = read_trajectory(common::reference_dir().join("trajectory.jsonl"))
        .expect("reading trajectory.jsonl");
    let mut rng = PyRandom::new(30);
    let _ = Population::seed(n, 500, &mut rng).unwrap();
    let mut pop = Population::from_triples(n, &traj[0].1).unwrap();
    let moves = propose(&mut pop, &mut rng).unwrap();
    // The list after step 2 does not follow from the proposals of step 1.
    let wrong = Population::from_triples(n, &traj[2].1).unwrap();
    assert!(recorded_reverts(&pop, &moves, &wrong).is_err());
    // Swapping two entries of the right list breaks it too.
    let mut t = traj[1].1.clone();
    t.swap(0, 1);
    let swapped = Population::from_triples(n, &t).unwrap();
    assert!(recorded_reverts(&pop, &moves, &swapped).is_err());
}
