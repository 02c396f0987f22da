//! Trajectory files for `replay`, mutated systematically (issue 11, "Bad input, tried
//! systematically"): the published seed-30 recording
//! (`tests/data/abm_elastic_nh_plane_stress_seed30`, 21 lines of 500 cells; tests/data/README.md) with one line made malformed (cut short, junk,
//! not UTF-8, a key missing, unknown or of the wrong type), a cell unknown to the lattice (off
//! it, on a corner, on another cell, an orientation code outside 1–4), a cell dropped or added,
//! a wrong step number or two lines swapped, after up to three blank lines (so that line numbers
//! are the file's, not the records'). Seeded and repeatable; read by `app::replay::read_recording`,
//! the check `replay` makes before any solve.
//!
//! Expected: every mutation is an error, one line, naming the file and the line the mutation
//! is on (a wrong count on the first line is found on the second, which disagrees with it).
//! The unmutated recording reads back as `read_trajectory` gives it (the control). The binary
//! refuses a few of them before any solve, and a damaged `vertex_u.csv` beside the recording is
//! refused naming its line.

mod common;

use abm_fenicsx::app::replay::{read_recording, replay_file};
use abm_fenicsx::config::Scene;
use abm_fenicsx::io::read_trajectory;
use common::fuzz::{binary_fails, one_line_naming, runner, temp_dir};
use common::reference_dir;
use proptest::prelude::*;
use serde_json::{json, Value};
use std::path::Path;

const N: u64 = 100;

fn recording() -> (Scene, Vec<String>) {
    let dir = reference_dir();
    let scene = Scene::load(dir.join("scene.toml")).unwrap();
    let text = std::fs::read_to_string(dir.join("trajectory.jsonl")).unwrap();
    (scene, text.lines().map(String::from).collect())
}

/// The cells array of a line.
fn cells(line: &mut Value) -> &mut Vec<Value> {
    line["cells"].as_array_mut().unwrap()
}

/// Line `k` (0-based record) changed by mutation `kind` (choices `a`, `b`); the record whose
/// line the error must name.
fn mutate(lines: &mut [String], kind: usize, k: usize, a: usize, b: usize) -> usize {
    let mut v: Value = serde_json::from_str(&lines[k]).unwrap();
    let c = a % cells(&mut v).len();
    let n = N as usize;
    let mut record = k;
    match kind {
        0 => {
            let len = 1 + a % (lines[k].len() - 1);
            lines[k].truncate(len);
            return k;
        }
        1 => {
            let junk = [
                "junk",
                "{",
                "[]",
                "null",
                "{\"step\": 1,",
                "\u{0}\u{1}",
                "42",
            ];
            lines[k] = junk[b % junk.len()].into();
            return k;
        }
        2 => {
            // a marker that `check` turns into a byte that is not UTF-8
            let at = a % lines[k].len();
            lines[k].insert(at, '\u{1}');
            return k;
        }
        3 => {
            let key = ["step", "cells"][b % 2];
            v.as_object_mut().unwrap().remove(key);
        }
        4 => {
            v["extra"] = json!(b);
        }
        5 => {
            let bad = [
                json!("3"),
                json!(-1),
                json!(1.5),
                json!(null),
                json!({"a": 1}),
                json!(true),
            ];
            let key = ["step", "cells"][a % 2];
            v[key] = bad[b % bad.len()].clone();
        }
        6 => cells(&mut v)[c][b % 2] = json!(n + 1 + b % 1_000_000),
        7 => {
            let corner = [(0, 0), (0, n), (n, 0), (n, n)][b % 4];
            cells(&mut v)[c] = json!([corner.0, corner.1, 1]);
        }
        8 => {
            let other = cells(&mut v)[(c + 1 + b % 499) % 500].clone();
            cells(&mut v)[c] = other;
        }
        9 => {
            let code = [0, 5, 6, 255, 256, 1000, -1][b % 7];
            cells(&mut v)[c][2] = json!(code);
        }
        10 => {
            cells(&mut v).remove(c);
            record = k.max(1);
        }
        11 => {
            // an interior position no cell of the line holds
            let taken: Vec<Value> = cells(&mut v).iter().map(|x| json!([x[0], x[1]])).collect();
            let free = (0..)
                .map(|t: usize| (1 + (a + t) % (n - 1), 1 + (b + 7 * t) % (n - 1)))
                .find(|p| !taken.contains(&json!([p.0, p.1])))
                .unwrap();
            cells(&mut v).push(json!([free.0, free.1, 1]));
            record = k.max(1);
        }
        12 => v["step"] = json!(k + 1 + b % 1000),
        _ => {
            let j = if k + 1 < lines.len() { k + 1 } else { k - 1 };
            lines.swap(k, j);
            return k.min(j);
        }
    }
    lines[k] = serde_json::to_string(&v).unwrap();
    record
}

const KINDS: usize = 14;

fn check(
    dir: &Path,
    scene: &Scene,
    base: &[String],
    case: (usize, usize, usize, usize, usize),
) -> Result<(), String> {
    let (kind, k, a, b, blanks) = case;
    let mut lines = base.to_vec();
    let k = k % lines.len();
    let record = mutate(&mut lines, kind, k, a, b);
    let mut text = "\n".repeat(blanks);
    text.push_str(&lines.join("\n"));
    text.push('\n');
    let mut bytes = text.into_bytes();
    if kind == 2 {
        // the marker becomes a lone continuation byte: not UTF-8
        bytes
            .iter_mut()
            .filter(|b| **b == 1)
            .for_each(|b| *b = 0x80);
    }
    let path = dir.join("trajectory.jsonl");
    std::fs::write(&path, &bytes).unwrap();
    let line = blanks + record + 1;
    match read_recording(scene, &path) {
        Ok(_) => Err(format!("kind {kind} on record {k}: read without error")),
        Err(e) => {
            let msg = e.to_string();
            one_line_naming(&msg, &path)?;
            let at = format!("{}:{line}: ", path.display());
            if msg.contains(&at) {
                Ok(())
            } else {
                Err(format!(
                    "kind {kind} on record {k}: {msg} does not name line {line}"
                ))
            }
        }
    }
}

#[test]
fn mutated_trajectories_fail_with_one_line_naming_file_and_line() {
    let (scene, base) = recording();
    let dir = temp_dir("traj");
    // the control: the recording as it is reads back as read_trajectory gives it
    let path = reference_dir().join("trajectory.jsonl");
    let (lines, lists) = read_recording(&scene, &path).unwrap();
    assert_eq!(lines, (1..=21).collect::<Vec<_>>());
    let plain: Vec<_> = read_trajectory(&path)
        .unwrap()
        .into_iter()
        .map(|r| r.1)
        .collect();
    assert_eq!(lists, plain);

    let strategy = (
        0..KINDS,
        0..base.len(),
        any::<usize>(),
        any::<usize>(),
        0..=3usize,
    );
    let t = std::time::Instant::now();
    runner(2000, 3)
        .run(&strategy, |case| {
            check(&dir, &scene, &base, case).map_err(TestCaseError::fail)
        })
        .unwrap();
    // every kind on the first, a middle and the last line
    for kind in 0..KINDS {
        for k in [0, 10, base.len() - 1] {
            check(&dir, &scene, &base, (kind, k, 3 * k + kind, kind, kind % 3)).unwrap();
        }
    }
    eprintln!("2000 random cases + {} in {:?}", 3 * KINDS, t.elapsed());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn empty_recording_and_binary_replay_are_refused() {
    let (scene, base) = recording();
    let dir = temp_dir("traj-bin");
    let path = dir.join("trajectory.jsonl");
    std::fs::write(&path, "\n\n").unwrap();
    let msg = read_recording(&scene, &path).unwrap_err().to_string();
    assert_eq!(
        msg,
        format!("{}: no recorded step (an empty trajectory)", path.display())
    );

    let scene_file = reference_dir().join("scene.toml");
    let out = dir.join("out");
    for (kind, k) in [(6, 4), (10, 7), (0, 20)] {
        let mut lines = base.clone();
        let record = mutate(&mut lines, kind, k, 11, 5);
        std::fs::write(&path, lines.join("\n")).unwrap();
        let at = format!("{}:{}: ", path.display(), record + 1);
        let args = [
            "replay",
            scene_file.to_str().unwrap(),
            path.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ];
        binary_fails(&args, &[&at]);
    }
    assert!(!out.exists(), "nothing is written for a refused recording");

    // a vertex_u.csv beside the recording: a step past its last, a short line, junk in a number
    std::fs::write(&path, base.join("\n")).unwrap();
    let vu = dir.join("vertex_u.csv");
    let stop = std::sync::atomic::AtomicBool::new(false);
    for (body, line) in [
        ("999999,0,0,0,0", 2),
        ("0,0,0,0,0\n1,2,3", 3),
        ("0,0,0,x,0", 2),
    ] {
        std::fs::write(&vu, format!("step,i,j,ux,uy\n{body}\n")).unwrap();
        let e = replay_file(&scene, &path, &stop).unwrap_err().to_string();
        one_line_naming(&e, &vu).unwrap();
        assert!(e.contains(&format!("vertex_u.csv:{line}: ")), "{e}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A list the step's proposals cannot explain (the first cell of line 2 put on a free position
/// two or more squares away; a move is one square) passes the line checks and is found while
/// replaying step 1: the error names the file and line 2 too.
#[test]
fn an_unexplained_move_is_found_while_replaying_and_names_its_line() {
    let (mut scene, base) = recording();
    let dir = temp_dir("traj-move");
    let path = dir.join("trajectory.jsonl");
    let mut v: Value = serde_json::from_str(&base[1]).unwrap();
    let taken: Vec<Value> = cells(&mut v).iter().map(|x| json!([x[0], x[1]])).collect();
    let (i, j) = (
        cells(&mut v)[0][0].as_u64().unwrap(),
        cells(&mut v)[0][1].as_u64().unwrap(),
    );
    let far = (1..N)
        .flat_map(|a| (1..N).map(move |b| (a, b)))
        .find(|&(a, b)| a.abs_diff(i).max(b.abs_diff(j)) >= 2 && !taken.contains(&json!([a, b])))
        .unwrap();
    cells(&mut v)[0] = json!([far.0, far.1, 1]);
    let mut lines = base.clone();
    lines[1] = serde_json::to_string(&v).unwrap();
    std::fs::write(&path, lines.join("\n")).unwrap();
    read_recording(&scene, &path).unwrap();
    scene.output_dir = dir.join("out");
    let stop = std::sync::atomic::AtomicBool::new(false);
    let e = replay_file(&scene, &path, &stop).unwrap_err().to_string();
    one_line_naming(&e, &path).unwrap();
    assert!(
        e.contains(&format!("{}:2: step 1: ", path.display())),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
