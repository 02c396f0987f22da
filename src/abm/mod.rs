//! Agent-based model (MODEL.md §5–8).
//!
//! - [`random`]: the CPython-compatible `random` stream (§7).
//! - [`lattice`]: positions, orientations, boundary override, dipole point loads and the
//!   deformation function def (§5), orientation counts (§8).
//! - [`population`]: the ordered cell list with occupancy, seeding (§7).
//! - [`rules`]: move proposals (§6 step 1) and acceptance (§6 step 3).
//!
//! The effective dipole count N_dipole (§8, eq. 31) needs the P1 L2 projection and lives with the
//! finite elements; this module only provides the loads ([`point_loads`]) and the counts.

pub mod lattice;
pub mod population;
pub mod random;
pub mod rules;

pub use lattice::{point_loads, Cell, Lattice, Orientation, OrientationCounts, Pos};
pub use population::Population;
pub use random::PyRandom;
pub use rules::{
    accept, accept_with, propose, recorded_reverts, revert, Decision, DefMap, Inconsistent, Move,
    TIE_TOLERANCE,
};

use thiserror::Error;

/// Invalid cell configurations (seeding requests, recorded lists, inconsistent moves).
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum AbmError {
    #[error("cells.count = {count} exceeds the {positions} lattice positions (corners excluded)")]
    TooManyCells { count: usize, positions: usize },
    #[error(
        "cell position ({i}, {j}) is not a lattice position for n = {n} (0..=n, corners excluded)"
    )]
    InvalidPosition { i: usize, j: usize, n: usize },
    #[error("two cells at position ({i}, {j})")]
    DuplicatePosition { i: usize, j: usize },
    #[error("cell at ({i}, {j}) has orientation code {code}, expected 1-4")]
    InvalidOrientation { i: usize, j: usize, code: u8 },
    #[error("boundary cell at ({i}, {j}) has orientation code {code}, not aligned with its edge")]
    Misaligned { i: usize, j: usize, code: u8 },
    #[error("no cell at position ({i}, {j})")]
    NoCellAt { i: usize, j: usize },
}
