//! The linear response of a base state to point loads on vertex dofs, by sparse forward solves:
//! what the `linear` solver mode (`chord.rs`) computes, read only where it is needed.
//!
//! The `linear` step from the base state x_b with loads f (MODEL.md §4–5; `chord.rs`) is
//! u = x_b + J⁻¹ b(f), J the Dirichlet-eliminated tangent at x_b (`linsolve/dirichlet.rs`:
//! identity in the Dirichlet rows and columns) and b(f) its right-hand side: −(x_b − g) in the
//! Dirichlet rows D, (f − R_b)_F − J_FD b_D in the free rows F, R_b = R(x_b) without loads. The
//! loads enter b in the free rows only (a Dirichlet row replaces whatever load sits on a clamped
//! vertex, MODEL.md §5), so b(f) = b(0) + f_F and
//!
//!   u = x₀ + J⁻¹ f_F,   x₀ = x_b + J⁻¹ b(0),
//!
//! x₀ once per base (one full solve, refined as the `linear` mode refines it). A probe reads
//! wᵀ u for vectors w with a few entries on vertex u dofs (the differences of eq. 26), and its
//! loads are sums of such vectors, f_F = Σ_k t_k w_k,F. With the kept factorization
//! P L D Lᵀ Pᵀ = S J (S the row scaling of `linsolve/ldlt.rs`, 1 on every u row, so S w = w):
//!
//!   wᵀ u = wᵀ x₀ + Σ_k t_k (L⁻¹ Pᵀ w_F)ᵀ D⁻¹ (L⁻¹ Pᵀ w_k,F),
//!
//! (Dirichlet rows of J⁻¹ f_F are zero, so wᵀ J⁻¹ f_F = w_Fᵀ J⁻¹ f_F). Each L⁻¹ Pᵀ w_F is a
//! sparse forward solve (`linsolve/sparse_rhs.rs`), shared by the w that reads a difference and
//! the load along it. The forms are those of the factorization without iterative refinement:
//! exact for a Cholesky factor, of the regularized matrix for an LDLᵀ whose pivots were
//! regularized (x₀ is refined).
//!
//! The full `linear` step also checks det F > 0 at every quadrature point of u; the response,
//! which never forms u, does not.

use super::linsolve::{Reach, Triangular};

/// One entry of a sparse vector on the vertex u dofs: `value` at component `component` (0: x,
/// 1: y) of vertex `vertex` (index j (n + 1) + i).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexEntry {
    pub vertex: usize,
    pub component: usize,
    pub value: f64,
}

/// The linear response of one base state (module docs).
#[derive(Debug, Clone)]
pub struct LinearResponse {
    tri: Triangular,
    /// x₀ = x_b + J⁻¹ b(0).
    x0: Vec<f64>,
    /// The u dof of each vertex component, and whether it is a Dirichlet dof.
    dofs: Vec<[(usize, bool); 2]>,
}

impl LinearResponse {
    /// From the factor of J, x₀, the P2 node of each vertex and the Dirichlet dofs.
    pub(crate) fn new(
        tri: Triangular,
        x0: Vec<f64>,
        vertex_nodes: impl Iterator<Item = usize>,
        is_dirichlet: &[bool],
    ) -> LinearResponse {
        let dofs = vertex_nodes
            .map(|m| [0, 1].map(|c| (2 * m + c, is_dirichlet[2 * m + c])))
            .collect();
        LinearResponse { tri, x0, dofs }
    }

    /// The factor the forward solves use.
    pub fn factor(&self) -> &Triangular {
        &self.tri
    }

    /// A solve buffer for [`LinearResponse::forward`].
    pub fn reach(&self) -> Reach {
        self.tri.reach()
    }

    fn dof(&self, e: &VertexEntry) -> (usize, bool) {
        self.dofs[e.vertex][e.component]
    }

    /// wᵀ x₀.
    pub fn base(&self, w: &[VertexEntry]) -> f64 {
        w.iter().map(|e| e.value * self.x0[self.dof(e).0]).sum()
    }

    /// `out` ← L⁻¹ Pᵀ w_F (w without its Dirichlet entries).
    pub fn forward(&self, w: &[VertexEntry], out: &mut Reach) {
        let free: Vec<(usize, f64)> = w
            .iter()
            .map(|e| (self.dof(e), e.value))
            .filter(|((_, dirichlet), _)| !dirichlet)
            .map(|((d, _), v)| (d, v))
            .collect();
        self.tri.forward(&free, out);
    }

    /// w_aᵀ J⁻¹ w_b,F for the forward solves `a`, `b` of w_a, w_b.
    pub fn form(&self, a: &Reach, b: &Reach) -> f64 {
        self.tri.form(a, b)
    }
}
