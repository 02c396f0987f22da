//! The model's plain vocabulary, shared by every layer (a leaf module: it imports nothing of the
//! crate): the material law, the kinematics and the solvent dynamics of MODEL.md §3–4, a nodal
//! point load, what one implicit Euler step cost, and how close a state is to the model's limits.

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
/// Where a solver's kept factorization was computed: the state x_b, q_old, the top boundary
/// value and τ of that assembly (the base of the chord modes, `fem::chord`). A resume that
/// rebuilds the factorization there takes the iterates of the uninterrupted run, bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptBase {
    pub x: Vec<f64>,
    pub x_old: Vec<f64>,
    pub top: f64,
    pub dt: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Newton iterations (0 when the initial guess already met the stopping rule).
    pub newton_iterations: usize,
    /// |R| at the initial guess and at the end (the `linear` solver mode does not evaluate the
    /// residual after its one step: NaN there; reports are not written to files).
    pub initial_residual: f64,
    pub final_residual: f64,
    /// The step's first attempt failed and the line-search Newton of the recovery solved it
    /// (MODEL.md §4 as in the published code first, README "Recovery").
    pub damped: bool,
}

/// A value of the state at a point of the sheet (a quadrature point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    pub value: f64,
    pub at: [f64; 2],
}

/// How close a state is to the limits of the model's energy (MODEL.md §3): det F > 0, the Gent
/// lock I₁ − 3 < J_m, φ ∈ (0, 1); the extreme values over the quadrature points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// The smallest det F.
    pub det_f: Extreme,
    /// The largest (I₁ − 3)/J_m (Gent sheets; 1 is the lock).
    pub gent: Option<Extreme>,
    /// The smallest and the largest φ (sheets with a solvent).
    pub phi: Option<[Extreme; 2]>,
}

impl std::fmt::Display for Extremes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = |e: &Extreme| format!("({:.4}, {:.4})", e.at[0], e.at[1]);
        write!(
            f,
            "min det F = {:.4e} at {}",
            self.det_f.value,
            at(&self.det_f)
        )?;
        if let Some(g) = &self.gent {
            write!(f, ", max (I1 - 3)/J_m = {:.6} at {}", g.value, at(g))?;
        }
        if let Some([lo, hi]) = &self.phi {
            write!(
                f,
                ", phi in [{:.4e}, {:.4e}] (min at {}, max at {})",
                lo.value,
                hi.value,
                at(lo),
                at(hi)
            )?;
        }
        Ok(())
    }
}
