"""The :class:`Network`: one system object shared by generators, writer, driver and reference.

Conventions (see :mod:`lmpfiber.physics.conventions`): lengths in units of the lattice spacing, node
indices are 0-based, bond vectors are minimum-image vectors in the (possibly tilted) periodic
box, valid while every bond is shorter than half the smallest box width.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .conventions import SHEAR_TILT, connectivity, crosslink_connectivity
from ..errors import ParameterError

NO_FIBER = -1


@dataclass(frozen=True)
class Box:
    """A periodic, possibly tilted box (a LAMMPS triclinic cell).

    Parameters
    ----------
    lengths : tuple of 2 or 3 floats
        Edge lengths ``(Lx, Ly[, Lz])`` (length units), > 0.
    tilts : tuple of 3 floats
        Tilt factors ``(xy, xz, yz)`` (length units); xz and yz are 0 in 2D.
    origin : tuple of floats, optional
        Lower corner of the cell (default 0).

    Notes
    -----
    The cell matrix H has columns a = (Lx, 0, 0), b = (xy, Ly, 0), c = (xz, yz, Lz), as in
    LAMMPS; simple shear changes the tilt xy (2D) or xz (3D).

    Raises
    ------
    ParameterError
        A wrong number of entries, a length that is not finite and > 0, a non-zero 3D tilt in
        2D.
    """

    lengths: tuple[float, ...]
    tilts: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin: tuple[float, ...] | None = None

    def __post_init__(self):
        lengths = tuple(float(v) for v in self.lengths)
        if len(lengths) not in (2, 3):
            raise ParameterError("box.lengths", f"needs 2 or 3 entries, got {len(lengths)}")
        if not all(np.isfinite(lengths)) or min(lengths) <= 0:
            raise ParameterError("box.lengths", f"must be finite and > 0, got {lengths}")
        tilts = tuple(float(v) for v in self.tilts)
        if len(tilts) != 3 or not all(np.isfinite(tilts)):
            raise ParameterError("box.tilts", f"needs 3 finite entries (xy, xz, yz), got {tilts}")
        if len(lengths) == 2 and (tilts[1] or tilts[2]):
            raise ParameterError("box.tilts", "xz and yz must be 0 in 2D")
        origin = (0.0,) * len(lengths) if self.origin is None else tuple(map(float, self.origin))
        if len(origin) != len(lengths):
            raise ParameterError("box.origin", f"needs {len(lengths)} entries, got {len(origin)}")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "tilts", tilts)
        object.__setattr__(self, "origin", origin)

    @property
    def dim(self) -> int:
        return len(self.lengths)

    @property
    def matrix(self) -> np.ndarray:
        """Cell matrix H (dim x dim); columns are the periodic translation vectors."""
        xy, xz, yz = self.tilts
        if self.dim == 2:
            return np.array([[self.lengths[0], xy], [0.0, self.lengths[1]]])
        lx, ly, lz = self.lengths
        return np.array([[lx, xy, xz], [0.0, ly, yz], [0.0, 0.0, lz]])

    @property
    def volume(self) -> float:
        """Area in 2D, volume in 3D."""
        return float(np.prod(self.lengths))

    @property
    def min_width(self) -> float:
        """Smallest distance between opposite faces of the cell."""
        h = self.matrix
        hinv = np.linalg.inv(h)
        return float(1.0 / np.linalg.norm(hinv, axis=1).max())

    @property
    def shear_tilt(self) -> float:
        """The tilt driven by simple shear: xy in 2D, xz in 3D."""
        return self.tilts[0] if self.dim == 2 else self.tilts[1]

    @property
    def gradient_length(self) -> float:
        """Box length along the shear gradient: Ly in 2D, Lz in 3D."""
        return self.lengths[SHEAR_TILT[self.dim][2]]

    def with_shear_tilt(self, tilt: float) -> "Box":
        """Copy of the box with the shear tilt replaced."""
        xy, xz, yz = self.tilts
        tilts = (tilt, xz, yz) if self.dim == 2 else (xy, tilt, yz)
        return Box(self.lengths, tilts, self.origin)

    def minimum_image(self, vectors: np.ndarray) -> np.ndarray:
        """Minimum-image form of separation vectors, shape (..., dim)."""
        h = self.matrix
        s = np.linalg.solve(h, np.asarray(vectors, dtype=float).T).T
        s -= np.round(s)
        return s @ h.T

    def wrap(self, positions: np.ndarray) -> np.ndarray:
        """Positions mapped into the primary cell [origin, origin + H)."""
        h = self.matrix
        o = np.asarray(self.origin)
        s = np.linalg.solve(h, (np.asarray(positions, dtype=float) - o).T).T
        s -= np.floor(s)
        s[s >= 1.0] = 0.0
        return s @ h.T + o


@dataclass(frozen=True, eq=False)
class Network:
    """A periodic network of harmonic bonds: the one system object that generators return
    and the data-file writer, the engines and the reference consume. Immutable.

    Parameters
    ----------
    positions : (N, dim) array
        Node coordinates (length units).
    box : Box
        The periodic box; bond vectors are its minimum images.
    bonds : (Nb, 2) int array
        Node indices (0-based) of each bond.
    rest_lengths : (Nb,) array
        Rest length l0 of each bond, its stress-free length as built (length units).
    fibers : (Nb,) int array, optional
        Fiber id of each bond, ``NO_FIBER`` (-1) for a bond of no fiber (default: none).

    Raises
    ------
    ParameterError
        A wrong shape, non-finite positions, a node index out of range, a bond joining a node
        to itself, a rest length not finite and > 0, or a bond spanning half a box period or
        more (the minimum-image convention).
    """

    positions: np.ndarray
    box: Box
    bonds: np.ndarray
    rest_lengths: np.ndarray
    fibers: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self):
        pos = np.array(self.positions, dtype=float)
        dim = self.box.dim
        if pos.ndim != 2 or pos.shape[1] != dim:
            raise ParameterError("positions", f"must have shape (N, {dim}), got {pos.shape}")
        if not np.isfinite(pos).all():
            raise ParameterError("positions", "must be finite")
        bonds = np.array(self.bonds, dtype=np.int64).reshape(-1, 2) if len(self.bonds) else \
            np.zeros((0, 2), dtype=np.int64)
        if bonds.size and (bonds.min() < 0 or bonds.max() >= len(pos)):
            raise ParameterError("bonds", f"node indices must be in [0, {len(pos) - 1}]")
        if bonds.size and (bonds[:, 0] == bonds[:, 1]).any():
            raise ParameterError("bonds", "a bond cannot join a node to itself")
        rest = np.array(self.rest_lengths, dtype=float).reshape(-1)
        if rest.shape != (len(bonds),):
            raise ParameterError("rest_lengths", f"must have shape ({len(bonds)},), got {rest.shape}")
        if rest.size and (not np.isfinite(rest).all() or rest.min() <= 0):
            raise ParameterError("rest_lengths", "must be finite and > 0")
        if rest.size:
            # minimum image is unambiguous while l0 * u stays inside half a period along every
            # cell axis (u: the bond's direction, from the minimum-image vector)
            vec = self.box.minimum_image(pos[bonds[:, 1]] - pos[bonds[:, 0]])
            norm = np.linalg.norm(vec, axis=1, keepdims=True)
            unit = np.divide(vec, norm, out=np.zeros_like(vec), where=norm > 0)
            reach = rest * np.abs(np.linalg.solve(self.box.matrix, unit.T)).max(axis=0)
            if (reach >= 0.5).any():
                b = int(np.argmax(reach))
                raise ParameterError(
                    "rest_lengths",
                    f"bond {b} (l0 = {rest[b]:.6g}) spans {reach[b]:.3f} box periods; bonds must "
                    "span less than half a period (minimum-image convention): use a larger box")
        fibers = np.full(len(bonds), NO_FIBER, dtype=np.int64) if self.fibers is None else \
            np.array(self.fibers, dtype=np.int64).reshape(-1)
        if fibers.shape != (len(bonds),):
            raise ParameterError("fibers", f"must have shape ({len(bonds)},), got {fibers.shape}")
        for name, arr in (("positions", pos), ("bonds", bonds), ("rest_lengths", rest),
                          ("fibers", fibers)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # -- sizes -------------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.box.dim

    @property
    def n_nodes(self) -> int:
        return len(self.positions)

    @property
    def n_bonds(self) -> int:
        return len(self.bonds)

    def degree(self) -> np.ndarray:
        """Number of bonds at each node, shape (N,)."""
        return np.bincount(self.bonds.ravel(), minlength=self.n_nodes)

    @property
    def z(self) -> float:
        """Average connectivity z = 2 Nb / N over nodes with at least one bond."""
        return connectivity(self.n_bonds, int((self.degree() > 0).sum()))

    @property
    def z_crosslinks(self) -> float:
        """Connectivity over crosslinks, degree-2 nodes contracted
        (:func:`lmpfiber.physics.conventions.crosslink_connectivity`; the Mikado convention)."""
        deg = self.degree()
        return crosslink_connectivity(self.n_bonds, int((deg > 0).sum()), int((deg == 2).sum()))

    @property
    def length_density(self) -> float:
        """rho = sum of rest lengths / box volume (length^(1-dim)), the normalization of K_c
        in the paper's Fig. 7b."""
        return float(self.rest_lengths.sum() / self.box.volume)

    # -- geometry ----------------------------------------------------------------------------
    def bond_vectors(self, positions: np.ndarray | None = None, box: Box | None = None) -> np.ndarray:
        """Minimum-image vectors r_j - r_i of all bonds, shape (Nb, dim)."""
        pos = self.positions if positions is None else positions
        box = self.box if box is None else box
        return box.minimum_image(pos[self.bonds[:, 1]] - pos[self.bonds[:, 0]])

    def bond_lengths(self, positions: np.ndarray | None = None, box: Box | None = None) -> np.ndarray:
        return np.linalg.norm(self.bond_vectors(positions, box), axis=1)

    def angle_bonds(self) -> np.ndarray:
        """Pairs of bond indices (b1, b2) of consecutive bonds of one fiber, shape (Na, 2).

        Two bonds of the same fiber that share a node are consecutive; pairs are ordered by
        (fiber, shared node)."""
        has = np.flatnonzero(self.fibers != NO_FIBER)
        if not has.size:
            return np.zeros((0, 2), dtype=np.int64)
        bond = np.r_[has, has]
        node = np.r_[self.bonds[has, 0], self.bonds[has, 1]]
        fiber = self.fibers[bond]
        order = np.lexsort((bond, node, fiber))
        bond, node, fiber = bond[order], node[order], fiber[order]
        same = (fiber[1:] == fiber[:-1]) & (node[1:] == node[:-1])
        if (same[1:] & same[:-1]).any():
            raise ParameterError("fibers", "a fiber passes a node more than once")
        first = np.flatnonzero(same)
        return np.stack([bond[first], bond[first + 1]], axis=1)

    def angles(self) -> np.ndarray:
        """Triplets (i, j, k) of consecutive bonds i-j, j-k of one fiber, shape (Na, 3);
        j is the shared node (see :meth:`angle_bonds`)."""
        pairs = self.angle_bonds()
        b1, b2 = self.bonds[pairs[:, 0]], self.bonds[pairs[:, 1]]
        j = np.where((b1[:, 0] == b2[:, 0]) | (b1[:, 0] == b2[:, 1]), b1[:, 0], b1[:, 1])
        i = np.where(b1[:, 0] == j, b1[:, 1], b1[:, 0])
        k = np.where(b2[:, 0] == j, b2[:, 1], b2[:, 0])
        return np.stack([i, j, k], axis=1)

    # -- derived networks --------------------------------------------------------------------
    def subset(self, keep_bonds: np.ndarray) -> "Network":
        """Network with only the bonds selected by a boolean mask; unbonded nodes are dropped."""
        keep_bonds = np.asarray(keep_bonds, dtype=bool)
        if keep_bonds.shape != (self.n_bonds,):
            raise ParameterError("keep_bonds", f"must have shape ({self.n_bonds},)")
        bonds = self.bonds[keep_bonds]
        used = np.zeros(self.n_nodes, dtype=bool)
        used[bonds.ravel()] = True
        new_index = np.cumsum(used) - 1
        return Network(self.positions[used], self.box, new_index[bonds],
                       self.rest_lengths[keep_bonds], self.fibers[keep_bonds])

    def with_positions(self, positions: np.ndarray, box: Box | None = None) -> "Network":
        """Same topology and rest lengths, new positions (and box)."""
        return Network(positions, self.box if box is None else box, self.bonds,
                       self.rest_lengths, self.fibers)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Network):
            return NotImplemented
        return (self.box == other.box and self.positions.shape == other.positions.shape
                and np.array_equal(self.positions, other.positions)
                and np.array_equal(self.bonds, other.bonds)
                and np.array_equal(self.rest_lengths, other.rest_lengths)
                and np.array_equal(self.fibers, other.fibers))

    def __repr__(self) -> str:
        return (f"Network(dim={self.dim}, nodes={self.n_nodes}, bonds={self.n_bonds}, "
                f"z={self.z:.4f}, box={self.box.lengths})")
