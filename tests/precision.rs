//! `abm-fenicsx precision` (the work-precision benchmark, `abm_fenicsx::app::precision`) on a
//! small scene (n = 12, 20 cells, 4 steps, 2 seeds; modes published, converged 1e-10, linear):
//! - the `published` variant replays its own recording (the reference run, published mode) with
//!   every non-tie decision agreeing, and there are non-tie decisions;
//! - field errors against the tight reference (converged 1e-12): `converged 1e-10` within 1e-8,
//!   `linear` no better than `converged` and within 10 % (the loads are small);
//! - the ensemble finals of each seed are the last row of a plain `coupling::run` of that seed in
//!   that mode, made here (counts exactly); the published run of the scene's seed is the
//!   reference run's, kept when it is made (the progress tick its peak was read at shows it);
//! - resumability (`DIR/parts/`): run again with every part present, the CSV is the same byte
//!   for byte, timings included (nothing was run again); with some parts deleted (a seed run, a
//!   field part, the reference), everything but the re-run parts' timings is the same as the
//!   uninterrupted benchmark's; parts of another benchmark (other `--steps`) are refused, naming
//!   the option; a damaged part is an error naming its file; a benchmark split over runs given
//!   parts of the seed range (`--first-seed`) assembles to the uninterrupted CSV but for timings.

use abm_fenicsx::app::precision::{precision, precision_csv, Hooks, Plan, Variant, VariantResult};
use abm_fenicsx::backend::native::Native;
use abm_fenicsx::config::{Scene, SolverMode};
use abm_fenicsx::coupling::{self, VecSink};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "abm-fenicsx-precision-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scene() -> Scene {
    let text = "name = \"small\"\n[run]\nsteps = 4\ndt = 1e-3\nseed = 3\n[mesh]\nn = 12\n\
                [cells]\ncount = 20\ntraction = 1e-3\n[output]\nfields_every = 1000\n";
    Scene::from_toml_str(text, "small").unwrap()
}

fn plan(steps: usize, seeds: &[u64]) -> Plan {
    Plan {
        variants: vec![
            Variant {
                mode: SolverMode::Published,
                tolerance: 1e-6,
            },
            Variant {
                mode: SolverMode::Converged,
                tolerance: 1e-10,
            },
            Variant {
                mode: SolverMode::Linear,
                tolerance: 1e-6,
            },
        ],
        steps,
        seeds: seeds.to_vec(),
        trajectory: None,
        field_samples: 2,
    }
}

fn bench(dir: &Path, steps: usize) -> Result<Vec<VariantResult>, String> {
    bench_seeds(dir, steps, &[3, 4])
}

fn bench_seeds(dir: &Path, steps: usize, seeds: &[u64]) -> Result<Vec<VariantResult>, String> {
    let mut progress = |_: usize, _: usize| {};
    let mut hooks = Hooks {
        progress: &mut progress,
        reset_peak: &|| {},
        peak: &|| None,
    };
    precision(&scene(), &plan(steps, seeds), dir, &mut hooks).map_err(|e| e.to_string())
}

/// The CSV without the timing columns (s_per_step_*).
fn without_timings(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| !(1..=3).contains(k))
                .map(|(_, f)| f.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn precision_benchmark_values_and_resume() {
    let dir = tmp("a");
    let results = bench(&dir, 4).unwrap();
    let [published, converged, linear] = [&results[0], &results[1], &results[2]];

    // The reference run is the published run of the scene's seed: kept as that seed's part when
    // it is made, at the first field part (progress tick 1), not made again in the seed loop
    // (after the 3 field ticks). The peak hook here returns the progress tick it is read at.
    let order = tmp("order");
    let tick = std::cell::Cell::new(0usize);
    let mut progress = |done: usize, _: usize| tick.set(done);
    let mut hooks = Hooks {
        progress: &mut progress,
        reset_peak: &|| {},
        peak: &|| Some(tick.get() as u64),
    };
    precision(&scene(), &plan(4, &[3, 4]), &order, &mut hooks).unwrap();
    let peak_at = |f: &str| {
        let text = std::fs::read_to_string(order.join("parts").join(f)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["peak_bytes"].as_u64().unwrap()
    };
    assert_eq!(peak_at("seed-3-published.json"), 1);
    assert!(peak_at("seed-4-published.json") >= 4);
    let _ = std::fs::remove_dir_all(&order);

    assert!(published.non_tie > 0);
    assert_eq!(
        published.agree, published.non_tie,
        "published replays its own recording"
    );
    assert!(
        converged.field_error_u <= 1e-8,
        "{}",
        converged.field_error_u
    );
    assert!(
        converged.field_error_def <= 1e-8,
        "{}",
        converged.field_error_def
    );
    assert!(linear.field_error_u >= converged.field_error_u);
    assert!(linear.field_error_u < 0.1, "{}", linear.field_error_u);

    // Finals against plain runs of each seed and mode.
    for (res, mode) in results.iter().zip([
        (SolverMode::Published, 1e-6),
        (SolverMode::Converged, 1e-10),
        (SolverMode::Linear, 1e-6),
    ]) {
        assert_eq!(res.finals.len(), 2);
        assert_eq!(res.seconds.len(), 2 * 4);
        for (k, seed) in [3u64, 4].into_iter().enumerate() {
            let mut s = scene();
            s.run.seed = seed;
            s.solver.mode = mode.0;
            s.solver.tolerance = mode.1;
            let mut b = Native::new(&s);
            let mut sink = VecSink { rows: Vec::new() };
            coupling::run(&s, &mut b, &mut sink, &AtomicBool::new(false)).unwrap();
            let last = sink.rows.last().unwrap();
            let c = &last.counts;
            assert_eq!(
                res.finals[k][..3],
                [c.vertical as f64, c.horizontal as f64, c.diagonal as f64],
                "{} seed {seed}",
                res.label
            );
        }
    }

    // Every part present: nothing is run again.
    let csv = precision_csv(&results);
    let again = precision_csv(&bench(&dir, 4).unwrap());
    assert_eq!(again, csv);

    // Split over runs given parts of the seed range (`--first-seed`), in another directory:
    // the whole range then reads every part and gives the same CSV but for the timings.
    let split = tmp("split");
    bench_seeds(&split, 4, &[4]).unwrap();
    assert!(!split.join("parts/seed-3-published.json").exists());
    bench_seeds(&split, 4, &[3]).unwrap();
    let joined = precision_csv(&bench(&split, 4).unwrap());
    assert_eq!(without_timings(&joined), without_timings(&csv));
    let _ = std::fs::remove_dir_all(&split);

    // Parts deleted: computed again, the rest read.
    let parts = dir.join("parts");
    for f in [
        "seed-4-linear.json",
        "field-converged-1e-10.json",
        "reference/trajectory.jsonl",
    ] {
        std::fs::remove_file(parts.join(f)).unwrap();
    }
    let resumed = precision_csv(&bench(&dir, 4).unwrap());
    assert_eq!(without_timings(&resumed), without_timings(&csv));
    let lines: Vec<&str> = csv.lines().collect();
    let resumed_lines: Vec<&str> = resumed.lines().collect();
    // The published and converged seed runs were read, timings and all.
    assert_eq!(resumed_lines[1], lines[1]);
    assert_eq!(resumed_lines[2], lines[2]);

    // Another benchmark's parts are refused.
    let e = bench(&dir, 3).unwrap_err();
    assert!(e.contains("--steps differs") && e.contains("parts"), "{e}");

    // A damaged part names its file.
    std::fs::write(parts.join("seed-3-published.json"), b"{\"seconds\": [1.0,").unwrap();
    let e = bench(&dir, 4).unwrap_err();
    assert!(e.contains("seed-3-published.json"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
