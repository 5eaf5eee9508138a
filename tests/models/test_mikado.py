"""Mikado networks: crossing search, straight fibers, chain merging, connectivity, dilution,
short-segment merging."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import ParameterError
from lmpfiber.models import MODELS, dilute, generate, merge_collinear, mikado
from lmpfiber.models.mikado import crossings
from lmpfiber.physics.bending import bending_triplets
from lmpfiber.physics.conventions import force_floor
from lmpfiber.protocol.quasistatic import strain_grid, sweep


def degree_two_fibers(net) -> np.ndarray:
    """Fiber ids (M, 2) of the two bonds at each degree-2 node."""
    nodes = np.flatnonzero(net.degree() == 2)
    ends = net.bonds.ravel()
    at = np.isin(ends, nodes)
    order = np.argsort(ends[at], kind="stable")
    return np.repeat(net.fibers, 2)[at][order].reshape(-1, 2)


def chain_nodes(net) -> int:
    """Number of degree-2 nodes with both bonds on one fiber (inside it: fibers are straight)."""
    fib = degree_two_fibers(net)
    return int((fib[:, 0] == fib[:, 1]).sum())


def test_registered():
    assert MODELS["mikado"].generator is mikado
    assert generate("mikado", W=12, seed=3) == mikado(W=12, seed=3)


def test_crossings_match_brute_force():
    rng = np.random.default_rng(5)
    W, L, n = 12.0, 4.0, 70
    centers = rng.random((n, 2)) * W
    theta = rng.random(n) * np.pi
    units = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    pairs, arcs, points = crossings(centers, units, L, W)
    brute = set()
    for i in range(n):
        for j in range(i + 1, n):
            d = centers[j] - centers[i]
            d -= W * np.round(d / W)
            a = np.column_stack([units[i], -units[j]])
            s, t = np.linalg.solve(a, d)
            if abs(s) <= L / 2 and abs(t) <= L / 2:
                brute.add((i, j))
    assert set(map(tuple, pairs.tolist())) == brute
    # the crossing point lies on both fibers (periodically)
    for (i, j), (s, t), p in zip(pairs, arcs, points):
        for c, u, a in ((centers[i], units[i], s), (centers[j], units[j], t)):
            d = c + a * u - p
            np.testing.assert_allclose(d - W * np.round(d / W), 0.0, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_network_geometry(seed):
    net = mikado(W=20, seed=seed)
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=1e-12)
    deg = net.degree()
    assert deg.min() >= 2 and deg.max() <= 4
    assert (net.fibers >= 0).all()
    vec = net.bond_vectors()
    unit = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    for f in np.unique(net.fibers):
        u = unit[net.fibers == f]
        # all segments of a fiber are parallel: straight fibers
        np.testing.assert_allclose(np.abs(u @ u[0]), 1.0, atol=1e-9)
    # a fiber is longer than the sum of its segments (the ends beyond the crosslinks are cut)
    L = 7.0 / np.sqrt(np.pi)
    assert np.bincount(net.fibers, weights=net.rest_lengths).max() <= L + 1e-12
    net.angles()  # every fiber passes each node at most once


def test_connectivity_at_density_7():
    zs, zx = [], []
    for seed in range(3):
        net = mikado(W=50, seed=seed)
        assert chain_nodes(net) == 0  # merged: bonds run between consecutive crosslinks
        # every remaining degree-2 node is the last crosslink of both its fibers (a kink)
        fib = degree_two_fibers(net)
        assert (fib[:, 0] != fib[:, 1]).all() and 0.18 < len(fib) / net.n_nodes < 0.26
        zs.append(net.z)
        zx.append(net.z_crosslinks)
    # the paper's z ~ 3.4 counts crosslinks (kinks contracted); 2 Nb / N over all nodes is lower
    assert 3.08 < np.mean(zs) < 3.18
    assert 3.3 < np.mean(zx) < 3.5


def test_merging_conserves_fiber_length():
    # dilution without merging leaves nodes inside straight fibers; merging removes exactly them
    full = mikado(W=30, seed=0)
    cut = dilute(full, z=2.9, rng=np.random.default_rng(0))
    merged = merge_collinear(cut)
    n_chain = chain_nodes(cut)
    assert n_chain > 10 and chain_nodes(merged) == 0
    assert (merged.n_nodes, merged.n_bonds) == (cut.n_nodes - n_chain, cut.n_bonds - n_chain)
    np.testing.assert_allclose(np.bincount(merged.fibers, weights=merged.rest_lengths),
                               np.bincount(cut.fibers, weights=cut.rest_lengths), rtol=1e-13)
    np.testing.assert_allclose(merged.bond_lengths(), merged.rest_lengths, rtol=1e-12)
    assert merged.degree().min() >= 2


@pytest.mark.parametrize("kwargs", [{"W": 30, "seed": 0, "z": 3.3},
                                    {"W": 30, "seed": 1, "z": 3.0},
                                    {"W": 20, "seed": 2, "z": 3.3, "density": 10.5}])
def test_dilution_lands_on_crosslink_target(kwargs):
    net = mikado(**kwargs)
    n_crosslinks = int((net.degree() >= 3).sum())
    assert abs(net.z_crosslinks - kwargs["z"]) <= 2 / n_crosslinks
    assert chain_nodes(net) == 0 and merge_collinear(net) is net
    assert net.degree().min() >= 2
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=1e-12)
    # bending runs along straight fibers from crosslink to crosslink
    triplets, _ = bending_triplets(net)
    assert len(triplets) and (net.degree()[triplets[:, 1]] >= 3).all()


def test_z_above_the_pruned_network_is_refused():
    with pytest.raises(ParameterError, match=r"over crosslinks must be in \(2, 3\.[45]") as err:
        mikado(W=20, seed=1, z=3.6)
    assert err.value.name == "z"


def test_default_length_gives_one_crosslink_per_unit_area():
    W, rho = 50.0, 7.0
    L = rho / np.sqrt(np.pi)
    rng = np.random.default_rng(0)
    n = int(round(rho * W * W / L ** 2))
    centers = rng.random((n, 2)) * W
    theta = rng.random(n) * np.pi
    pairs, _, _ = crossings(centers, np.stack([np.cos(theta), np.sin(theta)], 1), L, W)
    assert len(pairs) / W ** 2 == pytest.approx(1.0, abs=0.05)


def test_large_network_reaches_the_target_z():
    """(Its generation time is measured by benchmarks/generation_time.py.)"""
    net = mikado(W=100, seed=0, z=3.3)
    assert abs(net.z_crosslinks - 3.3) <= 2 / (net.degree() >= 3).sum()


def test_dilution_and_reproducibility():
    a = mikado(W=20, seed=4, z=2.9)
    assert abs(a.z_crosslinks - 2.9) <= 2 / (a.degree() >= 3).sum()
    assert a.degree().min() >= 2
    assert a == mikado(W=20, seed=4, z=2.9)
    assert a != mikado(W=20, seed=5, z=2.9)
    assert mikado(W=20, seed=4, min_segment=0.01) == mikado(W=20, seed=4, min_segment=0.01)


def test_length_and_density_options():
    net = mikado(W=20, seed=0, density=10.0, length=3.0)
    assert net.z > mikado(W=20, seed=0).z  # denser: closer to 4
    assert net.rest_lengths.max() <= 3.0


def test_min_segment_merges_short_bonds():
    full = mikado(W=30, seed=2)
    merged = mikado(W=30, seed=2, min_segment=0.05)
    assert full.rest_lengths.min() < 0.05
    assert merged.rest_lengths.min() >= 0.05
    assert merged.n_nodes < full.n_nodes
    np.testing.assert_allclose(merged.bond_lengths(), merged.rest_lengths, rtol=1e-12)
    assert merged.degree().min() >= 2
    merged.angles()
    assert merge_collinear(merged) is merged
    # merged clusters kink the fibers through them: no longer straight, bending is refused
    with pytest.raises(ParameterError) as err:
        bending_triplets(merged)
    assert err.value.name == "kappa"
    diluted = mikado(W=30, seed=2, min_segment=0.05, z=3.0)
    assert abs(diluted.z_crosslinks - 3.0) <= 2 / (diluted.degree() >= 3).sum()
    assert diluted.rest_lengths.min() >= 0.05


def test_force_floor_of_short_bonds():
    """0.3 eps L sqrt(sum (mu/l0)^2): above ftol 1e-12 for W = 30 (l0_min 4.5e-4, where FIRE
    stalls, benchmarks/results/short_bonds.md), below it with min_segment = 0.05. An explicit
    ftol below the floor warns; the default tolerance follows the floor."""
    short = mikado(W=30, seed=0, z=3.3)
    assert force_floor(short) == pytest.approx(
        0.3 * np.finfo(float).eps * 30 * np.sqrt(np.sum(short.rest_lengths ** -2.0)), rel=1e-12,
        abs=0)
    merged = mikado(W=30, seed=0, z=3.3, min_segment=0.05)
    assert force_floor(short) > 5e-12 > 1e-12 > 3 * force_floor(merged)
    with pytest.warns(RuntimeWarning, match=r"^ftol = 1e-12 is below the force round-off floor"):
        LammpsShear(short, minimizer=Minimizer(ftol=1e-12)).close()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for net, ftol in ((merged, 1e-12), (short, 4 * force_floor(short))):
            sim = LammpsShear(net)
            assert sim.ftol == pytest.approx(ftol, rel=1e-12, abs=0)
            sim.close()


@pytest.mark.parametrize("kwargs, name", [
    ({"W": 6}, "W"),                      # default L = 3.95 > W/2
    ({"W": 0}, "W"),
    ({"W": 20, "length": 10.0}, "length"),
    ({"W": 20, "length": -1.0}, "length"),
    ({"W": 20, "density": 0.0}, "density"),
    ({"W": 20, "density": 1e-4, "length": 1.0}, "density"),
    ({"W": 20, "min_segment": 0.0}, "min_segment"),
    ({"W": 20, "z": 3.9}, "z"),
])
def test_bad_parameters(kwargs, name):
    with pytest.raises(ParameterError) as err:
        mikado(seed=0, **kwargs)
    assert err.value.name == name


@pytest.mark.parametrize("kwargs", [{"W": 10, "seed": 1}, {"W": 14, "seed": 1, "z": 3.3}])
def test_lammps_matches_reference(kwargs):
    """From a common rigid state (LAMMPS sweep to gamma = 0.6), both engines shear on; the
    diluted instance (z = 3.3 over crosslinks) has bonds merged through chain nodes."""
    net = mikado(**kwargs)
    with LammpsShear(net) as sim:
        sweep(sim, strain_grid(0.6, 0.1))
        start = net.with_positions(sim.positions(), sim.box)
    grid = strain_grid(0.04, 0.02)
    with LammpsShear(start) as sim:
        lmp = sweep(sim, grid)
    ref = sweep(ReferenceShear(start), grid)
    assert lmp["converged"].all() and ref["converged"].all()
    assert (ref["sigma_xy"] > 1e-3).all()
    np.testing.assert_allclose(lmp["sigma_xy"], ref["sigma_xy"], rtol=1e-6)


def test_cli_generate_model_options(tmp_path, capsys):
    from lmpfiber.cli import main
    from lmpfiber.io import read_data
    data = tmp_path / "m.data"
    assert main(["generate", "mikado", "--W", "20", "--seed", "2", "--density", "9",
                 "--min-segment", "0.01", "-o", str(data)]) == 0
    assert read_data(data) == mikado(W=20, seed=2, density=9.0, min_segment=0.01)
    assert "density=9.0" in data.read_text().splitlines()[0]
    assert main(["generate", "triangular", "--W", "8", "--seed", "1", "--density", "7",
                 "-o", str(data)]) == 2
    assert "--density: is an option of mikado, not of triangular" in capsys.readouterr().err
