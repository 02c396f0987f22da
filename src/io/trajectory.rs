//! `trajectory.jsonl`: one JSON object per line, `{"step": k, "cells": [[i, j, o], ...]}` with
//! lattice indices (x = i/n, y = j/n) and orientation code o in 1..=4 (MODEL.md §5), in the
//! model's list order. The same format as the published-code recordings under
//! `tests/data/abm_*`. Each line is flushed as soon as it is written.

use super::IoError;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A cell on the lattice: (i, j, orientation code 1–4).
pub type LatticeCell = (usize, usize, u8);

/// One recorded step: (step, cells in list order).
pub type TrajectoryRecord = (usize, Vec<LatticeCell>);

/// The JSON line for one step (without the newline), spaced like Python's `json.dumps`.
pub(crate) fn trajectory_line(step: usize, cells: &[LatticeCell]) -> String {
    let mut s = String::with_capacity(24 + 16 * cells.len());
    s.push_str("{\"step\": ");
    s.push_str(&step.to_string());
    s.push_str(", \"cells\": [");
    for (k, (i, j, o)) in cells.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str(&format!("[{i}, {j}, {o}]"));
    }
    s.push_str("]}");
    s
}

/// The whole file for these (step, cells) records, a line each.
pub(crate) fn trajectory_text<'a>(
    records: impl IntoIterator<Item = (usize, &'a [LatticeCell])>,
) -> String {
    let mut text = String::new();
    for (step, cells) in records {
        text.push_str(&trajectory_line(step, cells));
        text.push('\n');
    }
    text
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    step: usize,
    cells: Vec<LatticeCell>,
}

/// Parse one line of a trajectory.
pub(crate) fn parse_trajectory_line(line: &str) -> Result<(usize, Vec<LatticeCell>), String> {
    let l: Line = serde_json::from_str(line).map_err(|e| e.to_string())?;
    if let Some((i, j, o)) = l.cells.iter().find(|c| !(1..=4).contains(&c.2)) {
        return Err(format!(
            "cell [{i}, {j}, {o}]: orientation code must be 1-4"
        ));
    }
    Ok((l.step, l.cells))
}

/// Writes `trajectory.jsonl` line by line, flushing after each line.
#[derive(Debug)]
pub struct TrajectoryWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl TrajectoryWriter {
    /// Create (truncate) the file.
    pub fn create(path: impl AsRef<Path>) -> Result<TrajectoryWriter, IoError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| IoError::io(&path, e))?;
        Ok(TrajectoryWriter {
            path,
            out: BufWriter::new(file),
        })
    }

    /// Replace the file with `records` (through a rename: a kill leaves either the old file or
    /// the new one), then append from there.
    pub fn rewrite(
        path: impl AsRef<Path>,
        records: &[TrajectoryRecord],
    ) -> Result<TrajectoryWriter, IoError> {
        let path = path.as_ref().to_path_buf();
        let text = trajectory_text(records.iter().map(|(s, c)| (*s, c.as_slice())));
        let out = super::rewrite_for_append(&path, text.as_bytes())?;
        Ok(TrajectoryWriter { path, out })
    }

    /// Append the cell list of one step and flush.
    pub fn write_step(&mut self, step: usize, cells: &[LatticeCell]) -> Result<(), IoError> {
        if let Some((i, j, o)) = cells.iter().find(|c| !(1..=4).contains(&c.2)) {
            return Err(IoError::Data(format!(
                "trajectory step {step}: cell [{i}, {j}, {o}] has an orientation code outside 1-4"
            )));
        }
        writeln!(self.out, "{}", trajectory_line(step, cells))
            .and_then(|_| self.out.flush())
            .map_err(|e| IoError::io(&self.path, e))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Read a whole trajectory: (step, cells) per non-empty line, in file order.
pub fn read_trajectory(path: impl AsRef<Path>) -> Result<Vec<TrajectoryRecord>, IoError> {
    Ok(read_trajectory_lines(path)?
        .into_iter()
        .map(|(_, rec)| rec)
        .collect())
}

/// [`read_trajectory`] with the 1-based line number of each record.
pub fn read_trajectory_lines(
    path: impl AsRef<Path>,
) -> Result<Vec<(usize, TrajectoryRecord)>, IoError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut out = Vec::new();
    for (k, line) in BufReader::new(file).lines().enumerate() {
        let parse = |reason: String| IoError::Parse {
            path: path.to_path_buf(),
            line: k + 1,
            reason,
        };
        let line = line.map_err(|e| parse(e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        out.push((k + 1, parse_trajectory_line(&line).map_err(parse)?));
    }
    Ok(out)
}

/// `vertex_u.csv` (`step,i,j,ux,uy`, as beside the published recordings) → step → vertex values
/// indexed k = j(n+1) + i (vertices missing from the file are NaN). Steps past `last_step` (the
/// recording's last) are an error, so that a short file cannot ask for a field per step of
/// any number of steps.
pub fn read_vertex_u(
    path: impl AsRef<Path>,
    n: usize,
    last_step: usize,
) -> Result<std::collections::BTreeMap<usize, Vec<[f64; 2]>>, IoError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut out: std::collections::BTreeMap<usize, Vec<[f64; 2]>> = Default::default();
    let parse_err = |line: usize, reason: String| IoError::Parse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    for (ln, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.trim().split(',').collect();
        if f.len() != 5 {
            if line.trim().is_empty() {
                continue;
            }
            return Err(parse_err(ln + 1, "expected step,i,j,ux,uy".into()));
        }
        let int = |s: &str| {
            s.parse::<usize>()
                .map_err(|e| parse_err(ln + 1, e.to_string()))
        };
        let flt = |s: &str| {
            s.parse::<f64>()
                .map_err(|e| parse_err(ln + 1, e.to_string()))
        };
        let (step, i, j) = (int(f[0])?, int(f[1])?, int(f[2])?);
        if step > last_step {
            return Err(parse_err(
                ln + 1,
                format!("step {step} is past the recording's last step {last_step}"),
            ));
        }
        if i > n || j > n {
            return Err(parse_err(
                ln + 1,
                format!("vertex ({i}, {j}) outside the n = {n} mesh"),
            ));
        }
        let v = out
            .entry(step)
            .or_insert_with(|| vec![[f64::NAN; 2]; (n + 1) * (n + 1)]);
        v[j * (n + 1) + i] = [flt(f[3])?, flt(f[4])?];
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_format() {
        assert_eq!(
            trajectory_line(3, &[(61, 82, 3), (0, 5, 1)]),
            "{\"step\": 3, \"cells\": [[61, 82, 3], [0, 5, 1]]}"
        );
        assert_eq!(trajectory_line(0, &[]), "{\"step\": 0, \"cells\": []}");
    }

    #[test]
    fn jsonl_round_trip() {
        let dir = crate::io::test_util::temp_dir("traj");
        let path = dir.join("trajectory.jsonl");
        let steps: Vec<(usize, Vec<LatticeCell>)> = vec![
            (0, vec![(61, 82, 3), (36, 43, 1), (100, 10, 1)]),
            (1, vec![(61, 83, 4), (36, 43, 2), (100, 10, 1)]),
            (2, vec![]),
        ];
        let mut w = TrajectoryWriter::create(&path).unwrap();
        for (s, c) in &steps {
            w.write_step(*s, c).unwrap();
        }
        assert_eq!(read_trajectory(&path).unwrap(), steps);
        assert!(matches!(
            w.write_step(3, &[(1, 1, 5)]),
            Err(IoError::Data(_))
        ));
        drop(w);
        std::fs::write(&path, "{\"step\": 0, \"cells\": [[1, 2, 0]]}\n").unwrap();
        let e = read_trajectory(&path).unwrap_err().to_string();
        assert!(
            e.ends_with(":1: cell [1, 2, 0]: orientation code must be 1-4"),
            "{e}"
        );
        std::fs::write(&path, "{\"step\": 0, \"cels\": []}\n").unwrap();
        assert!(matches!(
            read_trajectory(&path),
            Err(IoError::Parse { line: 1, .. })
        ));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn reads_the_published_recording() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/abm_elastic_nh_plane_stress_seed30/trajectory.jsonl");
        // The published recording is in the repository (tests/data/README.md); missing data fails.
        let t = read_trajectory(&p).unwrap();
        assert_eq!(t[0].0, 0);
        assert_eq!(t[0].1.len(), 500);
        assert_eq!(t[0].1[0], (61, 82, 3));
        // our writer reproduces the recording's lines byte for byte
        let text = std::fs::read_to_string(&p).unwrap();
        let first = text.lines().next().unwrap();
        assert_eq!(trajectory_line(t[0].0, &t[0].1), first);
    }
}
