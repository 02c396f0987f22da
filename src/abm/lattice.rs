//! The cell lattice, orientations, dipole loads and the deformation function (MODEL.md §5).
//!
//! - Positions are the mesh vertices (i, j), 0 ≤ i, j ≤ n, x = i/n, y = j/n, with the four
//!   corners excluded (§5, \[ref\]).
//! - Orientation codes (§5): 1 vertical d = (0, 1), 2 horizontal d = (1, 0), 3 diagonal
//!   d = (1, 1), 4 anti-diagonal with end points (i+1, j−1) and (i−1, j+1), i.e. d = (−1, 1);
//!   lattice units (d is h times these). Boundary override: on i = 0 or i = n a cell is vertical,
//!   else on j = 0 or j = n horizontal (x-rule first).
//! - Dipole (§5, eq. 24–25): point forces of magnitude `traction` at x̂ − d (pulled along +d/|d|)
//!   and x̂ + d (pulled along −d/|d|), i.e. both towards the cell centre. Every end point lies on
//!   the lattice: boundary cells are aligned with their edge and 1 ≤ j ≤ n−1 (resp. i) there,
//!   interior cells have 1 ≤ i, j ≤ n−1. Loads on clamped vertices are emitted too; the backend's
//!   Dirichlet rows replace them (§5).
//! - Deformation function (§5, eq. 26), from vertex values of u indexed k = j(n+1) + i:
//!   |u_x(x̂−d) − u_x(x̂+d)| horizontal, |u_y(x̂−d) − u_y(x̂+d)| vertical, the Euclidean norm of
//!   u(x̂−d) − u(x̂+d) for both diagonals.

use crate::backend::VertexLoad;
use serde::{Deserialize, Serialize};

/// A lattice position (i, j), x = i/n, y = j/n.
pub type Pos = (usize, usize);

/// Dipole orientation with the reference codes of MODEL.md §5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Orientation {
    Vertical = 1,
    Horizontal = 2,
    Diagonal = 3,
    AntiDiagonal = 4,
}

impl Orientation {
    /// From the reference code 1–4.
    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(Orientation::Vertical),
            2 => Some(Orientation::Horizontal),
            3 => Some(Orientation::Diagonal),
            4 => Some(Orientation::AntiDiagonal),
            _ => None,
        }
    }

    /// The reference code 1–4.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Half-axis d in lattice units: the dipole ends are x̂ − d and x̂ + d.
    pub fn offset(self) -> (i64, i64) {
        match self {
            Orientation::Vertical => (0, 1),
            Orientation::Horizontal => (1, 0),
            Orientation::Diagonal => (1, 1),
            Orientation::AntiDiagonal => (-1, 1),
        }
    }
}

/// One cell: lattice position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Cell {
    pub i: usize,
    pub j: usize,
    pub orient: Orientation,
}

impl Cell {
    pub fn new(i: usize, j: usize, orient: Orientation) -> Self {
        Cell { i, j, orient }
    }

    pub fn pos(&self) -> Pos {
        (self.i, self.j)
    }

    /// `[i, j, code]`, the trajectory.jsonl form (INTERFACE.md).
    pub fn to_triple(&self) -> (usize, usize, u8) {
        (self.i, self.j, self.orient.code())
    }
}

/// Geometry of the (n+1)² vertex lattice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lattice {
    pub n: usize,
}

impl Lattice {
    pub fn new(n: usize) -> Self {
        Lattice { n }
    }

    /// Number of vertices, (n+1)².
    pub fn vertex_count(&self) -> usize {
        (self.n + 1) * (self.n + 1)
    }

    /// Vertex index k = j(n+1) + i (the backend's vertex order).
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * (self.n + 1) + i
    }

    pub fn is_corner(&self, i: usize, j: usize) -> bool {
        (i == 0 || i == self.n) && (j == 0 || j == self.n)
    }

    /// A cell position: on the vertex lattice and not a corner.
    pub fn is_position(&self, i: usize, j: usize) -> bool {
        i <= self.n && j <= self.n && !self.is_corner(i, j)
    }

    /// All cell positions in x-major order ((0,1), (0,2), …, (0,n−1), (1,0), …), corners removed
    /// (MODEL.md §7).
    pub fn positions(&self) -> Vec<Pos> {
        let mut v = Vec::with_capacity(self.vertex_count().saturating_sub(4));
        for i in 0..=self.n {
            for j in 0..=self.n {
                if !self.is_corner(i, j) {
                    v.push((i, j));
                }
            }
        }
        v
    }

    /// Boundary override of MODEL.md §5: vertical on x = 0, 1; else horizontal on y = 0, 1.
    pub fn override_orientation(&self, i: usize, j: usize, drawn: Orientation) -> Orientation {
        if i == 0 || i == self.n {
            Orientation::Vertical
        } else if j == 0 || j == self.n {
            Orientation::Horizontal
        } else {
            drawn
        }
    }

    /// Whether the cell's orientation respects the boundary override.
    pub fn is_aligned(&self, cell: &Cell) -> bool {
        self.override_orientation(cell.i, cell.j, cell.orient) == cell.orient
    }

    /// The two dipole end points (x̂ − d, x̂ + d), `None` if one leaves the lattice (never for a
    /// valid, aligned cell).
    pub fn ends(&self, cell: &Cell) -> Option<(Pos, Pos)> {
        let (di, dj) = cell.orient.offset();
        let shift = |s: i64| -> Option<Pos> {
            let i = cell.i as i64 + s * di;
            let j = cell.j as i64 + s * dj;
            let n = self.n as i64;
            if (0..=n).contains(&i) && (0..=n).contains(&j) {
                Some((i as usize, j as usize))
            } else {
                None
            }
        };
        Some((shift(-1)?, shift(1)?))
    }

    /// Positions neighbouring (i, j) in the fixed order of MODEL.md §6 step 1:
    /// (−1,−1), (0,−1), (+1,−1), (−1,0), (+1,0), (−1,+1), (0,+1), (+1,+1) as (Δi, Δj);
    /// out-of-lattice and corner positions are dropped.
    pub fn neighbours(&self, i: usize, j: usize) -> Vec<Pos> {
        const ORDER: [(i64, i64); 8] = [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ];
        let n = self.n as i64;
        ORDER
            .iter()
            .filter_map(|&(di, dj)| {
                let a = i as i64 + di;
                let b = j as i64 + dj;
                if (0..=n).contains(&a) && (0..=n).contains(&b) {
                    let p = (a as usize, b as usize);
                    (!self.is_corner(p.0, p.1)).then_some(p)
                } else {
                    None
                }
            })
            .collect()
    }

    /// Deformation function def(q, cell) of MODEL.md §5 (eq. 26) from vertex values `u`
    /// (indexed k = j(n+1) + i). Returns 0 if an end point or a vertex value is missing.
    pub fn deformation(&self, u: &[[f64; 2]], cell: &Cell) -> f64 {
        let Some((a, b)) = self.ends(cell) else {
            return 0.0;
        };
        let (Some(ua), Some(ub)) = (u.get(self.index(a.0, a.1)), u.get(self.index(b.0, b.1)))
        else {
            return 0.0;
        };
        let dx = ua[0] - ub[0];
        let dy = ua[1] - ub[1];
        match cell.orient {
            Orientation::Horizontal => dx.abs(),
            Orientation::Vertical => dy.abs(),
            Orientation::Diagonal | Orientation::AntiDiagonal => dx.hypot(dy),
        }
    }

    /// The two nodal forces of one cell's dipole (MODEL.md §5).
    pub fn cell_loads(&self, cell: &Cell, traction: f64) -> Option<[VertexLoad; 2]> {
        let (minus, plus) = self.ends(cell)?;
        let (di, dj) = cell.orient.offset();
        let len = ((di * di + dj * dj) as f64).sqrt();
        let e = [di as f64 / len, dj as f64 / len];
        Some([
            VertexLoad {
                i: minus.0,
                j: minus.1,
                f: [traction * e[0], traction * e[1]],
            },
            VertexLoad {
                i: plus.0,
                j: plus.1,
                f: [-traction * e[0], -traction * e[1]],
            },
        ])
    }
}

/// All dipole point loads of `cells` on the lattice of size n, two per cell in list order
/// (several may sit on one vertex; the backend adds them up).
pub fn point_loads(cells: &[Cell], n: usize, traction: f64) -> Vec<VertexLoad> {
    let lat = Lattice::new(n);
    cells
        .iter()
        .filter_map(|c| lat.cell_loads(c, traction))
        .flatten()
        .collect()
}

/// Orientation counts of MODEL.md §8: vertical (1), horizontal (2), diagonal (3 + 4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OrientationCounts {
    pub vertical: usize,
    pub horizontal: usize,
    pub diagonal: usize,
}

impl OrientationCounts {
    pub fn of(cells: &[Cell]) -> Self {
        let mut c = OrientationCounts::default();
        for cell in cells {
            match cell.orient {
                Orientation::Vertical => c.vertical += 1,
                Orientation::Horizontal => c.horizontal += 1,
                Orientation::Diagonal | Orientation::AntiDiagonal => c.diagonal += 1,
            }
        }
        c
    }

    pub fn total(&self) -> usize {
        self.vertical + self.horizontal + self.diagonal
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(n: usize, f: impl Fn(f64, f64) -> [f64; 2]) -> Vec<[f64; 2]> {
        let mut u = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                u.push(f(i as f64 / n as f64, j as f64 / n as f64));
            }
        }
        u
    }

    #[test]
    fn deformation_of_each_orientation() {
        let n = 10;
        let lat = Lattice::new(n);
        // u = (3x + 5y, 7x − 2y): differences over the end points are linear in d.
        let u = field(n, |x, y| [3.0 * x + 5.0 * y, 7.0 * x - 2.0 * y]);
        let h = 0.1;
        let at = |o| lat.deformation(&u, &Cell::new(4, 6, o));
        // vertical: ends (4,5), (4,7): |u_y diff| = |−2 · (−2h)|
        assert!((at(Orientation::Vertical) - 4.0 * h).abs() < 1e-12);
        // horizontal: |u_x diff| = |3 · (−2h)|
        assert!((at(Orientation::Horizontal) - 6.0 * h).abs() < 1e-12);
        // diagonal: diff = −2h (8, 5)
        let d = (2.0 * h) * (64.0f64 + 25.0).sqrt();
        assert!((at(Orientation::Diagonal) - d).abs() < 1e-12);
        // anti-diagonal: ends (5,5), (3,7): diff = 2h (3 − 5, 7 + 2) = 2h (−2, 9)
        let a = (2.0 * h) * (4.0f64 + 81.0).sqrt();
        assert!((at(Orientation::AntiDiagonal) - a).abs() < 1e-12);
    }

    #[test]
    fn point_loads_point_to_the_centre() {
        let n = 10;
        let t = 1e-3;
        for o in [
            Orientation::Vertical,
            Orientation::Horizontal,
            Orientation::Diagonal,
            Orientation::AntiDiagonal,
        ] {
            let cell = Cell::new(5, 5, o);
            let loads = point_loads(&[cell], n, t);
            assert_eq!(loads.len(), 2);
            let mut sum = [0.0, 0.0];
            for l in &loads {
                let norm = l.f[0].hypot(l.f[1]);
                assert!((norm - t).abs() < 1e-15);
                // force · (centre − end) > 0 and parallel to it
                let r = [5.0 - l.i as f64, 5.0 - l.j as f64];
                let dot = l.f[0] * r[0] + l.f[1] * r[1];
                let cross = l.f[0] * r[1] - l.f[1] * r[0];
                assert!(dot > 0.0 && cross.abs() < 1e-15, "{o:?} {l:?}");
                sum[0] += l.f[0];
                sum[1] += l.f[1];
            }
            assert!(sum[0].abs() < 1e-18 && sum[1].abs() < 1e-18);
        }
        let ad = point_loads(&[Cell::new(5, 5, Orientation::AntiDiagonal)], n, t);
        let mut ends: Vec<_> = ad.iter().map(|l| (l.i, l.j)).collect();
        ends.sort();
        assert_eq!(ends, vec![(4, 6), (6, 4)]);
        // x̂ − d end pulled along +d/|d|
        let v = point_loads(&[Cell::new(0, 3, Orientation::Vertical)], n, t);
        assert_eq!((v[0].i, v[0].j, v[0].f), (0, 2, [0.0, t]));
        assert_eq!((v[1].i, v[1].j, v[1].f), (0, 4, [0.0, -t]));
    }

    #[test]
    fn geometry() {
        let lat = Lattice::new(3);
        let p = lat.positions();
        assert_eq!(p.len(), 16 - 4);
        assert_eq!(&p[..3], &[(0, 1), (0, 2), (1, 0)]);
        assert_eq!(lat.neighbours(0, 1), vec![(1, 0), (1, 1), (0, 2), (1, 2)]);
        assert_eq!(
            lat.override_orientation(0, 0, Orientation::Diagonal),
            Orientation::Vertical
        );
        assert_eq!(
            lat.override_orientation(2, 3, Orientation::Diagonal),
            Orientation::Horizontal
        );
        assert_eq!(
            lat.override_orientation(2, 2, Orientation::Diagonal),
            Orientation::Diagonal
        );
        for (i, j) in p {
            let o = lat.override_orientation(i, j, Orientation::AntiDiagonal);
            assert!(lat.ends(&Cell::new(i, j, o)).is_some());
        }
    }
}
