//! Newton's method for one implicit Euler step (MODEL.md §4): full steps from the initial guess,
//! stopping when ‖R‖₂ < atol or ‖R‖₂/‖R₀‖₂ < rtol, R₀ the residual at the guess, with the
//! Dirichlet rows of R holding x − g. A guess that already meets the rule costs no iteration.
//!
//! R = ∂E/∂q + (solvent terms) − f, f the nodal point loads. The linear systems are solved with
//! faer: the symbolic factorization is computed once per mesh and reused. The factorization is
//! chosen by the system's structure:
//! - elastic plane stress: the tangent is the Hessian of E, symmetric positive definite near
//!   stable states once the Dirichlet dofs are eliminated symmetrically: sparse Cholesky (LLᵀ);
//! - everything else is symmetric after scaling the η rows by −τ (the c–η coupling becomes
//!   −M in both blocks) and indefinite: p and η are "negative" unknowns. Sparse LDLᵀ with the
//!   expected pivot signs (+ for u, c; − for p, η) and dynamic regularization of pivots that are
//!   zero or of the wrong sign (the p block of plane strain), followed by iterative refinement
//!   against the unregularized matrix until the solve is exact to roundoff;
//! - sparse LU when either of those fails (not positive definite, refinement not converging).

use super::assembly::{Assembler, EvalInput, Located};
use super::material::PointError;
use crate::backend::{SolveError, StepReport};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LdltRef, SymbolicCholesky};
use faer::sparse::linalg::cholesky::{LltRef, SymmetricOrdering};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::Side;
use std::time::{Duration, Instant};

/// Parallelism of the sparse factorizations and solves. Sequential: on the 2-core machines this
/// project runs on, faer's rayon-parallel supernodal kernels took 1.8× longer than sequential
/// ones for the n = 100 systems (docs/performance.md), and the results do not depend on it.
pub const FACTOR_PARALLELISM: faer::Par = faer::Par::Seq;

/// Stopping rule and iteration cap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonParams {
    pub atol: f64,
    pub rtol: f64,
    pub max_iterations: usize,
}

/// Which factorization the system's structure allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorization {
    Cholesky,
    Ldlt,
    Lu,
}

/// Accumulated wall time per phase (for benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    pub assembly: Duration,
    pub factorization: Duration,
    pub solve: Duration,
    pub iterations: usize,
}

/// Median seconds per phase of one Newton iteration ([`Newton::phase_medians`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseMedians {
    pub residual: f64,
    pub assembly: f64,
    pub factorization: f64,
    pub solve: f64,
    pub iteration: f64,
    pub kind: Factorization,
}

/// The Newton solver of one mesh and material: the assembler, the fixed pattern, the symbolic
/// factorization and work arrays.
pub struct Newton {
    pub asm: Assembler,
    pub kind: Factorization,
    /// Nested-dissection order (forward, inverse) for the symmetric factorizations.
    order: (Vec<usize>, Vec<usize>),
    llt_values: Vec<f64>,
    sym_lu: Option<SymbolicLu<usize>>,
    sym_ldlt: Option<SymbolicCholesky<usize>>,
    ldlt_values: Vec<f64>,
    /// Expected pivot signs (+1 for u and c, −1 for p and η) and the row scaling (−τ for η).
    signs: Vec<i8>,
    row_scale: Vec<f64>,
    vals: Vec<f64>,
    res: Vec<f64>,
    pub timings: Timings,
}

/// The solver error for a density undefined at a point (`jm`: the Gent limit, for the message).
pub fn locate(l: Located, jm: f64) -> SolveError {
    let [x, y] = l.x;
    match l.err {
        PointError::DetF(det) => SolveError::NonPositiveDetF { det, x, y },
        PointError::Gent(trc) => SolveError::GentLimit { trc, jm, x, y },
        PointError::Phi(phi) => SolveError::PhiOutOfRange { phi, x, y },
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl Newton {
    pub fn new(asm: Assembler) -> Newton {
        let kind = if asm.mat.solvent.is_none() && !asm.mat.plane_strain {
            Factorization::Cholesky
        } else {
            Factorization::Ldlt
        };
        let nnz = asm.nnz();
        let ndof = asm.dofs.ndof;
        let mut signs = vec![1i8; ndof];
        let nv = asm.dofs.n_vertices;
        for off in [asm.dofs.p, asm.dofs.eta].into_iter().flatten() {
            signs[off..off + nv].fill(-1);
        }
        let mut newton = Newton {
            asm,
            kind,
            order: (Vec::new(), Vec::new()),
            llt_values: Vec::new(),
            sym_lu: None,
            sym_ldlt: None,
            ldlt_values: Vec::new(),
            signs: Vec::new(),
            row_scale: vec![1.0; ndof],
            vals: vec![0.0; nnz],
            res: vec![0.0; ndof],
            timings: Timings::default(),
        };
        newton.signs = signs;
        let fwd = newton.asm.nested_dissection();
        let mut inv = vec![0; fwd.len()];
        for (k, &d) in fwd.iter().enumerate() {
            inv[d] = k;
        }
        newton.order = (fwd, inv);
        newton
    }

    fn pattern(&self) -> SymbolicSparseColMatRef<'_, usize> {
        let n = self.asm.dofs.ndof;
        SymbolicSparseColMatRef::new_checked(n, n, &self.asm.col_ptr, None, &self.asm.row_idx)
    }

    /// R(x) − f with Dirichlet rows x − g, into `self.res`; returns ‖R‖₂.
    fn residual(
        &mut self,
        inp: &EvalInput,
        loads: &[f64],
        top: f64,
        with_matrix: bool,
    ) -> Result<f64, SolveError> {
        let t = Instant::now();
        let vals = if with_matrix {
            Some(&mut self.vals[..])
        } else {
            None
        };
        self.asm
            .assemble(inp, &mut self.res, vals)
            .map_err(|l| locate(l, self.asm.mat.jm))?;
        for (r, f) in self.res.iter_mut().zip(loads) {
            *r -= f;
        }
        for &(d, factor) in &self.asm.dirichlet {
            self.res[d] = inp.x[d] - factor * top;
        }
        self.timings.assembly += t.elapsed();
        let r = norm(&self.res);
        if !r.is_finite() {
            return Err(SolveError::NonFinite { what: "residual" });
        }
        Ok(r)
    }

    /// Solves J δ = −R (with the current `self.vals`, `self.res`), eliminating Dirichlet dofs
    /// symmetrically; returns δ.
    fn linear_solve(&mut self) -> Result<Vec<f64>, SolveError> {
        let n = self.asm.dofs.ndof;
        let mut rhs: Vec<f64> = self.res.iter().map(|r| -r).collect();
        // Dirichlet rows: δ_d = −(x_d − g_d); move J_{:,d} δ_d to the right-hand side.
        for &(d, _) in &self.asm.dirichlet {
            let dd = rhs[d];
            for k in self.asm.col_ptr[d]..self.asm.col_ptr[d + 1] {
                let r = self.asm.row_idx[k];
                if !self.asm.is_dirichlet[r] && dd != 0.0 {
                    rhs[r] -= self.vals[k] * dd;
                }
            }
        }
        for c in 0..n {
            let cd = self.asm.is_dirichlet[c];
            for k in self.asm.col_ptr[c]..self.asm.col_ptr[c + 1] {
                let r = self.asm.row_idx[k];
                if cd || self.asm.is_dirichlet[r] {
                    self.vals[k] = if r == c { 1.0 } else { 0.0 };
                }
            }
        }
        if self.vals.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { what: "Jacobian" });
        }
        let lin = |e: String| SolveError::Linear(e);
        let mut solved = false;
        if self.kind == Factorization::Cholesky {
            match self.llt_solve(&mut rhs) {
                Ok(()) => solved = true,
                // Not positive definite (e.g. past a material instability): LDLT, then LU.
                Err(_) => self.kind = Factorization::Ldlt,
            }
        }
        if !solved && self.kind == Factorization::Ldlt {
            match self.ldlt_solve(&rhs) {
                Ok(x) => {
                    rhs = x;
                    solved = true;
                }
                // Refinement not converging (severely ill-conditioned): LU from now on.
                Err(_) => self.kind = Factorization::Lu,
            }
        }
        if !solved {
            let t = Instant::now();
            if self.sym_lu.is_none() {
                let s = SymbolicLu::try_new(self.pattern()).map_err(|e| lin(format!("{e:?}")))?;
                self.sym_lu = Some(s);
            }
            let sym = self
                .sym_lu
                .clone()
                .ok_or_else(|| lin("no symbolic factorization".into()))?;
            let mat = SparseColMatRef::new(self.pattern(), &self.vals);
            let lu = Lu::try_new_with_symbolic(sym, mat).map_err(|e| lin(format!("LU: {e:?}")))?;
            self.timings.factorization += t.elapsed();
            let t2 = Instant::now();
            lu.solve_in_place(faer::ColMut::from_slice_mut(&mut rhs).as_mat_mut());
            self.timings.solve += t2.elapsed();
        }
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite {
                what: "Newton update",
            });
        }
        Ok(rhs)
    }

    /// The symmetrizing row scaling of the η rows, −τ (MODEL.md §4: the c–η coupling becomes −M
    /// in both off-diagonal blocks).
    fn set_row_scale(&mut self, dt: f64) {
        if let Some(off) = self.asm.dofs.eta {
            let nv = self.asm.dofs.n_vertices;
            self.row_scale[off..off + nv].fill(-dt);
        }
    }

    /// The symbolic Cholesky structure (nested-dissection order), once per mesh.
    fn ensure_symbolic(&mut self) -> Result<(), SolveError> {
        if self.sym_ldlt.is_none() {
            let n = self.asm.dofs.ndof;
            let perm = faer::perm::PermRef::new_checked(&self.order.0, &self.order.1, n);
            let s = factorize_symbolic_cholesky(
                self.pattern(),
                Side::Lower,
                SymmetricOrdering::Custom(perm),
                Default::default(),
            )
            .map_err(|e| SolveError::Linear(format!("{e:?}")))?;
            self.ldlt_values = vec![0.0; s.len_val()];
            self.sym_ldlt = Some(s);
        }
        Ok(())
    }

    /// Cholesky solve of J δ = b in place (J in `self.vals`, Dirichlet-eliminated, SPD).
    fn llt_solve(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        let lin = |e: String| SolveError::Linear(e);
        let t = Instant::now();
        self.ensure_symbolic()?;
        let sym = self
            .sym_ldlt
            .as_ref()
            .ok_or_else(|| lin("no symbolic factorization".into()))?;
        if self.llt_values.len() != sym.len_val() {
            self.llt_values = vec![0.0; sym.len_val()];
        }
        let par = FACTOR_PARALLELISM;
        let n = self.asm.dofs.ndof;
        let mat = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.asm.col_ptr, None, &self.asm.row_idx),
            &self.vals,
        );
        let mut mem =
            MemBuffer::try_new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                .map_err(|e| lin(format!("{e:?}")))?;
        sym.factorize_numeric_llt(
            &mut self.llt_values,
            mat,
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| lin(format!("LLT: {e:?}")))?;
        self.timings.factorization += t.elapsed();
        let t2 = Instant::now();
        let mut smem = MemBuffer::try_new(sym.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| lin(format!("{e:?}")))?;
        LltRef::new(sym, &self.llt_values).solve_in_place_with_conj(
            faer::Conj::No,
            faer::ColMut::from_slice_mut(rhs).as_mat_mut(),
            par,
            MemStack::new(&mut smem),
        );
        self.timings.solve += t2.elapsed();
        Ok(())
    }

    /// Symmetric indefinite solve of J δ = b (J in `self.vals`, Dirichlet-eliminated): scale the
    /// η rows by −τ to symmetrize, LDLᵀ with sign-guided regularization, iterative refinement.
    fn ldlt_solve(&mut self, b: &[f64]) -> Result<Vec<f64>, SolveError> {
        let n = self.asm.dofs.ndof;
        let lin = |e: String| SolveError::Linear(e);
        let t = Instant::now();
        // Row scaling (−τ on η rows) and the scaled values.
        let mut a = self.vals.clone();
        for c in 0..n {
            for k in self.asm.col_ptr[c]..self.asm.col_ptr[c + 1] {
                a[k] *= self.row_scale[self.asm.row_idx[k]];
            }
        }
        self.ensure_symbolic()?;
        let sym = self
            .sym_ldlt
            .as_ref()
            .ok_or_else(|| lin("no symbolic factorization".into()))?;
        let par = FACTOR_PARALLELISM;
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let reg = LdltRegularization {
            dynamic_regularization_signs: Some(&self.signs),
            dynamic_regularization_delta: 1e-10 * scale,
            dynamic_regularization_epsilon: 1e-14 * scale,
        };
        let mat = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.asm.col_ptr, None, &self.asm.row_idx),
            &a,
        );
        let mut mem =
            MemBuffer::try_new(sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()))
                .map_err(|e| lin(format!("{e:?}")))?;
        sym.factorize_numeric_ldlt(
            &mut self.ldlt_values,
            mat,
            Side::Lower,
            reg,
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| lin(format!("LDLT: {e:?}")))?;
        if self.ldlt_values.iter().any(|v| !v.is_finite()) {
            return Err(lin("LDLT: non-finite factor".into()));
        }
        self.timings.factorization += t.elapsed();
        let t2 = Instant::now();
        let mut smem = MemBuffer::try_new(sym.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| lin(format!("{e:?}")))?;
        let ldlt = LdltRef::new(sym, &self.ldlt_values);
        // Scaled right-hand side, then refinement: x += A⁻¹_reg (b − A x).
        let bs: Vec<f64> = b.iter().zip(&self.row_scale).map(|(v, s)| v * s).collect();
        let bnorm = norm(&bs);
        let mut x = vec![0.0; n];
        let mut r = bs.clone();
        let mut last = f64::INFINITY;
        for _ in 0..20 {
            let mut d = r.clone();
            ldlt.solve_in_place_with_conj(
                faer::Conj::No,
                faer::ColMut::from_slice_mut(&mut d).as_mat_mut(),
                par,
                MemStack::new(&mut smem),
            );
            for (xi, di) in x.iter_mut().zip(&d) {
                *xi += di;
            }
            r.copy_from_slice(&bs);
            for c in 0..n {
                for k in self.asm.col_ptr[c]..self.asm.col_ptr[c + 1] {
                    r[self.asm.row_idx[k]] -= a[k] * x[c];
                }
            }
            // Converged to roundoff, or stagnating at a level far below Newton's needs.
            let rn = norm(&r);
            if !(rn > 1e-12 * bnorm) || (rn > 0.5 * last && rn <= 1e-9 * bnorm) {
                self.timings.solve += t2.elapsed();
                return Ok(x);
            }
            last = rn;
        }
        Err(lin("LDLT refinement did not converge".into()))
    }

    /// Median wall time of each phase of one Newton iteration at state `x` over `reps`
    /// repetitions (for `cargo bench`): residual assembly, residual + Jacobian assembly, numeric
    /// factorization, triangular solves, and the whole iteration (assembly + factorization +
    /// solve + the residual of the update).
    pub fn phase_medians(
        &mut self,
        x: &[f64],
        x_old: &[f64],
        dt: f64,
        loads: &[f64],
        top: f64,
        reps: usize,
    ) -> Result<PhaseMedians, SolveError> {
        self.set_row_scale(dt);
        let median = |mut v: Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v[v.len() / 2]
        };
        let (mut res, mut jac, mut fac, mut sol, mut whole) =
            (vec![], vec![], vec![], vec![], vec![]);
        for _ in 0..reps.max(1) {
            let inp = EvalInput { x, x_old, dt };
            let t = Instant::now();
            self.residual(&inp, loads, top, false)?;
            res.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            self.residual(&inp, loads, top, true)?;
            jac.push(t.elapsed().as_secs_f64());
            let before = self.timings;
            let t = Instant::now();
            let delta = self.linear_solve()?;
            let lin = t.elapsed().as_secs_f64();
            fac.push((self.timings.factorization - before.factorization).as_secs_f64());
            sol.push((self.timings.solve - before.solve).as_secs_f64());
            let x1: Vec<f64> = x.iter().zip(&delta).map(|(a, b)| a + b).collect();
            let t = Instant::now();
            self.residual(&EvalInput { x: &x1, x_old, dt }, loads, top, false)?;
            whole.push(jac.last().copied().unwrap_or(0.0) + lin + t.elapsed().as_secs_f64());
        }
        Ok(PhaseMedians {
            residual: median(res),
            assembly: median(jac),
            factorization: median(fac),
            solve: median(sol),
            iteration: median(whole),
            kind: self.kind,
        })
    }

    /// One implicit Euler step: `x` is the initial guess on entry (and `x_old` the previous
    /// state), the solution on success; on failure `x` holds the last iterate (callers keep the
    /// guess if they need it: the native backend's guess is `x_old` itself).
    pub fn solve(
        &mut self,
        x: &mut Vec<f64>,
        x_old: &[f64],
        dt: f64,
        loads: &[f64],
        top: f64,
        p: &NewtonParams,
    ) -> Result<StepReport, SolveError> {
        self.set_row_scale(dt);
        self.iterate(x, x_old, dt, loads, top, p)
    }

    fn iterate(
        &mut self,
        x: &mut Vec<f64>,
        x_old: &[f64],
        dt: f64,
        loads: &[f64],
        top: f64,
        p: &NewtonParams,
    ) -> Result<StepReport, SolveError> {
        let r0 = self.residual(&EvalInput { x, x_old, dt }, loads, top, false)?;
        let done = |r: f64| r < p.atol || r / r0 < p.rtol;
        if done(r0) {
            self.asm
                .check_state(x)
                .map_err(|l| locate(l, self.asm.mat.jm))?;
            return Ok(StepReport {
                newton_iterations: 0,
                initial_residual: r0,
                final_residual: r0,
            });
        }
        let mut r = r0;
        for it in 1..=p.max_iterations {
            // The tangent at the current iterate: at the first iteration assembled now, later
            // alongside the residual of the previous update (one assembly pass per iteration).
            if it == 1 {
                self.residual(&EvalInput { x, x_old, dt }, loads, top, true)?;
            }
            let delta = self.linear_solve()?;
            for (xi, di) in x.iter_mut().zip(&delta) {
                *xi += di;
            }
            self.timings.iterations += 1;
            let more = it < p.max_iterations;
            r = self.residual(&EvalInput { x, x_old, dt }, loads, top, more)?;
            if done(r) {
                self.asm
                    .check_state(x)
                    .map_err(|l| locate(l, self.asm.mat.jm))?;
                return Ok(StepReport {
                    newton_iterations: it,
                    initial_residual: r0,
                    final_residual: r,
                });
            }
        }
        Err(SolveError::NotConverged {
            iterations: p.max_iterations,
            residual: r,
            initial: r0,
        })
    }
}
