"""Helper: run a load-free stretching scene of tests/data (MODEL.md §6.5; provenance in tests/data/README.md)."""
import csv
from pathlib import Path
import time

import numpy as np

from fem_py.solver import Hydrogel

# The published reference data is in the repository: <repo>/tests/data.
REF = str(Path(__file__).resolve().parents[2] / "tests" / "data")


def read_csv(name):
    with open(f"{REF}/{name}/stress_strain.csv") as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def run_stretch(h: Hydrogel, steps, dt=0.01, strain_max=1.0, ramp_time=1.0, log=None):
    """Row k (1-based) carries strain ε((k−1)τ): one implicit Euler step with top = ε(t_{k−1}),
    record E and σ, then the predictor if t_{k−1} < t_ramp."""
    rows = []
    for k in range(1, steps + 1):
        t = (k - 1) * dt
        eps = strain_max * min(t, ramp_time) / ramp_time
        t0 = time.perf_counter()
        its, r0, r = h.step(eps, dt)
        rows.append(dict(step=k, t=t, strain=eps, energy=h.energy(), stress=h.stress(),
                         its=its, r0=r0, r=r, time=time.perf_counter() - t0))
        if log:
            log(rows[-1])
        if t < ramp_time:
            h.add_predictor(strain_max * dt / ramp_time)
    return rows
