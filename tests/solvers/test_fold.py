"""The fold of the floppy branch: constraints, continuation, the fold system, the response."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber import Network
from lmpfiber.errors import ConvergenceError
from lmpfiber.models import triangular
from lmpfiber.physics.energy import energy, stress
from lmpfiber.solvers import polish_bonds
from lmpfiber.solvers.constraints import BondConstraints, MinimumNorm, affine
from lmpfiber.solvers.critical_state import find_fold
from lmpfiber.solvers.fold import FoldSystem, continue_branch, project

from networks import zigzag_chain


@pytest.fixture(scope="module")
def net() -> Network:
    return triangular(W=8, z=3.3, seed=2)


def perturbed(net: Network, gamma: float, seed: int = 0) -> np.ndarray:
    x = affine(net.positions.ravel(), gamma, net.dim)
    return x + 1e-3 * np.random.default_rng(seed).standard_normal(x.size)


def test_rigidity_matrix_and_derivatives_match_finite_differences(net):
    c, g, h = BondConstraints(net), 0.1, 1e-5
    x = perturbed(net, g)
    u = np.random.default_rng(1).standard_normal(x.size)
    r, length = c.geometry(x, g)
    R, a = c.rigidity(r, length)
    np.testing.assert_allclose((c.residual(x + h * u, g) - c.residual(x - h * u, g)) / (2 * h),
                               R @ u, atol=1e-8)
    shear = (c.residual(affine(x, h, 2), g + h) - c.residual(affine(x, -h, 2), g - h)) / (2 * h)
    np.testing.assert_allclose(shear, a, atol=1e-8)
    gram = c.gram_pattern.matrix(c.gram(r, length)).toarray()
    np.testing.assert_allclose(gram, np.triu((R @ R.T).toarray()), atol=1e-15)
    uu, ug, gg = c.second_derivatives(r, length)
    du = u.reshape(-1, 2)[net.bonds[:, 1]] - u.reshape(-1, 2)[net.bonds[:, 0]]

    def lengths(eps, t):
        return c.geometry(affine(x + t * u, eps, 2), g + eps)[1]

    k = 1e-4
    mixed = (lengths(k, k) - lengths(k, -k) - lengths(-k, k) + lengths(-k, -k)) / (4 * k * k)
    np.testing.assert_allclose(mixed, np.einsum("ba,ba->b", ug, du), atol=1e-6)
    curve = (lengths(0, k) - 2 * lengths(0, 0) + lengths(0, -k)) / k ** 2
    np.testing.assert_allclose(curve, np.einsum("ba,bac,bc->b", du, uu, du), atol=1e-5)
    bend = (lengths(k, 0) - 2 * lengths(0, 0) + lengths(-k, 0)) / k ** 2
    np.testing.assert_allclose(bend, gg, atol=1e-5)


def test_minimum_norm_solution_is_the_pseudo_inverse_one(net):
    c = BondConstraints(net)
    x = perturbed(net, 0.2)
    r, length = c.geometry(x, 0.2)
    solver = MinimumNorm(c)
    solver.at(r, length)
    R = solver.R.toarray()
    b = R @ np.random.default_rng(2).standard_normal(x.size)  # consistent
    np.testing.assert_allclose(solver.solve(b), np.linalg.pinv(R) @ b, atol=1e-9)


def test_fold_system_is_the_jacobian_of_the_fold_equations(net):
    c, g = BondConstraints(net), 0.1
    x = perturbed(net, g)
    s = np.random.default_rng(3).standard_normal(net.n_bonds)
    system, n = FoldSystem(c), c.size

    def equations(z):
        """The fold equations in the displacement u before the affine shear: dl/du is
        S^T (dl/dx), S = 1 + dgamma e_x e_y^T."""
        xx = affine(x + z[:n], z[n], 2)
        rr, ll = c.geometry(xx, g + z[n])
        R, a = c.rigidity(rr, ll)
        force = (R.T @ (s + z[n + 1:])).reshape(-1, 2)
        force[:, 1] += z[n] * force[:, 0]
        return np.concatenate([force.ravel(), [a @ (s + z[n + 1:])], ll - c.rest])

    values, _, _ = system.values(*c.geometry(x, g), s, 0.0, 0.0, 0.0)
    m = system.factor.pattern.matrix(values).toarray()
    m = m + np.triu(m, 1).T
    h, jac = 1e-6, np.empty_like(m)
    for k in range(system.n):
        e = np.zeros(system.n)
        e[k] = h
        jac[:, k] = (equations(e) - equations(-e)) / (2 * h)
    np.testing.assert_allclose(m, jac, atol=1e-7)


def test_zigzag_chain_folds_where_it_is_pulled_straight():
    net = zigzag_chain()
    gc = 0.6
    kc = gc ** 2 / (net.box.lengths[0] * (1 + gc ** 2) ** 1.5)
    for d in (1, -1):
        fold = find_fold(net, net.positions, 0.0, d)
        assert fold.gamma == pytest.approx(d * gc, abs=1e-9)
        assert fold.modulus == pytest.approx(kc, rel=1e-8)
        assert fold.stable and fold.residual < 1e-9
        # a straight chain carries one uniform tension
        np.testing.assert_allclose(fold.tensions, fold.tensions.mean(), rtol=1e-6)


def test_fold_is_floppy_with_a_self_stress_and_rigid_just_above(net):
    fold = find_fold(net, net.positions, 0.0, 1)
    c = BondConstraints(net)
    box = c.box(fold.gamma)
    assert energy(fold.x, box, net.bonds, net.rest_lengths) < 1e-17
    r, length = c.geometry(fold.x.ravel(), fold.gamma)
    R, a = c.rigidity(r, length)
    assert np.abs(R.T @ fold.tensions).max() < 1e-8 * np.abs(fold.tensions).max()
    assert fold.tensions @ a > 0 and fold.stable
    for excess, rigid in ((1e-5, True), (-1e-5, False)):
        start = affine(fold.x.ravel(), excess, 2).reshape(-1, 2)
        x, *_ = polish_bonds(net, start, c.box(fold.gamma + excess), ftol=1e-13, maxiter=500)
        sigma = stress(x, c.box(fold.gamma + excess), net.bonds, net.rest_lengths)[3]
        if rigid:  # sigma = K_c excess, to first order
            assert sigma == pytest.approx(fold.modulus * excess, rel=1e-3)
        else:
            assert abs(sigma) < 1e-12


def test_continuation_refuses_a_stressed_start_and_projects_a_near_floppy_one(net):
    c = BondConstraints(net)
    with pytest.raises(ConvergenceError, match="not a floppy state"):
        continue_branch(c, net.positions.ravel() * 1.001, 0.0, 1)
    near = net.positions.ravel() + 1e-7 * np.random.default_rng(4).standard_normal(c.size)
    x, ok, _ = project(c, MinimumNorm(c), near, 0.0, 1e-12, 10)
    assert ok and np.abs(c.residual(x, 0.0)).max() <= 1e-12


@pytest.mark.parametrize("escapes", [0, 2])
def test_a_fold_called_unstable_is_passed_at_most_escapes_times(monkeypatch, escapes):
    """A fold that is not prestress stable is sheared by ``excess`` and relaxed, and the
    branch followed on, at most ``escapes`` times; the zigzag chain has one fold only (pulled
    straight), so every pass ends on it again and the result is that fold, still reported
    unstable, with the factorizations of every pass counted."""
    from lmpfiber.solvers import critical_state
    from lmpfiber.solvers.fold import FoldSettings

    net, real = zigzag_chain(), critical_state.critical_response
    polished = []

    def unstable(*args, **kwargs):
        tensions, modulus, _, imbalance = real(*args, **kwargs)
        return tensions, modulus, False, imbalance

    def polish(*args, **kwargs):
        polished.append(args[2])
        return polish_bonds(*args, **kwargs)

    stable = find_fold(net, net.positions, 0.0, 1)
    monkeypatch.setattr(critical_state, "critical_response", unstable)
    monkeypatch.setattr(critical_state, "polish_bonds", polish)
    fold = find_fold(net, net.positions, 0.0, 1, settings=FoldSettings(escapes=escapes))
    assert not fold.stable
    assert fold.gamma == pytest.approx(stable.gamma, abs=1e-9)
    assert fold.modulus == pytest.approx(stable.modulus, rel=1e-6)
    assert 0 < len(polished) <= escapes if escapes else not polished
    assert (fold.factorizations > stable.factorizations) == bool(polished)
    for box in polished:  # sheared by excess = 1e-6 beyond the fold (tilt modulo Lx)
        shift = (box.tilts[0] - stable.gamma * net.box.lengths[1]) % net.box.lengths[0]
        assert shift == pytest.approx(1e-6 * net.box.lengths[1], rel=1e-3)
