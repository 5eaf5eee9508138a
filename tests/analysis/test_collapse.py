"""The Houdayer-Hartmann collapse quality and its minimization."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.analysis.collapse import (fit_collapse, houdayer_hartmann, log_curve,
                                        product_grid, scaled)
from lmpfiber.errors import ParameterError

SIZES = (16, 32, 64, 128)


def _family(a=0.7, omega=-0.5, noise=0.0, seed=0):
    """log-log curves y = W^omega F(x W^a), F a smooth crossover, with relative noise."""
    rng = np.random.default_rng(seed)
    x = np.geomspace(1e-4, 1, 40)
    out = {}
    for W in SIZES:
        u = x * W ** a
        y = W ** omega * u * (1 + u ** 2) ** -0.1 * np.exp(noise * rng.standard_normal(x.size))
        out[W] = log_curve(x, y, np.full(x.size, max(noise, 1e-9)) * y)
    return out


def _curves(family, a, omega):
    return [scaled(lx + a * np.log(W), ly - omega * np.log(W), d) for W, (lx, ly, d) in
            family.items()]


def test_quality_is_zero_for_a_perfect_collapse_and_one_within_the_errors():
    # noise-free: only the straight-line interpolation between points (errors floor 1e-3)
    assert houdayer_hartmann(_curves(_family(), 0.7, -0.5)) < 0.2
    assert houdayer_hartmann(_curves(_family(), 0.72, -0.5)) > 10
    noisy = _family(noise=0.05)
    assert 0.6 < houdayer_hartmann(_curves(noisy, 0.7, -0.5)) < 1.6
    assert houdayer_hartmann(_curves(noisy, 0.5, -0.5)) > 10
    with pytest.raises(ParameterError, match="curves"):
        houdayer_hartmann(_curves(noisy, 0.7, -0.5)[:1])


def test_fit_collapse_recovers_the_exponents():
    family = _family(noise=0.02, seed=4)

    def objective(t):
        return houdayer_hartmann(_curves(family, *t))

    grid = product_grid(np.linspace(0.3, 1.5, 5), np.linspace(-1.5, 0.0, 4))
    best, quality = fit_collapse(objective, grid, [(0.05, 3.0), (-5.0, 5.0)])
    assert best == pytest.approx([0.7, -0.5], abs=0.01)
    assert quality < 2
    assert len(grid) == 20


def test_log_curve_drops_non_positive_points_and_floors_errors():
    lx, ly, d = log_curve(np.array([1.0, 2.0, -1.0]), np.array([1.0, 0.0, 1.0]),
                          np.array([np.nan, 0.1, 0.1]))
    assert lx.tolist() == [0.0] and ly.tolist() == [0.0] and d.tolist() == [1e-3]
