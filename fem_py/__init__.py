"""fem_py: the dolfinx 0.5.2 backend of abm-fenicsx (spec/MODEL.md §1–§4, §8).

``forms``  -- UFL energy densities, residual, Jacobian, stress (MODEL.md §2–§4, §8);
``solver`` -- :class:`Hydrogel`, one implicit Euler step with an exact Newton stopping rule and
              the observables, with the API of the Rust ``Backend`` trait.

Needs Debian 12's python3-dolfinx (0.5.2); import it with /usr/bin/python3.
"""
from .solver import (Hydrogel, SolveError, NewtonDivergence, GentLimit,  # noqa: F401
                     NonPositiveJacobian, PhiOutOfRange, NonFinite, LinearSolverError)
