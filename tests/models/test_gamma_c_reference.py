"""gamma_c of every network model at a small size: the LAMMPS engine (the production FIRE ->
Newton relaxation) against the independent scipy reference, through the same protocol. Every
trial must be decided the same way, so the two brackets are the same to the last bit."""

from __future__ import annotations

import pytest

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.models import generate
from lmpfiber.protocol import Protocol, critical_strain, preset

#: 5 bisections (bracket width 0.05 / 32) and K_c from gamma_c + 1e-3: the cheapest protocol
#: that still places gamma_c; every trial relaxed to ftol (no settled rigidity)
PROTOCOL = Protocol(dgamma=0.05, bisections=5, excess_min=1e-3, settle=None)

#: name: (model, generator keywords); seeds with a gamma_c below the protocol's gamma_max
CASES = {
    "mikado": ("mikado", {"W": 8, "z": 3.3, "seed": 2}),                   # 58 nodes
    "voronoi": ("voronoi", {"W": 5, "z": 2.6, "seed": 1}),                 # 19 nodes
    "packing-2d": ("packing", {"W": 5, "z": 3.3, "seed": 1}),              # 23 nodes
    "packing-3d": ("packing", {"W": 4, "z": 3.3, "dim": 3, "seed": 1}),    # 50 nodes
    "phantom": ("triangular", {"W": 12, "z": 3.3, "phantom": True, "seed": 2}),  # 142 nodes
}
#: the reference's L-BFGS takes ~16 s of CPU on the phantom lattice
SLOW = {"phantom"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
                                  for n in CASES])
def test_gamma_c_matches_the_reference(name):
    model, params = CASES[name]
    net = generate(model, **params)
    with LammpsShear(net, minimizer=preset("paper").minimizer) as sim:
        lmp = critical_strain(sim, PROTOCOL)
    ref = critical_strain(ReferenceShear(net), PROTOCOL)
    assert (lmp.gamma_lo, lmp.gamma_hi) == (ref.gamma_lo, ref.gamma_hi)
    assert lmp.bisections == ref.bisections == PROTOCOL.bisections
    assert lmp.width == pytest.approx(0.05 / 2 ** 5, rel=1e-9)
    assert lmp.K_c == pytest.approx(ref.K_c, rel=1e-6)
    assert 0 < lmp.gamma_c < PROTOCOL.gamma_max and lmp.K_c > 1e-3
