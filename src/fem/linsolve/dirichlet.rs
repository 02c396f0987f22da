//! The symmetric elimination of the Dirichlet dofs (MODEL.md §4: u = 0 on Γ_bot, u = (0, ε) on
//! Γ_top). Newton's residual holds x − g in the Dirichlet rows, so the update there is
//! δ_D = −(x − g); the Dirichlet rows and columns of J are replaced by the identity and the
//! columns' values at the free rows move to the right-hand side, b_F ← b_F − J_FD δ_D. The
//! eliminated J stays symmetric where J is.

use super::sparsity::Pattern;

/// The Jacobian of one state with its Dirichlet rows and columns replaced by the identity; `dcol`
/// holds the eliminated column values at the free rows, for the right-hand side (the solver's
/// `eliminate` writes both).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Eliminated<'a> {
    pub(crate) vals: &'a [f64],
    pub(crate) dcol: &'a [f64],
}

/// Where the Dirichlet dofs sit in the pattern.
#[derive(Debug, Clone)]
pub(crate) struct Dirichlet {
    /// Entries (value index, row, Dirichlet column) of Dirichlet columns at free rows.
    entries: Vec<(usize, usize, usize)>,
    /// Entries in a Dirichlet row or column, with their eliminated value (1 on the diagonal).
    fixed: Vec<(usize, f64)>,
}

impl Dirichlet {
    pub(crate) fn new(pattern: &Pattern, is_dirichlet: &[bool]) -> Dirichlet {
        let mut entries = Vec::new();
        let mut fixed = Vec::new();
        let row_idx = pattern.row_idx();
        for c in 0..pattern.ndof() {
            let cd = is_dirichlet[c];
            for k in pattern.column(c) {
                let r = row_idx[k];
                if cd && !is_dirichlet[r] {
                    entries.push((k, r, c));
                }
                if cd || is_dirichlet[r] {
                    fixed.push((k, if r == c { 1.0 } else { 0.0 }));
                }
            }
        }
        Dirichlet { entries, fixed }
    }

    /// Eliminates the Dirichlet rows and columns of freshly assembled values in place, keeping
    /// the column values the right-hand side needs in `dcol`.
    pub(crate) fn eliminate(&self, vals: &mut [f64], dcol: &mut Vec<f64>) {
        dcol.clear();
        dcol.extend(self.entries.iter().map(|&(k, _, _)| vals[k]));
        for &(k, v) in &self.fixed {
            vals[k] = v;
        }
    }

    /// b_F ← b_F − J_FD b_D: the eliminated columns `dcol` (of [`Dirichlet::eliminate`]) times
    /// the Dirichlet values of `rhs` moved to its free rows.
    pub(crate) fn move_columns(&self, rhs: &mut [f64], dcol: &[f64]) {
        for (&(_, r, d), &v) in self.entries.iter().zip(dcol) {
            let dd = rhs[d];
            if dd != 0.0 {
                rhs[r] -= v * dd;
            }
        }
    }
}
