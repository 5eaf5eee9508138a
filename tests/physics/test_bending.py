"""Bending along fibers: the LAMMPS cosine series against the exact energy and the reference,
and the bending sample on both sides of the central-force gamma_c."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lmpfiber import Box, Network
from lmpfiber.engines.lammps import LammpsShear, Minimizer
from lmpfiber.engines.lammps.driver import LammpsState
from lmpfiber.engines.reference import (
    ReferenceShear,
    bending_energy,
    bending_gradient,
    deflections,
)
from lmpfiber.errors import ConvergenceError, ParameterError
from lmpfiber.io import read_data, write_data
from lmpfiber.physics.bending import (
    FIT_RANGE,
    bending_triplets,
    deflection_series,
    lammps_angle_coeffs,
    series_energy,
)
from lmpfiber.protocol import Protocol, critical_strain, run_bending_sample
from lmpfiber.protocol.quasistatic import sweep

KAPPA = 2.0  # energy x length; the triplet below has l_ijk,0 = 1, so k = 2


def straight_triplet(dim: int = 2) -> Network:
    pos = np.array([[0.0, 5.0, 5.0], [1.0, 5.0, 5.0], [2.0, 5.0, 5.0]])[:, :dim]
    return Network(pos, Box((10.0,) * dim), [[0, 1], [1, 2]], [1.0, 1.0], [0, 0])


def bent(phi: float, dim: int = 2) -> np.ndarray:
    """Positions with unit bonds (no bond force) and deflection phi at the middle node."""
    pos = np.array([[0.0, 5.0, 5.0], [1.0, 5.0, 5.0],
                    [1.0 + np.cos(phi), 5.0 + np.sin(phi), 5.0]])
    return pos[:, :dim]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("phi", [1e-6, 1e-3, 0.1, 1.0])
def test_single_triplet_energy_and_forces(phi, dim):
    k = KAPPA / 1.0
    exact_e, exact_f = 0.5 * k * phi ** 2, k * phi  # |force| on an end node at distance 1
    net = straight_triplet(dim)
    pos = bent(phi, dim)
    with LammpsShear(net, kappa=KAPPA) as sim:
        sim.restore_state(LammpsState(0.0, 0.0, pos))
        e, _, f = sim.evaluate()
    assert np.linalg.norm(f[2]) == pytest.approx(exact_f, rel=1e-6)
    assert np.linalg.norm(f[0]) == pytest.approx(exact_f, rel=1e-6)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-14)
    # the energy of a cosine series cancels O(k) terms: ~1e-15 k absolute at tiny phi
    assert e == pytest.approx(exact_e, rel=1e-6, abs=1e-14 * k)
    triplets, l_ijk = bending_triplets(net)
    kt = KAPPA / l_ijk
    assert bending_energy(pos, net.box, triplets, kt) == pytest.approx(exact_e, rel=1e-12)
    g = bending_gradient(pos, net.box, triplets, kt)
    assert np.linalg.norm(g[2]) == pytest.approx(exact_f, rel=1e-9)
    assert abs(deflections(pos, net.box, triplets)[0]) == pytest.approx(phi, rel=1e-9)


def test_series_accuracy_over_fit_range():
    b = deflection_series()
    assert b[0] == 2.0 and b[1] == pytest.approx(1 / 3, rel=1e-3)
    phi = np.linspace(1e-4, FIT_RANGE, 2000)
    rel = series_energy(np.pi - phi) / phi ** 2 - 1
    assert np.abs(rel).max() < 6e-7


def test_angle_coeffs_reproduce_series():
    """The LAMMPS hybrid terms add up to k/2 times the series at any angle."""
    theta = np.linspace(0.3, np.pi, 50)
    total = np.zeros_like(theta)
    for text in lammps_angle_coeffs(1.0):
        style, *num = text.split()
        if style == "fourier":
            kk, c0, c1, c2 = map(float, num)
            total += kk * (c0 + c1 * np.cos(theta) + c2 * np.cos(2 * theta))
        else:
            c, b, n = float(num[0]), int(num[1]), int(num[2])
            total += 2 / n ** 2 * c * (1 - b * (-1) ** n * np.cos(n * theta))
    np.testing.assert_allclose(total, 0.5 * series_energy(theta), rtol=0, atol=1e-13)


def test_sweep_matches_reference(diluted8):
    """kappa~ = 1e-5: LAMMPS vs exact reference within 1e-3 at every step, small strains too."""
    grid = [1e-3, 5e-3, 1e-2, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
    with LammpsShear(diluted8, kappa=1e-5) as sim:
        lmp = sweep(sim, grid)
    ref = sweep(ReferenceShear(diluted8, kappa=1e-5), grid)
    assert lmp["converged"].all() and ref["converged"].all()
    assert (ref["sigma_xy"][1:] > 0).all()
    np.testing.assert_allclose(lmp["sigma_xy"][1:], ref["sigma_xy"][1:], rtol=1e-3)
    np.testing.assert_allclose(lmp["energy"][1:], ref["energy"][1:], rtol=1e-3)


def test_central_force_run_has_no_angles(diluted8, tmp_path):
    path = tmp_path / "cf.data"
    write_data(diluted8, path)
    text = path.read_text()
    assert "Angles" not in text and "angle" not in text.split("Masses")[0]
    bend = tmp_path / "bend.data"
    write_data(diluted8, bend, kappa=1e-5)
    text = bend.read_text()
    n = len(diluted8.angles())
    assert f"{5 * n} angles" in text and "Atoms # angle" in text
    assert read_data(bend) == read_data(path)  # angles are regenerated from fibers


def test_kappa_needs_straight_fibers():
    net = Network([[0.0, 0.0], [1.0, 0.0], [2.0, 0.5]], Box((10.0, 10.0)), [[0, 1], [1, 2]],
                  [1.0, np.hypot(1.0, 0.5)], [0, 0])
    with pytest.raises(ParameterError, match="^kappa: fibers must be straight"):
        bending_triplets(net)
    nofib = Network([[0.0, 0.0], [1.0, 0.0]], Box((10.0, 10.0)), [[0, 1]], [1.0])
    with pytest.raises(ParameterError, match="^kappa: bending needs fibers"):
        LammpsShear(nofib, kappa=1e-3)


#: Dgamma = 0.1, 0.0316, 0.01 on both sides of gamma_c (diluted8: gamma_c = 0.293 for +1).
COARSE = Protocol(dgamma=0.05, bisections=10, excess_min=1e-2, excess_max=1e-1, per_decade=2, settle=None)


def bending_sample(network, kappa, bending_minimizer=Minimizer()):
    with LammpsShear(network, minimizer=Minimizer(polish="newton")) as central, \
            LammpsShear(network, minimizer=bending_minimizer, kappa=kappa) as bending:
        return run_bending_sample(central, bending, COARSE, directions=(1,))


def test_bending_sample_both_sides_of_the_central_gamma_c(diluted8):
    """kappa~ = 1e-6, 1e-5: K/kappa the same below gamma_c, K -> central-force K_c above."""
    with LammpsShear(diluted8, minimizer=Minimizer(polish="newton")) as central:
        cf = critical_strain(central, COARSE)
    runs = [bending_sample(diluted8, kappa) for kappa in (1e-6, 1e-5)]
    excess = [-0.1, -10 ** -1.5, -0.01, 0.01, 10 ** -1.5, 0.1]
    for run in runs:
        assert run.critical[1] == dataclasses.replace(cf, seconds=run.critical[1].seconds)
        assert run.l0 == 1.0 and run.kappa_reduced == run.kappa
        t = run.table
        assert list(t["phase"]) == ["initial"] + ["below"] * 3 + ["above"] * 3
        assert t["converged"].all() and (t["gamma_c"][1:] == cf.gamma_c).all()
        np.testing.assert_allclose(t["excess"][1:], excess, rtol=1e-9)
    below = [r.table[r.table["phase"] == "below"] for r in runs]
    above = [r.table[r.table["phase"] == "above"] for r in runs]
    for run, rows in zip(runs, below):  # bending alone holds the stress: K ~ kappa
        assert (rows["sigma_xy"] > 0).all() and (rows["K"] > 0).all()
        assert rows["K"].max() < 0.05 * cf.K_c
    # far below gamma_c (Dgamma = 0.1) K/kappa does not depend on kappa~ (measured: 0.8 %)
    k_far = [rows["K"].iloc[0] / r.kappa for r, rows in zip(runs, below)]
    assert k_far[0] == pytest.approx(k_far[1], rel=0.03)
    # above gamma_c K tends to the central force K_c (same two points) as kappa~ -> 0
    err = [abs(rows["K"].iloc[0] / cf.K_c - 1) for rows in above]
    assert err[0] < 1e-3 and err[0] < err[1] < 0.01


def test_bending_sample_refuses_unconverged_steps_and_bad_engines(diluted8, diluted12):
    with pytest.raises(ConvergenceError, match=r"\(below\) not converged after 3 runs"):
        bending_sample(diluted8, 1e-5, Minimizer(maxiter=10))
    with pytest.raises(ParameterError, match="^kappa: the bending engine needs kappa > 0"):
        run_bending_sample(ReferenceShear(diluted8), ReferenceShear(diluted8))
    with pytest.raises(ParameterError, match="^central: must be a central-force engine"):
        run_bending_sample(ReferenceShear(diluted8, kappa=1e-5),
                           ReferenceShear(diluted8, kappa=1e-5))
    with pytest.raises(ParameterError, match="^bending: must hold the same network"):
        run_bending_sample(ReferenceShear(diluted8), ReferenceShear(diluted12, kappa=1e-5))
