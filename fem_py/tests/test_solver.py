"""Solver behaviour: mesh (MODEL.md §1), vertex ordering, loads (§5), Newton rule (§4), errors,
the predictor (§6.5) and the reference stress–strain data."""
import time

import basix
import numpy as np
import pytest

from fem_py.solver import GentLimit, NewtonDivergence, PhiOutOfRange, SolveError, Stagnation
from conftest import VARIANTS, variant_id, hydrogel
from reference import read_csv, run_stretch


def legacy_left_right_cells(n):
    """Cells of legacy DOLFIN RectangleMesh(..., "left/right") as vertex sets of lattice k:
    row iy starts with "right" (diagonal v0–v3) if iy is even, "left" (v1–v2) if odd, and the
    diagonal alternates along the row."""
    cells = set()
    for iy in range(n):
        right = iy % 2 == 0
        for ix in range(n):
            v0 = iy * (n + 1) + ix
            v1, v2 = v0 + 1, v0 + n + 1
            v3 = v2 + 1
            if right:
                cells |= {frozenset((v0, v1, v3)), frozenset((v0, v2, v3))}
            else:
                cells |= {frozenset((v0, v1, v2)), frozenset((v1, v2, v3))}
            right = not right
    return cells


@pytest.mark.parametrize("n", [4, 7, 16])
def test_mesh_matches_legacy_left_right(n):
    h = hydrogel(n, "neo-hooke", "plane-stress")
    got = {frozenset(c) for c in h.dofs.cell_k.tolist()}
    assert len(got) == 2 * n * n
    assert got == legacy_left_right_cells(n)
    # vertices coincide with the cell lattice
    assert h.mesh.geometry.x.shape[0] == (n + 1) ** 2


def test_quadrature_is_radon_7_point():
    pts, wts = basix.make_quadrature(basix.CellType.triangle, 5)
    assert len(wts) == 7
    assert np.isclose(wts.sum(), 0.5)
    i = np.argmax(wts)
    assert np.allclose(pts[i], [1 / 3, 1 / 3]) and np.isclose(wts[i], 9 / 80, rtol=0, atol=1e-15)


@pytest.mark.parametrize("v", [VARIANTS[0], VARIANTS[5]], ids=variant_id)
def test_vertex_order_and_predictor(v):
    n = 5
    h = hydrogel(n, *v)
    if h._mixed:
        h.q.sub(0).interpolate(lambda X: np.stack([X[0], 2 * X[1]]))
    else:
        h.q.interpolate(lambda X: np.stack([X[0], 2 * X[1]]))
    k = np.arange((n + 1) ** 2)
    i, j = k % (n + 1), k // (n + 1)
    u = h.vertex_u()
    assert u.shape == ((n + 1) ** 2, 2)
    assert np.allclose(u[:, 0], i / n, atol=1e-14) and np.allclose(u[:, 1], 2 * j / n, atol=1e-14)
    h.reset()
    h.add_predictor(0.3)
    u = h.vertex_u()
    assert np.allclose(u[:, 0], 0) and np.allclose(u[:, 1], 0.3 * j / n, atol=1e-15)
    # the whole P2 field: u_y = 0.3 y exactly, so the top Dirichlet rows of R are 0 for top = 0.3
    h.set_old(dt=1.0, top=0.3)
    R = h.residual(bcs=True)
    assert np.max(np.abs(R[h.bcs[3].dof_indices()[0]])) < 1e-15
    f = h.vertex_fields()
    assert set(f) == {"u", "c", "eta", "p", "trc"}
    if v[2] is None:
        assert f["c"] is None and f["eta"] is None
    else:
        assert np.allclose(f["c"], 0.2) and np.allclose(f["eta"], 0.0)
    assert (f["p"] is None) == (v[1] == "plane-stress")
    assert f["trc"].shape == ((n + 1) ** 2,)


def test_loads_on_vertex_dofs():
    n = 4
    h = hydrogel(n, "gent", "plane-strain")
    h.set_loads([1, 1, 2], [2, 2, 0], [0.1, 0.2, 5.0], [-0.3, 0.0, 5.0])
    h.set_old(dt=1.0, top=0.0)
    R = h.residual(bcs=False)
    k = 2 * (n + 1) + 1
    assert np.isclose(R[h.dofs.ux[k]], -0.3) and np.isclose(R[h.dofs.uy[k]], 0.3)
    assert np.isclose(np.abs(R).sum(), 0.6 + 10.0)
    # Dirichlet rows replace whatever load sits on a clamped vertex (MODEL.md §5)
    Rb = h.residual(bcs=True)
    kb = 2
    assert Rb[h.dofs.ux[kb]] == 0.0 and Rb[h.dofs.uy[kb]] == 0.0
    assert np.isclose(np.abs(Rb).sum(), 0.6)


def dipole(n):
    """One horizontal dipole at the centre pointing inwards (MODEL.md §5)."""
    c = n // 2
    return [c - 1, c + 1], [c, c], [1e-1, -1e-1], [0.0, 0.0]


@pytest.mark.parametrize("v", VARIANTS, ids=variant_id)
def test_newton_step_and_energy_decay(v):
    """A loaded step converges; E − ⟨f,u⟩ does not increase over a step (MODEL.md §4); a
    converged elastic state costs no iteration; save/restore round trip."""
    n = 6
    h = hydrogel(n, *v, atol=1e-10, rtol=1e-12, max_iterations=25)
    h.set_loads(*dipole(n))
    x0 = h.save()
    phi0 = h.energy() - h.load_vector() @ x0
    its, r0, r = h.step(0.0, 1e-3)
    assert its >= 1 and (r < 1e-10 or r / r0 < 1e-12)
    x1 = h.save()
    phi1 = h.energy() - h.load_vector() @ x1
    assert phi1 <= phi0 + 1e-12
    its2, r02, r2 = h.step(0.0, 1e-3)
    x2 = h.save()
    phi2 = h.energy() - h.load_vector() @ x2
    assert phi2 <= phi1 + 1e-12
    if v[2] is None:
        assert its2 == 0 and r02 == r
    h.restore(x1)
    assert np.array_equal(h.save(), x1)


@pytest.mark.parametrize("kin", ["plane-stress", "plane-strain"])
def test_gent_limit_error_leaves_state_unchanged(kin):
    n = 4
    h = hydrogel(n, "gent", kin, max_iterations=10)
    h.set_loads(*dipole(n))
    h.step(0.0, 0.01)
    before = h.save()
    with pytest.raises((GentLimit, NewtonDivergence)) as e:
        h.step(3.0, 0.01)
    assert isinstance(e.value, SolveError)
    assert np.array_equal(h.save(), before)
    # a predictor beyond the limit fails at the initial guess with GentLimit
    h.add_predictor(3.0)
    moved = h.save()
    with pytest.raises(GentLimit) as e:
        h.step(3.0, 0.01)
    assert e.value.trc >= 2.0 and 0 <= e.value.x <= 1 and 0 <= e.value.y <= 1
    assert np.array_equal(h.save(), moved)
    h.restore(before)
    its, r0, r = h.step(0.01, 0.01)
    assert r < 1e-6 or r / r0 < 1e-9


def test_newton_divergence_when_too_few_iterations():
    h = hydrogel(4, "neo-hooke", "plane-stress", max_iterations=1, atol=1e-14, rtol=1e-14)
    before = h.save()
    with pytest.raises(NewtonDivergence) as e:
        h.step(0.2, 0.01)
    assert e.value.iterations == 1 and e.value.residual > 0
    assert np.array_equal(h.save(), before)


def test_line_search_recovers_what_full_steps_cannot():
    """A stretch to ε = 0.5 in one step of a Gent sheet: Newton with 2 full steps fails; with
    ``recover`` the line-search Newton converges to the equilibrium a plain Newton with enough
    iterations finds (the same stopping rule, so to its tolerance)."""
    kw = dict(atol=1e-10, rtol=1e-12)
    plain = hydrogel(6, "gent", "plane-stress", max_iterations=2, **kw)
    with pytest.raises(NewtonDivergence):
        plain.step(0.5, 0.01)
    damped = hydrogel(6, "gent", "plane-stress", max_iterations=2, recover=True, **kw)
    its, r0, r = damped.step(0.5, 0.01)
    assert damped.damped and (r < 1e-10 or r / r0 < 1e-12)
    ref = hydrogel(6, "gent", "plane-stress", max_iterations=50, **kw)
    ref.step(0.5, 0.01)
    assert not ref.damped
    assert np.max(np.abs(damped.save() - ref.save())) < 1e-8


def test_stagnation_below_roundoff():
    """A tolerance below roundoff (Gent Cahn–Hilliard plane strain, mobility 1e5) stops early
    with Stagnation, far below |R0|, instead of running to max_iterations."""
    h = hydrogel(8, "gent", "plane-strain", "cahn-hilliard", atol=1e-13, rtol=1e-13,
                 max_iterations=40)
    with pytest.raises(Stagnation) as e:
        h.step(0.02, 0.02)
    assert e.value.iterations < 40 and 1e-13 < e.value.residual < 1e-6 * e.value.initial


def test_phi_out_of_range():
    h = hydrogel(4, "neo-hooke", "plane-stress", "allen-cahn")
    x = h.save()
    x[h.dofs.field_all["c"]] = -0.01   # J̄ = 0.16 > 0, φ = αc/J̄ < 0
    h.restore(x)
    with pytest.raises(PhiOutOfRange) as e:
        h.step(0.0, 1e-3)
    assert e.value.phi <= 0
    assert np.array_equal(h.save(), x)


def _compare(rows, ref, tol):
    for r in rows:
        R = ref[r["step"] - 1]
        assert np.isclose(r["strain"], R["strain"], rtol=0, atol=1e-14)
        for key in ("energy", "stress"):
            scale = max(abs(R[key]), 1e-12)
            assert abs(r[key] - R[key]) <= tol * scale, (r["step"], key, r[key], R[key])


def test_reference_gent_plane_stress_elastic_first_10_steps():
    """tests/data/stretch_gent_plane_stress_elastic, n = 100, rows 1–10."""
    ref = read_csv("stretch_gent_plane_stress_elastic")
    t0 = time.perf_counter()
    h = hydrogel(100, "gent", "plane-stress")  # MODEL.md §6, §10 values
    rows = run_stretch(h, 10, dt=0.01, strain_max=1.0, ramp_time=1.0)
    _compare(rows, ref, 1e-5)
    print(f"10 steps at n=100: {time.perf_counter() - t0:.1f} s")


@pytest.mark.slow
def test_reference_gent_plane_stress_elastic_full():
    """All 89 rows, then the step that failed in the published code fails here too."""
    ref = read_csv("stretch_gent_plane_stress_elastic")
    h = hydrogel(100, "gent", "plane-stress")  # MODEL.md §6, §10 values
    rows = run_stretch(h, len(ref), dt=0.01, strain_max=1.0, ramp_time=1.0)
    _compare(rows, ref, 1e-5)
    with pytest.raises(SolveError):
        h.step(len(ref) * 0.01, 0.01)


def test_reference_gent_plane_stress_allen_cahn_first_10_steps():
    """tests/data/stretch_gent_plane_stress_ac_c1, n = 100, rows 1–10 (~30 s)."""
    ref = read_csv("stretch_gent_plane_stress_ac_c1")
    h = hydrogel(100, "gent", "plane-stress", "allen-cahn")  # MODEL.md §6, §10
    rows = run_stretch(h, 10, dt=0.01, strain_max=1.0, ramp_time=1.0)
    _compare(rows, ref, 1e-5)


@pytest.mark.slow
def test_reference_gent_plane_stress_allen_cahn_full():
    """All 92 rows; the next step fails here (PhiOutOfRange in a Newton iterate) as the
    published code's Newton failed there."""
    ref = read_csv("stretch_gent_plane_stress_ac_c1")
    h = hydrogel(100, "gent", "plane-stress", "allen-cahn")  # MODEL.md §6, §10
    rows = run_stretch(h, len(ref), dt=0.01, strain_max=1.0, ramp_time=1.0)
    _compare(rows, ref, 1e-5)
    with pytest.raises(SolveError):
        h.step(len(ref) * 0.01, 0.01)


def test_timings_count_step_phases_without_changing_results():
    h = hydrogel(6, "gent", "plane-stress", "allen-cahn")
    t = h.timings()
    assert t["steps"] == 0 and t["step"] == 0.0
    h.set_loads([2, 3], [3, 3], [1e-3, -1e-3], [0.0, 1e-3])
    its, _, _ = h.step(0.01, 1e-3)
    assert its > 0
    first = h.save()
    t = h.timings()
    assert t["steps"] == 1
    parts = ("residual", "jacobian", "solve", "checks", "other")
    assert all(t[k] > 0.0 for k in parts[:4]) and t["other"] >= 0.0
    assert abs(sum(t[k] for k in parts) - t["step"]) <= 1e-9 * max(t["step"], 1.0)
    # resetting the counters changes nothing else
    h.reset_timings()
    assert h.timings()["step"] == 0.0 and h.timings()["steps"] == 0
    h.reset()
    h.step(0.01, 1e-3)
    assert np.array_equal(h.save(), first)
    assert h.timings()["steps"] == 1


@pytest.mark.parametrize("v", [VARIANTS[0], VARIANTS[4]], ids=variant_id)
def test_repeated_start_reuses_the_factorization(v):
    """The final solve of an ABM step starts from the tentative one's state (MODEL.md §6): its
    first Newton iteration reuses the LU factors of J there (J depends on the state and τ, not
    on the loads), and the step gives what a fresh Hydrogel computes from that state with those
    loads. Another τ is another J."""
    n = 6
    kw = dict(atol=1e-10, rtol=1e-12, max_iterations=25)
    i, j, fx, fy = dipole(n)
    h = hydrogel(n, *v, **kw)
    x0 = h.save()
    h.set_loads(i, j, fx, fy)
    assert h.step(0.0, 1e-3)[0] >= 1
    assert h.reused_factorizations == 0
    h.restore(x0)
    h.set_loads(i, j, [0.5 * f for f in fx], fy)
    assert h.step(0.0, 1e-3)[0] >= 1
    assert h.reused_factorizations == 1
    fresh = hydrogel(n, *v, **kw)
    fresh.restore(x0)
    fresh.set_loads(i, j, [0.5 * f for f in fx], fy)
    fresh.step(0.0, 1e-3)
    scale = max(1.0, np.abs(fresh.save()).max())
    assert np.abs(h.save() - fresh.save()).max() <= 1e-13 * scale
    h.restore(x0)
    h.step(0.0, 2e-3)
    assert h.reused_factorizations == 1


@pytest.mark.parametrize("kin", ["plane-stress", "plane-strain"])
def test_converged_states_are_checked_at_the_top_edge_points(kin):
    """u = (0, a y²) stretches the sheet more towards the top (F₂₂ = 1 + 2ay): tr(C̄ − I₃) is
    largest on the top edge, at y = 1, beyond every 7-point quadrature point.  With J_m between
    the two maxima the quadrature points pass, and only the top-edge points of σ_eng (MODEL.md
    §8) can catch the state: GentLimit for a converged state, at y = 1, with
    tr(C̄ − I₃) = 1 + F₂₂² + F₂₂⁻² − 3 (F₃₃ = 1/det F, MODEL.md §3)."""
    from fem_py.checks import LINE3, StateChecks
    n, a = 4, 0.3
    h = hydrogel(n, "gent", kin)
    u = h.q.sub(0) if h._mixed else h.q
    u.interpolate(lambda X: np.stack([0 * X[0], a * X[1] ** 2]))
    h.q.x.scatter_forward()
    chk = h._checks
    # the top-edge points: 3 Gauss points on each of the n top edges, all at y = 1
    assert chk.top_xy.shape == (3 * n, 2)
    assert np.allclose(chk.top_xy[:, 1], 1.0, rtol=0, atol=1e-14)
    expect_x = np.sort((np.arange(n)[:, None] + LINE3[None, :]).ravel() / n)
    assert np.allclose(np.sort(chk.top_xy[:, 0]), expect_x, rtol=0, atol=1e-14)
    f22 = 1 + 2 * a
    top_trc = 1 + f22 ** 2 + f22 ** -2 - 3
    assert np.allclose(chk.top_values()[:, 0], top_trc, rtol=1e-12, atol=0)
    inner = chk.values()[..., 0].max()
    assert inner < top_trc - 1e-3
    jm = (inner + top_trc) / 2
    mid = StateChecks(h.ufl_forms["checks"], h.mesh, h.num_cells, h.variant, jm)
    mid.check(h.q.x.array, converged=False)        # the quadrature points are inside
    with pytest.raises(GentLimit) as e:
        mid.check(h.q.x.array, converged=True)
    assert np.isclose(e.value.trc, top_trc, rtol=1e-12) and e.value.y == 1.0
    assert np.isclose(mid.extremes()["gent"][0], top_trc / jm, rtol=1e-12)
