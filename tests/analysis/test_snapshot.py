"""Network pictures: bonds split through the periodic box, PNG snapshots, CLI draw."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.analysis.snapshot import bond_length_distribution, periodic_segments, snapshot
from lmpfiber.cli import main
from lmpfiber.errors import ParameterError
from lmpfiber.io import read_data
from lmpfiber.models import mikado, triangular, voronoi
from lmpfiber.physics.network import Box, Network

PNG = b"\x89PNG\r\n\x1a\n"


def check_pieces(net: Network, box: Box) -> None:
    """Pieces lie in the primary cell, and the pieces of a bond add up to its vector."""
    segments, bond = periodic_segments(net, box=box)
    frac = np.linalg.solve(box.matrix, (segments.reshape(-1, box.dim) - box.origin).T).T
    assert frac.min() > -1e-12 and frac.max() < 1 + 1e-12
    total = np.zeros((net.n_bonds, box.dim))
    np.add.at(total, bond, segments[:, 1] - segments[:, 0])
    np.testing.assert_allclose(total, net.bond_vectors(box=box), atol=1e-12)
    assert np.bincount(bond, minlength=net.n_bonds).max() <= box.dim + 1


def test_bond_across_the_corner_is_split_in_three():
    box = Box((10.0, 10.0))
    net = Network([[9.5, 9.8], [0.5, 0.6]], box, [[0, 1]], [np.hypot(1.0, 0.8)])
    segments, bond = periodic_segments(net)
    assert len(segments) == 3 and (bond == 0).all()
    check_pieces(net, box)


@pytest.mark.parametrize("tilt", [0.0, 3.0, -4.9])
def test_pieces_in_tilted_2d_box(tilt):
    net = voronoi(W=10, seed=0)
    check_pieces(net, net.box.with_shear_tilt(tilt))


def test_pieces_in_3d_box():
    rng = np.random.default_rng(0)
    box = Box((6.0, 5.0, 4.0), (0.5, 1.5, -0.5), (1.0, -2.0, 0.0))
    pos = rng.random((50, 3)) * 4
    bonds = np.array([(i, j) for i in range(50) for j in range(i)])
    vec = box.minimum_image(pos[bonds[:, 1]] - pos[bonds[:, 0]])
    short = np.linalg.norm(vec, axis=1) < 1.8
    net = Network(pos, box, bonds[short], np.linalg.norm(vec[short], axis=1))
    check_pieces(net, box)


def test_snapshot_png(tmp_path, saved_figures):
    net = triangular(W=8, seed=0, z=3.5)
    out = tmp_path / "tri.png"
    values, widths = net.bond_lengths() - 1.0, np.linspace(0.5, 2, net.n_bonds)
    snapshot(net, out, values=values, widths=widths, label="tension", cmap="coolwarm")
    assert out.read_bytes()[:8] == PNG
    (fig,) = saved_figures
    ax, bar = fig.axes
    outline, lines = ax.collections
    segments, bond = periodic_segments(net)
    np.testing.assert_allclose(np.array(lines.get_segments()), segments, atol=1e-12)
    np.testing.assert_array_equal(lines.get_array(), values[bond])  # each piece its bond's
    np.testing.assert_array_equal(lines.get_linewidths(), widths[bond])
    assert lines.get_cmap().name == "coolwarm"
    assert bar.get_ylabel() == "tension" and ax.get_title() == repr(net)
    assert len(outline.get_segments()) == 4  # the cell, dashed
    np.testing.assert_allclose(np.unique(np.array(outline.get_segments()).reshape(-1, 2),
                                         axis=0),
                               [[0, 0], [0, net.box.lengths[1]], [net.box.lengths[0], 0],
                                list(net.box.lengths)], atol=1e-12)
    with pytest.raises(ParameterError) as err:
        snapshot(net, tmp_path / "bad.png", values=np.ones(3))
    assert err.value.name == "values"


def test_bond_length_distribution_png(tmp_path, saved_figures):
    out = tmp_path / "lengths.png"
    networks = {"Mikado": mikado(W=20, seed=0), "Voronoi": [voronoi(W=20, seed=s) for s in (0, 1)]}
    bond_length_distribution(networks, out, bins=30)
    assert out.read_bytes()[:8] == PNG
    (fig,) = saved_figures
    (ax,) = fig.axes
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "probability density"
    assert ax.get_xlabel() == r"$\ell_0 / \langle \ell_0 \rangle$"
    pooled = {"Mikado": networks["Mikado"].rest_lengths,
              "Voronoi": np.concatenate([n.rest_lengths for n in networks["Voronoi"]])}
    for line, (name, l0) in zip(ax.lines, pooled.items()):
        assert line.get_label() == rf"{name} ($\langle \ell_0 \rangle$ = {l0.mean():.3g})"
        x, density = line.get_xdata(), line.get_ydata()
        assert (density > 0).all() and len(x) <= 30 and (np.diff(x) > 0).all()
        # bin centres of 30 equal bins over [min, max] of l0 / <l0>, density normalized to 1
        lo, hi = l0.min() / l0.mean(), l0.max() / l0.mean()
        width = (hi - lo) / 30
        np.testing.assert_allclose((x - lo) / width % 1, 0.5, atol=1e-9)
        counts = np.round(density * width * len(l0)).astype(int)
        np.testing.assert_allclose(density * width * len(l0), counts, atol=1e-6)
        assert counts.sum() == len(l0)
        assert (x > 2).any()  # the long tail of both models


@pytest.mark.parametrize("model, extra, color", [("voronoi", [], "l0"),
                                                 ("mikado", ["--z", "3.0"], "fiber"),
                                                 ("packing", ["--dim", "3"], "none")])
def test_cli_draw(tmp_path, model, extra, color, saved_figures):
    data, png = tmp_path / "net.data", tmp_path / "net.png"
    W = "4" if model == "packing" else "12"
    assert main(["generate", model, "--W", W, "--seed", "1", *extra, "-o", str(data)]) == 0
    assert main(["draw", str(data), "--color-by", color, "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == PNG
    net = read_data(data)
    (fig,) = saved_figures
    ax = fig.axes[0]
    lines = ax.collections[-1]
    assert ax.get_title() == "net.data"
    _, bond = periodic_segments(net)
    if color == "none":
        assert lines.get_array() is None and len(fig.axes) == 1  # no colour bar
    else:
        expected = net.fibers if color == "fiber" else net.rest_lengths
        np.testing.assert_array_equal(lines.get_array(), expected[bond])
        assert lines.get_cmap().name == ("tab20" if color == "fiber" else "viridis")
        assert fig.axes[1].get_ylabel() == color
    assert len(lines.get_linewidths()) in (1, len(bond))
    assert (ax.name == "3d") == (net.dim == 3)


def test_cli_draw_missing_file(tmp_path, capsys):
    assert main(["draw", str(tmp_path / "none.data"), "-o", str(tmp_path / "x.png")]) == 2
    assert "lmpfiber draw: error" in capsys.readouterr().err
