//! Sparse Cholesky, J = LLᵀ: the factorization of the elastic plane-stress tangent, the Hessian
//! of E (MODEL.md §3) with the Dirichlet dofs eliminated symmetrically, positive definite near
//! stable states. A pivot that is not positive fails the factorization (the solver then falls
//! back to LDLᵀ).

use super::symbolic::Symbolic;
use super::{Factor, System, FACTOR_PARALLELISM};
use crate::fem::error::{Factorization, LinearError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::LltRef;
use faer::sparse::SparseColMatRef;
use faer::Side;

/// The numeric values of L in the shared symbolic structure.
#[derive(Debug, Default)]
pub(crate) struct Cholesky {
    values: Vec<f64>,
}

impl Factor for Cholesky {
    fn kind(&self) -> Factorization {
        Factorization::Cholesky
    }

    fn lower(&self) -> Option<&[f64]> {
        Some(&self.values)
    }

    fn factorize(
        &mut self,
        sys: &System<'_>,
        sym: &mut Symbolic,
        vals: &[f64],
    ) -> Result<(), LinearError> {
        let kind = Factorization::Cholesky;
        let (symbolic, mem) = sym.symmetric_with_scratch(kind)?;
        self.values.resize(symbolic.len_val(), 0.0);
        let mat = SparseColMatRef::new(sys.pattern.faer(), vals);
        symbolic
            .factorize_numeric_llt(
                &mut self.values,
                mat,
                Side::Lower,
                LltRegularization::default(),
                FACTOR_PARALLELISM,
                MemStack::new(mem),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| LinearError::numeric(kind, e))
    }

    fn solve_in_place(
        &self,
        _sys: &System<'_>,
        sym: &Symbolic,
        d: &mut [f64],
    ) -> Result<(), LinearError> {
        let par = FACTOR_PARALLELISM;
        let symbolic = sym.symmetric(Factorization::Cholesky)?;
        let mut mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, par))
            .map_err(LinearError::memory)?;
        LltRef::new(symbolic, &self.values).solve_in_place_with_conj(
            faer::Conj::No,
            faer::ColMut::from_slice_mut(d).as_mat_mut(),
            par,
            MemStack::new(&mut mem),
        );
        Ok(())
    }
}
