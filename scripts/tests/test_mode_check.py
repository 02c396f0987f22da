"""The archived `converged` runs of the stretched scenes against `published` mode.

Checks that seeds 1 and 2 of `stretched_nh_ac` and `stretched_gent_ac` in the reproduction's
archive (`docs/reproduction/runs/<scene>/seed-<s>/timeseries.csv`, `converged` at 1e-6) made
the same decisions over their first 100 steps as the same scenes run in `published` mode, the
published Newton iterates (`docs/reproduction/mode_check/<scene>/seed-<s>/timeseries.csv`; how
they were made, by the binary of the archived runs: `docs/reproduction/mode_check/README.md`).
The expected values are those published-mode runs: every count, move, revert and N_dipole
equal, row by row, and the energies within 1e-9 relative (the modes' solver tolerances). Also
the flip times that README states.
"""

import csv
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent.parent / "docs" / "reproduction"
SAME = ["step", "vertical", "horizontal", "diagonal", "moved", "reverted", "n_dipole"]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("scene,seed,flip", [
    ("stretched_nh_ac", 1, 0.081), ("stretched_nh_ac", 2, 0.081),
    ("stretched_gent_ac", 1, 0.091), ("stretched_gent_ac", 2, 0.090)])
def test_published_mode_makes_the_archived_stretched_runs_first_100_steps(scene, seed, flip):
    published = rows(DOCS / "mode_check" / scene / f"seed-{seed}" / "timeseries.csv")
    converged = rows(DOCS / "runs" / scene / f"seed-{seed}" / "timeseries.csv")
    assert [int(r["step"]) for r in published] == list(range(101))
    for p, c in zip(published, converged):
        assert [p[k] for k in SAME] == [c[k] for k in SAME], p["step"]
        assert float(p["energy"]) == pytest.approx(float(c["energy"]), rel=1e-9), p["step"]
    # from this t on (to t = 0.1) horizontal cells outnumber vertical ones
    k = next(k for k in range(101) if all(int(r["horizontal"]) > int(r["vertical"])
                                           for r in published[k:]))
    assert float(published[k]["t"]) == pytest.approx(flip)
