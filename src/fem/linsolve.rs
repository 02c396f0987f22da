//! The linear systems of Newton's method (MODEL.md §4): J δ = −R with the Dirichlet dofs
//! eliminated symmetrically, solved with faer. The symbolic factorization is computed once per
//! mesh, in a geometric nested-dissection order ([`Assembler::nested_dissection`]). The numeric
//! factorization is chosen by the system's structure:
//! - elastic plane stress: J is the Hessian of E, symmetric positive definite near stable states:
//!   sparse Cholesky (LLᵀ);
//! - everything else is symmetric after scaling the η rows by −τ (the c–η coupling becomes −M in
//!   both blocks) and indefinite: p and η are "negative" unknowns. Sparse LDLᵀ with the expected
//!   pivot signs (+ for u, c; − for p, η) and dynamic regularization of pivots that are zero or of
//!   the wrong sign (the p block of plane strain), then iterative refinement against the
//!   unregularized matrix;
//! - sparse LU when either of those fails (not positive definite, refinement not converging).
//!
//! **Reusing factorizations.** The last few numeric factorizations are kept. Before a new one is
//! computed, a kept one is tried as the preconditioner of iterative refinement,
//! x ← x + P⁻¹(b − J x), against the current J:
//! - at the first linear solve of an implicit Euler step, where J is that of a converged state
//!   (the previous step's, or the same state again for the final solve of an ABM step) or one a
//!   tiny Newton update away: the refinement contracts by 1e-5 to 1e-8 per sweep;
//! - not at later Newton iterations: J has moved further there, the refinement would contract by
//!   about 1e-2 per sweep and cost more than a new factorization.
//!
//! The solution is accepted only when ‖b − J x‖ ≤ 1e-11 ‖b‖ (a fresh LDLᵀ of the hydrogel
//! systems gives 4e-12), so the Newton iterates are those of fresh factorizations to roundoff. A
//! refinement whose first sweep predicts more sweeps than a new factorization costs (fixed
//! budget, so that every run makes the same choices) is abandoned for a new one.

use super::assembly::Assembler;
use crate::backend::SolveError;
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

/// Numeric factorizations kept for reuse (the start of the tentative solve, and the two latest).
const KEPT: usize = 3;

/// Relative residual a refined solve must reach (fresh LDLᵀ, or a reused factorization; a fresh
/// LDLᵀ of the hydrogel systems gives about 4e-12 without refinement) ...
const EXACT: f64 = 1e-11;
/// ... or stagnate at, when roundoff in J x limits it (the row-scaled hydrogel systems stop near
/// 2e-12): far below what Newton's iterates feel.
const FLOOR: f64 = 1e-9;

/// Refinement sweeps (a triangular solve and a product with J) a kept factorization may spend:
/// about what a new Cholesky factorization and its solve cost at n = 100 (0.13 s against 0.023 s
/// per sweep, docs/performance.md; a hydrogel LDLᵀ costs more, about 10 sweeps). A fixed number
/// rather than timings keeps every run's sequence of solves, hence its output, identical.
const KEPT_SWEEPS: usize = 5;

/// Whether a linear solve may try kept factorizations before a new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reuse {
    /// The first linear solve of an implicit Euler step: the hinted and the latest one.
    First,
    /// Later Newton iterations (J has moved too far: refinement contracts by about 1e-2 per
    /// sweep, slower than a new factorization), and benchmarks of a new factorization.
    Never,
}

/// Sweeps to reach [`EXACT`] at a contraction `rho` per sweep.
fn predicted_sweeps(rho: f64) -> usize {
    if !(rho < 1.0) {
        return usize::MAX;
    }
    if rho <= 0.0 {
        return 1;
    }
    (EXACT.ln() / rho.ln()).ceil() as usize
}

/// Which factorization the system's structure allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorization {
    Cholesky,
    Ldlt,
    Lu,
}

/// Accumulated wall time per phase and counts (for benchmarks and `StepReport`s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    pub assembly: Duration,
    pub factorization: Duration,
    pub solve: Duration,
    pub iterations: usize,
    /// Numeric factorizations computed.
    pub factorizations: usize,
    /// Linear solves done by refinement with a kept factorization instead of a new one.
    pub reused: usize,
}

/// A kept numeric factorization: which one, its values, and a generation stamp (0: empty) so
/// that a reference to it can tell whether it was overwritten since.
#[derive(Debug, Clone, Default)]
struct Slot {
    kind: Option<Factorization>,
    values: Vec<f64>,
    generation: u64,
    last_used: u64,
}

/// A reference to a kept factorization (slot index, generation).
pub type FactorRef = (usize, u64);

/// The Jacobian of one state with its Dirichlet rows and columns replaced by the identity; `dcol`
/// holds the eliminated column values (for the right-hand side) in the order of
/// `LinearSolver::dirichlet_entries`.
#[derive(Debug, Clone, Copy)]
pub struct Eliminated<'a> {
    pub vals: &'a [f64],
    pub dcol: &'a [f64],
}

/// Factorizations of one mesh's Jacobians: pattern data, orderings, symbolic factorizations and
/// the kept numeric ones.
pub struct LinearSolver {
    pub kind: Factorization,
    /// Nested-dissection order (forward, inverse) for the symmetric factorizations.
    order: (Vec<usize>, Vec<usize>),
    sym: Option<SymbolicCholesky<usize>>,
    sym_lu: Option<SymbolicLu<usize>>,
    slots: Vec<Slot>,
    clock: u64,
    /// The slot of the latest new factorization.
    latest: Option<usize>,
    /// Expected pivot signs (+1 for u and c, −1 for p and η) and the row scaling (−τ for η).
    signs: Vec<i8>,
    row_scale: Vec<f64>,
    /// Entries (value index, row, Dirichlet column) of Dirichlet columns at free rows.
    dirichlet_entries: Vec<(usize, usize, usize)>,
    /// Entries in a Dirichlet row or column, with their eliminated value (1 on the diagonal).
    fixed_entries: Vec<(usize, f64)>,
    /// Why the factorization changed during the run (Cholesky → LDLᵀ → LU), for the user.
    pub fallbacks: Vec<String>,
    /// Scratch memory of the numeric factorizations, allocated once per mesh (a new buffer per
    /// factorization cost page faults on every call).
    scratch: Option<MemBuffer>,
}

fn lin(e: String) -> SolveError {
    SolveError::Linear(e)
}

impl LinearSolver {
    pub fn new(asm: &Assembler) -> LinearSolver {
        let kind = if asm.mat.solvent.is_none() && !asm.mat.plane_strain {
            Factorization::Cholesky
        } else {
            Factorization::Ldlt
        };
        let ndof = asm.dofs.ndof;
        let mut signs = vec![1i8; ndof];
        let nv = asm.dofs.n_vertices;
        for off in [asm.dofs.p, asm.dofs.eta].into_iter().flatten() {
            signs[off..off + nv].fill(-1);
        }
        let fwd = asm.nested_dissection();
        let mut inv = vec![0; fwd.len()];
        for (k, &d) in fwd.iter().enumerate() {
            inv[d] = k;
        }
        let mut dirichlet_entries = Vec::new();
        let mut fixed_entries = Vec::new();
        for c in 0..ndof {
            let cd = asm.is_dirichlet[c];
            for k in asm.col_ptr[c]..asm.col_ptr[c + 1] {
                let r = asm.row_idx[k];
                if cd && !asm.is_dirichlet[r] {
                    dirichlet_entries.push((k, r, c));
                }
                if cd || asm.is_dirichlet[r] {
                    fixed_entries.push((k, if r == c { 1.0 } else { 0.0 }));
                }
            }
        }
        LinearSolver {
            kind,
            order: (fwd, inv),
            sym: None,
            sym_lu: None,
            slots: vec![Slot::default(); KEPT],
            clock: 0,
            latest: None,
            signs,
            row_scale: vec![1.0; ndof],
            dirichlet_entries,
            fixed_entries,
            fallbacks: Vec::new(),
            scratch: None,
        }
    }

    /// Number of eliminated Dirichlet-column values an [`Eliminated`] carries.
    pub fn n_dirichlet_entries(&self) -> usize {
        self.dirichlet_entries.len()
    }

    /// Eliminate the Dirichlet rows and columns of freshly assembled values in place, keeping
    /// the column values the right-hand side needs in `dcol`.
    pub fn eliminate(&self, vals: &mut [f64], dcol: &mut Vec<f64>) {
        dcol.clear();
        dcol.extend(self.dirichlet_entries.iter().map(|&(k, _, _)| vals[k]));
        for &(k, v) in &self.fixed_entries {
            vals[k] = v;
        }
    }

    /// The symmetrizing row scaling of the η rows, −τ (MODEL.md §4: the c–η coupling becomes −M
    /// in both off-diagonal blocks).
    pub fn set_row_scale(&mut self, asm: &Assembler, dt: f64) {
        if let Some(off) = asm.dofs.eta {
            let nv = asm.dofs.n_vertices;
            self.row_scale[off..off + nv].fill(-dt);
        }
    }

    fn pattern<'a>(asm: &'a Assembler) -> SymbolicSparseColMatRef<'a, usize> {
        let n = asm.dofs.ndof;
        SymbolicSparseColMatRef::new_checked(n, n, &asm.col_ptr, None, &asm.row_idx)
    }

    /// Solves J δ = −R (`res` holds R with its Dirichlet rows x − g): the Dirichlet unknowns are
    /// set to −(x − g) and their columns moved to the right-hand side. `hint` names a kept
    /// factorization likely to fit J; `at` says which linear solve of a Newton solve this is.
    /// Returns δ and the kept factorization that solved it (None for LU).
    pub fn solve(
        &mut self,
        asm: &Assembler,
        jac: Eliminated,
        res: &[f64],
        hint: Option<FactorRef>,
        at: Reuse,
        timings: &mut Timings,
    ) -> Result<(Vec<f64>, Option<FactorRef>), SolveError> {
        let mut rhs: Vec<f64> = res.iter().map(|r| -r).collect();
        for (&(_, r, d), &v) in self.dirichlet_entries.iter().zip(jac.dcol) {
            let dd = rhs[d];
            if dd != 0.0 {
                rhs[r] -= v * dd;
            }
        }
        if at == Reuse::First {
            let mut tried = [usize::MAX; 2];
            let hinted = hint
                .filter(|&(s, g)| self.slots[s].generation == g)
                .map(|h| h.0);
            for (t, s) in [hinted, self.latest].into_iter().flatten().enumerate() {
                if tried.contains(&s) || self.slots[s].kind != Some(self.kind) {
                    continue;
                }
                tried[t] = s;
                let t0 = Instant::now();
                let x = self.refine(asm, s, jac.vals, &rhs, Some(KEPT_SWEEPS))?;
                timings.solve += t0.elapsed();
                if let Some(x) = x {
                    timings.reused += 1;
                    return Ok((x, Some(self.touch(s))));
                }
            }
        }
        if jac.vals.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { what: "Jacobian" });
        }
        let x = self.fresh(asm, jac.vals, rhs, hint, timings)?;
        if x.0.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite {
                what: "Newton update",
            });
        }
        Ok(x)
    }

    fn touch(&mut self, s: usize) -> FactorRef {
        self.clock += 1;
        self.slots[s].last_used = self.clock;
        (s, self.slots[s].generation)
    }

    /// A new factorization of J (into the least recently used slot other than `keep`), then the
    /// solve; falls back from Cholesky to LDLᵀ to LU.
    fn fresh(
        &mut self,
        asm: &Assembler,
        vals: &[f64],
        mut rhs: Vec<f64>,
        keep: Option<FactorRef>,
        timings: &mut Timings,
    ) -> Result<(Vec<f64>, Option<FactorRef>), SolveError> {
        let keep = keep.map(|k| k.0);
        let slot = (0..KEPT)
            .filter(|&s| Some(s) != keep || KEPT == 1)
            .min_by_key(|&s| self.slots[s].last_used)
            .unwrap_or(0);
        if self.kind == Factorization::Cholesky {
            match self.factor(asm, slot, vals, Factorization::Cholesky, timings) {
                Ok(()) => {
                    let t = Instant::now();
                    self.apply(slot, &mut rhs)?;
                    timings.solve += t.elapsed();
                    return Ok((rhs, Some(self.touch(slot))));
                }
                Err(e) => {
                    self.fallbacks.push(format!(
                        "Cholesky failed at factorization {} ({e}): the tangent is not positive \
                         definite; LDLT from now on",
                        timings.factorizations
                    ));
                    self.kind = Factorization::Ldlt;
                }
            }
        }
        if self.kind == Factorization::Ldlt {
            let solved = match self.factor(asm, slot, vals, Factorization::Ldlt, timings) {
                Ok(()) => {
                    let t = Instant::now();
                    let x = self.refine(asm, slot, vals, &rhs, None)?;
                    timings.solve += t.elapsed();
                    x.ok_or_else(|| "its refinement did not converge".to_string())
                }
                Err(e) => Err(e.to_string()),
            };
            match solved {
                Ok(x) => return Ok((x, Some(self.touch(slot)))),
                Err(why) => {
                    self.slots[slot].generation = 0;
                    self.fallbacks.push(format!(
                        "LDLT failed at factorization {} ({why}): ill-conditioned or strongly \
                         indefinite tangent; LU from now on",
                        timings.factorizations
                    ));
                    self.kind = Factorization::Lu;
                }
            }
        }
        let t = Instant::now();
        if self.sym_lu.is_none() {
            let s = SymbolicLu::try_new(Self::pattern(asm)).map_err(|e| lin(format!("{e:?}")))?;
            self.sym_lu = Some(s);
        }
        let sym = self
            .sym_lu
            .clone()
            .ok_or_else(|| lin("no symbolic factorization".into()))?;
        let mat = SparseColMatRef::new(Self::pattern(asm), vals);
        let lu = Lu::try_new_with_symbolic(sym, mat).map_err(|e| lin(format!("LU: {e:?}")))?;
        timings.factorization += t.elapsed();
        timings.factorizations += 1;
        let t2 = Instant::now();
        lu.solve_in_place(faer::ColMut::from_slice_mut(&mut rhs).as_mat_mut());
        timings.solve += t2.elapsed();
        Ok((rhs, None))
    }

    /// The symbolic Cholesky structure (nested-dissection order), once per mesh.
    fn symbolic(&mut self, asm: &Assembler) -> Result<&SymbolicCholesky<usize>, SolveError> {
        if self.sym.is_none() {
            let n = asm.dofs.ndof;
            let perm = faer::perm::PermRef::new_checked(&self.order.0, &self.order.1, n);
            let s = factorize_symbolic_cholesky(
                Self::pattern(asm),
                Side::Lower,
                SymmetricOrdering::Custom(perm),
                Default::default(),
            )
            .map_err(|e| lin(format!("{e:?}")))?;
            self.sym = Some(s);
        }
        self.sym
            .as_ref()
            .ok_or_else(|| lin("no symbolic factorization".into()))
    }

    /// Numeric LLᵀ of J, or LDLᵀ of the row-scaled J, into `slot`.
    fn factor(
        &mut self,
        asm: &Assembler,
        slot: usize,
        vals: &[f64],
        kind: Factorization,
        timings: &mut Timings,
    ) -> Result<(), SolveError> {
        let t = Instant::now();
        let n = asm.dofs.ndof;
        self.symbolic(asm)?;
        let mut values = std::mem::take(&mut self.slots[slot].values);
        self.slots[slot].generation = 0;
        let sym = self
            .sym
            .as_ref()
            .ok_or_else(|| lin("no symbolic factorization".into()))?;
        values.resize(sym.len_val(), 0.0);
        let par = FACTOR_PARALLELISM;
        if self.scratch.is_none() {
            let req = sym
                .factorize_numeric_llt_scratch::<f64>(par, Default::default())
                .or(sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()));
            self.scratch = Some(MemBuffer::try_new(req).map_err(|e| lin(format!("{e:?}")))?);
        }
        let Some(mem) = self.scratch.as_mut() else {
            return Err(lin("no factorization scratch".into()));
        };
        let result = if kind == Factorization::Cholesky {
            let mat = SparseColMatRef::new(Self::pattern(asm), vals);
            sym.factorize_numeric_llt(
                &mut values,
                mat,
                Side::Lower,
                LltRegularization::default(),
                par,
                MemStack::new(mem),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| lin(format!("LLT: {e:?}")))
        } else {
            // Row scaling (−τ on η rows) makes J symmetric.
            let mut a = vals.to_vec();
            for c in 0..n {
                for k in asm.col_ptr[c]..asm.col_ptr[c + 1] {
                    a[k] *= self.row_scale[asm.row_idx[k]];
                }
            }
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let reg = LdltRegularization {
                dynamic_regularization_signs: Some(&self.signs),
                dynamic_regularization_delta: 1e-10 * scale,
                dynamic_regularization_epsilon: 1e-14 * scale,
            };
            let mat = SparseColMatRef::new(Self::pattern(asm), &a);
            sym.factorize_numeric_ldlt(
                &mut values,
                mat,
                Side::Lower,
                reg,
                par,
                MemStack::new(mem),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| lin(format!("LDLT: {e:?}")))
            .and_then(|()| {
                if values.iter().all(|v| v.is_finite()) {
                    Ok(())
                } else {
                    Err(lin("LDLT: non-finite factor".into()))
                }
            })
        };
        timings.factorization += t.elapsed();
        timings.factorizations += 1;
        self.slots[slot].values = values;
        result?;
        self.clock += 1;
        let s = &mut self.slots[slot];
        s.kind = Some(kind);
        s.generation = self.clock;
        s.last_used = self.clock;
        self.latest = Some(slot);
        Ok(())
    }

    /// d ← P⁻¹ d with the factorization in `slot` (for LDLᵀ, of the row-scaled J: d is scaled
    /// first).
    fn apply(&self, slot: usize, d: &mut [f64]) -> Result<(), SolveError> {
        let par = FACTOR_PARALLELISM;
        let sym = self
            .sym
            .as_ref()
            .ok_or_else(|| lin("no symbolic factorization".into()))?;
        let mut smem = MemBuffer::try_new(sym.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| lin(format!("{e:?}")))?;
        let s = &self.slots[slot];
        match s.kind {
            Some(Factorization::Cholesky) => LltRef::new(sym, &s.values).solve_in_place_with_conj(
                faer::Conj::No,
                faer::ColMut::from_slice_mut(d).as_mat_mut(),
                par,
                MemStack::new(&mut smem),
            ),
            Some(Factorization::Ldlt) => {
                for (v, sc) in d.iter_mut().zip(&self.row_scale) {
                    *v *= sc;
                }
                LdltRef::new(sym, &s.values).solve_in_place_with_conj(
                    faer::Conj::No,
                    faer::ColMut::from_slice_mut(d).as_mat_mut(),
                    par,
                    MemStack::new(&mut smem),
                )
            }
            _ => return Err(lin(format!("no factorization kept in slot {slot}"))),
        }
        Ok(())
    }

    /// Iterative refinement x ← x + P⁻¹(b − J x) from x = 0 with the factorization in `slot`,
    /// residuals measured after the row scaling. `Some(x)` once ‖b − J x‖ ≤ [`EXACT`]·‖b‖, or
    /// when a sweep gains less than a factor 10 below [`FLOOR`]·‖b‖; `None` after 20 sweeps. A
    /// reused factorization (`budget`: the sweeps a new factorization costs) gives up (`None`)
    /// when the contraction of its first sweep predicts more sweeps than that, or a later sweep
    /// gains less than a factor 2.
    fn refine(
        &self,
        asm: &Assembler,
        slot: usize,
        vals: &[f64],
        b: &[f64],
        budget: Option<usize>,
    ) -> Result<Option<Vec<f64>>, SolveError> {
        let n = asm.dofs.ndof;
        let scaled_norm = |v: &[f64]| {
            v.iter()
                .zip(&self.row_scale)
                .map(|(x, s)| (x * s) * (x * s))
                .sum::<f64>()
                .sqrt()
        };
        let bnorm = scaled_norm(b);
        let mut x = vec![0.0; n];
        let mut r = b.to_vec();
        let mut last = f64::INFINITY;
        let reused = budget.is_some();
        let sweeps = budget.unwrap_or(20);
        for sweep in 0..sweeps {
            let mut d = r.clone();
            self.apply(slot, &mut d)?;
            for (xi, di) in x.iter_mut().zip(&d) {
                *xi += di;
            }
            r.copy_from_slice(b);
            for c in 0..n {
                let xc = x[c];
                for k in asm.col_ptr[c]..asm.col_ptr[c + 1] {
                    r[asm.row_idx[k]] -= vals[k] * xc;
                }
            }
            let rn = scaled_norm(&r);
            if rn <= EXACT * bnorm {
                return Ok(Some(x));
            }
            // Stagnating at the roundoff floor of the residual itself.
            if rn <= FLOOR * bnorm && rn > 0.1 * last {
                return Ok(Some(x));
            }
            let slow = !(rn <= 0.5 * last);
            if reused && (slow || (sweep == 0 && predicted_sweeps(rn / bnorm) > sweeps)) {
                return Ok(None);
            }
            last = rn;
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scene;
    use crate::fem::assembly::EvalInput;
    use crate::fem::material::Material;
    use crate::fem::mesh::Mesh;

    /// The elastic plane-stress tangent at the reference state, Dirichlet-eliminated.
    fn tangent(n: usize) -> (Assembler, Vec<f64>, Vec<f64>) {
        let asm = Assembler::new(
            Mesh::unit_square(n),
            Material::from_scene(&Scene::default()),
        );
        let x = asm.reference_state();
        let mut r = vec![0.0; asm.dofs.ndof];
        let mut vals = vec![0.0; asm.nnz()];
        asm.assemble(
            &EvalInput {
                x: &x,
                x_old: &x,
                dt: 1e-3,
            },
            &mut r,
            Some(&mut vals),
        )
        .unwrap();
        let lin = LinearSolver::new(&asm);
        let mut dcol = Vec::new();
        lin.eliminate(&mut vals, &mut dcol);
        (asm, vals, dcol)
    }

    /// A right-hand side with zero Dirichlet rows (so that the eliminated system is J δ = −R).
    fn rhs(asm: &Assembler, f: impl Fn(usize) -> f64) -> Vec<f64> {
        (0..asm.dofs.ndof)
            .map(|k| if asm.is_dirichlet[k] { 0.0 } else { f(k) })
            .collect()
    }

    fn residual_of(asm: &Assembler, vals: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let mut r = b.to_vec();
        for c in 0..asm.dofs.ndof {
            for k in asm.col_ptr[c]..asm.col_ptr[c + 1] {
                r[asm.row_idx[k]] -= vals[k] * x[c];
            }
        }
        r.iter().map(|v| v * v).sum::<f64>().sqrt() / b.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// A kept factorization solves a slightly changed J by refinement to roundoff (and is
    /// counted as reused); a very different J gets a new factorization. Both answers satisfy
    /// J δ = −R to 1e-12, checked with an independent product.
    #[test]
    fn kept_factorizations_are_reused_only_when_exact() {
        let (asm, vals, dcol) = tangent(6);
        let mut lin = LinearSolver::new(&asm);
        let mut t = Timings::default();
        let res = rhs(&asm, |k| ((k * 7 % 11) as f64 - 5.0) * 1e-3);
        let b: Vec<f64> = res.iter().map(|r| -r).collect();
        // J δ = −R with `vals` (hint: a kept factorization), checked by an independent product
        let mut solve = |vals: &[f64], hint: Option<FactorRef>, t: &mut Timings| {
            let jac = Eliminated { vals, dcol: &dcol };
            let (x, f) = lin.solve(&asm, jac, &res, hint, Reuse::First, t).unwrap();
            assert!(residual_of(&asm, vals, &x, &b) < 1e-12);
            f
        };
        let f0 = solve(&vals, None, &mut t);
        assert_eq!((t.factorizations, t.reused), (1, 0));
        // J(1 + 1e-6 noise): refinement with the kept factorization.
        let near: Vec<f64> = vals
            .iter()
            .enumerate()
            .map(|(k, v)| v * (1.0 + 1e-6 * ((k % 5) as f64 - 2.0)))
            .collect();
        let f1 = solve(&symmetrize(&asm, &near), f0, &mut t);
        assert_eq!((t.factorizations, t.reused), (1, 1));
        assert_eq!(f0, f1);
        // 2 J: the kept factorization is off by a factor 2, a new one is computed.
        let far: Vec<f64> = vals.iter().map(|v| 2.0 * v).collect();
        solve(&far, f0, &mut t);
        assert_eq!((t.factorizations, t.reused), (2, 1));
    }

    /// (A + Aᵀ)/2 in the symmetric pattern.
    fn symmetrize(asm: &Assembler, v: &[f64]) -> Vec<f64> {
        let mut out = v.to_vec();
        for c in 0..asm.dofs.ndof {
            for k in asm.col_ptr[c]..asm.col_ptr[c + 1] {
                let r = asm.row_idx[k];
                let rows = &asm.row_idx[asm.col_ptr[r]..asm.col_ptr[r + 1]];
                let kt = asm.col_ptr[r] + rows.binary_search(&c).unwrap();
                out[k] = 0.5 * (v[k] + v[kt]);
            }
        }
        out
    }

    /// An indefinite J (the tangent minus its mean diagonal): Cholesky fails, the sign-guided
    /// LDLᵀ cannot be refined to it, LU solves it; each change is reported once, and the answer
    /// satisfies J δ = −R to 1e-12.
    #[test]
    fn factorization_failures_fall_back_and_are_reported() {
        let (asm, mut vals, dcol) = tangent(4);
        let n = asm.dofs.ndof;
        let diag: Vec<usize> = (0..n)
            .map(|c| {
                let rows = &asm.row_idx[asm.col_ptr[c]..asm.col_ptr[c + 1]];
                asm.col_ptr[c] + rows.binary_search(&c).unwrap()
            })
            .collect();
        let mean = diag.iter().map(|&k| vals[k]).sum::<f64>() / n as f64;
        for &k in &diag {
            vals[k] -= mean;
        }
        let mut lin = LinearSolver::new(&asm);
        assert_eq!(lin.kind, Factorization::Cholesky);
        let mut t = Timings::default();
        let res = rhs(&asm, |k| (k as f64 * 0.3).cos());
        let (x, f) = lin
            .solve(
                &asm,
                Eliminated {
                    vals: &vals,
                    dcol: &dcol,
                },
                &res,
                None,
                Reuse::First,
                &mut t,
            )
            .unwrap();
        assert_eq!(lin.kind, Factorization::Lu);
        assert!(f.is_none());
        assert_eq!(lin.fallbacks.len(), 2, "{:?}", lin.fallbacks);
        assert!(lin.fallbacks[0].contains("Cholesky failed"));
        assert!(lin.fallbacks[1].contains("LU from now on"));
        let b: Vec<f64> = res.iter().map(|r| -r).collect();
        assert!(residual_of(&asm, &vals, &x, &b) < 1e-12);
    }
}
