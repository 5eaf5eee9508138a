"""Lazy, environment-free loading of the LAMMPS Python module.

The PyPI ``lammps`` wheel links ``liblammps.so`` against ``libmpi.so.12``, which the ``mpich``
wheel installs under ``<prefix>/lib`` -- a directory the dynamic loader does not search. We load
that library once with ``RTLD_GLOBAL`` before importing ``lammps``, so no ``LD_LIBRARY_PATH``
is needed.
"""

from __future__ import annotations

import ctypes
import functools
import os
import sys
from importlib import metadata
from types import ModuleType

from ...errors import LammpsUnavailableError

_MPI_SONAME = "libmpi.so.12"


def _mpich_library() -> str | None:
    """Path of libmpi.so.12 from the installed ``mpich`` distribution, if any."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        files = []
    for f in files:
        if f.name == _MPI_SONAME:
            return str(f.locate())
    candidate = os.path.join(sys.prefix, "lib", _MPI_SONAME)
    return candidate if os.path.exists(candidate) else None


@functools.cache
def lammps_module() -> ModuleType:
    """Import and return the ``lammps`` module, preloading MPI; raise a clear error if absent."""
    if sys.platform.startswith("linux"):
        lib = _mpich_library()
        if lib is not None:
            try:
                ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
            except OSError as exc:  # pragma: no cover - broken install
                raise LammpsUnavailableError(f"cannot load {lib}: {exc}") from exc
    try:
        import lammps  # noqa: PLC0415  (lazy by design)
    except ImportError as exc:
        raise LammpsUnavailableError(
            "the LAMMPS Python module is not installed: pip install 'lammps[mpi]'") from exc
    return lammps


def new_instance(cmdargs: list[str] | None = None):
    """A new ``lammps.lammps`` instance (screen off unless ``cmdargs`` say otherwise)."""
    mod = lammps_module()
    try:
        return mod.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"]
                          + list(cmdargs or []))
    except OSError as exc:
        raise LammpsUnavailableError(
            f"LAMMPS cannot start ({exc}); the lammps wheel needs {_MPI_SONAME} from the "
            "'mpich' package: pip install 'lammps[mpi]'") from exc
