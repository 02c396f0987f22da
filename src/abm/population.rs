//! The ordered cell list with its occupancy map, and seeding (MODEL.md §6, §7).
//!
//! The list order matters: moves iterate over it and a moved (or moved-back) cell is removed and
//! appended at the end (§6 steps 1 and 3). Seeding (§7): the x-major position list with the corners
//! removed is shuffled; the first `len − count` positions stay empty, the rest become cells in that
//! order; then each cell in order draws its orientation `randint(1, 4)`, followed by the boundary
//! override of §5.

use super::lattice::{Cell, Lattice, Orientation, OrientationCounts, Pos};
use super::random::PyRandom;
use super::AbmError;

/// Cells in list order plus an occupancy map over the vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct Population {
    lattice: Lattice,
    cells: Vec<Cell>,
    occupied: Vec<bool>,
}

impl Population {
    /// A population from an explicit ordered list; rejects positions off the lattice or on a
    /// corner, two cells on one position, and misaligned boundary cells.
    pub fn new(n: usize, cells: Vec<Cell>) -> Result<Self, AbmError> {
        let lattice = Lattice::new(n);
        let mut occupied = vec![false; lattice.vertex_count()];
        for c in &cells {
            if !lattice.is_position(c.i, c.j) {
                return Err(AbmError::InvalidPosition { i: c.i, j: c.j, n });
            }
            if !lattice.is_aligned(c) {
                return Err(AbmError::Misaligned {
                    i: c.i,
                    j: c.j,
                    code: c.orient.code(),
                });
            }
            let k = lattice.index(c.i, c.j);
            if occupied[k] {
                return Err(AbmError::DuplicatePosition { i: c.i, j: c.j });
            }
            occupied[k] = true;
        }
        Ok(Population {
            lattice,
            cells,
            occupied,
        })
    }

    /// From `[i, j, code]` triples (the trajectory.jsonl form).
    pub fn from_triples(n: usize, triples: &[(usize, usize, u8)]) -> Result<Self, AbmError> {
        let cells = triples
            .iter()
            .map(|&(i, j, o)| {
                Orientation::from_code(o)
                    .map(|o| Cell::new(i, j, o))
                    .ok_or(AbmError::InvalidOrientation { i, j, code: o })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Population::new(n, cells)
    }

    /// Seeding of MODEL.md §7 with `count` cells, drawing from `rng`.
    pub fn seed(n: usize, count: usize, rng: &mut PyRandom) -> Result<Self, AbmError> {
        let lattice = Lattice::new(n);
        let mut positions = lattice.positions();
        if count > positions.len() {
            return Err(AbmError::TooManyCells {
                count,
                positions: positions.len(),
            });
        }
        rng.shuffle(&mut positions);
        let empty = positions.len() - count;
        let mut cells = Vec::with_capacity(count);
        for &(i, j) in &positions[empty..] {
            let drawn = draw_orientation(rng);
            cells.push(Cell::new(i, j, lattice.override_orientation(i, j, drawn)));
        }
        Population::new(n, cells)
    }

    pub fn lattice(&self) -> Lattice {
        self.lattice
    }

    pub fn n(&self) -> usize {
        self.lattice.n
    }

    /// The cells in list order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    pub fn triples(&self) -> Vec<(usize, usize, u8)> {
        self.cells.iter().map(Cell::to_triple).collect()
    }

    pub fn is_occupied(&self, p: Pos) -> bool {
        self.lattice.is_position(p.0, p.1) && self.occupied[self.lattice.index(p.0, p.1)]
    }

    /// Empty neighbours of `p` in the fixed order of MODEL.md §6 step 1.
    pub fn empty_neighbours(&self, p: Pos) -> Vec<Pos> {
        self.lattice
            .neighbours(p.0, p.1)
            .into_iter()
            .filter(|&q| !self.is_occupied(q))
            .collect()
    }

    pub fn counts(&self) -> OrientationCounts {
        OrientationCounts::of(&self.cells)
    }

    /// Remove the cell at `from` from the list and append `to` at the end, updating the occupancy
    /// at once (§6 steps 1 and 3). `to` must be an empty position (or `from` itself).
    pub(crate) fn relocate(&mut self, from: Pos, to: Cell) -> Result<(), AbmError> {
        let idx = self
            .cells
            .iter()
            .position(|c| c.pos() == from)
            .ok_or(AbmError::NoCellAt {
                i: from.0,
                j: from.1,
            })?;
        if to.pos() != from && self.is_occupied(to.pos()) {
            return Err(AbmError::DuplicatePosition { i: to.i, j: to.j });
        }
        if !self.lattice.is_position(to.i, to.j) {
            return Err(AbmError::InvalidPosition {
                i: to.i,
                j: to.j,
                n: self.lattice.n,
            });
        }
        self.cells.remove(idx);
        let kf = self.lattice.index(from.0, from.1);
        self.occupied[kf] = false;
        let kt = self.lattice.index(to.i, to.j);
        self.occupied[kt] = true;
        self.cells.push(to);
        Ok(())
    }
}

/// `randint(1, 4)` as an orientation (always one of the four codes).
pub(crate) fn draw_orientation(rng: &mut PyRandom) -> Orientation {
    match rng.randint(1, 4) {
        1 => Orientation::Vertical,
        2 => Orientation::Horizontal,
        3 => Orientation::Diagonal,
        _ => Orientation::AntiDiagonal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeding_counts_and_validity() {
        let mut rng = PyRandom::new(30);
        let p = Population::seed(12, 40, &mut rng).unwrap();
        assert_eq!(p.len(), 40);
        assert_eq!(p.counts().total(), 40);
        let lat = p.lattice();
        for c in p.cells() {
            assert!(lat.is_position(c.i, c.j) && lat.is_aligned(c));
        }
        assert!(Population::seed(3, 13, &mut rng).is_err());
    }

    #[test]
    fn relocate_appends_and_updates() {
        let cells = vec![
            Cell::new(2, 2, Orientation::Diagonal),
            Cell::new(3, 3, Orientation::Vertical),
        ];
        let mut p = Population::new(5, cells).unwrap();
        p.relocate((2, 2), Cell::new(2, 3, Orientation::Horizontal))
            .unwrap();
        assert_eq!(p.triples(), vec![(3, 3, 1), (2, 3, 2)]);
        assert!(!p.is_occupied((2, 2)) && p.is_occupied((2, 3)));
        assert!(p
            .relocate((3, 3), Cell::new(2, 3, Orientation::Vertical))
            .is_err());
        assert!(Population::new(5, vec![Cell::new(0, 0, Orientation::Vertical)]).is_err());
        assert!(Population::new(5, vec![Cell::new(0, 2, Orientation::Diagonal)]).is_err());
    }
}
