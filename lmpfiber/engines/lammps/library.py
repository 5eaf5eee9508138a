"""Lazy, environment-free loading of the LAMMPS Python module.

The PyPI ``lammps`` wheel links ``liblammps.so`` against ``libmpi.so.12``, which the ``mpich``
wheel installs under ``<prefix>/lib`` -- a directory the dynamic loader does not search. We load
that library once with ``RTLD_GLOBAL`` before importing ``lammps``, so no ``LD_LIBRARY_PATH``
is needed.

MPI is finalized once, when the process exits (:func:`atexit.register`, run on a normal exit,
an uncaught exception, Ctrl-C, and the command line's SIGTERM): every LAMMPS instance still
open is closed first. Without it each process leaves MPICH's 1 MB shared-memory segment
``/dev/shm/mpich_shm_<pid>_0`` behind. A process killed by SIGKILL cannot clean up; a later
process that happens to get the same pid (Linux reuses pids, by default below 32768) would then
fail in ``MPI_Init``, so a segment named for this process's pid found before MPI starts -- its
owner is dead, since no two live processes share a pid -- is removed first.
"""

from __future__ import annotations

import atexit
import ctypes
import functools
import os
import sys
import weakref
from importlib import metadata
from pathlib import Path
from types import ModuleType

from ...errors import LammpsUnavailableError

_MPI_SONAME = "libmpi.so.12"
#: Where MPICH keeps its shared-memory segments, ``mpich_shm_<pid in hex>_<n>``.
SHM = Path("/dev/shm")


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


#: The LAMMPS instances of this process not yet garbage collected, closed at exit.
_INSTANCES: "weakref.WeakSet" = weakref.WeakSet()
#: The LAMMPS shared library, once an instance has started (None: MPI never initialized).
_LIBRARY: list = []


def new_instance(cmdargs: list[str] | None = None):
    """A new ``lammps.lammps`` instance (screen off unless ``cmdargs`` say otherwise)."""
    mod = lammps_module()
    if not _LIBRARY:
        remove_stale_segments()
    try:
        lmp = mod.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"]
                         + list(cmdargs or []))
    except OSError as exc:
        raise LammpsUnavailableError(
            f"LAMMPS cannot start ({exc}); the lammps wheel needs {_MPI_SONAME} from the "
            "'mpich' package: pip install 'lammps[mpi]'") from exc
    if not _LIBRARY:
        _LIBRARY.append(lmp.lib)
        atexit.register(finalize)
    _INSTANCES.add(lmp)
    return lmp


def remove_stale_segments() -> None:
    """Remove MPICH's segments named for this process's pid, left by a dead process of the
    same pid (call before MPI starts: afterwards they are this process's own)."""
    for path in SHM.glob(f"mpich_shm_{os.getpid():x}_*"):
        path.unlink(missing_ok=True)


def finalize() -> None:
    """Close every open LAMMPS instance and finalize MPI (run at exit; no LAMMPS instance
    can start afterwards in this process)."""
    for lmp in list(_INSTANCES):
        lmp.close()
    if _LIBRARY:
        _LIBRARY.pop().lammps_mpi_finalize()
