"""Dof bookkeeping of the hydrogel spaces (docs/spec/MODEL.md §1, §2, §4, §5): which entry
of the dolfinx state vector belongs to which field and vertex, and the Dirichlet dofs.

- Vertex order: the n×n mesh's vertices are the lattice (i/n, j/n), 0 ≤ i, j ≤ n (MODEL.md §1);
  every vertex array of ``fem_py`` is indexed k = j(n+1) + i.
- Fields (MODEL.md §2): u (P2 vector) first, then p (P1, plane strain), η, c (P1, hydrogel),
  as :attr:`fem_py.forms.Variant.field_names`; elastic plane stress is the plain P2 space.
  A P2 vertex basis function is 1 at its vertex and every other one 0 there, so the vertex dofs
  of u carry the vertex values and the nodal loads f of MODEL.md §5.
- Dirichlet (MODEL.md §4): u = 0 on Γ_bot (y = 0), u = (0, ε) on Γ_top (y = 1).
"""

from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np
from dolfinx import fem, mesh as dmesh

#: A dof coordinate is the lattice point (i/n, j/n) if n·x is within this of (i, j).
LATTICE_TOL = 1e-8

#: Facet markers of the boundary parts (``ds(TOP)`` is Γ_top in the stress of MODEL.md §8).
TOP, BOTTOM = 1, 2


def lattice_index(xy: np.ndarray, n: int, tol: float = LATTICE_TOL
                  ) -> Tuple[np.ndarray, np.ndarray]:
    """For points xy (m, ≥2): mask of lattice points (i/n, j/n) and their k = j(n+1)+i."""
    s = xy[:, :2] * n
    r = np.rint(s)
    mask = np.all(np.abs(s - r) < tol, axis=1)
    ij = r.astype(np.int64)
    k = ij[:, 1] * (n + 1) + ij[:, 0]
    return mask, k


def boundary_conditions(msh, Vu, zero: fem.Constant, top: fem.Constant
                        ) -> Tuple[dmesh.MeshTags, List[fem.DirichletBCMetaClass]]:
    """Facet tags (:data:`TOP`, :data:`BOTTOM`) and the Dirichlet conditions of MODEL.md §4 on
    the displacement space ``Vu``, in the order u_x = 0, u_y = 0 on Γ_bot, u_x = 0, u_y = top
    on Γ_top."""
    fdim = msh.topology.dim - 1
    top_f = dmesh.locate_entities_boundary(msh, fdim, lambda x: np.isclose(x[1], 1.0))
    bot_f = dmesh.locate_entities_boundary(msh, fdim, lambda x: np.isclose(x[1], 0.0))
    facets = np.concatenate([top_f, bot_f]).astype(np.int32)
    marks = np.concatenate([np.full(len(top_f), TOP, np.int32),
                            np.full(len(bot_f), BOTTOM, np.int32)])
    order = np.argsort(facets)
    tags = dmesh.meshtags(msh, fdim, facets[order], marks[order])
    Vux, Vuy = Vu.sub(0), Vu.sub(1)
    bcs = []
    for facets_of, values in ((bot_f, (zero, zero)), (top_f, (zero, top))):
        for Vc, val in zip((Vux, Vuy), values):
            dofs = fem.locate_dofs_topological(Vc, fdim, facets_of)
            bcs.append(fem.dirichletbc(val, dofs, Vc))
    return tags, bcs


class DofMaps:
    """Index maps between the state vector, the fields and the vertex lattice.

    Args:
        V: the (mixed) space; Vu: its displacement (sub)space; field_names: the fields in
        element order (:attr:`fem_py.forms.Variant.field_names`); msh: the mesh; n: squares per
        side; num_cells: the number of (local) cells.

    Attributes (dof indices into the state vector, int64):
        ux, uy: (N,) the u_x, u_y dof of vertex k, N = (n+1)²;
        uy_all, uy_all_y: every u_y dof (P2 nodes included) and the y coordinate of its node;
        field_vertex: name → (N,) the dof of vertex k, for the P1 fields (p, eta, c);
        field_all: name → all dofs of that P1 field;
        cell_k: (cells, 3) the lattice index k of each cell's vertices.
    """

    def __init__(self, V, Vu, field_names, msh, n: int, num_cells: int):
        self.n = n
        self.num_vertices = N = (n + 1) ** 2

        def vertex_map(Vsub):
            Vc, m = Vsub.collapse()
            m = np.asarray(m, dtype=np.int64)
            X = Vc.tabulate_dof_coordinates()
            mask, k = lattice_index(X, n)
            out = np.full(N, -1, dtype=np.int64)
            out[k[mask]] = m[mask]
            assert np.all(out >= 0), "a vertex without a dof"
            return out, m, X

        self.ux, _, _ = vertex_map(Vu.sub(0))
        self.uy, self.uy_all, Xuy = vertex_map(Vu.sub(1))
        self.uy_all_y = Xuy[:, 1].copy()
        self.field_vertex: Dict[str, np.ndarray] = {}
        self.field_all: Dict[str, np.ndarray] = {}
        for idx, name in enumerate(field_names):
            if name == "u":
                continue
            self.field_vertex[name], self.field_all[name], _ = vertex_map(V.sub(idx))

        gx = msh.geometry.x
        gdm = msh.geometry.dofmap.array.reshape(-1, 3)[:num_cells]
        mask, k = lattice_index(gx, n)
        assert np.all(mask), "a mesh node off the vertex lattice"
        self.cell_k = k[gdm]
        self._vertex_ncells = np.bincount(self.cell_k.ravel(), minlength=N).astype(float)

    def nodal_loads(self, i, j, fx, fy, out: np.ndarray) -> None:
        """The nodal load vector f of MODEL.md §5 into ``out`` (state-vector order, zeroed
        first): forces (fx, fy) on the u dofs of the vertices (i/n, j/n); i, j: int arrays (m,),
        fx, fy: arrays (m,) or scalars.  Loads on the same vertex add up."""
        i = np.atleast_1d(np.asarray(i, dtype=np.int64))
        j = np.atleast_1d(np.asarray(j, dtype=np.int64))
        fx = np.broadcast_to(np.asarray(fx, dtype=float), i.shape)
        fy = np.broadcast_to(np.asarray(fy, dtype=float), i.shape)
        if i.shape != j.shape:
            raise ValueError("i and j must have the same length")
        if np.any((i < 0) | (i > self.n) | (j < 0) | (j > self.n)):
            raise ValueError("load outside the vertex lattice")
        k = j * (self.n + 1) + i
        out[:] = 0.0
        np.add.at(out, self.ux[k], fx)
        np.add.at(out, self.uy[k], fy)

    def cells_to_vertices(self, cell_values: np.ndarray) -> np.ndarray:
        """Mean over the cells adjacent to each vertex of per-cell values (cells,) → (N,)."""
        acc = np.zeros(self.num_vertices)
        np.add.at(acc, self.cell_k, cell_values[:, None])
        return acc / self._vertex_ncells
