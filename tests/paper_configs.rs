//! The published runs as scene files: every `configs/paper/*.toml` parses into the shared
//! `config::Scene` (unknown keys rejected) and carries the values of the published run it is
//! named after. The expected values are the table of spec/MODEL.md §10 ("Published scenario
//! parameters", from the paper and the authors' published code), transcribed into `EXPECTED`
//! below, plus the common values under that table (n = 100, τ = 1e-3, t_ramp = 1, mob = 1e5,
//! γ = 5e-4, α = 4, c̄ = 0.2, J_m = 2, μ = 1, f_trac = 1e-3, 500 cells, seed 30) and the solver
//! settings of §4/§6 (cell runs: atol = rtol = 1e-6, ≤ 50 iterations, substeps 2; stretching:
//! atol 1e-6, rtol 1e-9, ≤ 10 iterations, substeps 1). Each file must open with comment lines that
//! name the paper figure.

use abm_fenicsx::config::{Dynamics, Kinematics, Law, Scene};
use std::path::{Path, PathBuf};

mod common;

use Dynamics::{AllenCahn as AC, CahnHilliard as CH};
use Kinematics::{PlaneStrain as PE, PlaneStress as PS};
use Law::{Gent as G, NeoHooke as NH};

struct Expected {
    file: &'static str,
    law: Law,
    kinematics: Kinematics,
    /// `None`: purely elastic, no [solvent] table.
    solvent: Option<(Dynamics, f64)>,
    strain_max: f64,
    steps: usize,
    cells: bool,
}

const fn cells(
    file: &'static str,
    law: Law,
    kinematics: Kinematics,
    solvent: Option<(Dynamics, f64)>,
    strain_max: f64,
    steps: usize,
) -> Expected {
    Expected {
        file,
        law,
        kinematics,
        solvent,
        strain_max,
        steps,
        cells: true,
    }
}

const fn stretch(
    file: &'static str,
    law: Law,
    kinematics: Kinematics,
    solvent: Option<(Dynamics, f64)>,
) -> Expected {
    Expected {
        file,
        law,
        kinematics,
        solvent,
        strain_max: 1.0,
        steps: 1000,
        cells: false,
    }
}

/// spec/MODEL.md §10, one row per file.
const EXPECTED: &[Expected] = &[
    // Cell runs.
    cells("elastic_nh_plane_stress", NH, PS, None, 0.0, 5000),
    cells("elastic_nh_plane_strain", NH, PE, None, 0.0, 5000),
    cells("hydrogel_nh_ac", NH, PS, Some((AC, 1.0)), 0.0, 5000),
    cells("hydrogel_gent_ac", G, PS, Some((AC, 1.0)), 0.0, 5000),
    cells("hydrogel_gent_ch", G, PS, Some((CH, 1.0)), 0.0, 5000),
    cells("stretched_nh_ac", NH, PS, Some((AC, 1.0)), 0.9, 3000),
    cells("stretched_gent_ac", G, PS, Some((AC, 1.0)), 0.9, 3000),
    // Stress-strain curves without cells (Figs 6-9).
    stretch("stretch_nh_plane_stress_elastic", NH, PS, None),
    stretch("stretch_nh_plane_strain_elastic", NH, PE, None),
    stretch("stretch_gent_plane_stress_elastic", G, PS, None),
    stretch("stretch_gent_plane_strain_elastic", G, PE, None),
    stretch(
        "stretch_gent_plane_stress_ac_c0p01",
        G,
        PS,
        Some((AC, 0.01)),
    ),
    stretch("stretch_gent_plane_stress_ac_c1", G, PS, Some((AC, 1.0))),
    stretch(
        "stretch_gent_plane_stress_ac_c100",
        G,
        PS,
        Some((AC, 100.0)),
    ),
    stretch(
        "stretch_gent_plane_stress_ch_c0p01",
        G,
        PS,
        Some((CH, 0.01)),
    ),
    stretch("stretch_gent_plane_stress_ch_c1", G, PS, Some((CH, 1.0))),
    stretch(
        "stretch_gent_plane_stress_ch_c100",
        G,
        PS,
        Some((CH, 100.0)),
    ),
    stretch(
        "stretch_gent_plane_strain_ch_c0p01",
        G,
        PE,
        Some((CH, 0.01)),
    ),
    stretch("stretch_gent_plane_strain_ch_c1", G, PE, Some((CH, 1.0))),
    stretch(
        "stretch_gent_plane_strain_ch_c100",
        G,
        PE,
        Some((CH, 100.0)),
    ),
    stretch("stretch_nh_plane_stress_ac_c0p01", NH, PS, Some((AC, 0.01))),
    stretch("stretch_nh_plane_stress_ac_c1", NH, PS, Some((AC, 1.0))),
    stretch("stretch_nh_plane_stress_ac_c100", NH, PS, Some((AC, 100.0))),
    stretch("stretch_nh_plane_stress_ch_c1", NH, PS, Some((CH, 1.0))),
];

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper")
}

fn files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(config_dir())
        .expect("configs/paper")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

fn load(file: &str) -> (String, Scene) {
    let path = config_dir().join(format!("{file}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    (text, common::scene_file::load_scene(&path))
}

#[test]
fn every_file_has_a_table_row_and_every_row_a_file() {
    let mut on_disk: Vec<String> = files().iter().map(|p| stem(p)).collect();
    let mut expected: Vec<String> = EXPECTED.iter().map(|e| e.file.to_string()).collect();
    on_disk.sort();
    expected.sort();
    assert_eq!(on_disk, expected);
}

#[test]
fn files_carry_the_published_values() {
    let mut failures = Vec::new();
    for e in EXPECTED {
        let (text, s) = load(e.file);
        let mut check = |what: &str, ok: bool, got: String| {
            if !ok {
                failures.push(format!("{}: {what} = {got}", e.file));
            }
        };
        // Header comment naming the figure.
        let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
        check(
            "header comment naming the figure",
            header.iter().any(|l| l.contains("Fig.")),
            format!("{header:?}"),
        );
        check("name", s.name == e.file, s.name.clone());
        check(
            "output_dir (no top-level output key)",
            s.output_dir == Path::new("out").join(e.file),
            format!("{:?}", s.output_dir),
        );
        // §10 table.
        check(
            "material.law",
            s.material.law == e.law,
            format!("{:?}", s.material.law),
        );
        check(
            "material.kinematics",
            s.material.kinematics == e.kinematics,
            format!("{:?}", s.material.kinematics),
        );
        match (&s.solvent, e.solvent) {
            (None, None) => {}
            (Some(sv), Some((dynamics, c0))) => {
                check(
                    "solvent.dynamics",
                    sv.dynamics == dynamics,
                    format!("{:?}", sv.dynamics),
                );
                check("solvent.c0", sv.c0 == c0, sv.c0.to_string());
                check("solvent.alpha", sv.alpha == 4.0, sv.alpha.to_string());
                check("solvent.c_bar", sv.c_bar == 0.2, sv.c_bar.to_string());
                check("solvent.gamma", sv.gamma == 5e-4, sv.gamma.to_string());
                check(
                    "solvent.mobility",
                    sv.mobility == 1e5,
                    sv.mobility.to_string(),
                );
                check("solvent.n_mono", sv.n_mono == 1.0, sv.n_mono.to_string());
            }
            (got, _) => check("[solvent]", false, format!("{got:?}")),
        }
        check(
            "stretch.strain_max",
            s.stretch.strain_max == e.strain_max,
            s.stretch.strain_max.to_string(),
        );
        check("run.steps", s.run.steps == e.steps, s.run.steps.to_string());
        // Common values.
        check("mesh.n", s.mesh.n == 100, s.mesh.n.to_string());
        check("run.dt", s.run.dt == 1e-3, s.run.dt.to_string());
        check("run.seed", s.run.seed == 30, s.run.seed.to_string());
        check(
            "run.backend",
            s.run.backend == abm_fenicsx::config::BackendKind::Native,
            format!("{:?}", s.run.backend),
        );
        check(
            "stretch.ramp_time",
            s.stretch.ramp_time == 1.0,
            s.stretch.ramp_time.to_string(),
        );
        check(
            "material.mu",
            s.material.mu == 1.0,
            s.material.mu.to_string(),
        );
        check(
            "material.jm",
            s.material.jm == 2.0,
            s.material.jm.to_string(),
        );
        check(
            "cells.traction",
            s.cells.traction == 1e-3,
            s.cells.traction.to_string(),
        );
        check(
            "output.fields_every",
            s.output.fields_every == 100,
            s.output.fields_every.to_string(),
        );
        check(
            "solver.atol",
            s.solver.atol == 1e-6,
            s.solver.atol.to_string(),
        );
        if e.cells {
            check(
                "cells.count",
                s.cells.count == 500,
                s.cells.count.to_string(),
            );
            check(
                "run.substeps",
                s.run.substeps == 2,
                s.run.substeps.to_string(),
            );
            check(
                "solver.rtol",
                s.solver.rtol == 1e-6,
                s.solver.rtol.to_string(),
            );
            check(
                "solver.max_iterations",
                s.solver.max_iterations == 50,
                s.solver.max_iterations.to_string(),
            );
        } else {
            check("cells.count", s.cells.count == 0, s.cells.count.to_string());
            check(
                "run.substeps",
                s.run.substeps == 1,
                s.run.substeps.to_string(),
            );
            check(
                "solver.rtol",
                s.solver.rtol == 1e-9,
                s.solver.rtol.to_string(),
            );
            check(
                "solver.max_iterations",
                s.solver.max_iterations == 10,
                s.solver.max_iterations.to_string(),
            );
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn the_reference_scenes_match_their_paper_configs_except_for_the_shortening() {
    // tests/data/stretch_*/scene.toml describe the same runs with 100 load steps of
    // 0.01 (README there); everything else must equal the paper config of the same name.
    for name in [
        "stretch_gent_plane_stress_elastic",
        "stretch_gent_plane_stress_ac_c1",
        "stretch_gent_plane_stress_ac_c0p01",
        "stretch_gent_plane_stress_ac_c100",
        "stretch_gent_plane_strain_ch_c0p01",
        "stretch_gent_plane_strain_ch_c1",
        "stretch_gent_plane_strain_ch_c100",
    ] {
        let (_, paper) = load(name);
        let mut r = common::scene_file::load_scene(
            &Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
                .join(name)
                .join("scene.toml"),
        );
        assert_eq!((r.run.steps, r.run.dt), (100, 0.01));
        r.run.steps = paper.run.steps;
        r.run.dt = paper.run.dt;
        r.output.fields_every = paper.output.fields_every;
        assert_eq!(r, paper, "{name}");
    }
    // The published seed-30 cell runs: 20 steps of the elastic plane-stress and plane-strain
    // scenes and of every hydrogel cell scene.
    for (scene, name) in [
        (
            "elastic_nh_plane_stress",
            "abm_elastic_nh_plane_stress_seed30",
        ),
        (
            "elastic_nh_plane_strain",
            "abm_elastic_nh_plane_strain_seed30",
        ),
        ("hydrogel_gent_ac", "abm_hydrogel_gent_ac_seed30"),
        ("hydrogel_gent_ch", "abm_hydrogel_gent_ch_seed30"),
        ("hydrogel_nh_ac", "abm_hydrogel_nh_ac_seed30"),
        ("stretched_gent_ac", "abm_stretched_gent_ac_seed30"),
        ("stretched_nh_ac", "abm_stretched_nh_ac_seed30"),
    ] {
        let (_, paper) = load(scene);
        let mut r = common::scene_file::load_scene(
            &Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
                .join(name)
                .join("scene.toml"),
        );
        assert_eq!(r.run.steps, 20);
        r.run.steps = paper.run.steps;
        r.output.fields_every = paper.output.fields_every;
        r.name = paper.name.clone();
        r.output_dir = paper.output_dir.clone();
        assert_eq!(r, paper, "{name}");
    }
}

#[test]
fn the_loader_rejects_unknown_keys() {
    let err = common::scene_file::scene_from_toml_str("[run]\nstepz = 3\n", "x").unwrap_err();
    assert!(err.contains("stepz"), "{err}");
}
