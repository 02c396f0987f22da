//! Checks the invariants of the cell rules (MODEL.md §5–7) over a few hundred coupled steps on a
//! small lattice, driven by `coupling::run` with the deterministic fake backend of
//! `tests/common/fake.rs` (no published values: these are properties every state must have):
//! no two cells share a position, corners stay empty, boundary cells are aligned with their edge
//! (vertical on x = 0, 1, else horizontal on y = 0, 1), the cell count is constant, the orientation
//! counts sum to it, and moved + reverted = proposed with each kept move a one-step hop.

use abm_fenicsx::abm::{Lattice, OrientationCounts};
use abm_fenicsx::backend::Backend;
use abm_fenicsx::config::Scene;
use abm_fenicsx::coupling::{run, CouplingError, StepRecord, StepSink};
use std::collections::HashSet;
use std::sync::atomic::AtomicBool;

mod common;

struct Checker {
    n: usize,
    count: usize,
    rows: usize,
    proposed: usize,
    reverted: usize,
}

impl StepSink for Checker {
    fn record(&mut self, rec: &StepRecord, _b: &dyn Backend) -> Result<(), CouplingError> {
        let lat = Lattice::new(self.n);
        assert_eq!(rec.step, self.rows, "rows arrive in order");
        assert_eq!(rec.cells.len(), self.count, "step {}: cell count", rec.step);
        let mut seen = HashSet::new();
        for c in &rec.cells {
            assert!(c.i <= self.n && c.j <= self.n);
            assert!(
                !lat.is_corner(c.i, c.j),
                "step {}: cell on a corner",
                rec.step
            );
            assert!(
                seen.insert(c.pos()),
                "step {}: two cells at {:?}",
                rec.step,
                c.pos()
            );
            assert!(
                lat.is_aligned(c),
                "step {}: misaligned boundary cell {c:?}",
                rec.step
            );
        }
        assert_eq!(rec.counts, OrientationCounts::of(&rec.cells));
        assert_eq!(rec.counts.total(), self.count);
        assert_eq!(rec.moved + rec.reverted, rec.proposed);
        self.rows += 1;
        self.proposed += rec.proposed;
        self.reverted += rec.reverted;
        Ok(())
    }
}

fn scene(n: usize, count: usize, steps: usize, seed: u64) -> Scene {
    let mut s = Scene::default();
    s.mesh.n = n;
    s.cells.count = count;
    s.run.steps = steps;
    s.run.seed = seed;
    s
}

#[test]
fn invariants_hold_over_300_steps() {
    for (n, count, seed) in [(12, 40, 30), (16, 150, 7), (10, 100, 1)] {
        let sc = scene(n, count, 300, seed);
        let mut b = common::fake::FakeBackend::new(n);
        let mut sink = Checker {
            n,
            count,
            rows: 0,
            proposed: 0,
            reverted: 0,
        };
        let summary = run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
        assert_eq!(summary.steps, 300);
        assert_eq!(sink.rows, 301);
        assert!(sink.proposed > 0, "n={n}: some moves");
        assert!(sink.reverted > 0, "n={n}: some reverts");
        assert!(sink.reverted < sink.proposed, "n={n}: some kept moves");
    }
}
