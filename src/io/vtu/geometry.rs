//! Cells as drawn: the segment x̂ − d → x̂ + d of a lattice cell and the orientation code of a
//! segment, both from the dipole half-axes of [`Orientation::offset`] (MODEL.md §5).

use crate::abm::Orientation;
use crate::io::LatticeCell;

/// Every orientation, in code order 1–4.
fn orientations() -> impl Iterator<Item = Orientation> {
    (1..=4).filter_map(Orientation::from_code)
}

/// The half-axis d of `o` in lattice units, signed so that a segment x̂ − d → x̂ + d runs
/// towards +x (towards +y when vertical): the direction every drawn segment has.
fn drawn_offset(o: Orientation) -> (i64, i64) {
    let (di, dj) = o.offset();
    if di < 0 || (di == 0 && dj < 0) {
        (-di, -dj)
    } else {
        (di, dj)
    }
}

/// The segments (x̂ − d, x̂ + d) of lattice cells (i, j, o) on an n-square mesh, h = 1/n, with
/// d = h times the half-axis of orientation code o ([`Orientation::offset`]), each segment
/// running towards +x (towards +y when vertical). Codes outside 1–4 are drawn as points (d = 0).
pub(crate) fn lattice_segments(n: usize, cells: &[LatticeCell]) -> Vec<([f64; 2], [f64; 2])> {
    let h = 1.0 / n.max(1) as f64;
    cells
        .iter()
        .map(|&(i, j, o)| {
            let x = [i as f64 * h, j as f64 * h];
            let (di, dj) = Orientation::from_code(o).map_or((0, 0), drawn_offset);
            let d = [di as f64 * h, dj as f64 * h];
            ([x[0] - d[0], x[1] - d[1]], [x[0] + d[0], x[1] + d[1]])
        })
        .collect()
}

/// Orientation code of a segment: the orientation whose half-axis has the direction of the
/// segment's, up to sign, by the signs of its components (a component below 1e-9 of the
/// segment's length is zero). A segment of length zero is vertical (1).
pub(super) fn segment_orientation(a: [f64; 2], b: [f64; 2]) -> u8 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let tol = 1e-9 * (dx.abs() + dy.abs()).max(f64::MIN_POSITIVE);
    let sign = |v: f64| -> i64 {
        if v.abs() <= tol {
            0
        } else if v > 0.0 {
            1
        } else {
            -1
        }
    };
    let (sx, sy) = (sign(dx), sign(dy));
    orientations()
        .find(|&o| {
            let (di, dj) = o.offset();
            let (si, sj) = (di.signum(), dj.signum());
            (si, sj) == (sx, sy) || (-si, -sj) == (sx, sy)
        })
        .unwrap_or(Orientation::Vertical)
        .code()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_segments_follow_the_orientation_codes() {
        let cells = [(5, 5, 1), (5, 5, 2), (5, 5, 3), (5, 5, 4)];
        let s = lattice_segments(10, &cells);
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-15;
        assert!(close(s[0].0, [0.5, 0.4]) && close(s[0].1, [0.5, 0.6]));
        assert!(close(s[1].0, [0.4, 0.5]) && close(s[1].1, [0.6, 0.5]));
        assert!(close(s[2].0, [0.4, 0.4]) && close(s[2].1, [0.6, 0.6]));
        assert!(close(s[3].0, [0.4, 0.6]) && close(s[3].1, [0.6, 0.4]));
        for (k, (a, b)) in s.iter().enumerate() {
            assert_eq!(segment_orientation(*a, *b) as usize, k + 1);
        }
    }
}
