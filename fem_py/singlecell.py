"""The refined single cell of the paper's Fig. 21 on dolfinx, the counterpart of the native
``coupling::singlecell``: the mesh of :func:`fem_py.refine.published_refinement` (dolfinx's own
marking and Plaza refinement), the residual of :func:`fem_py.forms.build_forms` minus the dead
load ∫ f_h·δu dx (f_h the P2 interpolant of the Gaussian dipole, scaled by i/steps in step i),
u = 0 on the rectangle's lower and upper edges, one implicit Euler step of τ per load step from
the previous state, Newton with full steps and the published rule (‖R‖ < atol or
‖R‖/‖R₀‖ < rtol, Dirichlet rows x − g) and an LU solve per iteration.
"""

from __future__ import annotations

from typing import Dict

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc
from dolfinx import fem, mesh as dmesh
import dolfinx.fem.petsc as fpetsc

from . import forms
from .errors import NewtonDivergence
from .newton import DEFAULT_LU_PACKAGE
from .refine import gaussian_dipole, mark_variation, refine_marked

#: A boundary point is on the lower (upper) edge when its y is within this of lo[1] (hi[1]).
EDGE_TOL = 1e-10


def solve_singlecell(lo, hi, nx: int, ny: int, x0, x1, delta0: float, traction: float,
                     delta: float, levels: int, law: str, kinematics: str, solvent,
                     mu: float, jm: float, steps: int, dt: float, atol: float, rtol: float,
                     max_iterations: int) -> Dict[str, np.ndarray]:
    """Run the ramp; returns the vertex coordinates ``x`` (nv, 2) and the vertex values ``u``
    (nv, 2) and ``c`` (nv,) (``None`` for elastic sheets) of the final state, and the Newton
    iterations per step ``iterations``."""
    msh = dmesh.create_rectangle(MPI.COMM_SELF, [np.array(lo, float), np.array(hi, float)],
                                 [nx, ny], dmesh.CellType.triangle,
                                 diagonal=dmesh.DiagonalType.left_right)
    f = gaussian_dipole(x0, x1, delta0, traction)
    for _ in range(levels):
        msh = refine_marked(msh, mark_variation(msh, f, delta))
    dyn = None if solvent is None else forms.normalize_dynamics(solvent["dynamics"])
    v = forms.Variant(forms.normalize_law(law), forms.normalize_kinematics(kinematics), dyn)
    V = fem.FunctionSpace(msh, forms.make_element(v))
    q, q_old = fem.Function(V), fem.Function(V)
    S = PETSc.ScalarType

    def const(x):
        return fem.Constant(msh, S(x))

    dt_c = const(dt)
    if v.hydrogel:
        prm = forms.Parameters(mu=const(mu), jm=const(jm), c0=const(solvent["c0"]),
                               alpha=const(solvent["alpha"]), c_bar=const(solvent["c_bar"]),
                               gamma=const(solvent["gamma"]), mobility=const(solvent["mobility"]),
                               n_mono=const(solvent["n_mono"]))
    else:
        prm = forms.Parameters(mu=const(mu), jm=const(jm))
    mixed = len(v.field_names) > 1
    Vu = V.sub(0) if mixed else V
    Vu2, _ = Vu.collapse()
    fh = fem.Function(Vu2)
    fh.interpolate(f)
    scale = const(0.0)
    ds = ufl.Measure("ds", domain=msh, metadata=forms.METADATA)
    ufl_forms = forms.build_forms(q, q_old, v, prm, dt_c, msh, ds)
    dx = ufl.Measure("dx", domain=msh, metadata=forms.METADATA)
    du = forms.split(ufl.TestFunction(V), v)["u"]
    R = ufl_forms["R"] - scale * ufl.inner(fh, du) * dx
    Rf, Jf = fem.form(R), fem.form(ufl_forms["J"])

    fdim = msh.topology.dim - 1
    edge = dmesh.locate_entities_boundary(
        msh, fdim, lambda x: np.isclose(x[1], lo[1], atol=EDGE_TOL)
        | np.isclose(x[1], hi[1], atol=EDGE_TOL))
    zero = const(0.0)
    bcs = [fem.dirichletbc(zero, fem.locate_dofs_topological(Vu.sub(k), fdim, edge), Vu.sub(k))
           for k in range(2)]

    if v.hydrogel:
        names = v.field_names
        c_sub = V.sub(names.index("c"))
        _, c_dofs = c_sub.collapse()
        q.x.array[c_dofs] = solvent["c_bar"]
    A = fpetsc.create_matrix(Jf)
    b = fpetsc.create_vector(Rf)
    ksp = PETSc.KSP().create(MPI.COMM_SELF)
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType(DEFAULT_LU_PACKAGE)
    dx_vec = A.createVecRight()

    def residual():
        with b.localForm() as bl:
            bl.set(0.0)
        fpetsc.assemble_vector(b, Rf)
        fpetsc.apply_lifting(b, [Jf], [bcs], x0=[q.vector], scale=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fpetsc.set_bc(b, bcs, q.vector, -1.0)
        return b.norm()

    iterations = []
    for step in range(1, steps + 1):
        scale.value = step / steps
        q_old.x.array[:] = q.x.array
        r0 = r = residual()
        it = 0
        while not (r < atol or r / r0 < rtol or r == 0.0):
            if it == max_iterations:
                raise NewtonDivergence(it, r, r0)
            A.zeroEntries()
            fpetsc.assemble_matrix(A, Jf, bcs=bcs)
            A.assemble()
            ksp.setOperators(A)
            ksp.solve(b, dx_vec)
            q.x.array[:] -= dx_vec.array
            q.x.scatter_forward()
            it += 1
            r = residual()
        iterations.append(it)

    # vertex values: interpolate the fields into P1 (exact at the vertices)
    V1v = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    u1 = fem.Function(V1v)
    u1.interpolate(q.sub(0).collapse() if mixed else q)
    X = V1v.tabulate_dof_coordinates()[:, :2]
    out = {"x": X, "u": u1.x.array.reshape(-1, 2).copy(), "c": None,
           "iterations": np.array(iterations, dtype=float)}
    if v.hydrogel:
        V1 = fem.FunctionSpace(msh, ("Lagrange", 1))
        c1 = fem.Function(V1)
        c1.interpolate(q.sub(v.field_names.index("c")).collapse())
        # V1 and V1v share the dof layout per vertex on this mesh; map by coordinates anyway
        Xc = V1.tabulate_dof_coordinates()[:, :2]
        key = {(round(p[0] * 1e12), round(p[1] * 1e12)): i for i, p in enumerate(Xc)}
        out["c"] = np.array([c1.x.array[key[(round(p[0] * 1e12), round(p[1] * 1e12))]]
                             for p in X])
    return out
