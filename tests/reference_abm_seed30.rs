//! The coupled cell model against the published seed-30 run of the paper authors' own code
//! (`tests/data/abm_elastic_nh_plane_stress_seed30/`: its scene.toml — elastic
//! neo-Hooke plane stress, n = 100, 500 cells, traction 1e-3, substeps 2, Newton atol = rtol = 1e-6
//! at most 50 iterations, 20 steps — plus trajectory.jsonl (ordered cell lists of steps 0..=20) and
//! vertex_u.csv (vertex displacements at steps 0, 1, 20; step 0 is the initial solve that defines
//! def_0), written by the published legacy-FEniCS implementation; see
//! tests/data/README.md). With the native backend:
//! (a) free-running `coupling::run` for 3 steps: the ordered cell lists of steps 0..=3 equal the
//!     recorded ones exactly, and the vertex displacements of rows 0 and 1 (taken by a StepSink
//!     from `Backend::vertex_u()`) are within 1e-10 of vertex_u.csv. Only the first steps are
//!     compared free-running: MODEL.md §6's clamped-edge quirk makes the published trajectory
//!     diverge at step 4.
//!
//! (b) `coupling::replay` over all 20 recorded steps: our seeding reproduces step 0, no
//!     acceptance decision differs from the recorded one (ties, |def_new − def_old| ≤ 1e-12, are
//!     allowed), and max |Δu| ≤ 1e-10 at the steps vertex_u.csv holds (0, 1, 20).
//!
//! The published Newton stops at |R| < 1e-6 or |R|/|R0| < 1e-6; agreement to 1e-10 is expected
//! because the native Newton computes the same iterates with the same stopping rule.

use abm_fenicsx::backend::native::Native;
use abm_fenicsx::backend::Backend;
use abm_fenicsx::coupling::{run, CouplingError, StepRecord, StepSink};
use abm_fenicsx::io::{read_trajectory, read_vertex_u};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

mod common;

const N: usize = 100;
const TOL_U: f64 = 1e-10;

/// Keeps every row and the vertex displacements of the rows in `keep_u`.
struct USink {
    keep_u: Vec<usize>,
    rows: Vec<StepRecord>,
    u: BTreeMap<usize, Vec<[f64; 2]>>,
}

impl StepSink for USink {
    fn record(&mut self, rec: &StepRecord, backend: &dyn Backend) -> Result<(), CouplingError> {
        if self.keep_u.contains(&rec.step) {
            self.u.insert(rec.step, backend.vertex_u().unwrap());
        }
        self.rows.push(rec.clone());
        Ok(())
    }
}

/// Largest |Δu| overall, on the clamped edges (j = 0, n) and elsewhere, with its vertex.
struct UDiff {
    max: f64,
    at: (usize, usize),
    clamped: f64,
    free: f64,
    max_ref: f64,
}

fn u_diff(ours: &[[f64; 2]], reference: &[[f64; 2]]) -> UDiff {
    assert_eq!(ours.len(), (N + 1) * (N + 1));
    assert_eq!(reference.len(), ours.len());
    let mut d = UDiff {
        max: 0.0,
        at: (0, 0),
        clamped: 0.0,
        free: 0.0,
        max_ref: 0.0,
    };
    for (k, (a, b)) in ours.iter().zip(reference).enumerate() {
        assert!(b[0].is_finite() && b[1].is_finite(), "vertex {k} missing");
        let (i, j) = (k % (N + 1), k / (N + 1));
        let e = (a[0] - b[0]).hypot(a[1] - b[1]);
        d.max_ref = d.max_ref.max(b[0].hypot(b[1]));
        if e.is_nan() || e > d.max {
            d.max = e;
            d.at = (i, j);
        }
        if j == 0 || j == N {
            d.clamped = d.clamped.max(e);
        } else {
            d.free = d.free.max(e);
        }
    }
    d
}

fn scene() -> abm_fenicsx::config::Scene {
    let sc = common::scene_file::load_published_scene(&common::reference_dir().join("scene.toml"));
    assert_eq!(sc.mesh.n, N);
    assert_eq!(sc.cells.count, 500);
    assert_eq!(sc.run.substeps, 2);
    assert!(sc.solvent.is_none());
    sc
}

#[test]
fn free_run_matches_the_first_published_steps() {
    let dir = common::reference_dir();
    let traj = read_trajectory(dir.join("trajectory.jsonl")).expect("reading trajectory.jsonl");
    let vu = read_vertex_u(dir.join("vertex_u.csv"), N, 20).expect("reading vertex_u.csv");
    let mut sc = scene();
    sc.run.steps = 3;

    let t0 = Instant::now();
    let mut b = Native::new(&sc);
    let mut sink = USink {
        keep_u: vec![0, 1],
        rows: Vec::new(),
        u: BTreeMap::new(),
    };
    let summary = run(&sc, &mut b, &mut sink, &AtomicBool::new(false)).expect("run");
    eprintln!(
        "free run: 3 steps in {:.1} s, {} Newton iterations, rows: {:?}",
        t0.elapsed().as_secs_f64(),
        summary.newton_iterations,
        sink.rows
            .iter()
            .map(|r| (r.step, r.proposed, r.reverted, r.newton_iterations))
            .collect::<Vec<_>>()
    );
    assert_eq!(sink.rows.len(), 4);
    for (k, row) in sink.rows.iter().enumerate() {
        let (step, ref cells) = traj[k];
        assert_eq!(row.step, step);
        let ours: Vec<(usize, usize, u8)> = row.cells.iter().map(|c| c.to_triple()).collect();
        assert_eq!(ours.len(), cells.len(), "step {step}: cell count");
        let first = ours.iter().zip(cells).position(|(a, b)| a != b);
        assert!(
            first.is_none(),
            "step {step}: cell lists differ first at index {}: ours {:?}, recorded {:?}",
            first.unwrap(),
            ours[first.unwrap()],
            cells[first.unwrap()]
        );
    }
    let mut failures = Vec::new();
    for step in [0, 1] {
        let d = u_diff(&sink.u[&step], &vu[&step]);
        eprintln!(
            "free run step {step}: max |du| = {:.3e} at vertex {:?} (clamped edges {:.3e}, elsewhere {:.3e}; max |u_ref| = {:.3e})",
            d.max, d.at, d.clamped, d.free, d.max_ref
        );
        if d.max.is_nan() || d.max > TOL_U {
            failures.push(format!("step {step}: max |du| = {:.3e} > {TOL_U:e}", d.max));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn replay_of_the_published_run_agrees() {
    let (_, failures) = common::replay_published_on_native(common::PLANE_STRESS_SEED30, TOL_U);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
