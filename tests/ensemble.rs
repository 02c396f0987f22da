//! `abm-fenicsx ensemble`, run as the release binary on a small scene (n = 12, 20 cells):
//! - a seed's run inside an ensemble is the plain `run` of the same scene and seed: the same
//!   trajectory file byte for byte and the same timeseries but for the wall time (the expected
//!   values are that plain run, made here);
//! - `ensemble.csv` holds the mean, sample standard deviation and standard error over seeds of
//!   the runs' own `timeseries.csv`, recomputed here from those files with our own CSV parsing;
//! - killing the whole ensemble (SIGKILL to its process group) part-way and running the command
//!   again gives the `ensemble.csv` of an uninterrupted ensemble: counts exactly, the other
//!   columns to 1e-9 relative (kept factorizations are not checkpointed, so solves after a
//!   resume make other roundoff; `tests/resume.rs`), solver effort (`newton_iterations`,
//!   `wall_seconds`) not compared;
//! - `--emit slurm` writes a script that passes `bash -n`, has one array task per run, whose
//!   per-task command is the one the local runner logged for that run, and whose task run by
//!   hand (`SLURM_ARRAY_TASK_ID`) gives that run's trajectory;
//! - a bad `--set` (unknown key, out of range) fails before any run starts, in one line naming
//!   the key;
//! - a run that fails numerically (traction 5 on this sheet: the solver's own diagnosis, no
//!   expected value of ours) does not stop the next one, the summary names it with its cause
//!   and the command exits non-zero; the same command again does not start it (its log keeps
//!   one attempt) and says so, and `--retry-failed` does (a second attempt, the same cause);
//! - `--status DIR` lists each run as its files have it: not started before any run, the failed
//!   run after the step of its last row with the summary's cause, the killed ensemble's runs at
//!   the step of their checkpoints (read here from each checkpoint's header line); read in part
//!   (`| head -1`) it ends with status 0 and nothing on stderr.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const EXE: &str = env!("CARGO_BIN_EXE_abm-fenicsx");

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("abm-fenicsx-ensemble-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene_text(n: usize, steps: usize, traction: f64, seed: u64) -> String {
    format!(
        "name = \"small\"\n[run]\nsteps = {steps}\ndt = 1e-3\nseed = {seed}\n[mesh]\nn = {n}\n\
         [cells]\ncount = 20\ntraction = {traction:e}\n[output]\nfields_every = 1000\n"
    )
}

fn abm(args: &[&str]) -> Output {
    Command::new(EXE).args(args).output().unwrap()
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "status {}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CSV file as header names and rows of fields (our own parsing).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// The timeseries without its `wall_seconds` column.
fn timeseries_but_wall(path: &Path) -> Vec<Vec<String>> {
    let (h, rows) = csv(path);
    let w = column(&h, "wall_seconds");
    rows.into_iter()
        .map(|mut r| {
            r.remove(w);
            r
        })
        .collect()
}

#[test]
fn runs_are_plain_runs_and_the_statistics_are_theirs() {
    let d = tmp("plain");
    std::fs::write(d.join("small.toml"), scene_text(12, 5, 1e-3, 1)).unwrap();
    let ens = d.join("ens");
    let out = abm(&[
        "ensemble",
        d.join("small.toml").to_str().unwrap(),
        "--seeds",
        "1-3",
        "--set",
        "cells.traction=1e-3,4e-3",
        "--output",
        ens.to_str().unwrap(),
        "--quiet",
    ]);
    ok(&out);

    // a plain run of one combination and seed
    std::fs::write(d.join("plain.toml"), scene_text(12, 5, 4e-3, 2)).unwrap();
    let plain = d.join("plain");
    ok(&abm(&[
        "run",
        d.join("plain.toml").to_str().unwrap(),
        "--output",
        plain.to_str().unwrap(),
        "--quiet",
    ]));
    let inside = ens.join("cells.traction=4e-3").join("seed-2");
    assert_eq!(
        std::fs::read(inside.join("trajectory.jsonl")).unwrap(),
        std::fs::read(plain.join("trajectory.jsonl")).unwrap()
    );
    assert_eq!(
        timeseries_but_wall(&inside.join("timeseries.csv")),
        timeseries_but_wall(&plain.join("timeseries.csv"))
    );

    // the statistics, recomputed from the runs' files
    let (eh, erows) = csv(&ens.join("ensemble.csv"));
    assert_eq!(erows.len(), 2 * 6, "2 combinations × rows 0..=5");
    for traction in ["1e-3", "4e-3"] {
        let label = format!("cells.traction={traction}");
        let runs: Vec<(Vec<String>, Vec<Vec<String>>)> = (1..=3)
            .map(|s| {
                csv(&ens
                    .join(&label)
                    .join(format!("seed-{s}"))
                    .join("timeseries.csv"))
            })
            .collect();
        let th = &runs[0].0;
        for (k, name) in th.iter().enumerate().skip(1) {
            for step in 0..=5usize {
                let x: Vec<f64> = runs.iter().map(|r| r.1[step][k].parse().unwrap()).collect();
                let mean = x.iter().sum::<f64>() / 3.0;
                let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / 2.0;
                let se = (var / 3.0).sqrt();
                let row = erows
                    .iter()
                    .find(|r| r[0] == label && r[1] == step.to_string())
                    .unwrap();
                assert_eq!(row[column(&eh, "n")], "3");
                let got_mean: f64 = row[column(&eh, &format!("{name}_mean"))].parse().unwrap();
                let got_se: f64 = row[column(&eh, &format!("{name}_se"))].parse().unwrap();
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-300;
                assert!(
                    close(got_mean, mean),
                    "{label} step {step} {name}: {got_mean} vs {mean}"
                );
                assert!(
                    close(got_se, se),
                    "{label} step {step} {name} se: {got_se} vs {se}"
                );
            }
        }
    }
    // the seeds differ, so the statistics are not trivial
    let v = column(&eh, "vertical_sd");
    assert!(erows.iter().any(|r| r[v].parse::<f64>().unwrap() > 0.0));
    let _ = std::fs::remove_dir_all(&d);
}

/// The rows of an ensemble.csv keyed by (combination, step): column name → field.
fn ensemble_table(path: &Path) -> BTreeMap<(String, String), BTreeMap<String, String>> {
    let (h, rows) = csv(path);
    rows.into_iter()
        .map(|r| {
            let key = (r[0].clone(), r[1].clone());
            (key, h.iter().cloned().zip(r).collect())
        })
        .collect()
}

#[test]
fn a_killed_ensemble_run_again_gives_the_uninterrupted_statistics() {
    use std::os::unix::process::CommandExt;
    let d = tmp("kill");
    std::fs::write(d.join("s.toml"), scene_text(24, 24, 1e-3, 1)).unwrap();
    let args = |dir: &Path| -> Vec<String> {
        [
            "ensemble",
            d.join("s.toml").to_str().unwrap(),
            "--seeds",
            "1-4",
            "--jobs",
            "2",
            "--output",
            dir.to_str().unwrap(),
            "--quiet",
        ]
        .map(String::from)
        .to_vec()
    };
    let whole = d.join("whole");
    ok(&Command::new(EXE).args(args(&whole)).output().unwrap());

    let killed = d.join("killed");
    let mut child = Command::new(EXE)
        .args(args(&killed))
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // wait until the first run is well under way (a checkpoint past a few steps), then kill
    // the ensemble and its runs at once, as a killed job would be
    let ck = killed.join("seed-1").join("timeseries.csv");
    let t0 = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(&ck).map_or(0, |t| t.lines().count());
        if rows > 8 || t0.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pgid = child.id() as i32;
    // SAFETY: kill(2) of the child's own process group with a valid signal.
    unsafe {
        libc::kill(-pgid, libc::SIGKILL);
    }
    let _ = child.wait();
    let partial = std::fs::read_to_string(killed.join("seed-4").join("timeseries.csv"))
        .map_or(0, |t| t.lines().count());
    assert!(
        partial < 26,
        "the ensemble was killed after it had finished"
    );
    // --status: each run as its checkpoint's header line (parsed here) has it
    let status = abm(&["ensemble", "--status", killed.to_str().unwrap()]);
    ok(&status);
    let text = String::from_utf8_lossy(&status.stdout).to_string();
    let mut tally = [0usize; 3];
    for seed in 1..=4 {
        let ck = std::fs::read(killed.join(format!("seed-{seed}")).join("checkpoint.bin"));
        let step = ck.ok().map(|b| {
            let head = String::from_utf8_lossy(&b[..b.iter().position(|&c| c == b'\n').unwrap()])
                .to_string();
            let at = head.find("\"step\":").unwrap() + 7;
            head[at..]
                .split(',')
                .next()
                .unwrap()
                .parse::<usize>()
                .unwrap()
        });
        let (line, k) = match step {
            Some(24) => ("finished (24 steps)".to_string(), 0),
            Some(s) => (format!("at step {s} of 24 (stopped, or running now)"), 1),
            None => ("not started".to_string(), 2),
        };
        tally[k] += 1;
        assert!(text.contains(&format!("seed-{seed}: {line}\n")), "{text}");
    }
    assert!(tally[1] >= 1, "no run was part-way: {text}");
    assert!(
        text.contains(&format!(
            "4 runs in {}: {} finished, {} at a step before the last, {} not started, 0 failed",
            killed.display(),
            tally[0],
            tally[1],
            tally[2]
        )),
        "{text}"
    );
    // seed 1 as if begun by another build: planned again, it keeps the line naming that build
    // (and, resumed, adds one naming this one)
    let scene1 = killed.join("seed-1").join("scene.toml");
    let text = std::fs::read_to_string(&scene1).unwrap();
    let (first, body) = text.split_once('\n').unwrap();
    assert!(
        first.starts_with("# the scene as run by abm-fenicsx "),
        "{first}"
    );
    let earlier =
        "# the scene as run by abm-fenicsx 0.0.9 (commit feedfacefeed), every default filled in";
    std::fs::write(&scene1, format!("{earlier}\n{body}")).unwrap();
    let rows1 = std::fs::read_to_string(killed.join("seed-1").join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    ok(&Command::new(EXE).args(args(&killed)).output().unwrap());
    let header: Vec<String> = std::fs::read_to_string(&scene1)
        .unwrap()
        .lines()
        .take_while(|l| l.starts_with('#'))
        .map(String::from)
        .collect();
    assert_eq!(header[0], earlier, "{header:?}");
    let version = String::from_utf8(abm(&["--version"]).stdout).unwrap();
    let this = version.trim().trim_start_matches("abm-fenicsx ");
    if rows1 < 26 {
        // killed before its last row: resumed by this build
        assert!(
            header[1].starts_with("# resumed after step ") && header[1].ends_with(this),
            "{header:?}"
        );
    }

    let a = ensemble_table(&whole.join("ensemble.csv"));
    let b = ensemble_table(&killed.join("ensemble.csv"));
    assert_eq!(a.len(), 25);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (key, ra) in &a {
        let rb = &b[key];
        for (name, va) in ra {
            if name.starts_with("wall_seconds") || name.starts_with("newton_iterations") {
                continue;
            }
            let vb = &rb[name];
            let exact = [
                "vertical",
                "horizontal",
                "diagonal",
                "moved",
                "reverted",
                "n",
            ]
            .iter()
            .any(|c| name == c || name.starts_with(&format!("{c}_")));
            if exact || name == "combination" || name == "step" {
                assert_eq!(va, vb, "{key:?} {name}");
            } else if !va.is_empty() || !vb.is_empty() {
                let (x, y): (f64, f64) = (va.parse().unwrap(), vb.parse().unwrap());
                assert!(
                    (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-14,
                    "{key:?} {name}: {x} vs {y}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_slurm_array_runs_the_local_runners_commands() {
    let d = tmp("slurm");
    std::fs::write(d.join("s.toml"), scene_text(12, 4, 1e-3, 1)).unwrap();
    let sweep = ["--seeds", "3,5", "--set", "material.law=neo-hooke,gent"];
    let run = |dir: &Path, extra: &[&str]| {
        let mut a = vec![
            "ensemble",
            d.join("s.toml").to_str().unwrap().to_string().leak(),
        ];
        a.extend(sweep);
        a.extend([
            "--output",
            dir.to_str().unwrap().to_string().leak(),
            "--quiet",
        ]);
        a.extend(extra);
        abm(&a)
    };
    let slurm_dir = d.join("slurm-ens");
    ok(&run(&slurm_dir, &["--emit", "slurm"]));
    let script = slurm_dir.join("slurm").join("ensemble.sbatch");
    let check = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "bash -n: {}",
        String::from_utf8_lossy(&check.stderr)
    );
    for f in ["aggregate.sbatch", "submit.sh"] {
        let p = slurm_dir.join("slurm").join(f);
        assert!(
            Command::new("bash")
                .arg("-n")
                .arg(&p)
                .status()
                .unwrap()
                .success(),
            "{f}"
        );
    }
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --array=0-3\n"), "{text}");
    // the task lines, in order
    let tasks: Vec<String> = text
        .split("tasks=(\n")
        .nth(1)
        .unwrap()
        .split("\n)")
        .next()
        .unwrap()
        .lines()
        .map(|l| l.trim().trim_matches('\'').to_string())
        .collect();
    assert_eq!(tasks.len(), 4);
    // nothing has run yet
    assert!(!slurm_dir
        .join("material.law=gent/seed-5/timeseries.csv")
        .exists());

    // the local runner on the same plan logs the commands it ran: the same, for the same dirs
    let local_dir = d.join("local-ens");
    ok(&run(&local_dir, &[]));
    let runs = [
        "material.law=neo-hooke/seed-3",
        "material.law=neo-hooke/seed-5",
        "material.law=gent/seed-3",
        "material.law=gent/seed-5",
    ];
    for (task, run_dir) in tasks.iter().zip(runs) {
        let log = std::fs::read_to_string(local_dir.join(run_dir).join("ensemble.log")).unwrap();
        let logged = log.lines().next().unwrap().strip_prefix("$ ").unwrap();
        let local_root = local_dir.to_str().unwrap();
        let slurm_root = slurm_dir.to_str().unwrap();
        assert_eq!(logged.replace(local_root, slurm_root), *task);
    }
    // task 2 run by hand, as Slurm would run it
    let status = Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        std::fs::read(slurm_dir.join(runs[2]).join("trajectory.jsonl")).unwrap(),
        std::fs::read(local_dir.join(runs[2]).join("trajectory.jsonl")).unwrap()
    );
    // the aggregation of what ran
    ok(&abm(&[
        "ensemble",
        "--aggregate",
        slurm_dir.to_str().unwrap(),
    ]));
    let (_, rows) = csv(&slurm_dir.join("ensemble.csv"));
    assert_eq!(rows.len(), 5, "one combination with one seed, rows 0..=4");
    assert!(rows
        .iter()
        .all(|r| r[0] == "material.law=gent" && r[2] == "1"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_set_fails_before_any_run_naming_the_key() {
    let d = tmp("bad");
    std::fs::write(d.join("s.toml"), scene_text(12, 4, 1e-3, 1)).unwrap();
    for (set, key) in [
        ("cells.tracton=1e-3", "cells.tracton"),
        ("cells.traction=1e-3,-1", "cells.traction"),
        ("material.law=rubber", "material.law"),
        ("mesh.n=0", "mesh.n"),
    ] {
        let dir = d.join("out");
        let out = abm(&[
            "ensemble",
            d.join("s.toml").to_str().unwrap(),
            "--seeds",
            "1-2",
            "--set",
            set,
            "--output",
            dir.to_str().unwrap(),
        ]);
        assert!(!out.status.success(), "{set}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(key), "{set}: {err}");
        assert!(!dir.exists(), "{set}: a run directory was made");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failed_run_does_not_stop_the_others_and_is_not_run_again() {
    let d = tmp("failed");
    std::fs::write(d.join("s.toml"), scene_text(12, 3, 1e-3, 1)).unwrap();
    let dir = d.join("ens");
    let run = |extra: &[&str]| {
        let mut a = vec![
            "ensemble",
            d.join("s.toml").to_str().unwrap().to_string().leak(),
            "--seeds",
            "1",
            "--set",
            "cells.traction=5,1e-3",
            "--jobs",
            "1",
            "--output",
            dir.to_str().unwrap().to_string().leak(),
            "--quiet",
        ];
        a.extend(extra);
        abm(&a)
    };
    let bad = dir.join("cells.traction=5").join("seed-1");
    let good = dir.join("cells.traction=1e-3").join("seed-1");
    let attempts = || {
        std::fs::read_to_string(bad.join("ensemble.log"))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("$ "))
            .count()
    };
    let status = || {
        let o = abm(&["ensemble", "--status", dir.to_str().unwrap()]);
        ok(&o);
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    // planned (the Slurm scripts written), nothing run: both runs not started
    ok(&run(&["--emit", "slurm"]));
    assert_eq!(
        status(),
        format!(
            "cells.traction=5/seed-1: not started\ncells.traction=1e-3/seed-1: not started\n\
             2 runs in {}: 0 finished, 0 at a step before the last, 2 not started, 0 failed\n",
            dir.display()
        )
    );
    let first = run(&[]);
    assert!(!first.status.success());
    let err = String::from_utf8_lossy(&first.stderr);
    let line = format!("failed: {}: solve failed at step", bad.display());
    assert!(err.contains(&line), "{err}");
    // the failing run came first in plan order (one at a time): the next one still ran
    assert_eq!(timeseries_but_wall(&good.join("timeseries.csv")).len(), 4);
    assert_eq!(attempts(), 1);
    let cause = err
        .lines()
        .find(|l| l.starts_with(&line))
        .unwrap()
        .to_string();
    // --status: the failed run after the step of its last good row (here none: it fails in
    // the initial solve), with the summary's cause
    let good_rows = timeseries_but_wall(&bad.join("timeseries.csv")).len();
    let when = match good_rows {
        0 => "before its first checkpoint".to_string(),
        k => format!("after step {} of 3", k - 1),
    };
    let why = cause.splitn(3, ": ").nth(2).unwrap();
    assert_eq!(
        status(),
        format!(
            "cells.traction=5/seed-1: failed {when}: {why}\n\
             cells.traction=1e-3/seed-1: finished (3 steps)\n\
             2 runs in {}: 1 finished, 0 at a step before the last, 0 not started, 1 failed\n",
            dir.display()
        )
    );

    let again = run(&[]);
    assert!(!again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        err.contains(&cause.replacen("failed:", "failed (before; not run again):", 1)),
        "{err}"
    );
    assert!(err.contains("--retry-failed"), "{err}");
    assert_eq!(attempts(), 1, "a run that failed before was started again");

    let retry = run(&["--retry-failed"]);
    assert!(!retry.status.success());
    assert!(String::from_utf8_lossy(&retry.stderr).contains(&cause));
    assert_eq!(attempts(), 2);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn status_read_in_part_ends_quietly() {
    // a plan of 20000 runs never started (its listing is larger than a pipe's buffer), read
    // one line and the pipe closed, as `| head -1` does: the command ends with status 0 and
    // nothing on stderr
    use std::io::{BufRead, BufReader};
    let d = tmp("status-pipe");
    let mut plan = String::from("scene = \"x\"\nsteps = 3\nkeys = []\n");
    for k in 0..20000 {
        plan += &format!("[[run]]\ncombination = []\nseed = {k}\ndir = \"seed-{k}\"\n");
    }
    std::fs::write(d.join("ensemble.toml"), plan).unwrap();
    let mut child = Command::new(EXE)
        .args(["ensemble", "--status", d.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first, "seed-0: not started\n");
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
    let _ = std::fs::remove_dir_all(&d);
}
