"""The published marking rule and dolfinx's own Plaza refinement (``dolfinx.mesh.refine``), the
fenicsx counterpart of the native ``src/fem/refine.rs`` (same rule, same marked edges), for the
refined single cell of the paper's Fig. 21 (``highres_singlecell`` of the published code).

Marking: g = P1 L² projection of |f_h|², f_h the P2 (vector) interpolant of the regularized
dipole f(x) = (f0 (exp(−|x−x0|²/(2 d0)) − exp(−|x−x1|²/(2 d0))), 0), d0 = δ0², f0 =
f_trac/(2π d0), with the degree-5 quadrature of :data:`fem_py.forms.METADATA` (exact); a cell is
marked when max − min of g over its vertex dofs exceeds ``delta``. The edges of the marked cells
are handed to ``dolfinx.mesh.refine`` (Plaza: the longest-edge closure and the subdivision are
dolfinx's).
"""

from __future__ import annotations

from typing import List, Tuple

import numpy as np
import ufl
from mpi4py import MPI
from dolfinx import fem, mesh as dmesh
from dolfinx.fem.petsc import LinearProblem

from .forms import METADATA


def gaussian_dipole(x0, x1, delta0: float, traction: float):
    """The force f(x) as a numpy callable for ``Function.interpolate`` (x: (3, m))."""
    d0 = delta0 * delta0
    f0 = traction / (2.0 * np.pi * d0)

    def f(x):
        g = lambda c: np.exp(-((x[0] - c[0]) ** 2 + (x[1] - c[1]) ** 2) / (2.0 * d0))
        return np.vstack([f0 * (g(x0) - g(x1)), np.zeros(x.shape[1])])

    return f


def mark_variation(msh, f, delta: float) -> np.ndarray:
    """Bool per (local) cell: max − min of the P1 projection of |f_h|² exceeds ``delta``."""
    V2 = fem.VectorFunctionSpace(msh, ("Lagrange", 2))
    fh = fem.Function(V2)
    fh.interpolate(f)
    V1 = fem.FunctionSpace(msh, ("Lagrange", 1))
    u, v = ufl.TrialFunction(V1), ufl.TestFunction(V1)
    dx = ufl.Measure("dx", domain=msh, metadata=METADATA)
    problem = LinearProblem(u * v * dx, ufl.inner(fh, fh) * v * dx,
                            petsc_options={"ksp_type": "preonly", "pc_type": "lu"})
    g = problem.solve().x.array
    ncells = msh.topology.index_map(msh.topology.dim).size_local
    cell_dofs = V1.dofmap.list.array.reshape(-1, 3)[:ncells]
    vals = g[cell_dofs]
    return (vals.max(axis=1) - vals.min(axis=1)) > delta


def refine_marked(msh, cells: np.ndarray):
    """dolfinx's Plaza refinement of the edges of the marked cells."""
    tdim = msh.topology.dim
    msh.topology.create_entities(1)
    msh.topology.create_connectivity(tdim, 1)
    c_to_e = msh.topology.connectivity(tdim, 1)
    edges = np.unique(np.concatenate(
        [c_to_e.links(c) for c in np.flatnonzero(cells)] or [np.zeros(0, np.int32)]))
    return dmesh.refine(msh, edges.astype(np.int32), redistribute=False)


def published_refinement(lo, hi, nx: int, ny: int, x0, x1, delta0: float, traction: float,
                         delta: float, levels: int) -> Tuple[np.ndarray, np.ndarray, List]:
    """``levels`` rounds of marking and refinement from the ``nx × ny`` left/right mesh of the
    rectangle [lo, hi]: the final mesh's vertex coordinates (nv, 2), its triangles (cells, 3)
    as vertex indices into them, and per level (marked cells, vertices, cells)."""
    msh = dmesh.create_rectangle(MPI.COMM_SELF, [np.array(lo, float), np.array(hi, float)],
                                 [nx, ny], dmesh.CellType.triangle,
                                 diagonal=dmesh.DiagonalType.left_right)
    f = gaussian_dipole(x0, x1, delta0, traction)
    stats = []
    for _ in range(levels):
        cells = mark_variation(msh, f, delta)
        msh = refine_marked(msh, cells)
        tdim = msh.topology.dim
        stats.append((int(cells.sum()), int(msh.geometry.x.shape[0]),
                      int(msh.topology.index_map(tdim).size_local)))
    x = msh.geometry.x[:, :2].copy()
    tri = msh.geometry.dofmap.array.reshape(-1, 3).astype(np.int64).copy()
    return x, tri, stats
