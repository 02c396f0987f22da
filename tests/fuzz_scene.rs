//! Scene files, mutated systematically (issue 11, "Bad input, tried systematically"): every
//! paper scene in `configs/paper/` with one mutation each (a value of another type, NaN, inf,
//! huge, negative or zero as text, an unknown key or section, a missing key, header or
//! section, a duplicated key, bytes that are not UTF-8, junk, a truncation, harmless
//! whitespace, an empty file), loaded through `app::scene::load_scene` as every command
//! does, seeded and repeatable. Never a panic; an error is one line naming the file and, where there is one, the
//! key (or the TOML syntax error's line).
//!
//! Which mutations must fail comes from INTERFACE.md and MODEL.md, written out here, not from
//! the validator: every float must be finite; a negative value is meaningless for every float
//! but `stretch.strain_max`, which is a compression down to -1 (where the top edge reaches the
//! bottom one; the values put in are -1 and -1e300); integers are counts (no sign, no fraction), and zero
//! is meaningless for `mesh.n`, `run.substeps`, `solver.max_iterations` and the output
//! intervals; enumerations take their names only; a missing key or table is its default
//! (compared with `Scene::default()` and `SolventCfg::default()`), and so is every key of an
//! empty file; i64::MAX is refused only where
//! it would allocate (`mesh.n`: the memory estimate, `cells.count`: the lattice) and loads
//! promptly elsewhere. The binary is run on a few of them too.

mod common;

use abm_fenicsx::app::scene::load_scene;
use abm_fenicsx::config::{Scene, SolventCfg};
use common::fuzz::{binary_fails, one_line_naming, runner, temp_dir};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

const CASES: u32 = 3000;

/// A `key = value` line of a scene file.
#[derive(Debug, Clone)]
struct KeyLine {
    line: usize,
    /// The table ("" at the top level).
    table: String,
    key: String,
    value: toml::Value,
}

impl KeyLine {
    fn path(&self) -> String {
        if self.table.is_empty() {
            self.key.clone()
        } else {
            format!("{}.{}", self.table, self.key)
        }
    }
}

/// The paper scenes: (file, its lines, its key lines, its table header lines (line, name)).
struct Source {
    lines: Vec<String>,
    keys: Vec<KeyLine>,
    headers: Vec<(usize, String)>,
}

fn sources() -> Vec<Source> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "{}", files.len());
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            let parsed: toml::Table = text.parse().unwrap();
            let lines: Vec<String> = text.lines().map(String::from).collect();
            let (mut keys, mut headers, mut table) = (Vec::new(), Vec::new(), String::new());
            for (k, l) in lines.iter().enumerate() {
                let t = l.trim();
                if let Some(name) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
                    table = name.to_string();
                    headers.push((k, table.clone()));
                } else if let Some((key, _)) = t.split_once('=').filter(|_| !t.starts_with('#')) {
                    let key = key.trim().to_string();
                    let value = if table.is_empty() {
                        parsed[&key].clone()
                    } else {
                        parsed[&table][&key].clone()
                    };
                    keys.push(KeyLine {
                        line: k,
                        table: table.clone(),
                        key,
                        value,
                    });
                }
            }
            Source {
                lines,
                keys,
                headers,
            }
        })
        .collect()
}

/// What a mutated file must give.
#[derive(Debug)]
enum Expect {
    /// An error naming all of these.
    Err(Vec<String>),
    /// Loads; the scene as TOML has `value` at `key` (None: just loads).
    Ok(Option<(String, toml::Value)>),
    /// No panic; an error is one line naming the file.
    Either,
}

fn err(needles: &[&str]) -> Expect {
    Expect::Err(needles.iter().map(|s| s.to_string()).collect())
}

/// The values put in for a key, as text, and whether each must fail at that key.
fn bad_value(kl: &KeyLine, pick: usize) -> (String, bool) {
    let key = kl.path();
    let zero_ok = ["run.steps", "run.seed", "cells.count"];
    let huge_ok = [
        "run.steps",
        "run.seed",
        "run.substeps",
        "solver.max_iterations",
        "output.fields_every",
        "output.trajectory_every",
    ];
    let enumerations = [
        "run.backend",
        "material.law",
        "material.kinematics",
        "solvent.dynamics",
        "solver.mode",
    ];
    let wrong_type = ["\"text\"", "true", "[1.0, 2.0]", "{ x = 1 }", "1979-05-27"];
    match &kl.value {
        toml::Value::Float(_) => {
            let all = [
                "nan", "+nan", "inf", "-inf", "1e400", "-1.0", "-1e300", "\"1.0\"",
            ];
            let v = *[&all[..], &wrong_type[1..]]
                .concat()
                .get(pick % 12)
                .unwrap();
            (v.to_string(), true)
        }
        toml::Value::Integer(_) => {
            let all = [
                "-1",
                "1.5",
                "nan",
                "inf",
                "\"3\"",
                "0",
                "9223372036854775807",
                "-9223372036854775808",
                "1e400",
            ];
            let v = *[&all[..], &wrong_type[..]].concat().get(pick % 14).unwrap();
            let fails = match v {
                "0" => !zero_ok.contains(&key.as_str()),
                "9223372036854775807" => !huge_ok.contains(&key.as_str()),
                _ => true,
            };
            (v.to_string(), fails)
        }
        _ => {
            let all = ["5", "nan", "-1.5", "true", "[\"a\"]", "\"bogus\""];
            let v = all[pick % all.len()];
            let fails = v != "\"bogus\"" || enumerations.contains(&key.as_str());
            (v.to_string(), fails)
        }
    }
}

/// The default value of `key` in a scene written by `to_toml` (every table present).
fn default_of(table: &str, key: &str) -> Option<toml::Value> {
    let scene = Scene {
        solvent: Some(SolventCfg::default()),
        ..Scene::default()
    };
    let t: toml::Table = scene.to_toml().unwrap().parse().unwrap();
    t.get(table)?.get(key).cloned()
}

fn write_lines(lines: &[String]) -> Vec<u8> {
    let mut s = lines.join("\n");
    s.push('\n');
    s.into_bytes()
}

/// Mutation `kind` of `src` with the choices `a`, `b`: the file's bytes and what it must give.
fn mutate(src: &Source, kind: usize, a: usize, b: usize) -> (Vec<u8>, Expect) {
    let mut lines = src.lines.clone();
    let kl = &src.keys[a % src.keys.len()];
    let (hline, hname) = &src.headers[a % src.headers.len()];
    let text = write_lines(&src.lines);
    match kind {
        0..=3 => {
            let (v, fails) = bad_value(kl, b);
            lines[kl.line] = format!("{} = {v}", kl.key);
            let expect = if v == "1e400" {
                // a float TOML may read as inf or refuse as a syntax error at its line
                Expect::Err(vec![format!("{}|line {}", kl.path(), kl.line + 1)])
            } else if fails {
                err(&[&kl.path()])
            } else {
                Expect::Ok(None)
            };
            (write_lines(&lines), expect)
        }
        4 => {
            lines.insert(hline + 1, "bogus_key = 1".into());
            (
                write_lines(&lines),
                err(&[&format!("unknown key '{hname}.bogus_key'")]),
            )
        }
        5 => {
            lines.insert(hline + 1, "[bogus]\nx = 1".into());
            (write_lines(&lines), err(&["unknown key 'bogus'"]))
        }
        6 => {
            lines.remove(kl.line);
            let expect = match (kl.key.as_str(), default_of(&kl.table, &kl.key)) {
                ("name", _) => Expect::Ok(Some(("name".into(), "case".into()))),
                (_, Some(d)) => Expect::Ok(Some((kl.path(), d))),
                (_, None) => Expect::Ok(None),
            };
            (write_lines(&lines), expect)
        }
        7 => {
            // the table's keys fall into the table before it (or the top level)
            lines.remove(*hline);
            (write_lines(&lines), err(&["unknown key '"]))
        }
        8 => {
            let end = src
                .headers
                .iter()
                .map(|h| h.0)
                .find(|&l| l > *hline)
                .unwrap_or(lines.len());
            lines.drain(*hline..end);
            (write_lines(&lines), Expect::Ok(None))
        }
        9 => {
            lines.insert(kl.line + 1, lines[kl.line].clone());
            let line = format!("line {}", kl.line + 2);
            (write_lines(&lines), err(&["duplicate key", &line]))
        }
        10 => {
            let mut t = text.clone();
            t.insert(a % (t.len() + 1), [0xff, 0xfe, 0x80, 0xc0][b % 4]);
            (t, err(&["cannot read scene file", "UTF-8"]))
        }
        11 => {
            let junk = ["=", "[[", "\"", "]", "= =", "x = ", "\u{0}", "{", "'''"];
            let mut t = String::from_utf8(text).unwrap();
            let mut at = a % (t.len() + 1);
            while !t.is_char_boundary(at) {
                at -= 1;
            }
            t.insert_str(at, junk[b % junk.len()]);
            (t.into_bytes(), Expect::Either)
        }
        12 => (text[..a % text.len()].to_vec(), Expect::Either),
        13 => {
            // harmless: spaces around '=', blank lines, a trailing comment
            lines[kl.line] = lines[kl.line].replacen('=', "   =  ", 1) + "  # note";
            lines.insert(kl.line, String::new());
            (write_lines(&lines), Expect::Ok(None))
        }
        14 => {
            // no key at all: every default (INTERFACE.md; tests/config_validation.rs)
            let only = ["", "\n\n", "# nothing but a comment\n", "   \t\n"];
            let expect = Expect::Ok(Some(("mesh.n".into(), 100.into())));
            (only[b % only.len()].as_bytes().to_vec(), expect)
        }
        _ => {
            // junk that is not UTF-8
            let mut junk: Vec<u8> = (0..1 + a % 300).map(|k| (k * 37 + b) as u8).collect();
            junk.push(0xff);
            (junk, err(&["cannot read scene file"]))
        }
    }
}

const KINDS: usize = 16;

fn check(dir: &Path, src: &Source, kind: usize, a: usize, b: usize) -> Result<(), String> {
    let (bytes, expect) = mutate(src, kind, a, b);
    let path = dir.join("case.toml");
    std::fs::write(&path, &bytes).unwrap();
    let got = load_scene(&path, |_| {});
    let text = String::from_utf8_lossy(&bytes);
    let ctx = || format!("kind {kind}, expected {expect:?}, file:\n{text}");
    match (&got, &expect) {
        (Err(e), Expect::Err(needles)) => {
            let msg = e.to_string();
            one_line_naming(&msg, &path).map_err(|r| format!("{r}; {}", ctx()))?;
            for n in needles {
                // `a|b`: either names the key or the syntax error's line
                if !n.split('|').any(|alt| msg.contains(alt)) {
                    return Err(format!("{msg:?} does not name {n:?}; {}", ctx()));
                }
            }
            Ok(())
        }
        (Err(e), Expect::Either) => {
            one_line_naming(&e.to_string(), &path).map_err(|r| format!("{r}; {}", ctx()))
        }
        (Ok(scene), Expect::Ok(value)) => {
            if let Some((key, v)) = value {
                let t: toml::Value = toml::Value::Table(scene.to_toml().unwrap().parse().unwrap());
                let got = key.split('.').try_fold(&t, |t, k| t.get(k));
                if got != Some(v) {
                    return Err(format!(
                        "{key} = {got:?}, expected the default {v}; {}",
                        ctx()
                    ));
                }
            }
            Ok(())
        }
        (Ok(_), Expect::Either) => Ok(()),
        (Err(e), Expect::Ok(_)) => Err(format!("unexpected error {e}; {}", ctx())),
        (Ok(_), Expect::Err(_)) => Err(format!("loaded; {}", ctx())),
    }
}

#[test]
fn mutated_scene_files_fail_with_one_line_naming_file_and_key() {
    let srcs = sources();
    let dir = temp_dir("scene");
    let strategy = (0..srcs.len(), 0..KINDS, any::<usize>(), any::<usize>());
    let t = std::time::Instant::now();
    runner(CASES, 1)
        .run(&strategy, |(f, kind, a, b)| {
            check(&dir, &srcs[f], kind, a, b).map_err(TestCaseError::fail)
        })
        .unwrap();
    // every kind on every file once more, so that none is left to chance
    for (f, src) in srcs.iter().enumerate() {
        for kind in 0..KINDS {
            check(&dir, src, kind, f * 7 + kind, f + kind).unwrap();
        }
    }
    eprintln!(
        "{CASES} random cases + {} in {:?}",
        srcs.len() * KINDS,
        t.elapsed()
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The binary: the same errors as one line on stderr, exit status 1, no panic; `mesh.n = 100000`
/// is refused with the memory it needs before anything is allocated.
#[test]
fn binary_refuses_bad_scenes_in_one_line() {
    let dir = temp_dir("scene-bin");
    let src =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper/elastic_nh_plane_stress.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let out = dir.join("out");
    let cases: [(&str, Vec<u8>, &[&str]); 5] = [
        (
            "huge.toml",
            text.replace("n = 100", "n = 100000").into_bytes(),
            &[
                "huge.toml: mesh.n = 100000 needs about ",
                " GB, this machine has ",
                " GB available",
            ],
        ),
        (
            "nan.toml",
            text.replace("mu = 1.0", "mu = nan").into_bytes(),
            &["nan.toml", "material.mu"],
        ),
        (
            "unknown.toml",
            text.replace("[cells]", "[cells]\ncuont = 3").into_bytes(),
            &["unknown.toml", "cells.cuont"],
        ),
        ("junk.toml", vec![0x00, 0xff, 0x13, 0x37], &["junk.toml"]),
        (
            "truncated.toml",
            text.as_bytes()[..text.find("mu = ").unwrap() + 4].to_vec(),
            &["truncated.toml", "line "],
        ),
    ];
    for (name, bytes, needles) in cases {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let args = [
            "run",
            p.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
            "--quiet",
        ];
        binary_fails(&args, needles);
    }
    assert!(!out.exists(), "nothing is written for a refused scene");
    let _ = std::fs::remove_dir_all(dir);
}
