"""Validity checks of a state at the quadrature points (docs/spec/MODEL.md §1, §3): is the
energy density W defined there, and is the converged state free of inverted elements?

At every point of the 7-point rule (degree :data:`fem_py.forms.QUADRATURE_DEGREE`) of every
cell, the UFL vector ``checks`` of :func:`fem_py.forms.build_forms` gives

    (tr(C̄ − I₃), det F, φ = αc/J̄, J̄ = 1 + α(c − c̄))     (φ = ½, J̄ = 1 without a solvent),

and a state must satisfy (MODEL.md §3)

- Gent: tr(C̄ − I₃) < J_m                     (else :class:`~fem_py.errors.GentLimit`);
- with a solvent: 0 < φ < 1 and J̄ > 0        (else :class:`~fem_py.errors.PhiOutOfRange`);
- the converged state: det F > 0              (else :class:`~fem_py.errors.NonPositiveJacobian`);
- finite state and values                     (else :class:`~fem_py.errors.NonFinite`).

Each error reports the worst point (largest |φ − ½|, largest tr(C̄ − I₃), smallest det F) and
its coordinates.
"""

from __future__ import annotations

from typing import Tuple

import basix
import numpy as np
import ufl
from dolfinx import fem

from . import forms
from .errors import GentLimit, NonFinite, NonPositiveJacobian, PhiOutOfRange

#: Components of the ``checks`` vector of forms.build_forms, in order.
CHECK_COMPONENTS = ("trc", "det", "phi", "jbar")


class StateChecks:
    """The ``checks`` expression and the point coordinates, compiled at the quadrature points.

    Args:
        checks: the UFL vector ``build_forms(...)["checks"]``.
        mesh: the dolfinx mesh; num_cells: its number of (local) cells.
        variant: the :class:`fem_py.forms.Variant`; jm: the Gent limit J_m.
    """

    def __init__(self, checks, mesh, num_cells: int, variant: forms.Variant, jm: float):
        qp, qw = basix.make_quadrature(basix.CellType.triangle, forms.QUADRATURE_DEGREE)
        #: the quadrature weights (reference triangle, sum ½)
        self.weights = qw
        self._checks = fem.Expression(checks, qp)
        self._xq = fem.Expression(ufl.SpatialCoordinate(mesh), qp)
        self._cells = np.arange(num_cells, dtype=np.int32)
        self._variant, self._jm = variant, jm

    def values(self) -> np.ndarray:
        """The ``checks`` vector at every point: shape (cells, points, 4), last axis in the
        order of :data:`CHECK_COMPONENTS`."""
        n = self._cells.size
        return self._checks.eval(self._cells).reshape(n, -1, len(CHECK_COMPONENTS))

    def cell_mean_trc(self) -> np.ndarray:
        """The quadrature mean of tr(C̄ − I₃) over each cell, shape (cells,)."""
        return self.values()[..., 0] @ self.weights / self.weights.sum()

    def _location(self, cell: int, point: int) -> Tuple[float, float]:
        xq = self._xq.eval(np.array([cell], dtype=np.int32)).reshape(-1, 2)
        return float(xq[point, 0]), float(xq[point, 1])

    def extremes(self) -> dict:
        """How close the state is to the limits of W (src/model.rs ``Extremes``): the smallest
        det F, the largest tr(C̄ − I₃)/J_m (Gent), the smallest and largest φ (with a solvent),
        each as (value, x, y) under the keys "det_f", "gent", "phi_min", "phi_max" (None where
        the scene has no such limit)."""
        vals = self.values()

        def at(a, pick):
            c, p = np.unravel_index(pick(a), a.shape)
            return (float(a[c, p]), *self._location(c, p))

        trc, det, phi = vals[..., 0], vals[..., 1], vals[..., 2]
        gent = self._variant.law == "gent"
        sol = self._variant.hydrogel
        return {
            "det_f": at(det, np.argmin),
            "gent": at(trc / self._jm, np.argmax) if gent else None,
            "phi_min": at(phi, np.argmin) if sol else None,
            "phi_max": at(phi, np.argmax) if sol else None,
        }

    def check(self, state: np.ndarray, converged: bool) -> None:
        """Raise the matching SolveError if the state vector ``state`` (the values behind the
        compiled expressions) leaves the domain of W.

        Intermediate iterates: only what makes the energy undefined (Gent limit, φ ∉ (0,1),
        J̄ ≤ 0, non-finite).  The converged state: also det F > 0."""
        if not np.all(np.isfinite(state)):
            raise NonFinite("state")
        vals = self.values()
        trc, det, phi, jbar = vals[..., 0], vals[..., 1], vals[..., 2], vals[..., 3]
        if self._variant.hydrogel:
            bad = (phi <= 0) | (phi >= 1) | (jbar <= 0) | ~np.isfinite(phi)
            if np.any(bad):
                score = np.where(bad, np.nan_to_num(np.abs(phi - 0.5), nan=np.inf), -1.0)
                score[jbar <= 0] = np.inf
                c, p = np.unravel_index(np.argmax(score), score.shape)
                raise PhiOutOfRange(float(phi[c, p]), *self._location(c, p))
        if self._variant.law == "gent":
            bad = ~(trc < self._jm)
            if np.any(bad):
                c, p = np.unravel_index(np.argmax(np.nan_to_num(trc, nan=np.inf)), trc.shape)
                raise GentLimit(float(trc[c, p]), self._jm, *self._location(c, p))
        if converged:
            if np.any(~(det > 0)):
                c, p = np.unravel_index(np.argmin(np.nan_to_num(det, nan=-np.inf)), det.shape)
                raise NonPositiveJacobian(float(det[c, p]), *self._location(c, p))
        if not np.all(np.isfinite(vals)):
            raise NonFinite("quadrature values")
