"""Nonaffine displacement fields between frames (Fig. A5)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from lmpfiber.analysis.nonaffine_field import (CAP, draw_nonaffine, nonaffine_field,
                                               nonaffine_figure)
from lmpfiber.analysis.trajectory import FrameState
from lmpfiber.errors import ParameterError
from lmpfiber.observables.nonaffinity import differential_nonaffinity
from networks import deformed, random_network

PNG = b"\x89PNG\r\n\x1a\n"


def frame(net, positions, box, gamma, index=0) -> FrameState:
    return FrameState(net, positions, box, gamma, np.zeros(net.n_bonds), index)


def test_affine_shear_has_no_nonaffine_field():
    net = random_network(2)
    x, box = deformed(net.positions, net.box, 0, 1, 0.02)
    field = nonaffine_field(frame(net, net.positions, net.box, 0.1),
                            frame(net, box.wrap(x), box, 0.12, 1))
    np.testing.assert_allclose(field.displacements, 0.0, atol=1e-12)
    assert field.dgamma == pytest.approx(0.02) and field.dGamma == pytest.approx(0, abs=1e-18)


def test_field_is_the_step_and_its_dgamma():
    net = random_network(2)
    rng = np.random.default_rng(1)
    kick = 0.01 * rng.standard_normal(net.positions.shape)
    kick -= kick.mean(axis=0)
    x, box = deformed(net.positions, net.box, 0, 1, 1e-3)
    field = nonaffine_field(frame(net, net.positions, net.box, 0.0),
                            frame(net, x + kick, box, 1e-3, 1))
    np.testing.assert_allclose(field.displacements, kick, atol=1e-12)
    assert field.dGamma == pytest.approx(
        differential_nonaffinity(kick, 1e-3, net.rest_lengths.mean()), rel=1e-12)
    with pytest.raises(ParameterError, match="same strain"):
        nonaffine_field(field.end, field.end)


def test_arrows_are_drawn_with_their_images_clipped_to_the_cell(tmp_path):
    net = random_network(2)
    x, box = deformed(net.positions, net.box, 0, 1, 1e-3)
    field = nonaffine_field(frame(net, net.positions, net.box, 0.0),
                            frame(net, x + 0.01, box, 1e-3, 1))
    fig, ax = plt.subplots()
    assert draw_nonaffine(ax, field, scale=2.0) == (2.0, 0)
    (quiver,) = [c for c in ax.collections if hasattr(c, "U")]
    assert len(quiver.U) == 9 * net.n_nodes
    assert quiver.get_clip_path() is not None
    plt.close(fig)
    nonaffine_figure([field, field], tmp_path / "a5.png", labels=["a", "b"], dpi=60)
    assert (tmp_path / "a5.png").read_bytes()[:8] == PNG
    with pytest.raises(ParameterError) as err:
        nonaffine_figure([field], tmp_path / "x.png", labels=["a", "b"])
    assert err.value.name == "labels"


def test_3d_field_as_projection(tmp_path):
    net = random_network(3)
    x, box = deformed(net.positions, net.box, 0, 2, 1e-3)
    field = nonaffine_field(frame(net, net.positions, net.box, 0.0),
                            frame(net, x + 0.01 * np.sin(net.positions), box, 1e-3, 1))
    with pytest.raises(ParameterError) as err:
        nonaffine_figure([field], tmp_path / "x.png")
    assert err.value.name == "plane"
    nonaffine_figure([field], tmp_path / "p.png", plane=(0, 2), slab=(0.0, 2.0), dpi=60)
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG


def test_default_scale_and_capped_arrows():
    """The 95th percentile arrow is drawn 0.8 l long; an outlier is capped at CAP l."""
    net = random_network(2)
    n = net.n_nodes
    kick = np.zeros((n, 2))
    kick[:, 0] = 0.01
    kick[0, 0] += 1.5  # one node moving far (below half the box): an outlier
    field = nonaffine_field(frame(net, net.positions, net.box, 0.0),
                            frame(net, net.positions + kick, net.box, 1e-3, 1))
    fig, ax = plt.subplots()
    scale, capped = draw_nonaffine(ax, field)
    (quiver,) = [c for c in ax.collections if hasattr(c, "U")]
    plt.close(fig)
    l0 = net.rest_lengths.mean()
    u = np.linalg.norm(field.displacements, axis=1)
    assert scale == pytest.approx(0.8 * l0 / np.percentile(u, 95))
    assert capped == 1
    drawn = np.hypot(quiver.U, quiver.V)[:n]
    assert drawn[0] == pytest.approx(CAP * l0) and drawn[1:].max() < CAP * l0
