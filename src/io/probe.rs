//! `probe.csv`: one row per probe (MODEL.md §9), in the order probed.
//!
//! Columns: `i,j,x,y,orientation,def` and, for pairs, `def_fixed`: the lattice position
//! (x = i/n, y = j/n), the orientation code (MODEL.md §5), def₁ (single) or def₂ (pair) of the
//! probed cell, and def₂* of the fixed cell. Values are written in Rust's shortest form that
//! reads back to the same f64.

use crate::abm::Cell;
use crate::io::IoError;
use std::io::Write;
use std::path::Path;

/// One probe as written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeRow {
    pub cell: Cell,
    pub def: f64,
    pub def_fixed: Option<f64>,
}

/// The header of `probe.csv` (`pair`: with the `def_fixed` column).
pub fn probe_header(pair: bool) -> &'static str {
    if pair {
        "i,j,x,y,orientation,def,def_fixed"
    } else {
        "i,j,x,y,orientation,def"
    }
}

/// Write `rows` (on the lattice of `n` squares per side) to `path`.
pub fn write_probe_csv(path: &Path, n: usize, rows: &[ProbeRow]) -> Result<(), IoError> {
    let pair = rows.iter().any(|r| r.def_fixed.is_some());
    let mut text = String::with_capacity(64 * (rows.len() + 1));
    text.push_str(probe_header(pair));
    text.push('\n');
    for r in rows {
        let c = &r.cell;
        text.push_str(&format!(
            "{},{},{},{},{},{}",
            c.i,
            c.j,
            c.i as f64 / n as f64,
            c.j as f64 / n as f64,
            c.orient.code(),
            r.def
        ));
        if pair {
            text.push_str(&format!(",{}", r.def_fixed.unwrap_or(f64::NAN)));
        }
        text.push('\n');
    }
    let io = |source| IoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::File::create(path).map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    f.flush().map_err(io)
}

/// Read `probe.csv` back (tests, comparisons).
pub fn read_probe_csv(path: &Path) -> Result<Vec<ProbeRow>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |line: usize, reason: String| IoError::Parse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 && f.len() != 7 {
            return Err(bad(k + 1, format!("{} fields, expected 6 or 7", f.len())));
        }
        let int = |s: &str| {
            s.parse::<usize>()
                .map_err(|e| bad(k + 1, format!("{s}: {e}")))
        };
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|e| bad(k + 1, format!("{s}: {e}")))
        };
        let code = int(f[4])?;
        let orient = u8::try_from(code)
            .ok()
            .and_then(crate::abm::Orientation::from_code)
            .ok_or_else(|| bad(k + 1, format!("orientation {code}, expected 1-4")))?;
        rows.push(ProbeRow {
            cell: Cell::new(int(f[0])?, int(f[1])?, orient),
            def: num(f[5])?,
            def_fixed: f.get(6).map(|s| num(s)).transpose()?,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::abm::Orientation;

    #[test]
    fn rows_read_back_bit_for_bit() {
        let dir = crate::io::test_util::temp_dir("probe_csv");
        let rows = vec![
            ProbeRow {
                cell: Cell::new(3, 0, Orientation::Horizontal),
                def: 0.1 + 0.2,
                def_fixed: Some(1e-300),
            },
            ProbeRow {
                cell: Cell::new(4, 5, Orientation::AntiDiagonal),
                def: 7.25e-4,
                def_fixed: Some(0.0),
            },
        ];
        let p = dir.join("probe.csv");
        write_probe_csv(&p, 10, &rows).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("i,j,x,y,orientation,def,def_fixed\n3,0,0.3,0,2,"));
        assert_eq!(read_probe_csv(&p).unwrap(), rows);
        let _ = std::fs::remove_dir_all(dir);
    }
}
