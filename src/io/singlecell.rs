//! The tables of a single-cell run (`[singlecell]` scenes):
//!
//! - `singlecell.csv`, one row per load step: `step,t,traction,newton_iterations,residual,
//!   energy,u_x0,u_x1,c_min,c_max` (the traction applied, Newton's iterations and final |R|, the
//!   energy E − ∫ f·u, u_x at the two Gaussian centres, the range of c over the vertices; empty
//!   c columns for elastic sheets);
//! - `profile.csv`, the line profiles of the final state: `line,s,x,y,u_x,u_y,c` for the line
//!   `axis` (along the cell, through both centres) and `across` (perpendicular to it through the
//!   cell's midpoint), s the coordinate along the line.
//!
//! Values in Rust's shortest form that reads back to the same f64; a NaN is never written (a
//! missing value is an empty field).

use crate::io::IoError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The header of `singlecell.csv`.
pub const SINGLECELL_HEADER: &str =
    "step,t,traction,newton_iterations,residual,energy,u_x0,u_x1,c_min,c_max";
/// The header of `profile.csv`.
pub const PROFILE_HEADER: &str = "line,s,x,y,u_x,u_y,c";

/// One row of `singlecell.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleCellRow {
    pub step: usize,
    pub t: f64,
    pub traction: f64,
    pub newton_iterations: usize,
    pub residual: f64,
    pub energy: f64,
    pub u_x0: f64,
    pub u_x1: f64,
    pub c_range: Option<[f64; 2]>,
}

/// One point of a line profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    pub line: &'static str,
    pub s: f64,
    pub x: [f64; 2],
    pub u: [f64; 2],
    pub c: Option<f64>,
}

fn num(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

/// `singlecell.csv`, appended and flushed row by row.
pub struct SingleCellWriter {
    path: PathBuf,
    file: std::fs::File,
}

impl SingleCellWriter {
    /// Create (truncate) the file and write its header.
    pub fn create(path: &Path) -> Result<SingleCellWriter, IoError> {
        let mut file = std::fs::File::create(path).map_err(|e| IoError::io(path, e))?;
        writeln!(file, "{SINGLECELL_HEADER}").map_err(|e| IoError::io(path, e))?;
        Ok(SingleCellWriter {
            path: path.to_path_buf(),
            file,
        })
    }

    pub fn write(&mut self, r: &SingleCellRow) -> Result<(), IoError> {
        let (lo, hi) = r.c_range.map_or((f64::NAN, f64::NAN), |c| (c[0], c[1]));
        let line = [
            r.step.to_string(),
            num(r.t),
            num(r.traction),
            r.newton_iterations.to_string(),
            num(r.residual),
            num(r.energy),
            num(r.u_x0),
            num(r.u_x1),
            num(lo),
            num(hi),
        ]
        .join(",");
        writeln!(self.file, "{line}").map_err(|e| IoError::io(&self.path, e))?;
        self.file.flush().map_err(|e| IoError::io(&self.path, e))
    }
}

/// Write `profile.csv`.
pub fn write_profiles(path: &Path, points: &[ProfilePoint]) -> Result<(), IoError> {
    let mut text = String::with_capacity(80 * (points.len() + 1));
    text.push_str(PROFILE_HEADER);
    text.push('\n');
    for p in points {
        text.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            p.line,
            num(p.s),
            num(p.x[0]),
            num(p.x[1]),
            num(p.u[0]),
            num(p.u[1]),
            p.c.map_or(String::new(), num)
        ));
    }
    crate::io::write_atomically(path, text.as_bytes())
}
