"""Jammed-packing-derived networks: contacts, rattlers, moduli, jamming, 3D shear in LAMMPS."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from lmpfiber.errors import ConvergenceError, ParameterError
from lmpfiber.models import MODELS, generate, packing, triangular
from lmpfiber.models.packing import (
    E_JAMMED,
    F_REL,
    PHI_TOL,
    RATIO,
    next_phi,
    Packer,
    JamState,
    contacts,
    jam,
    linear_moduli,
    remove_rattlers,
    small_diameter,
)

packing_module = importlib.import_module("lmpfiber.models.packing")
from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.protocol.quasistatic import strain_grid, sweep


@pytest.fixture(scope="module")
def jammed2d():
    return jam(W=20, seed=1, dim=2)


@pytest.fixture(scope="module")
def jammed3d():
    return jam(W=6, seed=1, dim=3)


def test_small_diameter_gives_phi():
    for dim, ball in ((2, np.pi / 4), (3, np.pi / 6)):
        d = small_diameter(0.8, 10, 6, 50.0, dim)
        phi = ball * (10 * d ** dim + 6 * (RATIO * d) ** dim) / 50.0
        assert phi == pytest.approx(0.8, rel=1e-14)


def test_contacts_are_periodic_overlaps():
    pos = np.array([[0.2, 5.0], [9.7, 5.0], [5.0, 5.0], [5.0, 6.01], [5.0, 3.99]])
    diam = np.array([1.0, 1.0, 1.0, 1.0, 1.0])
    pairs = contacts(pos, diam, 10.0)  # 0-1 across the boundary (0.5 < 1); 2-3, 2-4 gaps
    assert sorted(map(tuple, pairs.tolist())) == [(0, 1)]
    assert len(contacts(pos, np.full(5, 1.03), 10.0)) == 3


def test_remove_rattlers_cascades():
    # node 4 has 2 contacts (a rattler in 2D); removing it leaves node 3 with 2: also removed;
    # the triangle-of-triangles 0, 1, 2, 5 keeps >= 3 contacts each
    pairs = np.array([[0, 1], [0, 2], [1, 2], [0, 5], [1, 5], [2, 5], [3, 0], [3, 4], [4, 1],
                      [3, 2]])
    keep = remove_rattlers(pairs, 6, 2)
    np.testing.assert_array_equal(keep, [1, 1, 1, 1, 1, 1, 0, 0, 0, 0])


def test_linear_moduli_of_triangular_lattice():
    # central-force triangular lattice with k = mu / l0 = 1: G = sqrt(3)/4, B = sqrt(3)/2, affine
    b, g, b_aff, g_aff = linear_moduli(triangular(W=8, seed=0, cut=False))
    assert g == pytest.approx(np.sqrt(3) / 4, rel=1e-10) and g_aff == pytest.approx(g)
    assert b == pytest.approx(np.sqrt(3) / 2, rel=1e-10) and b_aff == pytest.approx(b)
    _, g, _, g_aff = linear_moduli(triangular(W=12, seed=1, z=3.3))
    assert g < 1e-12 * g_aff  # sub-isostatic: floppy


@pytest.mark.parametrize("which, dim, zrange, phirange", [
    ("jammed2d", 2, (3.9, 4.2), (0.82, 0.87)), ("jammed3d", 3, (5.8, 6.3), (0.62, 0.67))])
def test_jammed_network(request, which, dim, zrange, phirange):
    phi, net = request.getfixturevalue(which)
    assert phirange[0] < phi < phirange[1]
    assert zrange[0] < net.z < zrange[1]
    assert net.dim == dim and net.degree().min() >= dim + 1
    assert net.n_nodes > 0.85 * net.box.volume  # few rattlers
    assert (net.fibers == -1).all()
    np.testing.assert_allclose(net.bond_lengths(), net.rest_lengths, rtol=1e-12)
    b, g, b_aff, g_aff = linear_moduli(net)
    assert b > 1e-3 * b_aff and g > 1e-8 * g_aff  # jammed: both moduli non-zero
    # isostatic counting: at least d (N - 1) + 1 contacts for a rigid periodic packing
    assert net.n_bonds >= dim * (net.n_nodes - 1) + 1


def _path_state(phi, phi_j=0.65, slope=0.7):
    """A jammed state of a deflation path with sqrt(E/N) = slope (phi - phi_j) (no network)."""
    return JamState(phi, (slope * max(phi - phi_j, 0.0)) ** 2, 0.0, True, 0, np.zeros((1, 3)), None)


def test_next_phi_extrapolates_to_the_jamming_point():
    lo = _path_state(0.60)
    # no slope yet: bisection
    assert next_phi(lo, [_path_state(0.70)]) == pytest.approx(0.65)
    # sqrt(E/N) linear in phi: estimate 0.65, aim a tenth of the way up to the jammed end
    assert next_phi(lo, [_path_state(0.70), _path_state(0.66)]) == pytest.approx(0.651)
    # close to the estimate: at least PHI_TOL / 4 above it ...
    path = [_path_state(0.6501), _path_state(0.65002)]
    assert next_phi(lo, path) == pytest.approx(0.65 + 0.25 * PHI_TOL)
    # ... and once that is within PHI_TOL / 2 of the jammed end, certify 0.9 PHI_TOL below it
    path = [_path_state(0.65004), _path_state(0.650004)]
    assert next_phi(lo, path) == pytest.approx(0.650004 - 0.9 * PHI_TOL)
    # an estimate below the unjammed end is not used
    assert next_phi(_path_state(0.6515), [_path_state(0.70), _path_state(0.66)]) == \
        pytest.approx(0.5 * (0.6515 + 0.66))


def test_minimization_stops_once_classified():
    packer = Packer(6, 3, np.random.default_rng(0))
    try:
        loose = packer.minimize(0.50)  # dilute: stops once E/N < E_JAMMED
        assert 0 < loose.iterations and loose.energy <= E_JAMMED and loose.resolved
        assert not loose.jammed
        dense = packer.minimize(0.70)  # jammed: stops at F_REL of the contact forces
        contact_norm = 2 * np.sqrt(dense.energy * 216)
        assert dense.relaxed and packer.ftol < dense.fnorm <= F_REL * contact_norm
        assert dense.jammed
        tight = packer.minimize(0.70, dense, f_rel=0.0)  # from dense's positions, to the floor
        assert tight.relaxed and tight.fnorm <= packer.ftol and tight.jammed
        assert tight.energy == pytest.approx(dense.energy, rel=1e-6)
    finally:
        packer.close()


def test_unclassified_minimization_raises(monkeypatch):
    monkeypatch.setattr(packing_module, "_MAXITER", 5)
    with pytest.raises(ConvergenceError, match="not relaxed"):
        jam(W=6, seed=0, dim=3)


def test_packing_dilution_and_reproducibility():
    a = packing(W=8, seed=3, z=3.3)
    b = packing(W=8, seed=3, z=3.3)
    assert a == b
    assert abs(a.z - 3.3) <= 2 / a.n_nodes
    assert generate("packing", W=8, seed=4) != packing(W=8, seed=3)
    assert MODELS["packing"].generator is packing


def test_prune_after_reaches_z_on_the_diluted_contacts_then_prunes():
    """The paper's order: cut to z on the contact network, then prune; z ends above target,
    with no dangling bond, and the default order is unchanged by the option's existence."""
    later = packing(W=12, seed=3, z=3.3, prune_after=True)
    assert later.z > 3.3 + 2 / later.n_nodes
    assert np.bincount(later.bonds.ravel(), minlength=later.n_nodes).min() >= 2
    assert packing(W=12, seed=3, z=3.3, prune_after=False) == packing(W=12, seed=3, z=3.3)


@pytest.mark.parametrize("kwargs, name", [({"W": 3}, "W"), ({"W": 8.0}, "W"), ({"W": True}, "W"),
                                          ({"W": 8, "dim": 1}, "dim"),
                                          ({"W": 8, "z": 4.5}, "z")])
def test_bad_parameters(kwargs, name):
    with pytest.raises(ParameterError) as err:
        packing(seed=0, **kwargs)
    assert err.value.name == name


def test_3d_lammps_matches_reference():
    net = packing(W=4, seed=0, dim=3)
    grid = strain_grid(0.04, 0.02)
    with LammpsShear(net) as sim:
        lmp = sweep(sim, grid)
    ref = sweep(ReferenceShear(net), grid)
    assert lmp["converged"].all() and ref["converged"].all()
    assert (ref["sigma_xz"][1:] > 1e-6).all()  # rigid from the start: sigma_xz ~ G gamma
    np.testing.assert_allclose(lmp["sigma_xz"][1:], ref["sigma_xz"][1:], rtol=1e-6)
    for c in ("xx", "yy", "zz", "xy", "yz"):  # the other components agree too
        np.testing.assert_allclose(lmp[f"sigma_{c}"], ref[f"sigma_{c}"], rtol=0,
                                   atol=1e-6 * ref["sigma_xz"].abs().max())


def test_3d_diluted_lammps_matches_reference():
    net = packing(W=5, seed=0, dim=3, z=4.5)
    grid = strain_grid(0.4, 0.2)
    with LammpsShear(net) as sim:
        lmp = sweep(sim, grid)
    ref = sweep(ReferenceShear(net), grid)
    assert lmp["converged"].all() and ref["converged"].all()
    rigid = ref["sigma_xz"] > 1e-4
    assert rigid.iloc[-1]  # stiffened by gamma = 0.4 (seed 0 is floppy at 0.2)
    np.testing.assert_allclose(lmp["sigma_xz"][rigid], ref["sigma_xz"][rigid], rtol=1e-6)
    for sigma in (lmp["sigma_xz"][~rigid], ref["sigma_xz"][~rigid]):  # floppy in both
        np.testing.assert_allclose(sigma, 0.0, atol=1e-9)
