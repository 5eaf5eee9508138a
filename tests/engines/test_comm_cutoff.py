"""The ghost-atom shell of the LAMMPS driver: its default, its lower bound, and the error when
a bond stretches past it (LAMMPS itself does not notice on one process)."""

from __future__ import annotations

import pytest

from lmpfiber.engines.lammps import LammpsShear
from lmpfiber.errors import LostAtomsError, ParameterError


def test_default_comm_cutoff_is_2_5_longest_rest_lengths(full_lattice):
    with LammpsShear(full_lattice) as sim:
        assert sim.comm_cutoff == 2.5 * full_lattice.rest_lengths.max() == 2.5
    with pytest.raises(ParameterError, match=r"^comm_cutoff: must be in \(1, inf\), got 1.0"):
        LammpsShear(full_lattice, comm_cutoff=1.0)


def test_a_bond_stretched_past_comm_cutoff_is_an_error(full_lattice):
    """Full lattice (affine): the longest bond is 1.0460 at gamma = 0.1 and 1.1521 at 0.3."""
    with LammpsShear(full_lattice, comm_cutoff=1.05) as sim:
        step = sim.step_to(0.1)
        assert step.converged
        assert full_lattice.bond_lengths(sim.positions(), sim.box).max() == pytest.approx(
            1.04599, abs=1e-5)
        with pytest.raises(LostAtomsError, match=r"^a bond stretched to 1\.1520\d, beyond "
                                                 r"comm_cutoff = 1\.05: LAMMPS may have lost "
                                                 r"it") as e:
            sim.step_to(0.3)
    assert e.value.gamma == pytest.approx(0.3, abs=1e-15) and e.value.minimizer is sim.minimizer
