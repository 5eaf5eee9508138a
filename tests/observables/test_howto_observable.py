"""The toy observable of docs/howto-add-observable.md, registered as the page says, becomes a
column of the protocol's table."""

from __future__ import annotations

import numpy as np
import pytest

from lmpfiber.engines.reference import ReferenceShear
from lmpfiber.errors import ParameterError
from lmpfiber.models import triangular
from lmpfiber.observables import OBSERVABLES, bond_tensions, register, unregister
from lmpfiber.protocol import Protocol, run_sample

from pages import run_block


@pytest.fixture
def tension_fraction():
    yield run_block("docs/howto-add-observable.md")["tension_fraction"]
    unregister("tension_fraction")


def test_a_registered_observable_is_a_column(tension_fraction):
    net = triangular(W=8, z=3.3, seed=5)
    p = Protocol(dgamma=0.05, bisections=6, excess_min=1e-3, excess_max=1e-2, per_decade=1)
    engine = ReferenceShear(net)
    run = run_sample(engine, p, directions=(1,))
    table = run.table
    assert list(table.columns[table.columns.get_loc("dGamma") + 1:][:1]) == ["tension_fraction"]
    rigid = table[table["rigid"]]
    assert len(rigid) >= 3
    assert ((rigid["tension_fraction"] > 0) & (rigid["tension_fraction"] <= 1)).all()
    # the last row is the engine's last state: its column is the fraction of its tensions
    f = bond_tensions(net, engine.positions(), engine.box)
    bearing = np.abs(f) > p.psi_tol * np.abs(f).mean()
    assert table["tension_fraction"].iloc[-1] == pytest.approx((f[bearing] > 0).mean(),
                                                               abs=1e-12)
    assert OBSERVABLES["tension_fraction"] is tension_fraction


def test_observable_columns_are_unique(tension_fraction):
    with pytest.raises(ParameterError, match="^name:"):
        register("tension_fraction")(tension_fraction)
    register("copy")(lambda state: {"psi": 0.0})
    try:
        net = triangular(W=8, z=3.3, seed=5)
        with pytest.raises(ParameterError, match="^copy: gives columns \\['psi'\\]"):
            run_sample(ReferenceShear(net), Protocol(dgamma=0.05, bisections=2,
                                                     excess_min=1e-2), directions=(1,))
    finally:
        unregister("copy")
    with pytest.raises(ParameterError, match="^name:"):
        unregister("copy")
