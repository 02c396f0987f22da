//! Checks the coupled loop of MODEL.md §6 (`coupling::run`) and `coupling::replay` against the
//! protocol itself, using the deterministic fake backend of `tests/common/fake.rs`: number and
//! order of backend solves (one initial solve, `substeps` tentative steps, a final solve only when
//! something was reverted), rows 0..=steps delivered to the sink, typed solve errors naming the
//! step with all earlier rows delivered, the stop flag (after a step, and during a recovery), the
//! load-free ramp (strain column as in the
//! published `tests/data/stretch_*/stress_strain.csv`: step 1 strain 0, step 2 0.01
//! with dt = 0.01), and replay of our own recording (every decision agrees or ties, u identical).

use abm_fenicsx::backend::Backend;
use abm_fenicsx::config::Scene;
use abm_fenicsx::coupling::{replay, run, CouplingError, StepRecord, StepSink, VecSink};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

mod common;
use common::fake::FakeBackend;

fn cell_scene(n: usize, count: usize, steps: usize) -> Scene {
    let mut s = Scene::default();
    s.mesh.n = n;
    s.cells.count = count;
    s.run.steps = steps;
    // The published protocol: `substeps` tentative steps in every scene (the other modes skip
    // the second substep of an elastic scene, `tests/solver_modes.rs`).
    s.solver.mode = abm_fenicsx::config::SolverMode::Published;
    s
}

#[test]
fn solve_count_and_rows() {
    let sc = cell_scene(12, 50, 40);
    let mut b = FakeBackend::new(12);
    let mut sink = VecSink::default();
    let sum = run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
    assert_eq!(sink.rows.len(), 41);
    assert_eq!(
        sink.rows[0].newton_iterations, 2,
        "one initial solve of one substep"
    );
    let mut calls = 1;
    for r in &sink.rows[1..] {
        let solves = if r.reverted > 0 { 2 } else { 1 };
        assert_eq!(r.newton_iterations, 2 * 2 * solves, "step {}", r.step);
        calls += 2 * solves;
        assert_eq!(r.strain, 0.0);
        assert!((r.t - r.step as f64 * 1e-3).abs() < 1e-15);
    }
    assert_eq!(b.step_calls, calls);
    assert_eq!(sum.newton_iterations, 2 * calls);
    assert!(b.predictors.is_empty(), "no predictor without stretch");
}

#[test]
fn solve_error_names_the_step_and_keeps_rows() {
    let mut sc = cell_scene(12, 50, 40);
    // With recovery (the default) the one failure is cut into two halves that pass.
    let mut b = FakeBackend::new(12);
    b.fail_at_call = Some(2);
    let mut sink = VecSink::default();
    run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
    let cut: Vec<usize> = sink.rows.iter().map(|r| r.cutbacks).collect();
    assert_eq!(cut[..3], [0, 1, 0], "step 1 needed one cutback");
    // Without recovery the failure ends the run.
    sc.solver.max_cutbacks = 0;
    let mut b = FakeBackend::new(12);
    // call 1: initial solve; calls 2,3: step 1 tentative; a failure at call 2 is step 1.
    b.fail_at_call = Some(2);
    let mut sink = VecSink::default();
    let err = run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap_err();
    match err {
        CouplingError::Solve { step, strain, .. } => {
            assert_eq!(step, 1);
            assert_eq!(strain, 0.0);
        }
        e => panic!("unexpected error {e}"),
    }
    assert_eq!(sink.rows.len(), 1, "row 0 was delivered");
    let msg = format!("{}", {
        let mut b = FakeBackend::new(12);
        b.fail_at_call = Some(1);
        run(
            &sc,
            &mut b,
            &mut VecSink::default(),
            &AtomicBool::new(false),
        )
        .unwrap_err()
    });
    assert!(msg.contains("step 0") && msg.contains("Newton"), "{msg}");
}

struct StopAfter<'a> {
    flag: &'a AtomicBool,
    at: usize,
    rows: usize,
}
impl StepSink for StopAfter<'_> {
    fn record(&mut self, rec: &StepRecord, _b: &dyn Backend) -> Result<(), CouplingError> {
        self.rows += 1;
        if rec.step == self.at {
            self.flag.store(true, Ordering::Relaxed);
        }
        Ok(())
    }
}

#[test]
fn stop_flag_ends_after_the_step() {
    let sc = cell_scene(12, 50, 40);
    let flag = AtomicBool::new(false);
    let mut sink = StopAfter {
        flag: &flag,
        at: 3,
        rows: 0,
    };
    let mut b = FakeBackend::new(12);
    let sum = run(&sc, &mut b, &mut sink, &flag).unwrap();
    assert!(sum.stopped);
    assert_eq!(sum.steps, 3);
    assert_eq!(sink.rows, 4);
}

#[test]
fn a_stop_during_a_recovery_ends_the_run_after_the_step_before() {
    // The 8th solve fails. Unstopped, its step is cut in halves that pass and the run goes to
    // its end; with the flag set by that failure (a Ctrl-C during it), the run gives the step
    // up before its first cut: stopped after the step before, no solve after the failed one.
    let mut stretching = Scene::default();
    stretching.run.steps = 20;
    stretching.run.dt = 0.01;
    stretching.stretch.strain_max = 0.5;
    stretching.stretch.ramp_time = 0.2;
    stretching.cells.count = 0;
    stretching.mesh.n = 12;
    for sc in [cell_scene(12, 50, 20), stretching] {
        let mut b = FakeBackend::new(12);
        b.fail_at_call = Some(8);
        let mut sink = VecSink::default();
        let sum = run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
        assert!(!sum.stopped && sum.steps == 20);
        let failed = sink.rows.iter().position(|r| r.cutbacks > 0).unwrap();
        assert!(failed >= 2, "the failure is in step {failed}");

        let flag = std::sync::Arc::new(AtomicBool::new(false));
        let mut b = FakeBackend::new(12);
        b.fail_at_call = Some(8);
        b.on_failure = Some(flag.clone());
        let mut sink = VecSink::default();
        let sum = run(&sc, &mut b, &mut sink, &flag).unwrap();
        assert!(sum.stopped);
        assert_eq!(sum.steps, failed - 1);
        assert_eq!(sink.rows.len(), failed, "rows 0..step {}", failed - 1);
        assert_eq!(b.step_calls, 8, "no solve after the failed one");
    }
}

#[test]
fn load_free_stretching_ramp() {
    let mut sc = Scene::default();
    sc.mesh.n = 6;
    sc.cells.count = 0;
    sc.run.steps = 5;
    sc.run.dt = 0.01;
    sc.run.substeps = 1;
    sc.stretch.strain_max = 1.0;
    sc.stretch.ramp_time = 1.0;
    let mut b = FakeBackend::new(6);
    let mut sink = VecSink::default();
    run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
    let strains: Vec<f64> = sink.rows.iter().map(|r| r.strain).collect();
    let want = [0.0, 0.0, 0.01, 0.02, 0.03, 0.04];
    for (s, w) in strains.iter().zip(want) {
        assert!((s - w).abs() < 1e-15, "{strains:?}");
    }
    assert_eq!(sink.rows.len(), 6);
    assert_eq!(sink.rows[1].t, 0.0);
    assert!((sink.rows[2].t - 0.01).abs() < 1e-15);
    assert!(sink
        .rows
        .iter()
        .all(|r| r.cells.is_empty() && r.proposed == 0));
    assert_eq!(b.step_calls, 5);
    assert_eq!(b.predictors.len(), 5);
    assert!(b.predictors.iter().all(|&p| (p - 0.01).abs() < 1e-15));
    for (t, w) in b.tops.iter().zip(&want[1..]) {
        assert!((t - w).abs() < 1e-15);
    }
}

/// Records the cell lists and vertex u of every row.
#[derive(Default)]
struct Recorder {
    lists: Vec<Vec<(usize, usize, u8)>>,
    u: BTreeMap<usize, Vec<[f64; 2]>>,
    proposed: usize,
}
impl StepSink for Recorder {
    fn record(&mut self, rec: &StepRecord, b: &dyn Backend) -> Result<(), CouplingError> {
        self.lists
            .push(rec.cells.iter().map(|c| c.to_triple()).collect());
        self.u.insert(rec.step, b.vertex_u().unwrap());
        self.proposed += rec.proposed;
        Ok(())
    }
}

#[test]
fn replay_of_own_recording_agrees() {
    let mut sc = cell_scene(14, 80, 60);
    sc.stretch.strain_max = 0.5;
    sc.stretch.ramp_time = 0.02;
    let mut rec = Recorder::default();
    run(
        &sc,
        &mut FakeBackend::new(14),
        &mut rec,
        &AtomicBool::new(false),
    )
    .unwrap();
    let mut b = FakeBackend::new(14);
    let rep = replay(
        &sc,
        &mut b,
        &rec.lists,
        Some(&rec.u),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(rep.seeding_matches);
    assert_eq!(rep.step_count(), 60);
    assert_eq!(rep.decisions(), rec.proposed);
    assert_eq!(rep.differ(), 0, "{}", rep.summary_line());
    assert_eq!(rep.agree() + rep.ties(), rep.decisions());
    for s in &rep.steps {
        assert_eq!(s.max_du, Some(0.0), "step {}", s.step);
    }
    assert!(rep.summary_line().starts_with("steps=60 decisions="));

    // A different hydrogel response decides some moves differently, without breaking the replay.
    let mut other = FakeBackend::new(14);
    other.gain = -40.0;
    let rep = replay(&sc, &mut other, &rec.lists, None, &AtomicBool::new(false)).unwrap();
    assert_eq!(rep.decisions(), rec.proposed);
    assert!(rep.differ() > 0);
    assert!(rep.steps.iter().all(|s| s.max_du.is_none()));

    // A corrupted recording is an error naming the step.
    let mut bad = rec.lists.clone();
    bad[5].swap(0, 1);
    let err = replay(
        &sc,
        &mut FakeBackend::new(14),
        &bad,
        None,
        &AtomicBool::new(false),
    );
    match err {
        Err(CouplingError::Recording { step, .. }) => assert_eq!(step, 5),
        other => panic!("expected a recording error, got {other:?}"),
    }
}
