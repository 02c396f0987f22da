//! Move proposals and their acceptance (MODEL.md §6 steps 1 and 3).
//!
//! Step 1 ([`propose`]): for each cell, in the list order at the start of the step, draw
//! `r = randint(1, 5)`; if r ≤ 4 and the cell has empty neighbours, `choice` one of them (fixed
//! neighbour order, see [`Lattice::neighbours`](super::Lattice::neighbours)), draw an orientation
//! `randint(1, 4)` (always drawn, then the boundary override), and move the cell there at once
//! (removed from the list, appended at the end; later cells see it). A cell that stays keeps its
//! orientation. Each move is recorded as a [`Move`].
//!
//! Step 3 ([`accept`]): for each recorded move, in order, the cell is moved back with its old
//! orientation (removed, appended at the end) iff def(q*, new) > def_k(old position) **and** the
//! old position is empty now; otherwise the move is kept. def_k is the [`DefMap`] computed from
//! q_k for the cells at the start of the step. Each [`Decision`] keeps both values so replay can
//! call a decision a tie when they differ by at most [`TIE_TOLERANCE`].

use super::lattice::{Cell, Lattice, Orientation, Pos};
use super::population::{draw_orientation, Population};
use super::random::PyRandom;
use super::AbmError;

/// Two deformation values closer than this make a tie (MODEL.md §6, replay).
pub const TIE_TOLERANCE: f64 = 1e-12;

/// One move of step 1: the cell left `from` (orientation `old`) for `to` (orientation `new`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Move {
    pub from: Pos,
    pub old: Orientation,
    pub to: Pos,
    pub new: Orientation,
}

impl Move {
    pub fn old_cell(&self) -> Cell {
        Cell::new(self.from.0, self.from.1, self.old)
    }
    pub fn new_cell(&self) -> Cell {
        Cell::new(self.to.0, self.to.1, self.new)
    }
}

/// Position → deformation of the cell there (def_k of MODEL.md §6).
#[derive(Debug, Clone, PartialEq)]
pub struct DefMap {
    lattice: Lattice,
    values: Vec<Option<f64>>,
}

impl DefMap {
    /// def(q, cell) for every cell of `pop`, `u` the vertex values of q.
    pub fn compute(pop: &Population, u: &[[f64; 2]]) -> Self {
        let lattice = pop.lattice();
        let mut values = vec![None; lattice.vertex_count()];
        for c in pop.cells() {
            values[lattice.index(c.i, c.j)] = Some(lattice.deformation(u, c));
        }
        DefMap { lattice, values }
    }

    /// The value at `p`; `None` where no cell sat.
    pub fn get(&self, p: Pos) -> Option<f64> {
        if p.0 > self.lattice.n || p.1 > self.lattice.n {
            return None;
        }
        self.values[self.lattice.index(p.0, p.1)]
    }
}

/// One acceptance decision of step 3 and the values it was taken on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    pub mv: Move,
    /// def(q*, cell at its new position and orientation).
    pub def_new: f64,
    /// def_k(old position).
    pub def_old: f64,
    /// Whether the old position was empty when the decision was taken.
    pub old_empty: bool,
    /// The outcome: moved back.
    pub reverted: bool,
}

impl Decision {
    /// Evaluate the rule for `mv` against the current population (no change applied).
    pub fn evaluate(pop: &Population, mv: &Move, u_star: &[[f64; 2]], def_k: &DefMap) -> Self {
        let lat = pop.lattice();
        let def_new = lat.deformation(u_star, &mv.new_cell());
        // The old position held a cell at the start of the step, so def_k is defined there; a
        // missing value (never in a consistent run) counts as +inf, i.e. keep the move.
        let def_old = def_k.get(mv.from).unwrap_or(f64::INFINITY);
        let old_empty = !pop.is_occupied(mv.from);
        Decision {
            mv: *mv,
            def_new,
            def_old,
            old_empty,
            reverted: old_empty && def_new > def_old,
        }
    }

    /// The two values are within [`TIE_TOLERANCE`] and the rule depended on them.
    pub fn is_tie(&self) -> bool {
        self.old_empty && (self.def_new - self.def_old).abs() <= TIE_TOLERANCE
    }
}

/// Step 1 of MODEL.md §6 on `pop`, drawing from `rng`; returns the moves in order.
pub fn propose(pop: &mut Population, rng: &mut PyRandom) -> Result<Vec<Move>, AbmError> {
    let start: Vec<Cell> = pop.cells().to_vec();
    let lat = pop.lattice();
    let mut moves = Vec::new();
    for cell in start {
        // Every cell moves at most once per step, so at its turn it still sits where the start
        // list had it.
        let r = rng.randint(1, 5);
        if r > 4 {
            continue;
        }
        let free = pop.empty_neighbours(cell.pos());
        let Some(&to) = rng.choice(&free) else {
            continue;
        };
        let new = lat.override_orientation(to.0, to.1, draw_orientation(rng));
        pop.relocate(cell.pos(), Cell::new(to.0, to.1, new))?;
        moves.push(Move {
            from: cell.pos(),
            old: cell.orient,
            to,
            new,
        });
    }
    Ok(moves)
}

/// Revert `mv`: the cell at `mv.to` goes back to `mv.from` with its old orientation, appended at
/// the end of the list.
pub fn revert(pop: &mut Population, mv: &Move) -> Result<(), AbmError> {
    pop.relocate(mv.to, mv.old_cell())
}

/// Step 3 of MODEL.md §6: decide every move in order and apply the reverts to `pop`.
pub fn accept(
    pop: &mut Population,
    moves: &[Move],
    u_star: &[[f64; 2]],
    def_k: &DefMap,
) -> Result<Vec<Decision>, AbmError> {
    let mut out = Vec::with_capacity(moves.len());
    accept_with(pop, moves, u_star, def_k, |_, d| {
        out.push(*d);
        d.reverted
    })?;
    Ok(out)
}

/// Step 3 of MODEL.md §6 with the outcome of each move chosen by `revert_it(k, &decision)`:
/// every move is evaluated in order against the population as the chosen reverts so far left
/// it, and reverted when `revert_it` says so (our rule is `decision.reverted`; a replay applies
/// the recorded outcome and compares). Returns the number of reverted moves.
pub fn accept_with(
    pop: &mut Population,
    moves: &[Move],
    u_star: &[[f64; 2]],
    def_k: &DefMap,
    mut revert_it: impl FnMut(usize, &Decision) -> bool,
) -> Result<usize, AbmError> {
    let mut reverted = 0;
    for (k, mv) in moves.iter().enumerate() {
        let d = Decision::evaluate(pop, mv, u_star, def_k);
        if revert_it(k, &d) {
            revert(pop, mv)?;
            reverted += 1;
        }
    }
    Ok(reverted)
}

/// The recorded list after a step is not what the proposals of that step can lead to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("recorded list does not follow from the proposals: {reason}")]
pub struct Inconsistent {
    pub reason: String,
}

/// Derive the recorded acceptance decisions of a step from the recorded list after it.
///
/// `proposed` is the population after step 1 (all `moves` applied), `next` the recorded list after
/// the step. Under the rules of step 3 a move `m` was reverted iff its new position is empty in
/// `next`: a kept move's cell stays at `m.to` (nothing moves in step 3 but reverted cells), and a
/// reverted position cannot be refilled, since a revert into `m.to` would need an earlier move out
/// of `m.to`, whose old position was then occupied by `m`'s cell when it was decided. The derived
/// decisions are then checked by applying them in order (each revert needing its old position
/// empty) and comparing the result with `next` entry by entry, so the derivation is exact or an
/// error.
pub fn recorded_reverts(
    proposed: &Population,
    moves: &[Move],
    next: &Population,
) -> Result<Vec<bool>, Inconsistent> {
    let reverts: Vec<bool> = moves.iter().map(|m| !next.is_occupied(m.to)).collect();
    let mut pop = proposed.clone();
    for (m, &r) in moves.iter().zip(&reverts) {
        if r {
            if pop.is_occupied(m.from) {
                return Err(Inconsistent {
                    reason: format!(
                        "move {:?} -> {:?} reverted while its old position was occupied",
                        m.from, m.to
                    ),
                });
            }
            revert(&mut pop, m).map_err(|e| Inconsistent {
                reason: e.to_string(),
            })?;
        }
    }
    if pop.cells() != next.cells() {
        let k = pop
            .cells()
            .iter()
            .zip(next.cells())
            .position(|(a, b)| a != b);
        return Err(Inconsistent {
            reason: match k {
                Some(k) => format!(
                    "entry {k}: expected {:?}, recorded {:?}",
                    pop.cells()[k].to_triple(),
                    next.cells()[k].to_triple()
                ),
                None => format!("{} cells expected, {} recorded", pop.len(), next.len()),
            },
        });
    }
    Ok(reverts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_are_to_empty_neighbours_and_appended() {
        let mut rng = PyRandom::new(7);
        let mut pop = Population::seed(8, 30, &mut rng).unwrap();
        for _ in 0..50 {
            let before = pop.clone();
            let moves = propose(&mut pop, &mut rng).unwrap();
            assert_eq!(pop.len(), before.len());
            let tail = &pop.cells()[pop.len() - moves.len()..];
            for (m, c) in moves.iter().zip(tail) {
                assert_eq!(*c, m.new_cell());
                let di = m.from.0.abs_diff(m.to.0);
                let dj = m.from.1.abs_diff(m.to.1);
                assert!(di <= 1 && dj <= 1 && (di + dj) > 0);
                assert!(before.is_occupied(m.from));
            }
        }
    }

    #[test]
    fn acceptance_rule() {
        // One cell moves from (2,2) to (3,2); def_old = 0 at u = 0, def_new > 0 → reverted.
        let n = 5;
        let lat = Lattice::new(n);
        let cells = vec![Cell::new(2, 2, Orientation::Horizontal)];
        let pop0 = Population::new(n, cells).unwrap();
        let zero = vec![[0.0; 2]; lat.vertex_count()];
        let def0 = DefMap::compute(&pop0, &zero);
        let mut u = zero.clone();
        u[lat.index(4, 2)] = [1.0, 0.0];
        let mv = Move {
            from: (2, 2),
            old: Orientation::Horizontal,
            to: (3, 2),
            new: Orientation::Horizontal,
        };
        let mut pop = pop0.clone();
        pop.relocate((2, 2), mv.new_cell()).unwrap();
        let d = accept(&mut pop, &[mv], &u, &def0).unwrap();
        assert!(d[0].reverted && !d[0].is_tie());
        assert_eq!(pop, pop0);
        // equal values → kept, and a tie
        let mut pop = pop0.clone();
        pop.relocate((2, 2), mv.new_cell()).unwrap();
        let d = accept(&mut pop, &[mv], &zero, &def0).unwrap();
        assert!(!d[0].reverted && d[0].is_tie());
        assert_eq!(pop.triples(), vec![(3, 2, 2)]);
    }
}
