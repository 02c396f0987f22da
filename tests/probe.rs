//! The probes of MODEL.md §9 (`coupling::probe`, `app::probe`) on the native backend.
//!
//! Where the expected values come from:
//! - `a_probe_is_a_one_cell_run_step`: a run of the coupled loop (`coupling::run`, MODEL.md §6)
//!   with one cell, one step, from the unloaded sheet; def of the cell the run ends with, from
//!   the run's final state, is the probe of that cell (same base state, same loads, the same
//!   `substeps` implicit Euler steps of τ), to 1e-10 relative (both solved to 1e-12). Elastic
//!   and hydrogel (Allen–Cahn, where the two steps of τ carry the solvent's evolution).
//! - `the_unstretched_map_is_mirror_symmetric`: the sheet, its boundary conditions and the
//!   left/right mesh at even n are symmetric under x → 1 − x, which maps vertical and
//!   horizontal cells to themselves and diagonal to anti-diagonal ones; so def₁(i, j, o) =
//!   def₁(n − i, j, mirror(o)) to roundoff and the solver tolerance (1e-9 relative), on the whole
//!   lattice at n = 10 (every position and orientation).
//! - `a_pair_without_traction_on_the_fixed_cell_is_the_single_probe`: the pair probe with a
//!   fixed cell of traction 0 has the single probe's loads, so def₂ = def₁ (1e-12 relative);
//!   with the fixed cell pulling, def₂ differs (the interaction the pair probe measures) and
//!   def₂* at the far probe positions approaches def₁ of the lone fixed cell.
//! - `previous_start_reaches_the_same_elastic_equilibria`: on an elastic sheet each probe from
//!   the previous probe's result (`start = "previous"`, the published loop) ends at the same
//!   equilibrium as from the base state, to the Newton tolerance (1e-8 relative here); on a
//!   hydrogel sheet it does not (the history MODEL.md §9 describes).
//! - `a_stretched_base_is_the_stretch_runs_last_state`: the pre-stretch base equals the state
//!   `coupling::run` ends a load-free stretching run in (the same load steps, its predictor
//!   taken off again), bit for bit.
//! - `two_threads_give_the_values_of_one`: `app::probe::probe_scene` on 2 threads returns the
//!   values of 1 thread, in the same order (1e-10 relative: each thread's solves are the same
//!   function of the loads), by solves (`published`) and by the linear response (`linear`).
//! - `the_linear_response_gives_the_linear_steps_def`: the `linear` mode's probes by the linear
//!   response of the base state (sparse forward solves, `coupling::linear_probe`) against the
//!   full `linear` step of each probe (`run_probes`: a residual and a full solve, refined for
//!   LDLᵀ), every position and orientation at n = 10, single and pair, unstretched and
//!   pre-stretched: 1e-12 relative for the Cholesky factor (elastic plane stress) and the
//!   hydrogel's LDLᵀ (measured 1.6e-15 at most), 1e-7 for plane strain, whose LDLᵀ of the u–p
//!   saddle point has p pivots near 1e-13 and so loses digits without the full path's
//!   refinement (measured 1.9e-8).
//! - `the_command_writes_its_outputs`: `abm-fenicsx probe` on a small scene writes
//!   `scene.toml`, a `probe.png` and a `probe.csv` whose rows are the library's probes of that
//!   scene (1e-10 relative) in the same order.
//! - `probe_configs_carry_the_published_values`: `configs/paper/probe/*.toml` against the
//!   published `abm_interaction/*.json` values transcribed below.
//! - `bad_probe_tables_are_named`: one-line errors naming the `[probe]` key.

use abm_fenicsx::abm::{Cell, Lattice, Orientation};
use abm_fenicsx::app::probe::{probe_scene, ProbeHooks};
use abm_fenicsx::backend::native::Native;
use abm_fenicsx::backend::Backend;
use abm_fenicsx::config::{
    Dynamics, Kinematics, Law, ProbeCfg, ProbeKind, ProbeStart, Scene, SolventCfg, SolverMode,
};
use abm_fenicsx::coupling::probe::{base_state, probe_cells, run_probes, ProbePlan, ProbeValue};
use abm_fenicsx::coupling::{self, VecSink};
use std::path::Path;
use std::sync::atomic::AtomicBool;

mod common;

fn scene(n: usize, solvent: bool) -> Scene {
    let mut s = Scene {
        name: "probe_test".into(),
        ..Scene::default()
    };
    s.mesh.n = n;
    s.run.dt = 0.01;
    s.solver.mode = abm_fenicsx::config::SolverMode::Published;
    s.solver.atol = 1e-12;
    s.solver.rtol = 1e-12;
    if solvent {
        s.solvent = Some(SolventCfg {
            dynamics: Dynamics::AllenCahn,
            mobility: 1.0,
            ..SolventCfg::default()
        });
        s.solver.atol = 1e-10;
    }
    s.probe = Some(ProbeCfg::default());
    s
}

fn probes(s: &Scene, cells: &[Cell]) -> Vec<ProbeValue> {
    let mut b = Native::new(s);
    let base = base_state(s, &mut b, &mut |_| {}).unwrap();
    let plan = ProbePlan::of(s);
    let stop = AtomicBool::new(false);
    run_probes(&plan, &mut b, &base, cells, 0, &mut |_| {}, &stop).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn a_probe_is_a_one_cell_run_step() {
    for solvent in [false, true] {
        let mut s = scene(8, solvent);
        s.cells.count = 1;
        s.run.steps = 1;
        // the first seed whose cell ends off the clamped edges (where def = 0)
        let (b, cell) = (30..)
            .find_map(|seed| {
                s.run.seed = seed;
                let mut b = Native::new(&s);
                let mut sink = VecSink::default();
                coupling::run(&s, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
                let cell = sink.rows[1].cells[0];
                (cell.j > 0 && cell.j < 8).then_some((b, cell))
            })
            .unwrap();
        let from_run = Lattice::new(8).deformation(&b.vertex_u().unwrap(), &cell);
        let probe = probes(&s, &[cell])[0].def;
        let r = rel(from_run, probe);
        println!("solvent {solvent}: cell {cell:?}: run {from_run:e}, probe {probe:e}, rel {r:e}");
        assert!(from_run > 1e-6, "the cell pulls on the sheet");
        assert!(r < 1e-10, "solvent {solvent}: {r:e}");
    }
}

fn mirror(o: Orientation) -> Orientation {
    match o {
        Orientation::Diagonal => Orientation::AntiDiagonal,
        Orientation::AntiDiagonal => Orientation::Diagonal,
        o => o,
    }
}

#[test]
fn the_unstretched_map_is_mirror_symmetric() {
    let n = 10;
    let s = scene(n, false);
    let cells = probe_cells(&s);
    // every position of the lattice: 4 orientations inside, 1 on the edges, no corners
    assert_eq!(cells.len(), 4 * 9 * 9 + 4 * 9);
    let values = probes(&s, &cells);
    let at = |c: Cell| values.iter().find(|v| v.cell == c).unwrap().def;
    let mut worst: f64 = 0.0;
    for v in &values {
        let m = Cell::new(n - v.cell.i, v.cell.j, mirror(v.cell.orient));
        worst = worst.max(rel(v.def, at(m)));
    }
    println!("worst mirror difference {worst:e}");
    assert!(worst < 1e-9, "{worst:e}");
    // not a trivially symmetric map: the diagonals differ off the mirror lines x = 0.5 and (the
    // unstretched sheet is symmetric in y = 0.5 too) y = 0.5
    let c = Cell::new(3, 3, Orientation::Diagonal);
    assert!(rel(at(c), at(Cell::new(3, 3, Orientation::AntiDiagonal))) > 1e-6);
}

#[test]
fn a_pair_without_traction_on_the_fixed_cell_is_the_single_probe() {
    let n = 10;
    let mut s = scene(n, false);
    let single_cells = probe_cells(&s);
    let single = probes(&s, &single_cells);
    s.probe = Some(ProbeCfg {
        kind: ProbeKind::Pair,
        ..ProbeCfg::default()
    });
    let mut plan = ProbePlan::of(&s);
    let fixed = Cell::new(5, 5, Orientation::Vertical);
    assert_eq!(plan.fixed, Some((fixed, 1e-3)));
    let mut b = Native::new(&s);
    let base = base_state(&s, &mut b, &mut |_| {}).unwrap();
    let stop = AtomicBool::new(false);
    let cells = probe_cells(&s);
    assert_eq!(cells, single_cells);
    let pulling = run_probes(&plan, &mut b, &base, &cells, 0, &mut |_| {}, &stop).unwrap();
    plan.fixed = Some((fixed, 0.0));
    let idle = run_probes(&plan, &mut b, &base, &cells, 0, &mut |_| {}, &stop).unwrap();
    let mut worst: f64 = 0.0;
    for (a, b) in single.iter().zip(&idle) {
        assert_eq!(a.cell, b.cell);
        worst = worst.max(rel(a.def, b.def));
    }
    println!("pair without traction vs single: {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
    // the fixed cell's pull changes def₂ next to it, and def₂* is the fixed cell's own def
    let next = |v: &[ProbeValue]| {
        v.iter()
            .find(|p| p.cell == Cell::new(5, 3, Orientation::Vertical))
            .unwrap()
            .def
    };
    assert!(rel(next(&pulling), next(&single)) > 1e-3);
    let lone = probes(&scene(n, false), &[fixed])[0].def;
    let far = pulling
        .iter()
        .find(|p| p.cell == Cell::new(0, 1, Orientation::Vertical))
        .unwrap();
    let r = rel(far.def_fixed.unwrap(), lone);
    println!("def2* with the probe at (0, 1) vs the lone fixed cell: {r:e}");
    assert!(r < 0.02, "{r:e}");
}

#[test]
fn previous_start_reaches_the_same_elastic_equilibria() {
    for solvent in [false, true] {
        let mut s = scene(8, solvent);
        let cells: Vec<Cell> = probe_cells(&s).into_iter().step_by(7).collect();
        let base = probes(&s, &cells);
        s.probe = Some(ProbeCfg {
            start: ProbeStart::Previous,
            ..ProbeCfg::default()
        });
        let previous = probes(&s, &cells);
        let worst = base
            .iter()
            .zip(&previous)
            .map(|(a, b)| rel(a.def, b.def))
            .fold(0.0, f64::max);
        println!("solvent {solvent}: previous vs base start: {worst:e}");
        if solvent {
            assert!(worst > 1e-4, "a hydrogel probe carries history: {worst:e}");
        } else {
            assert!(worst < 1e-8, "{worst:e}");
        }
    }
}

#[test]
fn a_stretched_base_is_the_stretch_runs_last_state() {
    let mut s = scene(6, true);
    s.stretch.strain_max = 0.1;
    s.stretch.ramp_time = 0.05;
    s.probe = Some(ProbeCfg {
        stretch_steps: 4,
        ..ProbeCfg::default()
    });
    let mut b = Native::new(&s);
    let mut steps = Vec::new();
    let base = base_state(&s, &mut b, &mut |k| steps.push(k)).unwrap();
    assert_eq!(steps, [1, 2, 3, 4]);
    // load step 4 runs at ε(t_3) = 0.1 · 0.03/0.05, then the predictor (t_3 < t_ramp) is removed
    assert!((base.top - 0.06).abs() < 1e-15, "{}", base.top);
    let mut run = s.clone();
    run.cells.count = 0;
    run.run.steps = 4;
    let mut r = Native::new(&run);
    coupling::run(
        &run,
        &mut r,
        &mut VecSink::default(),
        &AtomicBool::new(false),
    )
    .unwrap();
    r.add_predictor(-0.1 * 0.01 / 0.05).unwrap();
    let expected = r.save().unwrap();
    let d = base
        .state
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-15, "{d:e}");
    let top_u = b.vertex_u().unwrap()[6 * 7 + 3][1];
    assert!((top_u - 0.06).abs() < 1e-12, "u_y on the top edge: {top_u}");
}

#[test]
fn two_threads_give_the_values_of_one() {
    let mut s = scene(8, false);
    s.probe = Some(ProbeCfg {
        kind: ProbeKind::Pair,
        stride: 3,
        ..ProbeCfg::default()
    });
    let hooks = ProbeHooks::silent();
    let stop = AtomicBool::new(false);
    for mode in [SolverMode::Published, SolverMode::Linear] {
        s.solver.mode = mode;
        let one = probe_scene(&s, 1, &hooks, &stop).unwrap();
        let two = probe_scene(&s, 2, &hooks, &stop).unwrap();
        assert_eq!((one.threads, two.threads), (1, 2));
        assert_eq!(two.by_linear_response, mode == SolverMode::Linear);
        assert_eq!(one.values.len(), probe_cells(&s).len());
        assert!(!two.stopped);
        for (a, b) in one.values.iter().zip(&two.values) {
            assert_eq!(a.cell, b.cell);
            assert!(rel(a.def, b.def) < 1e-10);
            assert!(rel(a.def_fixed.unwrap(), b.def_fixed.unwrap()) < 1e-10);
        }
    }
}

/// Independent probes by full solves after a pre-stretch (`linear` on the solve path: a hydrogel
/// with two implicit Euler steps per probe) give the same values on 1 and 2 threads, and the
/// same as probes on a backend that only ever saw the base state restored: the backend that
/// computed the base by the pre-stretch must not lend the first part of the list the tangent
/// of its last load step.
#[test]
fn pre_stretched_probes_do_not_depend_on_who_computed_the_base() {
    let mut s = scene(8, true);
    s.solver.mode = SolverMode::Linear;
    s.run.substeps = 2;
    s.stretch.strain_max = 0.1;
    s.stretch.ramp_time = 0.05;
    s.probe = Some(ProbeCfg {
        stride: 2,
        stretch_steps: 4,
        ..ProbeCfg::default()
    });
    let hooks = ProbeHooks::silent();
    let stop = AtomicBool::new(false);
    let one = probe_scene(&s, 1, &hooks, &stop).unwrap();
    let two = probe_scene(&s, 2, &hooks, &stop).unwrap();
    assert!(!one.by_linear_response);
    let cells = probe_cells(&s);
    let mut b = Native::new(&s);
    let base = base_state(&s, &mut b, &mut |_| {}).unwrap();
    let mut fresh = Native::new(&s);
    let plan = ProbePlan::of(&s);
    let alone = run_probes(&plan, &mut fresh, &base, &cells, 0, &mut |_| {}, &stop).unwrap();
    let scale = alone.iter().map(|v| v.def).fold(0.0, f64::max);
    for ((a, b), c) in one.values.iter().zip(&two.values).zip(&alone) {
        assert_eq!((a.cell, b.cell), (c.cell, c.cell));
        let d = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-6 * scale);
        assert!(
            d(a.def, c.def) < 1e-10,
            "1 thread {:?}: {} vs {}",
            a.cell,
            a.def,
            c.def
        );
        assert!(
            d(b.def, c.def) < 1e-10,
            "2 threads {:?}: {} vs {}",
            b.cell,
            b.def,
            c.def
        );
    }
}

/// The `linear` mode by the linear response of the base state (`app::probe::probe_scene`:
/// sparse forward solves with the base's factor) against the full `linear` step of each probe
/// (`run_probes` on a backend of its own with the base state restored: a residual, a full
/// solve, refined for LDLᵀ), on every position and orientation of the n = 10 lattice, single
/// and pair: elastic plane stress (Cholesky) unstretched and pre-stretched to ε = 0.06, and
/// the LDLᵀ systems, plane strain and an Allen–Cahn hydrogel with one step per probe.
#[test]
fn the_linear_response_gives_the_linear_steps_def() {
    let hooks = ProbeHooks::silent();
    let stop = AtomicBool::new(false);
    // (plane strain, solvent, pre-stretch steps, tolerance)
    let cases = [
        (false, false, 0, 1e-12),
        (false, false, 4, 1e-12),
        (true, false, 0, 1e-7),
        (true, false, 4, 1e-7),
        (false, true, 0, 1e-12),
        (false, true, 4, 1e-12),
    ];
    for (strain, solvent, stretch_steps, tol) in cases {
        for kind in [ProbeKind::Single, ProbeKind::Pair] {
            let mut s = scene(10, solvent);
            s.solver.mode = SolverMode::Linear;
            s.run.substeps = 1;
            if strain {
                s.material.kinematics = Kinematics::PlaneStrain;
            }
            s.stretch.strain_max = 0.1;
            s.stretch.ramp_time = 0.05;
            s.probe = Some(ProbeCfg {
                kind,
                stretch_steps,
                ..ProbeCfg::default()
            });
            let sparse = probe_scene(&s, 1, &hooks, &stop).unwrap();
            assert!(sparse.by_linear_response);
            let cells = probe_cells(&s);
            let mut b = Native::new(&s);
            let base = base_state(&s, &mut b, &mut |_| {}).unwrap();
            let mut full_backend = Native::new(&s);
            let plan = ProbePlan::of(&s);
            let full = run_probes(
                &plan,
                &mut full_backend,
                &base,
                &cells,
                0,
                &mut |_| {},
                &stop,
            )
            .unwrap();
            assert_eq!(sparse.values.len(), full.len());
            let (mut worst, mut worst_fixed) = (0.0f64, 0.0f64);
            let scale = full.iter().map(|v| v.def).fold(0.0, f64::max);
            for (a, b) in sparse.values.iter().zip(&full) {
                assert_eq!(a.cell, b.cell);
                // relative to the value, or to the map's largest where def vanishes (the
                // clamped edges: def = 0 to roundoff)
                worst = worst.max((a.def - b.def).abs() / b.def.abs().max(1e-6 * scale));
                if let (Some(x), Some(y)) = (a.def_fixed, b.def_fixed) {
                    worst_fixed = worst_fixed.max(rel(x, y));
                }
            }
            println!(
                "plane strain {strain}, solvent {solvent}, stretch {stretch_steps}, {kind:?}: \
                 def {worst:.1e}, def* {worst_fixed:.1e} ({} probes)",
                full.len()
            );
            assert!(
                worst < tol && worst_fixed < tol,
                "{worst:e} {worst_fixed:e}"
            );
        }
    }
}

/// One published `abm_interaction/*.json` (C1RUN or C2RUN): the scene's file stem after
/// `probe_`, kinematics, a solvent, the kind, JSON `alpha`·`t_final` (the strain), `t_final`,
/// `n_steps` when C0RUN (else 0) and `dt`.
type Published = (
    &'static str,
    Kinematics,
    bool,
    ProbeKind,
    f64,
    f64,
    usize,
    f64,
);

/// andreerhardt/hydrogel_abm, abm_interaction/: run_nh_stress.json and run_nh_strain.json
/// (C1RUN and C2RUN, no C0RUN, dt 0.001), the *_medpull (alpha 1, t_final 0.1), *_shortpull
/// (alpha 1, t_final 0.05) and run_nh_stress_stretched (alpha 0.9, t_final 1) with C0RUN,
/// n_steps 15, 15, 105 and dt 0.01, and run_nh_hydro_stress_stretched (case 3, Allen–Cahn,
/// alpha 0.9, t_final 1, n_steps 105, dt 0.01). All neo-Hooke (case 1 or 3), traction 1e-3.
const PUBLISHED: &[Published] = &[
    (
        "nh_stress_single",
        Kinematics::PlaneStress,
        false,
        ProbeKind::Single,
        0.0,
        1.0,
        0,
        1e-3,
    ),
    (
        "nh_stress_pair",
        Kinematics::PlaneStress,
        false,
        ProbeKind::Pair,
        0.0,
        1.0,
        0,
        1e-3,
    ),
    (
        "nh_strain_single",
        Kinematics::PlaneStrain,
        false,
        ProbeKind::Single,
        0.0,
        1.0,
        0,
        1e-3,
    ),
    (
        "nh_strain_pair",
        Kinematics::PlaneStrain,
        false,
        ProbeKind::Pair,
        0.0,
        1.0,
        0,
        1e-3,
    ),
    (
        "nh_stress_medpull",
        Kinematics::PlaneStress,
        false,
        ProbeKind::Single,
        0.1,
        0.1,
        15,
        0.01,
    ),
    (
        "nh_strain_medpull",
        Kinematics::PlaneStrain,
        false,
        ProbeKind::Single,
        0.1,
        0.1,
        15,
        0.01,
    ),
    (
        "nh_stress_shortpull",
        Kinematics::PlaneStress,
        false,
        ProbeKind::Single,
        0.05,
        0.05,
        15,
        0.01,
    ),
    (
        "nh_strain_shortpull",
        Kinematics::PlaneStrain,
        false,
        ProbeKind::Single,
        0.05,
        0.05,
        15,
        0.01,
    ),
    (
        "nh_stress_stretched",
        Kinematics::PlaneStress,
        false,
        ProbeKind::Single,
        0.9,
        1.0,
        105,
        0.01,
    ),
    (
        "nh_hydro_stress_stretched",
        Kinematics::PlaneStress,
        true,
        ProbeKind::Single,
        0.9,
        1.0,
        105,
        0.01,
    ),
];

#[test]
fn probe_configs_carry_the_published_values() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper/probe");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut expected: Vec<String> = PUBLISHED.iter().map(|p| format!("probe_{}", p.0)).collect();
    expected.sort();
    assert_eq!(on_disk, expected);
    for &(file, kinematics, solvent, kind, strain, t_final, stretch_steps, dt) in PUBLISHED {
        let name = format!("probe_{file}");
        let s = common::scene_file::load_scene(&dir.join(format!("{name}.toml")));
        let probe = s.probe.clone().unwrap();
        assert_eq!(s.name, name);
        assert_eq!(s.mesh.n, 100, "{name}");
        assert_eq!(s.material.law, Law::NeoHooke, "{name}");
        assert_eq!(s.material.kinematics, kinematics, "{name}");
        assert_eq!(s.solvent.is_some(), solvent, "{name}");
        if let Some(v) = &s.solvent {
            assert_eq!(
                (v.dynamics, v.c0, v.mobility),
                (Dynamics::AllenCahn, 1.0, 1e5)
            );
        }
        assert_eq!(s.cells.traction, 1e-3, "{name}");
        assert_eq!(s.run.dt, dt, "{name}");
        assert_eq!(s.run.substeps, if solvent { 2 } else { 1 }, "{name}");
        assert_eq!((s.solver.atol, s.solver.rtol), (1e-6, 1e-6), "{name}");
        assert_eq!(probe.kind, kind, "{name}");
        assert_eq!(probe.start, ProbeStart::Previous, "{name}");
        assert_eq!(probe.stretch_steps, stretch_steps, "{name}");
        if stretch_steps > 0 {
            assert!((s.stretch.strain_max - strain).abs() < 1e-15, "{name}");
            assert_eq!(s.stretch.ramp_time, t_final, "{name}");
        }
        let cells = probe_cells(&s);
        match kind {
            // x, y in linspace(0.02, 0.98, 9) rounded to 2 digits, orientations 1-4
            ProbeKind::Single => {
                assert_eq!(
                    (probe.x, probe.y, probe.stride),
                    ([0.02, 0.98], [0.02, 0.98], 12)
                );
                assert_eq!(cells.len(), 324);
            }
            // x, y in linspace(0.4, 0.5, 11); the fixed cell at (0.5, 0.5), vertical
            ProbeKind::Pair => {
                assert_eq!(
                    (probe.x, probe.y, probe.stride),
                    ([0.4, 0.5], [0.4, 0.5], 1)
                );
                assert_eq!((probe.fixed, probe.fixed_orientation), ([0.5, 0.5], 1));
                assert_eq!(cells.len(), 484);
            }
        }
        assert_eq!(
            cells[..2],
            [
                Cell::new(cells[0].i, cells[0].j, Orientation::Vertical),
                Cell::new(cells[0].i, cells[0].j, Orientation::Horizontal)
            ]
        );
    }
}

#[test]
fn bad_probe_tables_are_named() {
    for (text, needles) in [
        (
            "[probe]\nkind = \"triple\"\n",
            &["probe.kind", "triple", "\"pair\""][..],
        ),
        (
            "[probe]\nstart = \"last\"\n",
            &["probe.start", "\"previous\""],
        ),
        ("[probe]\nstrid = 2\n", &["probe.strid", "stride"]),
        ("[probe]\nx = [0.5, 0.2]\n", &["probe.x", "low <= high"]),
        (
            "[probe]\ny = [0.0, 0.505]\n",
            &["probe.y", "vertex coordinate"],
        ),
        ("[probe]\nstride = 0\n", &["probe.stride", ">= 1"]),
        ("[probe]\nfixed = [0.0, 1.0]\n", &["probe.fixed", "corners"]),
        (
            "[probe]\nfixed = [0.0, 0.5]\nfixed_orientation = 2\n",
            &["probe.fixed_orientation", "x = 0 or 1"],
        ),
        (
            "[probe]\nfixed_orientation = 5\n",
            &["probe.fixed_orientation", "1, 2, 3 or 4"],
        ),
        ("[probe]\nx = \"all\"\n", &["probe.x"]),
    ] {
        let msg = match common::scene_file::scene_from_toml_str(
            &format!("[mesh]\nn = 100\n{text}"),
            "bad",
        ) {
            Err(e) => e,
            Ok(s) => match s.validate() {
                Err(e) => e.to_string(),
                Ok(()) => panic!("accepted: {text}"),
            },
        };
        assert!(!msg.contains('\n'), "{msg}");
        for needle in needles {
            assert!(msg.contains(needle), "{text}: {msg} lacks {needle}");
        }
    }
}

#[test]
fn the_command_writes_its_outputs() {
    let dir = common::fuzz::temp_dir("probe_cli");
    let scene_path = dir.join("s.toml");
    let out = dir.join("out");
    std::fs::write(
        &scene_path,
        "[mesh]\nn = 6\n[cells]\ncount = 0\n[run]\ndt = 0.01\n[solver]\nmode = \"published\"\natol = 1e-12\nrtol = 1e-12\n\
         [probe]\nkind = \"pair\"\nx = [0.0, 0.5]\nstride = 2\n",
    )
    .unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_abm-fenicsx"))
        .args(["probe", scene_path.to_str().unwrap(), "--quiet", "--output"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    assert!(std::fs::metadata(out.join("probe.png")).unwrap().len() > 1000);
    let s = common::scene_file::load_scene(&out.join("scene.toml"));
    let rows = abm_fenicsx::io::read_probe_csv(&out.join("probe.csv")).unwrap();
    let expected = probes(&s, &probe_cells(&s));
    assert_eq!(rows.len(), expected.len());
    assert!(!rows.is_empty());
    for (r, e) in rows.iter().zip(&expected) {
        assert_eq!(r.cell, e.cell);
        assert!(rel(r.def, e.def) < 1e-10 || r.def == e.def);
        let (a, b) = (r.def_fixed.unwrap(), e.def_fixed.unwrap());
        assert!(rel(a, b) < 1e-10 || a == b);
    }
    let _ = std::fs::remove_dir_all(dir);
}
