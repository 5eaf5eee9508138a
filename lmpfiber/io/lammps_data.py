"""LAMMPS data files (``atom_style bond``, ``bond_style harmonic``) for :class:`Network`.

Layout written by :func:`write_data` (every float in shortest repr-exact form, so that
write -> read -> write is byte-identical)::

    <title>
    # lmpfiber dimension 2                  dimension of the network (comment)

    N atoms / Nb bonds / 1 atom types / T bond types
    xlo xhi / ylo yhi / zlo zhi             2D: z from -0.5 to 0.5, all atoms at z = 0
    xy xz yz                                only when a tilt is non-zero
    Masses / Bond Coeffs # harmonic / Atoms # bond / Bonds

* One bond type per distinct rest length (exact float equality), numbered by increasing l0,
  with ``K = mu / (2 l0)`` and ``r0 = l0`` (:func:`~lmpfiber.physics.conventions.harmonic_k`).
* Each bond's fiber id is a trailing comment on its Bonds line (``1 2 5 6 # fiber 3``); bonds of
  no fiber have none. LAMMPS and MDAnalysis both ignore everything after ``#``.
* When ``xlo + L`` does not give back ``L`` exactly on subtraction, the box line carries the
  exact edge length as a comment (``0.1 0.7999999999999999 xlo xhi # length 0.7``).

:func:`read_data` also reads data files written by other tools (see its docstring).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..physics.conventions import harmonic_k
from ..errors import DataFileError, ParameterError, check_range, check_type
from ..physics.bending import TERMS_PER_ANGLE, bending_triplets, lammps_angle_coeffs
from ..physics.network import NO_FIBER, Box, Network
from .atomic import write_text_atomic
from .network_checks import check_network_file, file_dimension

__all__ = ["read_data", "write_data"]

DEFAULT_TITLE = "LAMMPS data file written by lmpfiber"

_BOX_KEYS = ("xlo xhi", "ylo yhi", "zlo zhi")
_COUNT_KEYS = frozenset((
    "atoms", "bonds", "angles", "dihedrals", "impropers",
    "atom types", "bond types", "angle types", "dihedral types", "improper types",
    "extra bond per atom", "extra angle per atom", "extra dihedral per atom",
    "extra improper per atom", "extra special per atom"))
_READ_SECTIONS = frozenset(("Atoms", "Bonds", "Bond Coeffs"))
#: Sections that may appear in an ``atom_style bond`` (or angle/molecular) file but carry
#: nothing a Network needs (angles are regenerated from fibers).
_SKIP_SECTIONS = frozenset((
    "Masses", "Velocities", "Pair Coeffs", "PairIJ Coeffs", "Angles", "Angle Coeffs",
    "Dihedrals", "Dihedral Coeffs", "Impropers", "Improper Coeffs"))
#: Atom styles whose Atoms lines are ``id mol type x y z [ix iy iz]``.
_ATOM_STYLES = frozenset(("", "bond", "angle", "molecular"))

_DIM_RE = re.compile(r"lmpfiber\s+dimension\s+(\S+)")
_FIBER_RE = re.compile(r"fiber\s+(-?\d+)")
_LENGTH_RE = re.compile(r"length\s+(\S+)")


def _fmt(value: float) -> str:
    """Shortest string that reads back as exactly ``value``."""
    return repr(float(value))


def _box_line(lo: float, length: float, key: str) -> str:
    hi = lo + length
    line = f"{_fmt(lo)} {_fmt(hi)} {key}"
    return line if hi - lo == length else f"{line} # length {_fmt(length)}"


def _angle_sections(network: Network, kappa: float) -> tuple[list[str], list[str], int, int]:
    """Angle Coeffs and Angles lines of the bending series (lmpfiber.physics.bending), counts."""
    triplets, l_ijk = bending_triplets(network)
    groups, group_of = np.unique(l_ijk, return_inverse=True)
    coeffs, n_terms = [], TERMS_PER_ANGLE
    for g, l0 in enumerate(groups):
        for t, text in enumerate(lammps_angle_coeffs(kappa / l0)):
            coeffs.append(f"{g * n_terms + t + 1} {text}")
    angles = [f"{a * n_terms + t + 1} {group_of[a] * n_terms + t + 1} {i + 1} {j + 1} {k + 1}"
              for a, (i, j, k) in enumerate(triplets) for t in range(n_terms)]
    return coeffs, angles, len(angles), len(coeffs)


def _render(network: Network, mu: float, title: str, kappa: float = 0.0) -> str:
    box = network.box
    dim = network.dim
    origin = box.origin if dim == 3 else (*box.origin, -0.5)
    lengths = box.lengths if dim == 3 else (*box.lengths, 1.0)
    types, type_of_bond = np.unique(network.rest_lengths, return_inverse=True)
    pos = network.positions if dim == 3 else \
        np.column_stack([network.positions, np.zeros(network.n_nodes)])

    out = [title, f"# lmpfiber dimension {dim}", "",
           f"{network.n_nodes} atoms", f"{network.n_bonds} bonds", "1 atom types",
           f"{len(types)} bond types"]
    if kappa > 0:
        angle_coeffs, angles, n_angles, n_angle_types = _angle_sections(network, kappa)
        out += [f"{n_angles} angles", f"{n_angle_types} angle types"]
    out.append("")
    out += [_box_line(o, length, key) for o, length, key in zip(origin, lengths, _BOX_KEYS)]
    if any(box.tilts):
        out.append(" ".join(map(_fmt, box.tilts)) + " xy xz yz")
    out += ["", "Masses", "", "1 1.0"]
    if len(types):
        out += ["", "Bond Coeffs # harmonic", ""]
        out += [f"{t} {_fmt(harmonic_k(l0, mu))} {_fmt(l0)}" for t, l0 in enumerate(types, 1)]
    if kappa > 0:
        out += ["", "Angle Coeffs # hybrid", ""] + angle_coeffs
    out += ["", f"Atoms # {'angle' if kappa > 0 else 'bond'}", ""]
    out += [f"{i} 1 1 {_fmt(x)} {_fmt(y)} {_fmt(z)}" for i, (x, y, z) in enumerate(pos, 1)]
    if network.n_bonds:
        out += ["", "Bonds", ""]
        for b, ((i, j), t, fiber) in enumerate(zip(network.bonds, type_of_bond, network.fibers), 1):
            line = f"{b} {t + 1} {i + 1} {j + 1}"
            out.append(line if fiber == NO_FIBER else f"{line} # fiber {fiber}")
    if kappa > 0:
        out += ["", "Angles", ""] + angles
    return "\n".join(out) + "\n"


def write_data(network: Network, path: str | os.PathLike, *, mu: float = 1.0,
               kappa: float = 0.0, title: str = DEFAULT_TITLE) -> None:
    """Write ``network`` as a LAMMPS data file for ``atom_style bond`` / ``bond_style harmonic``.

    Parameters
    ----------
    network : Network
        The network; one bond type per bond, K = mu / (2 l0) and r0 = l0 (paper Eq. 1).
    path : path-like
        The file; written to a temporary file beside it and renamed over it, so readers never
        see a partial file.
    mu : float
        Bond stretching modulus (energy / length), > 0.
    kappa : float
        Bending rigidity (energy x length), >= 0. With kappa > 0 the file is for
        ``atom_style angle`` and carries the bending series of :mod:`lmpfiber.physics.bending`
        (``angle_style hybrid fourier cosine/periodic``) on every pair of consecutive fiber
        bonds; with 0 it has no angle terms.
    title : str
        The first line (one line).
    """
    check_type("network", network, Network, " (write_data(network, path): the network "
                                             "comes first)")
    check_range("mu", mu, 0.0, lo_open=True)
    check_range("kappa", kappa, 0.0)
    if "\n" in title or "\r" in title:
        raise ParameterError("title", "must be a single line")
    write_text_atomic(path, _render(network, float(mu), title, float(kappa)))


class _Reader:
    """Line-oriented parser of one data file; every error names the file and line."""

    def __init__(self, path: Path):
        self.path = path
        self.counts: dict[str, int] = {}
        self.bounds: dict[str, tuple[float, float]] = {}  # key -> (lo, length)
        self.tilts: tuple[float, float, float] | None = None
        self.recorded_dim: int | None = None
        # section name -> (keyword line, style hint, [(lineno, fields, comment)])
        self.sections: dict[str, tuple[int, str, list[tuple[int, list[str], str]]]] = {}

    def error(self, message: str, lineno: int | None = None) -> DataFileError:
        return DataFileError(message, path=self.path, line=lineno)

    def number(self, token: str, kind: type, what: str, lineno: int):
        """``kind(token)`` for kind int or float (finite), else a :class:`DataFileError`."""
        try:
            value = kind(token)
        except ValueError:
            noun = "an integer" if kind is int else "a number"
            raise self.error(f"{what}: {token!r} is not {noun}", lineno) from None
        if kind is float and not np.isfinite(value):
            raise self.error(f"{what}: {token!r} is not finite", lineno)
        return value

    def split(self, text: str) -> None:
        """Sort the lines of ``text`` into header values and section bodies."""
        current: str | None = None
        for lineno, raw in enumerate(text.splitlines()[1:], start=2):  # line 1: title
            content, _, comment = raw.partition("#")
            content, comment = content.strip(), comment.strip()
            if not content:
                if current is None and (m := _DIM_RE.fullmatch(comment)):
                    if m[1] not in ("2", "3"):
                        raise self.error(f"recorded dimension {m[1]!r} is not 2 or 3", lineno)
                    self.recorded_dim = int(m[1])
                continue
            if content[0].isalpha():
                current = " ".join(content.split())
                if current not in _READ_SECTIONS | _SKIP_SECTIONS:
                    raise self.error(f"unknown or unsupported section {current!r}", lineno)
                if current in self.sections:
                    raise self.error(f"second {current} section", lineno)
                self.sections[current] = (lineno, comment, [])
            elif current is None:
                self.header_line(content, comment, lineno)
            else:
                self.sections[current][2].append((lineno, content.split(), comment))

    def header_line(self, content: str, comment: str, lineno: int) -> None:
        tokens = content.split()
        k = next((i for i, t in enumerate(tokens) if t[0].isalpha()), len(tokens))
        key, values = " ".join(tokens[k:]), tokens[:k]
        if key in self.counts or key in self.bounds or (key == "xy xz yz" and self.tilts):
            raise self.error(f"header keyword {key!r} given twice", lineno)
        if key in _COUNT_KEYS and len(values) == 1:
            count = self.number(values[0], int, key, lineno)
            if count < 0:
                raise self.error(f"{key}: count {count} is negative", lineno)
            self.counts[key] = count
        elif key in _BOX_KEYS and len(values) == 2:
            lo, hi = (self.number(v, float, key, lineno) for v in values)
            if not hi > lo:
                raise self.error(f"{key}: upper bound {hi!r} must exceed lower bound {lo!r}",
                                 lineno)
            length = hi - lo
            if m := _LENGTH_RE.fullmatch(comment):  # exact edge length recorded by write_data
                exact = self.number(m[1], float, f"{key} length", lineno)
                if lo + exact == hi:
                    length = exact
            self.bounds[key] = (lo, length)
        elif key == "xy xz yz" and len(values) == 3:
            self.tilts = tuple(self.number(v, float, key, lineno) for v in values)
        else:
            raise self.error(f"unrecognised header line {content!r}", lineno)

    def section(self, name: str, count_key: str) -> list[tuple[int, list[str], str]]:
        """Lines of a section, checked against the header count (empty if both are absent)."""
        declared = self.counts.get(count_key, 0)
        if name not in self.sections:
            if declared:
                raise self.error(f"header declares {declared} {count_key} but there is no "
                                 f"{name} section")
            return []
        lineno, _, rows = self.sections[name]
        if len(rows) != declared:
            raise self.error(f"{name} section has {len(rows)} lines but the header declares "
                             f"{declared} {count_key}", lineno)
        return rows

    def atoms(self) -> tuple[dict[int, int], np.ndarray, np.ndarray]:
        """Map atom id -> 0-based node index (increasing id), (N, 3) positions and the line
        of each node."""
        if "Atoms" not in self.sections:
            raise self.error("no Atoms section: not a LAMMPS data file of a network")
        style = self.sections["Atoms"][1]
        if style not in _ATOM_STYLES:
            raise self.error(f"atom style {style!r} is not supported (need bond, angle or "
                             "molecular: id mol type x y z)", self.sections["Atoms"][0])
        ids, xyz, seen = [], [], {}
        for lineno, fields, _ in self.section("Atoms", "atoms"):
            if len(fields) not in (6, 9):
                raise self.error(f"Atoms line needs 6 or 9 columns (id mol type x y z "
                                 f"[ix iy iz]), got {len(fields)}", lineno)
            atom_id = self.number(fields[0], int, "atom id", lineno)
            if atom_id < 1:
                raise self.error(f"atom id {atom_id} must be >= 1", lineno)
            if atom_id in seen:
                raise self.error(f"atom id {atom_id} already defined on line {seen[atom_id]}",
                                 lineno)
            seen[atom_id] = lineno
            self.number(fields[1], int, "molecule id", lineno)
            self.number(fields[2], int, "atom type", lineno)
            for flag in fields[6:]:
                self.number(flag, int, "image flag", lineno)
            ids.append(atom_id)
            xyz.append([self.number(v, float, c, lineno) for v, c in zip(fields[3:6], "xyz")])
        order = np.argsort(ids, kind="stable")
        index = {ids[k]: node for node, k in enumerate(order)}
        lines = np.array(list(seen.values()), dtype=np.int64)[order]
        return index, np.array(xyz, dtype=float).reshape(-1, 3)[order], lines

    def rest_lengths_by_type(self) -> dict[int, float]:
        if "Bond Coeffs" not in self.sections:
            return {}
        lineno0, style, _ = self.sections["Bond Coeffs"]
        if style not in ("", "harmonic"):
            raise self.error(f"bond style {style!r} is not supported (need harmonic: "
                             "type K r0)", lineno0)
        n_types = self.counts.get("bond types", 0)
        r0: dict[int, float] = {}
        for lineno, fields, _ in self.section("Bond Coeffs", "bond types"):
            if len(fields) != 3:
                raise self.error(f"Bond Coeffs line needs 3 columns (type K r0), got "
                                 f"{len(fields)}", lineno)
            t = self.number(fields[0], int, "bond type", lineno)
            if not 1 <= t <= n_types:
                raise self.error(f"bond type {t} outside 1..{n_types}", lineno)
            if t in r0:
                raise self.error(f"Bond Coeffs for bond type {t} given twice", lineno)
            self.number(fields[1], float, "K", lineno)
            r0[t] = self.number(fields[2], float, "r0", lineno)
            if r0[t] <= 0:
                raise self.error(f"r0 of bond type {t} must be > 0, got {fields[2]}", lineno)
        return r0

    def bonds(self, index: dict[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                     np.ndarray]:
        """Bonds as node-index pairs, rest lengths, fiber ids and lines, in increasing bond
        id."""
        rows = self.section("Bonds", "bonds")
        r0 = self.rest_lengths_by_type()
        if rows and "Bond Coeffs" not in self.sections:
            raise self.error("no Bond Coeffs section: the rest lengths (r0) are unknown")
        ids, pairs, rest, fibers, seen = [], [], [], [], {}
        for lineno, fields, comment in rows:
            if len(fields) != 4:
                raise self.error(f"Bonds line needs 4 columns (id type atom1 atom2), got "
                                 f"{len(fields)}", lineno)
            bond_id, t, a, b = (self.number(v, int, what, lineno) for v, what in
                                zip(fields, ("bond id", "bond type", "atom id", "atom id")))
            if bond_id in seen:
                raise self.error(f"bond id {bond_id} already defined on line {seen[bond_id]}",
                                 lineno)
            seen[bond_id] = lineno
            if t not in r0:
                raise self.error(f"bond type {t} has no Bond Coeffs", lineno)
            for atom in (a, b):
                if atom not in index:
                    raise self.error(f"bond {bond_id} references missing atom {atom}", lineno)
            m = _FIBER_RE.fullmatch(comment)
            ids.append(bond_id)
            pairs.append((index[a], index[b]))
            rest.append(r0[t])
            fibers.append(int(m[1]) if m else NO_FIBER)
        order = np.argsort(ids, kind="stable")
        return (np.array(pairs, dtype=np.int64).reshape(-1, 2)[order],
                np.array(rest, dtype=float)[order], np.array(fibers, dtype=np.int64)[order],
                np.array(list(seen.values()), dtype=np.int64)[order])

    def box(self, dim: int) -> Box:
        for key in _BOX_KEYS[:dim]:
            if key not in self.bounds:
                raise self.error(f"missing {key!r} header line")
        origin = tuple(self.bounds[key][0] for key in _BOX_KEYS[:dim])
        lengths = tuple(self.bounds[key][1] for key in _BOX_KEYS[:dim])
        tilts = self.tilts or (0.0, 0.0, 0.0)
        if dim == 2 and (tilts[1] or tilts[2]):
            raise self.error(f"a 2D box needs xz = yz = 0, got xz = {tilts[1]!r}, "
                             f"yz = {tilts[2]!r}")
        return Box(lengths, tilts, origin)


def read_data(path: str | os.PathLike, *, dim: int | None = None) -> Network:
    """Read a LAMMPS data file into a :class:`Network`.

    Accepts files of ``atom_style bond`` (or ``angle``/``molecular``, same Atoms columns
    ``id mol type x y z [ix iy iz]``) with harmonic Bond Coeffs (``type K r0``; r0 becomes the
    rest length), comments anywhere, sections in any order, orthogonal or triclinic boxes and
    any atom ids (nodes are numbered by increasing atom id; bonds by increasing bond id).
    Masses, Velocities, Pair Coeffs and Angles/Dihedrals/Impropers (and their Coeffs) are
    skipped; image flags are ignored (positions are kept as written, box origin = lower corner).
    Fiber ids are taken from ``# fiber N`` comments on Bonds lines, else -1.

    Parameters
    ----------
    path : path-like
        The data file.
    dim : {2, 3}, optional
        The dimension; default the one recorded by :func:`write_data`, else 2 when all atoms
        share one z (the Network then keeps x, y only) and 3 otherwise.

    Returns
    -------
    Network

    Raises
    ------
    DataFileError
        Naming the file and line: a missing, empty or unreadable file, unknown sections,
        malformed lines, counts that disagree with the header, bonds to missing atoms, bond
        types without coefficients, :mod:`~lmpfiber.io.network_checks` (atoms far outside the
        box, duplicate or zero-length bonds), a 2D file read as 3D or a 3D one as 2D.
    """
    if dim is not None and dim not in (2, 3):
        raise ParameterError("dim", f"must be 2, 3 or None, got {dim!r}")
    path = Path(path)
    reader = _Reader(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise reader.error(f"cannot read: {err.strerror or err}") from err
    except UnicodeDecodeError:
        raise reader.error("not a text file") from None
    if not text.strip():
        raise reader.error("empty file, not a LAMMPS data file")
    reader.split(text)
    index, xyz, atom_lines = reader.atoms()
    bonds, rest, fibers, bond_lines = reader.bonds(index)
    dim = file_dimension(path, dim, reader.recorded_dim, bool((xyz[:, 2] == xyz[:1, 2]).all()))
    box = reader.box(dim)
    check_network_file(path, xyz[:, :dim], box, bonds, rest, fibers, atom_lines, bond_lines)
    try:
        return Network(xyz[:, :dim], box, bonds, rest, fibers)
    except ParameterError as err:
        raise reader.error(f"not a valid network: {err}") from err
