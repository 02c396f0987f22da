"""dolfinx 0.5.2 backend of the hydrogel model: one implicit Euler step (spec/MODEL.md §4) and the
observables (§8), with the API of the Rust ``Backend`` trait (src/backend/mod.rs).

Only plain numpy arrays go in and out.  Vertex arrays are indexed ``k = j*(n+1) + i`` for the
vertex (x, y) = (i/n, j/n).  The state vector (``save``/``restore``) is in dolfinx's own dof
order and is only meant to be handed back to a ``Hydrogel`` built with the same arguments.

The forms are compiled once in the constructor; everything that changes from step to step (top
boundary value, τ, loads, old state) goes through ``fem.Constant``s and Function/numpy vectors.

Serial only (the mesh lives on one process; ``comm`` must have size 1).
"""

from __future__ import annotations

import time
from typing import Dict, Optional, Tuple

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

import basix
import ufl
from dolfinx import fem, mesh as dmesh
import dolfinx.fem.petsc as fpetsc

from . import forms

__all__ = [
    "Hydrogel", "SolveError", "NewtonDivergence", "GentLimit", "NonPositiveJacobian",
    "PhiOutOfRange", "NonFinite", "LinearSolverError",
]


# --------------------------------------------------------------------------------------------
# Errors (mirroring SolveError of src/backend/mod.rs).  On any of them the state is unchanged.
# --------------------------------------------------------------------------------------------

class SolveError(RuntimeError):
    """Base class of every failure of :meth:`Hydrogel.step`.  The state is left unchanged."""


class NewtonDivergence(SolveError):
    """Newton did not meet the stopping rule within ``max_iterations`` (MODEL.md §4)."""

    def __init__(self, iterations: int, residual: float, initial: float):
        self.iterations, self.residual, self.initial = iterations, residual, initial
        super().__init__(f"Newton did not converge in {iterations} iterations "
                         f"(|R| = {residual:.3e}, |R0| = {initial:.3e})")


class GentLimit(SolveError):
    """tr(C̄ − I₃) ≥ J_m at a quadrature point (Gent energy undefined, MODEL.md §3)."""

    def __init__(self, trc: float, jm: float, x: float, y: float):
        self.trc, self.jm, self.x, self.y = trc, jm, x, y
        super().__init__(f"Gent network beyond its limit: tr(C - I) = {trc:.6f} >= J_m = {jm} "
                         f"at x = ({x:.4f}, {y:.4f})")


class NonPositiveJacobian(SolveError):
    """det F ≤ 0 at a quadrature point of the converged state."""

    def __init__(self, det: float, x: float, y: float):
        self.det, self.x, self.y = det, x, y
        super().__init__(f"det F = {det:.3e} <= 0 at x = ({x:.4f}, {y:.4f})")


class PhiOutOfRange(SolveError):
    """φ = αc/J̄ outside (0, 1) (or J̄ ≤ 0) at a quadrature point (MODEL.md §3)."""

    def __init__(self, phi: float, x: float, y: float):
        self.phi, self.x, self.y = phi, x, y
        super().__init__(f"solvent fraction phi = {phi:.6f} outside (0,1) "
                         f"at x = ({x:.4f}, {y:.4f})")


class NonFinite(SolveError):
    """NaN or inf in the residual, the Newton update or the state."""

    def __init__(self, what: str):
        self.what = what
        super().__init__(f"non-finite value (NaN or inf) in the {what}")


class LinearSolverError(SolveError):
    """The LU solve failed (e.g. a zero pivot)."""


# --------------------------------------------------------------------------------------------

def _lattice_index(xy: np.ndarray, n: int, tol: float = 1e-8) -> Tuple[np.ndarray, np.ndarray]:
    """For points xy (m, ≥2): mask of lattice points (i/n, j/n) and their k = j(n+1)+i."""
    s = xy[:, :2] * n
    r = np.rint(s)
    mask = np.all(np.abs(s - r) < tol, axis=1)
    ij = r.astype(np.int64)
    k = ij[:, 1] * (n + 1) + ij[:, 0]
    return mask, k


class Hydrogel:
    """The hydrogel (or purely elastic) sheet of MODEL.md §1–§4 on the n×n left/right mesh.

    Args:
        n: squares per side.
        law: "neo-hooke" | "gent".
        kinematics: "plane-stress" | "plane-strain".
        mu, jm: shear modulus μ and Gent limit J_m (J_m is unused by neo-Hooke).
        solvent: None for an elastic scene, else a dict with keys ``dynamics``
            ("cahn-hilliard" | "allen-cahn"), ``c0``, ``alpha``, ``c_bar``, ``gamma``,
            ``mobility``, ``n_mono`` (MODEL.md §3–§4).
        atol, rtol, max_iterations: Newton stopping rule of MODEL.md §4.
        comm: MPI communicator of size 1 (default COMM_SELF).
        linear_solver: PETSc LU factorization package ("mumps", "petsc", "superlu", ...);
            "mumps" falls back to PETSc's default LU if MUMPS is not available.
    """

    def __init__(self, n: int, law: str, kinematics: str, mu: float = 1.0, jm: float = 2.0,
                 solvent: Optional[dict] = None, atol: float = 1e-6, rtol: float = 1e-9,
                 max_iterations: int = 10, comm=MPI.COMM_SELF, linear_solver: str = "mumps"):
        if comm.size != 1:
            raise ValueError("fem_py.Hydrogel runs on a single process (communicator size 1)")
        self.n = int(n)
        self.atol, self.rtol, self.max_iterations = float(atol), float(rtol), int(max_iterations)
        dyn = None
        if solvent is not None:
            solvent = dict(solvent)
            dyn = forms.normalize_dynamics(solvent.get("dynamics", "cahn-hilliard"))
        self.variant = forms.Variant(forms.normalize_law(law),
                                     forms.normalize_kinematics(kinematics), dyn)
        self.solvent = solvent
        v = self.variant

        # ---- mesh (MODEL.md §1) --------------------------------------------------------------
        t0 = time.perf_counter()
        self.mesh = dmesh.create_unit_square(comm, self.n, self.n, dmesh.CellType.triangle,
                                             diagonal=dmesh.DiagonalType.left_right)
        msh = self.mesh
        tdim = msh.topology.dim
        msh.topology.create_connectivity(tdim - 1, tdim)
        self.num_cells = msh.topology.index_map(tdim).size_local

        # ---- spaces and state ----------------------------------------------------------------
        self.V = fem.FunctionSpace(msh, forms.make_element(v))
        self.q = fem.Function(self.V, name="q")
        self.q_old = fem.Function(self.V, name="q_old")
        names = v.field_names
        self._mixed = len(names) > 1
        self._Vu = self.V.sub(0) if self._mixed else self.V

        # ---- constants -------------------------------------------------------------------------
        S = PETSc.ScalarType

        def const(x):
            return fem.Constant(msh, S(x))

        self.dt = const(1.0)
        self.top = const(0.0)
        self._zero = const(0.0)
        if v.hydrogel:
            s = solvent
            self.c_bar_value = float(s.get("c_bar", 0.2))
            prm = forms.Parameters(
                mu=const(mu), jm=const(jm), c0=const(s.get("c0", 1.0)),
                alpha=const(s.get("alpha", 4.0)), c_bar=const(self.c_bar_value),
                gamma=const(s.get("gamma", 5e-4)), mobility=const(s.get("mobility", 1e5)),
                n_mono=const(s.get("n_mono", 1.0)))
        else:
            self.c_bar_value = None
            prm = forms.Parameters(mu=const(mu), jm=const(jm))
        self.prm = prm
        self.mu, self.jm = float(mu), float(jm)

        # ---- boundaries ------------------------------------------------------------------------
        fdim = tdim - 1
        top_f = dmesh.locate_entities_boundary(msh, fdim, lambda x: np.isclose(x[1], 1.0))
        bot_f = dmesh.locate_entities_boundary(msh, fdim, lambda x: np.isclose(x[1], 0.0))
        facets = np.concatenate([top_f, bot_f]).astype(np.int32)
        marks = np.concatenate([np.full(len(top_f), 1, np.int32),
                                np.full(len(bot_f), 2, np.int32)])
        order = np.argsort(facets)
        self.facet_tags = dmesh.meshtags(msh, fdim, facets[order], marks[order])
        ds = ufl.Measure("ds", domain=msh, subdomain_data=self.facet_tags,
                         metadata=forms.METADATA)
        Vux, Vuy = self._Vu.sub(0), self._Vu.sub(1)
        bcs = []
        for Vc, val in ((Vux, self._zero), (Vuy, self._zero)):
            dofs = fem.locate_dofs_topological(Vc, fdim, bot_f)
            bcs.append(fem.dirichletbc(val, dofs, Vc))
        for Vc, val in ((Vux, self._zero), (Vuy, self.top)):
            dofs = fem.locate_dofs_topological(Vc, fdim, top_f)
            bcs.append(fem.dirichletbc(val, dofs, Vc))
        self.bcs = bcs

        # ---- forms (compiled once) -------------------------------------------------------------
        self.ufl_forms = forms.build_forms(self.q, self.q_old, v, prm, self.dt, msh, ds(1))
        self._R = fem.form(self.ufl_forms["R"])
        self._J = fem.form(self.ufl_forms["J"])
        self._E = fem.form(self.ufl_forms["E"])
        self._S = fem.form(self.ufl_forms["stress"])
        qp, qw = basix.make_quadrature(basix.CellType.triangle, forms.QUADRATURE_DEGREE)
        self._qw = qw
        self._checks = fem.Expression(self.ufl_forms["checks"], qp)
        self._xq = fem.Expression(ufl.SpatialCoordinate(msh), qp)
        self._frozen = None
        self.compile_time = time.perf_counter() - t0

        # ---- dof maps ---------------------------------------------------------------------------
        N = (self.n + 1) ** 2
        self.num_vertices = N

        def vertex_map(Vsub):
            Vc, m = Vsub.collapse()
            m = np.asarray(m, dtype=np.int64)
            X = Vc.tabulate_dof_coordinates()
            mask, k = _lattice_index(X, self.n)
            out = np.full(N, -1, dtype=np.int64)
            out[k[mask]] = m[mask]
            assert np.all(out >= 0), "a vertex without a dof"
            return out, m, X

        self._ux, _, _ = vertex_map(Vux)
        self._uy, self._uy_all, Xuy = vertex_map(Vuy)
        self._uy_all_y = Xuy[:, 1].copy()
        self._field_dofs: Dict[str, np.ndarray] = {}
        self._field_all: Dict[str, np.ndarray] = {}
        for idx, name in enumerate(names):
            if name == "u":
                continue
            vm, allm, _ = vertex_map(self.V.sub(idx))
            self._field_dofs[name] = vm
            self._field_all[name] = allm

        # cell -> lattice vertices (for vertex averages of quadrature values)
        gx = msh.geometry.x
        gdm = msh.geometry.dofmap.array.reshape(-1, 3)[: self.num_cells]
        mask, k = _lattice_index(gx, self.n)
        assert np.all(mask)
        self._cell_k = k[gdm]
        self._vertex_ncells = np.bincount(self._cell_k.ravel(), minlength=N).astype(float)

        # ---- linear algebra ---------------------------------------------------------------------
        self._A = fpetsc.create_matrix(self._J)
        self._b = fpetsc.create_vector(self._R)
        self._dx = self._b.duplicate()
        self._f = np.zeros(self.q.x.array.size)
        pkg = linear_solver
        if pkg == "mumps" and not PETSc.Sys.hasExternalPackage("mumps"):
            pkg = None
        self.linear_solver = pkg or "petsc"
        self._ksp = self._lu(comm, self._A)
        # The Jacobians at the starting points of the two latest steps with a Newton iteration,
        # each with its own LU factorization: the final solve of an ABM step starts from the same
        # state as the tentative one (MODEL.md §6), and J depends only on the state and τ (not on
        # the loads, the boundary value or q_old), so its first iteration reuses the factors.
        self._starts = []
        self.reused_factorizations = 0

        self.reset_timings()
        self.reset()

    def _lu(self, comm, A) -> PETSc.KSP:
        """A direct-solve KSP (LU with the chosen package) for the matrix A."""
        ksp = PETSc.KSP().create(comm)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        if self.linear_solver != "petsc":
            pc.setFactorSolverType(self.linear_solver)
        ksp.setOperators(A)
        return ksp

    def _start_ksp(self) -> PETSc.KSP:
        """The KSP for the first Newton iteration at the current state: a kept one whose J was
        assembled at bitwise the same state and τ (its factorization is reused), or the least
        recently used of two, with J assembled now (factorized at its solve)."""
        dt = float(self.dt.value)
        q = self.q.x.array
        for entry in self._starts:
            if entry["dt"] == dt and np.array_equal(entry["q"], q):
                self._starts.remove(entry)
                self._starts.append(entry)
                self.reused_factorizations += 1
                return entry["ksp"]
        if len(self._starts) < 2:
            A = fpetsc.create_matrix(self._J)
            entry = {"A": A, "ksp": self._lu(self.q.function_space.mesh.comm, A)}
        else:
            entry = self._starts.pop(0)
        t0 = time.perf_counter()
        self._assemble_jacobian(True, entry["A"])
        self._timing["jacobian"] += time.perf_counter() - t0
        entry["ksp"].setOperators(entry["A"])
        entry["q"] = q.copy()
        entry["dt"] = dt
        self._starts.append(entry)
        return entry["ksp"]

    # ------------------------------------------------------------------------------------------
    # timing counters (wall time inside step(); diagnostics only, results are unaffected)
    # ------------------------------------------------------------------------------------------
    _TIMING_KEYS = ("residual", "jacobian", "solve", "checks", "step")

    def reset_timings(self) -> None:
        """Set the cumulative wall-time counters of :meth:`timings` to zero."""
        self._timing = dict.fromkeys(self._TIMING_KEYS, 0.0)
        self._timing_steps = 0

    def timings(self) -> Dict[str, float]:
        """Cumulative wall time (seconds, ``time.perf_counter``) spent inside :meth:`step` since
        construction or the last :meth:`reset_timings`, failed steps included:

        - ``residual``: assembly of the residual vector (form, loads, lifting, Dirichlet rows),
        - ``jacobian``: assembly of the Jacobian matrix,
        - ``solve``: the PETSc KSP solve (LU factorization + triangular solves),
        - ``checks``: validity checks of the state at the quadrature points,
        - ``other``: the rest of step() (norms, state updates, backup, ...),
        - ``step``: all of step() (= the sum of the five above),
        - ``steps``: number of step() calls."""
        t = dict(self._timing)
        t["other"] = max(0.0, t["step"] - t["residual"] - t["jacobian"] - t["solve"]
                         - t["checks"])
        t["steps"] = float(self._timing_steps)
        return t

    # ------------------------------------------------------------------------------------------
    # state
    # ------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Reference state u = 0, c = c̄, η = 0, p = 0 (MODEL.md §3); loads are kept."""
        self.q.x.array[:] = 0.0
        if self.variant.hydrogel:
            self.q.x.array[self._field_all["c"]] = self.c_bar_value
        self.q.x.scatter_forward()
        self.q_old.x.array[:] = self.q.x.array

    def save(self) -> np.ndarray:
        """Copy of the full state vector (dolfinx dof order), shape (ndofs,)."""
        return self.q.x.array.copy()

    def restore(self, state) -> None:
        """Set the state from a vector returned by :meth:`save` of an identical Hydrogel."""
        a = np.asarray(state, dtype=float)
        if a.shape != self.q.x.array.shape:
            raise ValueError(f"state has shape {a.shape}, expected {self.q.x.array.shape}")
        if not np.all(np.isfinite(a)):
            raise NonFinite("restored state")
        self.q.x.array[:] = a
        self.q.x.scatter_forward()

    @property
    def num_dofs(self) -> int:
        return self.q.x.array.size

    # ------------------------------------------------------------------------------------------
    # loads (MODEL.md §5): nodal forces on the P2 vertex dofs of u
    # ------------------------------------------------------------------------------------------
    def set_loads(self, i, j, fx, fy) -> None:
        """Replace all nodal point loads.  i, j: int arrays (m,) of lattice indices of the vertex
        (i/n, j/n); fx, fy: arrays (m,) (or scalars).  Loads on the same vertex add up."""
        i = np.atleast_1d(np.asarray(i, dtype=np.int64))
        j = np.atleast_1d(np.asarray(j, dtype=np.int64))
        fx = np.broadcast_to(np.asarray(fx, dtype=float), i.shape)
        fy = np.broadcast_to(np.asarray(fy, dtype=float), i.shape)
        if i.shape != j.shape:
            raise ValueError("i and j must have the same length")
        if np.any((i < 0) | (i > self.n) | (j < 0) | (j > self.n)):
            raise ValueError("load outside the vertex lattice")
        k = j * (self.n + 1) + i
        self._f[:] = 0.0
        np.add.at(self._f, self._ux[k], fx)
        np.add.at(self._f, self._uy[k], fy)

    def load_vector(self) -> np.ndarray:
        """The nodal load vector f in dof order (so ⟨f, u⟩ = f · state)."""
        return self._f.copy()

    # ------------------------------------------------------------------------------------------
    # assembly
    # ------------------------------------------------------------------------------------------
    def _assemble_residual(self, bcs: bool = True) -> PETSc.Vec:
        b = self._b
        with b.localForm() as bl:
            bl.set(0.0)
        fpetsc.assemble_vector(b, self._R)
        b.array[:] -= self._f
        if bcs:
            fpetsc.apply_lifting(b, [self._J], [self.bcs], x0=[self.q.vector], scale=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        if bcs:
            # Dirichlet rows: x - g
            fpetsc.set_bc(b, self.bcs, self.q.vector, -1.0)
        return b

    def _assemble_jacobian(self, bcs: bool = True, A: Optional[PETSc.Mat] = None) -> PETSc.Mat:
        A = self._A if A is None else A
        A.zeroEntries()
        fpetsc.assemble_matrix(A, self._J, bcs=self.bcs if bcs else [])
        A.assemble()
        return A

    def residual(self, bcs: bool = False) -> np.ndarray:
        """Assembled residual vector of MODEL.md §4 at the current state (with q_old as set by the
        last :meth:`step` or :meth:`set_old`) including −f; with ``bcs`` the Dirichlet rows hold
        x − g and the lifting is applied, as in Newton."""
        return self._assemble_residual(bcs).array.copy()

    def jacobian_action(self, d, bcs: bool = False) -> np.ndarray:
        """J(q) · d for the assembled Jacobian."""
        A = self._assemble_jacobian(bcs)
        x = A.createVecRight()
        x.array[:] = d
        y = A.createVecLeft()
        A.mult(x, y)
        return y.array.copy()

    def set_old(self, state=None, dt: Optional[float] = None, top: Optional[float] = None):
        """Set q_old (default: the current state), τ and the top value without stepping
        (for tests and diagnostics)."""
        self.q_old.x.array[:] = self.q.x.array if state is None else np.asarray(state)
        if dt is not None:
            self.dt.value = dt
        if top is not None:
            self.top.value = top

    # ------------------------------------------------------------------------------------------
    # validity checks at the quadrature points
    # ------------------------------------------------------------------------------------------
    def _quadrature_checks(self):
        cells = np.arange(self.num_cells, dtype=np.int32)
        vals = self._checks.eval(cells).reshape(self.num_cells, -1, 4)
        return vals

    def _location(self, cell: int, point: int) -> Tuple[float, float]:
        xq = self._xq.eval(np.array([cell], dtype=np.int32)).reshape(-1, 2)
        return float(xq[point, 0]), float(xq[point, 1])

    def _check_state(self, converged: bool) -> None:
        """Raise the matching SolveError if the state leaves the domain of W (MODEL.md §3).

        Intermediate iterates: only what makes the energy undefined (Gent limit, φ ∉ (0,1),
        J̄ ≤ 0, non-finite).  The converged state: also det F > 0."""
        if not np.all(np.isfinite(self.q.x.array)):
            raise NonFinite("state")
        vals = self._quadrature_checks()
        trc, det, phi, jbar = vals[..., 0], vals[..., 1], vals[..., 2], vals[..., 3]
        if self.variant.hydrogel:
            bad = (phi <= 0) | (phi >= 1) | (jbar <= 0) | ~np.isfinite(phi)
            if np.any(bad):
                score = np.where(bad, np.nan_to_num(np.abs(phi - 0.5), nan=np.inf), -1.0)
                score[jbar <= 0] = np.inf
                c, p = np.unravel_index(np.argmax(score), score.shape)
                raise PhiOutOfRange(float(phi[c, p]), *self._location(c, p))
        if self.variant.law == "gent":
            bad = ~(trc < self.jm)
            if np.any(bad):
                c, p = np.unravel_index(np.argmax(np.nan_to_num(trc, nan=np.inf)), trc.shape)
                raise GentLimit(float(trc[c, p]), self.jm, *self._location(c, p))
        if converged:
            if np.any(~(det > 0)):
                c, p = np.unravel_index(np.argmin(np.nan_to_num(det, nan=-np.inf)), det.shape)
                raise NonPositiveJacobian(float(det[c, p]), *self._location(c, p))
        if not np.all(np.isfinite(vals)):
            raise NonFinite("quadrature values")

    # ------------------------------------------------------------------------------------------
    # one implicit Euler step (MODEL.md §4)
    # ------------------------------------------------------------------------------------------
    def step(self, top: float, dt: float) -> Tuple[int, float, float]:
        """One implicit Euler step of size dt from the current state (q_old and initial guess)
        with u = (0, top) on Γ_top and u = 0 on Γ_bot.

        Newton with full steps; ‖R‖₂ of the full residual vector (Dirichlet rows x − g); stops
        when ‖R‖ < atol or ‖R‖/‖R₀‖ < rtol (a guess that meets the rule costs no iteration), at
        most max_iterations.  Returns (newton_iterations, r0, r_final).  Raises a SolveError
        subclass on failure, with the state unchanged."""
        t0 = time.perf_counter()
        try:
            return self._step(top, dt)
        finally:
            self._timing["step"] += time.perf_counter() - t0
            self._timing_steps += 1

    def _step(self, top: float, dt: float) -> Tuple[int, float, float]:
        backup = self.q.x.array.copy()
        self.q_old.x.array[:] = backup
        self.top.value = float(top)
        self.dt.value = float(dt)
        try:
            return self._newton()
        except BaseException as e:
            self.q.x.array[:] = backup
            self.q.x.scatter_forward()
            if isinstance(e, PETSc.Error):
                raise LinearSolverError(f"PETSc error {e}") from e
            raise

    def _residual_norm(self) -> float:
        t0 = time.perf_counter()
        b = self._assemble_residual(True)
        self._timing["residual"] += time.perf_counter() - t0
        r = b.norm(PETSc.NormType.NORM_2)
        if not np.isfinite(r):
            # diagnose: the energy is undefined somewhere
            self._check_state(converged=False)
            raise NonFinite("residual")
        return float(r)

    def _converged(self, r: float, r0: float) -> bool:
        return r < self.atol or (r0 > 0 and r / r0 < self.rtol) or r == 0.0

    def _timed_check_state(self, converged: bool) -> None:
        t0 = time.perf_counter()
        try:
            self._check_state(converged)
        finally:
            self._timing["checks"] += time.perf_counter() - t0

    def _newton(self) -> Tuple[int, float, float]:
        clock = time.perf_counter
        self._timed_check_state(converged=False)
        r0 = r = self._residual_norm()
        it = 0
        while not self._converged(r, r0):
            if it >= self.max_iterations:
                raise NewtonDivergence(it, r, r0)
            if it == 0:
                ksp = self._start_ksp()
            else:
                t0 = clock()
                A = self._assemble_jacobian(True)
                self._timing["jacobian"] += clock() - t0
                ksp = self._ksp
                ksp.setOperators(A)
            t1 = clock()
            ksp.solve(self._b, self._dx)
            self._timing["solve"] += clock() - t1
            reason = ksp.getConvergedReason()
            if reason < 0:
                raise LinearSolverError(f"LU solve failed (KSP reason {reason})")
            if not np.all(np.isfinite(self._dx.array)):
                raise NonFinite("Newton update")
            self.q.vector.axpy(-1.0, self._dx)
            self.q.x.scatter_forward()
            it += 1
            self._timed_check_state(converged=False)
            r = self._residual_norm()
        self._timed_check_state(converged=True)
        return it, r0, r

    # ------------------------------------------------------------------------------------------
    # predictor and observables
    # ------------------------------------------------------------------------------------------
    def add_predictor(self, slope: float) -> None:
        """MODEL.md §6.5: u_y += slope · y on the whole P2 displacement field (Lagrange
        interpolation of a linear function, exact at every P2 node)."""
        self.q.x.array[self._uy_all] += float(slope) * self._uy_all_y
        self.q.x.scatter_forward()

    def vertex_u(self) -> np.ndarray:
        """Vertex values of u, shape (N, 2), N = (n+1)², row k = j(n+1)+i ↔ vertex (i/n, j/n)."""
        x = self.q.x.array
        return np.stack([x[self._ux], x[self._uy]], axis=1)

    def vertex_trc(self) -> np.ndarray:
        """tr(C̄ − I₃) at the vertices: mean over the adjacent cells of each cell's quadrature
        mean (weights of the 7-point rule).  Shape (N,)."""
        vals = self._quadrature_checks()[..., 0]
        cm = vals @ self._qw / self._qw.sum()
        acc = np.zeros(self.num_vertices)
        np.add.at(acc, self._cell_k, cm[:, None])
        return acc / self._vertex_ncells

    def vertex_fields(self) -> Dict[str, Optional[np.ndarray]]:
        """Dict with ``u`` (N, 2), ``c``, ``eta``, ``p`` (N,) or None where the scene has no such
        field, and ``trc`` (N,).  Vertex order k = j(n+1)+i."""
        x = self.q.x.array
        out = {"u": self.vertex_u()}
        for name in ("c", "eta", "p"):
            out[name] = x[self._field_dofs[name]].copy() if name in self._field_dofs else None
        out["trc"] = self.vertex_trc()
        return out

    def energy(self) -> float:
        """E = ∫ W dx of MODEL.md §3 (point loads excluded)."""
        return float(fem.assemble_scalar(self._E))

    def stress(self) -> float:
        """σ_eng = ∫_{Γ_top} n·P n ds of MODEL.md §8."""
        return float(fem.assemble_scalar(self._S))

    # ------------------------------------------------------------------------------------------
    # test helper: the functional whose gradient is R (see forms.frozen_functional)
    # ------------------------------------------------------------------------------------------
    def frozen_value(self, frozen_state) -> float:
        """L(q; q̂) of :func:`fem_py.forms.frozen_functional` with q̂ = frozen_state, at the
        current state.  0 for elastic scenes."""
        if not self.variant.hydrogel:
            return 0.0
        if self._frozen is None:
            self._qhat = fem.Function(self.V)
            self._frozen = fem.form(forms.frozen_functional(
                self.q, self._qhat, self.q_old, self.variant, self.prm, self.dt, self.mesh))
        self._qhat.x.array[:] = frozen_state
        return float(fem.assemble_scalar(self._frozen))
