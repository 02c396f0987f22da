//! The model's plain vocabulary, shared by every layer (a leaf module: it imports nothing of the
//! crate): the material law, the kinematics and the solvent dynamics of MODEL.md §3–4, a nodal
//! point load, and what one implicit Euler step cost.

use serde::{Deserialize, Serialize};

/// The network's strain-energy density (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    #[serde(rename = "neo-hooke")]
    NeoHooke,
    #[serde(rename = "gent")]
    Gent,
}

/// Plane stress (F₃₃ from the incompressibility of the swollen network) or plane strain (a
/// pressure p enforces det F = J̄), MODEL.md §3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kinematics {
    #[serde(rename = "plane-stress")]
    PlaneStress,
    #[serde(rename = "plane-strain")]
    PlaneStrain,
}

/// The solvent's evolution (MODEL.md §4): Allen–Cahn (a reaction term) or Cahn–Hilliard
/// (diffusion only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Dynamics {
    #[serde(rename = "allen-cahn")]
    AllenCahn,
    #[serde(rename = "cahn-hilliard")]
    CahnHilliard,
}

/// A nodal point load on the lattice vertex (i, j), at (x, y) = (i/n, j/n).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexLoad {
    pub i: usize,
    pub j: usize,
    pub f: [f64; 2],
}

/// What one implicit Euler step cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Newton iterations (0 when the initial guess already met the stopping rule).
    pub newton_iterations: usize,
    /// |R| at the initial guess and at the end (the `linear` solver mode does not evaluate the
    /// residual after its one step: NaN there; reports are not written to files).
    pub initial_residual: f64,
    pub final_residual: f64,
}
