"""Dof bookkeeping of the hydrogel spaces (docs/spec/MODEL.md §1, §2, §4, §5): which entry
of the dolfinx state vector belongs to which field and vertex, and the Dirichlet dofs.

- Vertex order: the n×n mesh's vertices are the lattice (i/n, j/n), 0 ≤ i, j ≤ n (MODEL.md §1);
  every vertex array of ``fem_py`` is indexed k = j(n+1) + i.
- Fields (MODEL.md §2): u (P2 vector) first, then p (P1, plane strain), η, c (P1, hydrogel),
  as :attr:`fem_py.forms.Variant.field_names`; elastic plane stress is the plain P2 space.
  A P2 vertex basis function is 1 at its vertex and every other one 0 there, so the vertex dofs
  of u carry the vertex values and the nodal loads f of MODEL.md §5.
- Dirichlet (MODEL.md §4): u = 0 on Γ_bot (y = 0), u = (0, ε) on Γ_top (y = 1).
- Parallel (:mod:`fem_py.parallel`): on P > 1 ranks the state vector of a rank holds its owned
  dofs first, then its ghosts; the vertex maps hold −1 for the vertices the rank does not see,
  :class:`VertexGather` gathers the owned vertex values of every rank into the order k, and
  :class:`StateOrder` maps the state to the dof order of the serial (one-process) space, the
  order of a saved state whatever the number of ranks.
"""

from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np
from dolfinx import fem, mesh as dmesh

from .parallel import Gatherer, ordered_sum_array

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


def owned_size(V) -> int:
    """The number of entries of the state vector (``x.array``) that this rank owns: they come
    first, the ghosts after them."""
    im = V.dofmap.index_map
    return im.size_local * V.dofmap.index_map_bs


class DofMaps:
    """Index maps between the state vector, the fields and the vertex lattice.

    Args:
        V: the (mixed) space; Vu: its displacement (sub)space; field_names: the fields in
        element order (:attr:`fem_py.forms.Variant.field_names`); msh: the mesh; n: squares per
        side; num_cells: the number of (owned) cells; comm: the mesh's communicator.

    Attributes (dof indices into the state vector, int64; −1 for a vertex this rank does not
    see, only on P > 1 ranks):
        ux, uy: (N,) the u_x, u_y dof of vertex k, N = (n+1)²;
        uy_all, uy_all_y: every u_y dof (P2 nodes included) and the y coordinate of its node;
        field_vertex: name → (N,) the dof of vertex k, for the P1 fields (p, eta, c);
        field_all: name → all dofs of that P1 field;
        cell_k: (cells, 3) the lattice index k of each cell's vertices;
        owned: the number of state-vector entries this rank owns.
    """

    def __init__(self, V, Vu, field_names, msh, n: int, num_cells: int, comm):
        self.n = n
        self.num_vertices = N = (n + 1) ** 2
        self._comm = comm
        self.parallel = comm.size > 1
        self.owned = owned_size(V)
        #: name ("ux", "uy", "p", "eta", "c") → (owned dofs, their Gatherer) on P > 1 ranks
        self._gather: Dict[str, Tuple[np.ndarray, Gatherer]] = {}

        def vertex_map(name, Vsub):
            Vc, m = Vsub.collapse()
            m = np.asarray(m, dtype=np.int64)
            X = Vc.tabulate_dof_coordinates()
            mask, k = lattice_index(X, n)
            out = np.full(N, -1, dtype=np.int64)
            out[k[mask]] = m[mask]
            if self.parallel:
                mine = mask & (m < self.owned)
                self._gather[name] = (m[mine], Gatherer(comm, k[mine], N))
            else:
                assert np.all(out >= 0), "a vertex without a dof"
            return out, m, X

        self.ux, _, _ = vertex_map("ux", Vu.sub(0))
        self.uy, self.uy_all, Xuy = vertex_map("uy", Vu.sub(1))
        self.uy_all_y = Xuy[:, 1].copy()
        self.field_vertex: Dict[str, np.ndarray] = {}
        self.field_all: Dict[str, np.ndarray] = {}
        for idx, name in enumerate(field_names):
            if name == "u":
                continue
            self.field_vertex[name], self.field_all[name], _ = vertex_map(name, V.sub(idx))

        gx = msh.geometry.x
        gdm = msh.geometry.dofmap.array.reshape(-1, 3)[:num_cells]
        mask, k = lattice_index(gx, n)
        assert np.all(mask), "a mesh node off the vertex lattice"
        self.cell_k = k[gdm]
        counts = np.bincount(self.cell_k.ravel(), minlength=N).astype(float)
        if self.parallel:
            counts = ordered_sum_array(comm, counts)
        self._vertex_ncells = counts

    def vertex_values(self, x: np.ndarray, name: str) -> np.ndarray:
        """The values at the vertices (N,), order k, of the field ``name`` ("ux", "uy", "p",
        "eta", "c") in the state vector x; on P > 1 ranks gathered from the owners, the same
        on every rank."""
        if self.parallel:
            dofs, g = self._gather[name]
            return g.gather(x[dofs])
        dofs = {"ux": self.ux, "uy": self.uy}.get(name)
        return x[self.field_vertex[name] if dofs is None else dofs]

    def nodal_loads(self, i, j, fx, fy, out: np.ndarray) -> None:
        """The nodal load vector f of MODEL.md §5 into ``out`` (the owned entries of the state
        vector, zeroed first): forces (fx, fy) on the u dofs of the vertices (i/n, j/n) this rank
        owns; i, j: int arrays (m,), fx, fy: arrays (m,) or scalars.  Loads on the same vertex
        add up."""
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
        for dofs, f in ((self.ux[k], fx), (self.uy[k], fy)):
            mine = (dofs >= 0) & (dofs < self.owned)
            np.add.at(out, dofs[mine], f[mine])

    def cells_to_vertices(self, cell_values: np.ndarray) -> np.ndarray:
        """Mean over the cells adjacent to each vertex of per-cell values (cells,) → (N,); on
        P > 1 ranks over the cells of every rank (the same on every rank)."""
        acc = np.zeros(self.num_vertices)
        np.add.at(acc, self.cell_k, cell_values[:, None])
        if self.parallel:
            acc = ordered_sum_array(self._comm, acc)
        return acc / self._vertex_ncells


def half_lattice_keys(slots, n: int, size: int) -> np.ndarray:
    """For every entry of a state vector of length ``size`` (owned and ghosts): the key
    s·M + j₂(2n+1) + i₂, M = (2n+1)², of its node (i₂/2n, j₂/2n) in the component ``slots[s]``
    (u_x, u_y, then the P1 fields).  The P2 nodes of the left/right mesh are the whole half
    lattice, the P1 nodes its vertices, so a key names a dof independently of the mesh's
    partition and numbering."""
    m2 = 2 * n
    M = (m2 + 1) ** 2
    keys = np.full(size, -1, dtype=np.int64)
    for s, sub in enumerate(slots):
        Vc, m = sub.collapse()
        X = Vc.tabulate_dof_coordinates()
        h = X[:, :2] * m2
        r = np.rint(h)
        assert np.all(np.abs(h - r) < LATTICE_TOL), "a dof off the half lattice"
        r = r.astype(np.int64)
        keys[np.asarray(m, dtype=np.int64)] = s * M + r[:, 1] * (m2 + 1) + r[:, 0]
    assert np.all(keys >= 0), "a dof in no component"
    return keys


class StateOrder:
    """The state vector of P > 1 ranks in the dof order of the serial space (the order of
    ``Hydrogel.save`` on one process), so a saved state is the same whatever the number of
    ranks, and a checkpoint of any run can be resumed on any number of ranks.

    Args:
        comm: the mesh's communicator; slots: the component subspaces of this rank's space
        (:func:`half_lattice_keys`); serial_slots: a function returning the same components of
        the serial space (built on rank 0 only); n: squares per side; owned: this rank's owned
        entries; local: its entries with the ghosts; size: the global number of dofs.
    """

    def __init__(self, comm, slots, serial_slots, n: int, owned: int, local: int, size: int):
        keys = half_lattice_keys(slots, n, local)
        serial_of_key = None
        if comm.rank == 0:
            skeys = half_lattice_keys(serial_slots(), n, size)
            serial_of_key = np.full(len(slots) * (2 * n + 1) ** 2, -1, dtype=np.int64)
            serial_of_key[skeys] = np.arange(size, dtype=np.int64)
        serial_of_key = comm.bcast(serial_of_key, root=0)
        #: the serial index of every entry of this rank's state vector (ghosts included)
        self.serial = serial_of_key[keys]
        assert np.all(self.serial >= 0), "a dof without a serial index"
        self.size = size
        self._owned = owned
        self._gather = Gatherer(comm, self.serial[:owned], size)

    def gather(self, x: np.ndarray) -> np.ndarray:
        """The global state in serial order from this rank's state vector x."""
        return self._gather.gather(x[:self._owned])

    def local(self, state: np.ndarray) -> np.ndarray:
        """This rank's state vector (ghosts included) from a global state in serial order."""
        return state[self.serial]
