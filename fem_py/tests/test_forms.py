"""Consistency of the forms (MODEL.md §2–§4, §8) for all variants at n = 4."""
import numpy as np
import pytest

from conftest import VARIANTS, variant_id, hydrogel

N = 4


def build(v, n=N):
    return hydrogel(n, *v)


def perturbed(h, rng, amp_u=0.004):
    """A perturbed state: random u (all dofs), p, η, and c around c̄; random q_old; loads."""
    x = h.save()
    x[:] = 0.0
    fd = h.dofs.field_all
    others = np.concatenate([np.zeros(0, np.int64)] + list(fd.values()))
    u_dofs = np.setdiff1d(np.arange(x.size), others)
    x[u_dofs] = amp_u * rng.uniform(-1, 1, u_dofs.size)
    old = x.copy()
    if "p" in fd:
        x[fd["p"]] = 0.2 * rng.uniform(-1, 1, fd["p"].size)
    if "eta" in fd:
        x[fd["eta"]] = 0.1 * rng.uniform(-1, 1, fd["eta"].size)
    if "c" in fd:
        x[fd["c"]] = 0.2 + 0.02 * rng.uniform(-1, 1, fd["c"].size)
        old[fd["c"]] = 0.2 + 0.02 * rng.uniform(-1, 1, fd["c"].size)
    h.restore(x)
    h.set_old(old, dt=0.01, top=0.0)
    i = np.array([1, 2, 2, 3, 0])
    j = np.array([2, 1, 1, 3, 2])
    h.set_loads(i, j, 0.1 * rng.uniform(-1, 1, 5), 0.1 * rng.uniform(-1, 1, 5))
    return x


def functional(h, x):
    """E − ⟨f, u⟩ at state x."""
    h.restore(x)
    return h.energy() - h.load_vector() @ x


def nonvariational(h, x, d):
    """D L[d] for the non-variational part L(q; q̂ = x) of the residual (forms.frozen_functional).
    L is affine in q, so L(x + d) − L(x) is its exact directional derivative (a difference
    quotient with step 1 avoids the roundoff of the large mobility terms)."""
    h.restore(x + d)
    lp = h.frozen_value(x)
    h.restore(x)
    return lp - h.frozen_value(x)


def directions(h, rng):
    """Unit random directions: in each field alone (u, p, η, c) and in all of them."""
    size = h.num_dofs
    fd = h.dofs.field_all
    others = np.concatenate([np.zeros(0, np.int64)] + list(fd.values()))
    blocks = {"u": np.setdiff1d(np.arange(size), others), **fd}
    out = []
    for name, dofs in list(blocks.items()) + [("all", np.arange(size))]:
        d = np.zeros(size)
        d[dofs] = rng.standard_normal(dofs.size)
        out.append((name, d / np.linalg.norm(d)))
    return out


@pytest.mark.parametrize("v", VARIANTS, ids=variant_id)
def test_residual_is_gradient(v):
    """Assembled residual (loads included, no BC rows) = central FD of E − ⟨f,u⟩ (+ the
    non-variational terms L, affine in q, see forms.frozen_functional) in random directions:
    one per field (in a u or p direction L does not contribute; in an η direction only L does)
    and one in all fields."""
    rng = np.random.default_rng(1)
    h = build(v)
    x = perturbed(h, rng)
    R = h.residual(bcs=False)
    eps = 1e-5
    for name, d in directions(h, rng):
        fp = functional(h, x + eps * d)
        fm = functional(h, x - eps * d)
        fd = (fp - fm) / (2 * eps) + nonvariational(h, x, d)
        exact = R @ d
        assert np.isfinite(fd)
        assert abs(fd - exact) <= 1e-6 * max(abs(exact), 1e-6), (name, fd, exact)


@pytest.mark.parametrize("v", VARIANTS, ids=variant_id)
def test_jacobian_is_derivative_of_residual(v):
    rng = np.random.default_rng(2)
    h = build(v)
    x = perturbed(h, rng)
    eps = 1e-5
    for name, d in directions(h, rng):
        h.restore(x)
        Jd = h.jacobian_action(d, bcs=False)
        h.restore(x + eps * d)
        rp = h.residual(bcs=False)
        h.restore(x - eps * d)
        rm = h.residual(bcs=False)
        fd = (rp - rm) / (2 * eps)
        err = np.linalg.norm(fd - Jd) / np.linalg.norm(Jd)
        assert err < 1e-6, (name, err)


@pytest.mark.parametrize("v", VARIANTS, ids=variant_id)
def test_reference_state_is_stress_free(v):
    h = build(v)
    h.reset()
    h.set_old(dt=1e-3, top=0.0)
    assert np.linalg.norm(h.residual(bcs=False)) < 1e-12
    assert np.linalg.norm(h.residual(bcs=True)) < 1e-12
    assert abs(h.stress()) < 1e-13
    # C0/2 (φ ln φ + (1−φ) ln(1−φ) − ln(αc̄)) at φ = αc̄ = 0.8 (MODEL.md §3)
    e0 = 0.5 * (0.8 * np.log(0.8) + 0.2 * np.log(0.2) - np.log(0.8)) if v[2] else 0.0
    assert abs(h.energy() - e0) < 1e-13
    its, r0, r = h.step(0.0, 1e-3)
    assert its == 0 and r0 < 1e-12


@pytest.mark.parametrize("v", VARIANTS, ids=variant_id)
def test_homogeneous_stress_and_energy(v):
    """u = (a x, b y), constant c and p: compare E and σ_eng with the closed forms
    P = μ' (F − F33² F⁻ᵀ) + p J F⁻ᵀ, μ' = μ (neo-Hooke) or μ/(1 − trc/J_m) (Gent)."""
    law, kin, dyn = v
    h = build(v)
    a, b, c, p = -0.05, 0.12, 0.21, 0.3
    mu, jm, alpha, cbar = 1.0, 2.0, 4.0, 0.2
    if h._mixed:
        h.q.sub(0).interpolate(lambda X: np.stack([a * X[0], b * X[1]]))
    else:
        h.q.interpolate(lambda X: np.stack([a * X[0], b * X[1]]))
    x = h.save()
    if "c" in h.dofs.field_all:
        x[h.dofs.field_all["c"]] = c
    if "p" in h.dofs.field_all:
        x[h.dofs.field_all["p"]] = p
    h.restore(x)
    assert np.allclose(h.vertex_u()[:, 1], b * np.repeat(np.arange(N + 1) / N, N + 1))
    F = np.diag([1 + a, 1 + b])
    J = np.linalg.det(F)
    Jbar = 1 + alpha * (c - cbar) if dyn else 1.0
    F33 = Jbar / J
    trc = np.trace(F.T @ F) + F33 ** 2 - 3
    Finv_T = np.linalg.inv(F).T
    if law == "neo-hooke":
        W = mu / 2 * (trc - 2 * np.log(Jbar))
        mup = mu
    else:
        W = -mu / 2 * (jm * np.log(1 - trc / jm) + 2 * np.log(Jbar))
        mup = mu / (1 - trc / jm)
    P = mup * (F - F33 ** 2 * Finv_T)
    if dyn:
        phi = alpha * c / Jbar
        W += 0.5 * (phi * np.log(phi) + (1 - phi) * np.log(1 - phi) - np.log(alpha * cbar)) * Jbar
    if kin == "plane-strain":
        W += p * (J - Jbar)
        P += p * J * Finv_T
    assert abs(h.energy() - W) < 1e-12 * max(1, abs(W))
    assert abs(h.stress() - P[1, 1]) < 1e-12 * max(1, abs(P[1, 1]))
    assert np.allclose(h.vertex_fields()["trc"], trc, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("v", VARIANTS[:3], ids=variant_id)
def test_dirichlet_rows_hold_x_minus_g(v):
    rng = np.random.default_rng(3)
    h = build(v)
    x = perturbed(h, rng)
    top = 0.07
    h.set_old(dt=0.01, top=top)
    R = h.residual(bcs=True)
    bot_x, bot_y, top_x, top_y = (bc.dof_indices()[0] for bc in h.bcs)
    assert np.allclose(R[bot_x], x[bot_x], rtol=0, atol=1e-15)
    assert np.allclose(R[bot_y], x[bot_y], rtol=0, atol=1e-15)
    assert np.allclose(R[top_x], x[top_x], rtol=0, atol=1e-15)
    assert np.allclose(R[top_y], x[top_y] - top, rtol=0, atol=1e-15)
