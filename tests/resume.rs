//! `resume`: a run stopped after row k (killed, Ctrl-C, a failure after the checkpoint) and
//! continued from its output directory gives the run that was never stopped.
//!
//! Expected values come from the uninterrupted run of the same scene, made side by side here:
//! - on the deterministic fake backend (`tests/common/fake.rs`, no solver history) every row,
//!   every trajectory line and every predictor call is bit for bit the same, which checks the
//!   restored random stream, def_k, the predictor and the reset after row 0;
//! - on the native solver (a hydrogel cell scene with a stretch ramp, and a load-free Gent
//!   stretching run) the decisions and cell lists are identical and energy and stress agree to
//!   1e-10 relative (in `published` mode Newton's kept factorization of the step's start is not
//!   part of the checkpoint, so the first solves after a resume make other roundoff; the solves
//!   are accepted at 1e-11 relative residual);
//! - in the `converged` (at 1e-6) and `linear` modes on an unstretched elastic cell scene, where
//!   the kept factorization of one step is the next one's preconditioner or base, the resumed
//!   run is bit for bit the uninterrupted one (every row, energy and stress exactly), because
//!   the checkpoint holds where that factorization was computed; without it (the base dropped
//!   from the checkpoint) energies differ, so the base is what makes the resume exact;
//! - the output directory is consistent afterwards: rows 0..=steps once each, a row that was
//!   written after the checkpoint (a kill between the two writes) dropped, snapshots of later
//!   steps removed from disk and from `fields.pvd`.

use abm_fenicsx::abm::PyRandom;
use abm_fenicsx::app::sink::OutputSink;
use abm_fenicsx::backend::native::Native;
use abm_fenicsx::backend::Backend;
use abm_fenicsx::config::{Dynamics, Kinematics, Law, Scene, SolventCfg};
use abm_fenicsx::coupling::{self, ResumePoint};
use abm_fenicsx::io::{read_timeseries, read_trajectory, Checkpoint, TimeseriesRow};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

mod common;
use common::decision_key;
use common::fake::FakeBackend;
use common::killed::Killed;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("abm-fenicsx-resume-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The whole run into `dir`.
fn run_whole(scene: &Scene, b: &mut dyn Backend, dir: &Path) {
    let mut s = scene.clone();
    s.output_dir = dir.to_path_buf();
    let mut sink = OutputSink::create(&s).unwrap();
    coupling::run(&s, b, &mut sink, &AtomicBool::new(false)).unwrap();
    sink.finish(b).unwrap();
}

/// The run killed after row `k` into `dir`, then continued from `dir/checkpoint.bin` on
/// `fresh` (a new backend, as in a new process); `keep_base = false` drops the checkpoint's
/// kept base (the resumed solver factorizes afresh).
fn run_killed_then_resumed(
    scene: &Scene,
    b: &mut dyn Backend,
    fresh: &mut dyn Backend,
    dir: &Path,
    k: usize,
    after_kill: impl FnOnce(&Path),
    keep_base: bool,
) {
    let mut s = scene.clone();
    s.output_dir = dir.to_path_buf();
    let mut sink = OutputSink::create(&s).unwrap();
    let mut killed = Killed {
        inner: &mut sink,
        kill_after: k,
    };
    let err = coupling::run(&s, b, &mut killed, &AtomicBool::new(false)).unwrap_err();
    assert!(err.to_string().contains("killed"), "{err}");
    after_kill(dir);

    let ck = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    assert_eq!(ck.step, k);
    assert_eq!(ck.backend, fresh.name());
    let at = ResumePoint {
        step: ck.step,
        state: ck.state,
        cells: ck.cells,
        rng: ck
            .rng
            .map(|(w, i)| PyRandom::from_state(&w, i).expect("stream state")),
        base: if keep_base { ck.base } else { None },
    };
    let mut sink = OutputSink::resume(&s, k).unwrap();
    let summary = coupling::resume(&s, fresh, &mut sink, &AtomicBool::new(false), &at).unwrap();
    assert_eq!(summary.steps, s.run.steps);
    sink.finish(fresh).unwrap();
}

fn rows(dir: &Path) -> Vec<TimeseriesRow> {
    read_timeseries(dir.join("timeseries.csv")).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Same rows (steps, counts, decisions, iterations) and, within `tol` relative, energy/stress.
fn assert_same_rows(whole: &Path, resumed: &Path, tol: f64) {
    let (a, b) = (rows(whole), rows(resumed));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(decision_key(x), decision_key(y), "row {}", x.step);
        for (what, a, b, tol) in [
            ("energy", x.energy, y.energy, tol),
            ("stress", x.stress, y.stress, tol),
            ("n_dipole", x.n_dipole, y.n_dipole, tol.max(1e-12)),
        ] {
            assert!(rel(b, a) <= tol, "row {}: {what} {b} vs {a}", x.step);
        }
    }
}

fn assert_same_trajectory(whole: &Path, resumed: &Path) {
    assert_eq!(
        read_trajectory(whole.join("trajectory.jsonl")).unwrap(),
        read_trajectory(resumed.join("trajectory.jsonl")).unwrap()
    );
}

/// The native solver: the whole run against one killed after row `k` and resumed (same rows,
/// energy and stress to 1e-10, same cell lists).
fn native_resume_agrees(s: &Scene, k: usize, tag: &str) {
    s.validate().unwrap();
    let whole = tmp(&format!("{tag}-whole"));
    run_whole(s, &mut Native::new(s), &whole);
    let dir = tmp(tag);
    run_killed_then_resumed(
        s,
        &mut Native::new(s),
        &mut Native::new(s),
        &dir,
        k,
        |_| {},
        true,
    );
    assert_same_rows(&whole, &dir, 1e-10);
    if s.cells.count > 0 {
        assert_same_trajectory(&whole, &dir);
    }
    // the scenes are loaded (ramp, cells): the compared numbers are not trivially 0
    let last = *rows(&dir).last().unwrap();
    assert!(
        last.energy.is_finite() && last.stress.abs() > 0.0,
        "{last:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(whole);
}

fn fake_scene() -> Scene {
    let mut s = Scene::default();
    s.mesh.n = 12;
    s.cells.count = 40;
    s.run.steps = 8;
    s.stretch.strain_max = 0.05;
    s.stretch.ramp_time = 0.005;
    s.output.fields_every = 3;
    s
}

/// Fake backend: killed after row 0 and after row 4, resumed — bit for bit the uninterrupted
/// run (rows, trajectory, predictor slopes and the top values of every solve).
#[test]
fn fake_backend_resume_is_bit_exact() {
    let scene = fake_scene();
    let whole = tmp("fake-whole");
    let mut b = FakeBackend::new(12);
    run_whole(&scene, &mut b, &whole);
    for k in [0, 4] {
        let dir = tmp(&format!("fake-{k}"));
        let mut first = FakeBackend::new(12);
        let mut fresh = FakeBackend::new(12);
        run_killed_then_resumed(&scene, &mut first, &mut fresh, &dir, k, |_| {}, true);
        assert_same_rows(&whole, &dir, 0.0);
        assert_same_trajectory(&whole, &dir);
        // the killed run did the solves of step k + 1 before it failed; the resumed run redoes
        // them and every later one
        let tail = &b.tops[b.tops.len() - fresh.tops.len()..];
        assert_eq!(fresh.tops, tail, "k = {k}: the top value of every solve");
        assert!(first.tops.len() + fresh.tops.len() > b.tops.len());
        // the ramp ends at t = 0.005: predictors after steps 1..=5; a resume after row 4
        // applies again the one after step 4 (the checkpoint holds the state before it)
        let tail = &b.predictors[b.predictors.len() - fresh.predictors.len()..];
        assert_eq!(fresh.predictors, tail, "k = {k}: predictor calls");
        assert_eq!(fresh.predictors.len(), if k == 0 { 5 } else { 2 });
        let _ = std::fs::remove_dir_all(dir);
    }
    let _ = std::fs::remove_dir_all(whole);
}

/// A row and a trajectory line written after the checkpoint (the process killed between the
/// writes), a trajectory line cut in the middle and a later snapshot are dropped on resume; the
/// files hold each step once.
#[test]
fn rows_after_the_checkpoint_are_dropped() {
    let scene = fake_scene();
    let whole = tmp("drop-whole");
    run_whole(&scene, &mut FakeBackend::new(12), &whole);
    let dir = tmp("drop");
    let stray = |dir: &Path| {
        let ts = dir.join("timeseries.csv");
        let mut text = std::fs::read_to_string(&ts).unwrap();
        let last = text.lines().last().unwrap().to_string();
        text.push_str(&last.replacen("4,", "5,", 1));
        text.push('\n');
        std::fs::write(&ts, text).unwrap();
        let tr = dir.join("trajectory.jsonl");
        let mut text = std::fs::read_to_string(&tr).unwrap();
        // a complete line for step 5 and one cut short while it was written
        text.push_str("{\"step\": 5, \"cells\": [[1, 1, 1]]}\n{\"step\": 6, \"cells\": [[1,");
        std::fs::write(&tr, text).unwrap();
        for f in ["fields/step_000007.vtu", "fields/cells_000007.vtu"] {
            std::fs::write(dir.join(f), "stale").unwrap();
        }
    };
    run_killed_then_resumed(
        &scene,
        &mut FakeBackend::new(12),
        &mut FakeBackend::new(12),
        &dir,
        4,
        stray,
        true,
    );
    assert_same_rows(&whole, &dir, 0.0);
    let steps: Vec<usize> = rows(&dir).iter().map(|r| r.step).collect();
    assert_eq!(steps, (0..=8).collect::<Vec<_>>());
    assert_same_trajectory(&whole, &dir);
    assert!(!dir.join("fields/step_000007.vtu").exists());
    assert!(!dir.join("fields/cells_000007.vtu").exists());
    let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
    let listed: Vec<&str> = pvd.lines().filter(|l| l.contains("DataSet")).collect();
    let whole_pvd = std::fs::read_to_string(whole.join("fields.pvd")).unwrap();
    let whole_listed: Vec<&str> = whole_pvd
        .lines()
        .filter(|l| l.contains("DataSet"))
        .collect();
    // the resumed run also keeps the snapshot of row 4, the last row before it stopped
    // (`finish` is not reached by a killed run, so here it is the same list)
    assert_eq!(listed, whole_listed);
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(whole);
}

/// `converged` at 1e-6 and `linear`: a resume with the checkpoint's kept base is the
/// uninterrupted run bit for bit; one without it is not.
#[test]
fn chord_modes_resume_bit_exact() {
    use abm_fenicsx::config::SolverMode;
    for mode in [SolverMode::Converged, SolverMode::Linear] {
        let mut s = Scene::default();
        s.mesh.n = 12;
        s.cells.count = 30;
        s.run.steps = 6;
        s.solver.mode = mode;
        s.solver.tolerance = 1e-6;
        s.validate().unwrap();
        let tag = format!("{mode:?}");
        let whole = tmp(&format!("{tag}-whole"));
        run_whole(&s, &mut Native::new(&s), &whole);
        let dir = tmp(&tag);
        let without = tmp(&format!("{tag}-nobase"));
        for (d, keep_base) in [(&dir, true), (&without, false)] {
            let (mut first, mut fresh) = (Native::new(&s), Native::new(&s));
            run_killed_then_resumed(&s, &mut first, &mut fresh, d, 3, |_| {}, keep_base);
        }
        let ck = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
        assert!(
            ck.base.is_some(),
            "{tag}: the checkpoint holds the kept base"
        );
        assert_same_rows(&whole, &dir, 0.0);
        assert_same_trajectory(&whole, &dir);
        let differ = rows(&whole)
            .iter()
            .zip(&rows(&without))
            .any(|(a, b)| a.energy != b.energy);
        assert!(
            differ,
            "{tag}: without the base the resumed energies are the same"
        );
        for d in [whole, dir, without] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

/// Native solver, hydrogel (neo-Hooke, Allen–Cahn) with cells on a stretch ramp: the resumed
/// run makes the same decisions; energy and stress to 1e-10.
#[test]
fn native_hydrogel_cell_run_resumes() {
    let mut s = Scene::default();
    s.mesh.n = 10;
    s.cells.count = 24;
    s.run.steps = 5;
    s.stretch.strain_max = 0.05;
    s.stretch.ramp_time = 0.003;
    s.solvent = Some(SolventCfg {
        dynamics: Dynamics::AllenCahn,
        ..SolventCfg::default()
    });
    native_resume_agrees(&s, 2, "native");
}

/// Native solver, load-free Gent plane-strain stretching (predictor, pressure field): resumed
/// after load step 3 of 6, the stress–strain rows agree to 1e-10.
#[test]
fn native_stretching_run_resumes() {
    let mut s = Scene::default();
    s.mesh.n = 8;
    s.cells.count = 0;
    s.run.steps = 6;
    s.run.dt = 0.01;
    s.run.substeps = 1;
    s.material.law = Law::Gent;
    s.material.kinematics = Kinematics::PlaneStrain;
    s.stretch.strain_max = 0.3;
    s.stretch.ramp_time = 0.06;
    native_resume_agrees(&s, 3, "stretch");
}

/// The command line: `run --steps 3` then `resume DIR --steps 6` writes what `run` with 6 steps
/// writes (same cell lists), and `scene.toml`'s header names the build of each part, as
/// `scripts/reproduce` reads it back (`repro_archive`); edited `[solver]` and `[output]` values
/// are taken; a directory without a checkpoint, an edited model and too few steps each end in
/// one line naming the file, the key or the step.
#[test]
fn command_line_resume() {
    let d = tmp("cli");
    std::fs::create_dir_all(&d).unwrap();
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[run]\nsteps = 6\n[mesh]\nn = 10\n[cells]\ncount = 30\n[output]\nfields_every = 2\n",
    )
    .unwrap();
    let bin = || std::process::Command::new(env!("CARGO_BIN_EXE_abm-fenicsx"));
    let ok = |c: &mut std::process::Command| {
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let fails = |c: &mut std::process::Command| {
        let o = c.output().unwrap();
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        e
    };
    let (whole, part) = (d.join("whole"), d.join("part"));
    let s = scene.to_str().unwrap();
    ok(bin().args(["run", s, "--quiet", "--output", whole.to_str().unwrap()]));
    let p = part.to_str().unwrap();
    ok(bin().args(["run", s, "--quiet", "--steps", "3", "--output", p]));
    let out = ok(bin().args(["resume", p, "--quiet", "--steps", "6"]));
    assert!(out.contains("resumed after step 3, now at 6"), "{out}");
    assert_same_trajectory(&whole, &part);
    assert_same_rows(&whole, &part, 1e-10);
    let scene_toml = std::fs::read_to_string(part.join("scene.toml")).unwrap();
    assert!(
        scene_toml.contains("steps = 6"),
        "scene.toml records the new total"
    );
    // its header names the build that made rows 0..=3 and the one that resumed after row 3
    let version = ok(bin().arg("--version"));
    let version = version.trim().strip_prefix("abm-fenicsx ").unwrap();
    let header: Vec<&str> = scene_toml
        .lines()
        .take_while(|l| l.starts_with('#'))
        .collect();
    assert_eq!(
        header,
        [
            format!("# the scene as run by abm-fenicsx {version}, every default filled in"),
            format!("# resumed after step 3 by abm-fenicsx {version}"),
        ],
        "{scene_toml}"
    );
    // scripts/reproduce reads these lines back (repro_archive): each line names the build, and
    // `builds` lists it once
    let script = "import sys, pathlib, repro_archive as ra\n\
        d = pathlib.Path(sys.argv[1])\n\
        lines = (d / 'scene.toml').read_text().splitlines()\n\
        print([m.group(1) for m in map(ra.BUILD_LINE.fullmatch, lines) if m])\n\
        print(ra.builds(d))";
    let mut read_back = std::process::Command::new("/usr/bin/python3");
    read_back
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts"))
        .args(["-c", script, p]);
    assert_eq!(
        ok(&mut read_back),
        format!("['{version}', '{version}']\n['{version}']\n")
    );
    let out = ok(bin().args(["resume", p]));
    assert!(out.contains("complete at step 6"), "{out}");

    let e = fails(bin().args(["resume", p, "--steps", "4"]));
    assert!(e.contains("already at step 6"), "{e}");
    // [solver] and [output] may change (here: more iterations allowed, other snapshot spacing)
    let edited = scene_toml
        .replace("max_iterations = 25", "max_iterations = 30")
        .replace("fields_every = 2", "fields_every = 3");
    assert_ne!(edited, scene_toml);
    std::fs::write(part.join("scene.toml"), &edited).unwrap();
    let out = ok(bin().args(["resume", p, "--quiet", "--steps", "7"]));
    assert!(out.contains("now at 7"), "{out}");
    let scene_toml = std::fs::read_to_string(part.join("scene.toml")).unwrap();
    std::fs::write(
        part.join("scene.toml"),
        scene_toml.replace("count = 30", "count = 31"),
    )
    .unwrap();
    let e = fails(bin().args(["resume", p, "--steps", "8"]));
    assert!(e.contains("`cells.count` differs"), "{e}");
    std::fs::write(
        part.join("scene.toml"),
        scene_toml.replace("mu = 1.0", "mu = 2.0"),
    )
    .unwrap();
    let e = fails(bin().args(["resume", p, "--steps", "8"]));
    assert!(e.contains("`material.mu` differs"), "{e}");
    let e = fails(bin().args(["resume", d.to_str().unwrap()]));
    assert!(e.contains("scene.toml"), "{e}");
    std::fs::copy(part.join("scene.toml"), d.join("scene.toml")).unwrap();
    let e = fails(bin().args(["resume", d.to_str().unwrap()]));
    assert!(e.contains("no checkpoint"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}
