"""Force-chain pictures (Fig. 3a): bond classes by force, drawn through the periodic box."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from lmpfiber.analysis.force_chains import draw_force_chains, force_chain_figure, force_classes
from lmpfiber.analysis.trajectory import FrameState
from lmpfiber.errors import ParameterError
from lmpfiber.observables import bond_tensions, participation
from networks import random_network

PNG = b"\x89PNG\r\n\x1a\n"


def state_of(net) -> FrameState:
    return FrameState(net, net.positions, net.box, 0.0, bond_tensions(net, net.positions,
                                                                        net.box), 0)


def test_force_classes_follow_the_participation_rule():
    f = np.array([1.0, -2.0, 1e-5, -1e-5, 0.0, 3.0])
    classes = force_classes(f)
    assert classes["tension"].tolist() == [True, False, False, False, False, True]
    assert classes["compression"].tolist() == [False, True, False, False, False, False]
    assert classes["zero"].tolist() == [False, False, True, True, True, False]
    assert 1 - classes["zero"].mean() == participation(f)
    assert force_classes(np.zeros(3))["zero"].all()


def test_drawn_pieces_per_class():
    net = random_network(2)
    state = state_of(net)
    classes = force_classes(state.tensions)
    assert classes["tension"].any() and classes["compression"].any()
    fig, ax = plt.subplots()
    drawn = draw_force_chains(ax, state)
    plt.close(fig)
    for name, lines in drawn.items():
        assert len(lines.get_segments()) >= classes[name].sum()  # a bond is 1..3 pieces
    widths = drawn["tension"].get_linewidths()
    assert min(widths) >= 0.4 and max(widths) == pytest.approx(3.0)


def test_force_chain_figure_2d_and_3d(tmp_path):
    force_chain_figure(state_of(random_network(2)), tmp_path / "a.png", dpi=60)
    assert (tmp_path / "a.png").read_bytes()[:8] == PNG
    state = state_of(random_network(3))
    with pytest.raises(ParameterError) as err:
        force_chain_figure(state, tmp_path / "b.png")
    assert err.value.name == "plane"
    force_chain_figure(state, tmp_path / "b.png", plane=(0, 2), slab=(0.0, 2.0), dpi=60)
    assert (tmp_path / "b.png").read_bytes()[:8] == PNG


def test_slab_keeps_the_pieces_inside_it():
    state = state_of(random_network(3))
    fig, ax = plt.subplots()
    whole = draw_force_chains(ax, state, plane=(0, 2))
    ax.clear()
    part = draw_force_chains(ax, state, plane=(0, 2), slab=(1.0, 2.0))
    plt.close(fig)
    n = [sum(len(c.get_segments()) for c in d.values()) for d in (whole, part)]
    assert 0 < n[1] < n[0]
