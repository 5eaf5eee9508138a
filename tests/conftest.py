"""Shared small seeded fixtures."""

from __future__ import annotations

import os
from pathlib import Path

# One BLAS thread: scipy's L-BFGS-B (the reference engine) makes many tiny BLAS calls, and
# threaded OpenBLAS on a busy 2-core machine makes them ~10x slower. Set before numpy loads.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

from lmpfiber.models import triangular


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@pytest.fixture(scope="session", autouse=True)
def no_segments_left_behind():
    """Remove the MPICH segments of the processes the tests SIGKILL (a killed process cannot
    remove its own ``/dev/shm/mpich_shm_<pid>_0``), so that the suite leaves /dev/shm as it
    found it."""
    shm = Path("/dev/shm")
    before = set(shm.glob("mpich_shm_*")) if shm.is_dir() else set()
    yield
    for path in set(shm.glob("mpich_shm_*")) - before if shm.is_dir() else ():
        if not _alive(int(path.name.split("_")[2], 16)):
            path.unlink(missing_ok=True)


@pytest.fixture(scope="session")
def full_lattice():
    """Uncut, undiluted periodic triangular lattice, W = 8 (z = 6)."""
    return triangular(W=8, seed=0, cut=False)


@pytest.fixture(scope="session")
def diluted12():
    """Triangular, W = 12, cut, diluted to z = 3.3 (seed 1): floppy until gamma_c ~ 0.2."""
    return triangular(W=12, z=3.3, seed=1)


@pytest.fixture(scope="session")
def diluted8():
    """Triangular, W = 8, cut, diluted to z = 3.3 (seed 6): rigid from gamma ~ 0.3."""
    return triangular(W=8, z=3.3, seed=6)


@pytest.fixture
def saved_figures(monkeypatch):
    """The matplotlib figures saved during a test, in order (the files are still written), so
    that a test reads the plotted data, scales and labels instead of the PNG."""
    from matplotlib.figure import Figure

    figures = []
    real_savefig = Figure.savefig

    def savefig(self, *args, **kwargs):
        figures.append(self)
        return real_savefig(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return figures
