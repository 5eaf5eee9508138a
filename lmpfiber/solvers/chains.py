"""Chains of 2-coordinated nodes reduced to one-sided springs (ropes), for kappa = 0.

Without bending, a chain of bonds with rest lengths l_1 .. l_n (n >= 2) whose inner nodes
have no other bond is, at its energy minimum over the inner nodes, a rope between its end
nodes: with d the end-to-end distance and L = sum l_i, E = mu/2 (d - L)^2 / L for d > L (the
bonds in series, collinear, each stretched by the same tension mu (d - L) / L) and E = 0 for
d <= L (the chain folds with every bond at its rest length, possible while d >= 2 max l_i - L).
A rope is the harmonic bond of :mod:`.energy` with rest length L, cut to zero in compression;
its Hessian block is the bond's in tension and zero in compression.

Minimizing over the end (junction) nodes only removes the near-zero, often negative, curvature
of slightly compressed chains (W = 100 triangular z = 3.3: a quarter of the nodes are
2-coordinated): the reduced energy has no buckling mode. :func:`reduce_chains` gives the
reduced problem at a fixed box, :meth:`ChainReduction.expand` puts the inner nodes back at the
chains' minima, where their forces vanish and the end nodes' forces are the ropes' (to
round-off), so a state's force on the full network is its force on the reduced one.

A rope's energy has a kink at d = L, where Newton's quadratic model fails: near gamma_c many
chains are nearly straight (W = 36, a sweep state 5e-6 past gamma_c: 17 of 230 chains within
1e-7 of their contour), and with every chain a rope the polish took 42 iterations where the
full network took 3; chains near their kink therefore stay explicit (``straight``).
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..physics.network import Box, Network
from ..physics.energy import (ROUND_OFF_ALLOWANCE, HessianPattern, energy_and_gradient, energy_change, hessian_blocks, last_two)


@dataclass(frozen=True)
class ChainTopology:
    """The chains of a network: a property of its bonds only, computed once per network.

    kept         (M,) indices of the nodes kept as degrees of freedom, increasing: degree
                 != 2, and the 2-coordinated nodes of rings with no junction, of loops from a
                 junction back to itself that do not wind around the box, and of chains left
                 explicit (:meth:`select`)
    direct       (Nd,) the bonds between kept nodes
    ends         (Nc, 2) end nodes (network indices) of each chain, in walking order
    chain_bonds  bond indices of all chains, chain after chain, in walking order
    signs        (len(chain_bonds),) +1 where the walk runs a bond from its node 0 to its
                 node 1, -1 otherwise
    starts       (Nc + 1,) offsets of each chain in chain_bonds
    inner        inner nodes of all chains, chain after chain (n - 1 per chain of n bonds)
    """

    kept: np.ndarray
    direct: np.ndarray
    ends: np.ndarray
    chain_bonds: np.ndarray
    signs: np.ndarray
    starts: np.ndarray
    inner: np.ndarray

    @classmethod
    def of(cls, network: Network) -> "ChainTopology":
        """The topology of ``network``, reused while the same network is passed again."""
        last = getattr(_cache, "last", None)
        if last is not None and last[0]() is network:
            return last[1]
        found = cls._walk(network)
        _cache.last = (weakref.ref(network), found)
        return found

    def select(self, chains: np.ndarray) -> "ChainTopology":
        """The topology with only the chains where ``chains`` (bool, per chain) is True; the
        others' inner nodes are kept and their bonds direct."""
        counts = np.diff(self.starts)
        on_bond = np.repeat(chains, counts)
        on_node = np.repeat(chains, counts - 1)
        return ChainTopology(
            kept=np.sort(np.r_[self.kept, self.inner[~on_node]]),
            direct=np.sort(np.r_[self.direct, self.chain_bonds[~on_bond]]),
            ends=self.ends[chains], chain_bonds=self.chain_bonds[on_bond],
            signs=self.signs[on_bond], starts=np.r_[0, np.cumsum(counts[chains])],
            inner=self.inner[on_node])

    @classmethod
    def _walk(cls, network: Network) -> "ChainTopology":
        bonds = np.asarray(network.bonds)
        degree = network.degree()
        vectors, l0 = network.bond_vectors(), network.rest_lengths
        # incident bonds of every node: node -> list of bond indices
        incident: list[list[int]] = [[] for _ in range(network.n_nodes)]
        for b, (i, j) in enumerate(bonds.tolist()):
            incident[i].append(b)
            incident[j].append(b)
        in_chain = np.zeros(network.n_bonds, dtype=bool)
        ends, chain_bonds, signs, starts, inner = [], [], [], [0], []
        for a in np.flatnonzero(degree != 2).tolist():
            for b0 in incident[a]:
                if in_chain[b0]:
                    continue
                node, b, walk, walk_signs, walk_nodes = a, b0, [], [], []
                while True:
                    i, j = bonds[b]
                    walk.append(b)
                    walk_signs.append(1 if i == node else -1)
                    node = j if i == node else i
                    if degree[node] != 2:
                        break
                    walk_nodes.append(node)
                    b = incident[node][0] if incident[node][1] == b else incident[node][1]
                if len(walk) < 2:
                    continue  # a bond between two junctions stays a bond
                if node == a and not np.any(np.abs(
                        vectors[walk].T @ np.array(walk_signs)) > 0.5 * l0[walk].min()):
                    continue  # a closed loop at one node (no winding) is not a rope: kept
                in_chain[walk] = True
                ends.append((a, node))
                chain_bonds += walk
                signs += walk_signs
                inner += walk_nodes
                starts.append(len(chain_bonds))
        dropped = np.zeros(network.n_nodes, dtype=bool)
        dropped[inner] = True
        return cls(kept=np.flatnonzero(~dropped), direct=np.flatnonzero(~in_chain),
                   ends=np.array(ends, dtype=np.int64).reshape(-1, 2),
                   chain_bonds=np.array(chain_bonds, dtype=np.int64),
                   signs=np.array(signs, dtype=float), starts=np.array(starts, dtype=np.int64),
                   inner=np.array(inner, dtype=np.int64))


_cache = threading.local()


@dataclass(frozen=True)
class ChainReduction:
    """A network at a fixed box with its chains replaced by ropes (:func:`reduce_chains`).

    The reduced positions x are those of ``topology.kept``, flat (M*dim,). Its elements are
    the direct bonds, then one rope per chain; an element's vector is x_j - x_i + shift, with
    ``shifts`` the periodic lattice vectors that make it the bond's minimum image (direct
    bonds) or the sum of the chain's bond vectors (ropes) at the positions reduced.
    """

    network: Network
    box: Box
    topology: ChainTopology
    elements: np.ndarray      # (Ne, 2) in reduced node indices
    rest_lengths: np.ndarray  # (Ne,) l0 of a direct bond, L = sum l0 of a chain
    rope: np.ndarray          # (Ne,) True for the ropes
    shifts: np.ndarray        # (Ne, dim)
    positions: np.ndarray     # (N, dim) the full positions reduced (inner nodes' reference)

    @property
    def x(self) -> np.ndarray:
        """Reduced flat positions of the state reduced."""
        return self.positions[self.topology.kept].ravel()

    def geometry(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element vectors (Ne, dim) and lengths (Ne,) at reduced positions ``x``."""
        p = x.reshape(-1, self.network.dim)
        r = p[self.elements[:, 1]] - p[self.elements[:, 0]] + self.shifts
        return r, np.linalg.norm(r, axis=1)

    def _rest(self, length: np.ndarray) -> np.ndarray:
        """Rest lengths with each slack rope's set to its length (no tension, no energy)."""
        return np.where(self.rope & (length <= self.rest_lengths), length, self.rest_lengths)

    def objective(self, mu: float) -> tuple[Callable, Callable, Callable]:
        """``(fun, hess, change)`` of the reduced energy on reduced flat positions, as
        :func:`.engine.newton_polish` takes them (see :func:`.engine.objective`)."""
        dim, n = self.network.dim, len(self.topology.kept)
        pattern = HessianPattern(n, dim, self.elements)
        geometry = last_two(self.geometry)

        def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
            r, length = geometry(x)
            e, g = energy_and_gradient(x.reshape(n, dim), self.box, self.elements,
                                       self._rest(length), mu, geometry=(r, length))
            return e, g.ravel()

        def hess(x: np.ndarray) -> sp.spmatrix:
            r, length = geometry(x)
            k = hessian_blocks(x.reshape(n, dim), self.box, self.elements, self._rest(length),
                               mu, geometry=(r, length))
            k[self.rope & (length <= self.rest_lengths)] = 0.0
            return pattern(k)

        def change(x: np.ndarray, step: np.ndarray) -> tuple[float, float]:
            r, length = geometry(x)
            s = step.reshape(n, dim)
            new = np.linalg.norm(r + s[self.elements[:, 1]] - s[self.elements[:, 0]], axis=1)
            taut = ~self.rope | ((length > self.rest_lengths) & (new > self.rest_lengths))
            de, tol = energy_change(x.reshape(n, dim), self.box, self.elements[taut],
                                    self.rest_lengths[taut], step.reshape(n, dim), mu,
                                    geometry=(r[taut], length[taut]))
            # a rope that goes slack or taut: the difference of its two (small) energies
            cross = ~taut & ((length > self.rest_lengths) | (new > self.rest_lengths))
            stretch = np.maximum(np.c_[length[cross], new[cross]] - self.rest_lengths[cross, None],
                                 0.0)
            e_rope = 0.5 * mu * stretch ** 2 / self.rest_lengths[cross, None]
            de += float(np.sum(e_rope[:, 1] - e_rope[:, 0]))
            tol += ROUND_OFF_ALLOWANCE * float(np.finfo(float).eps) * float(e_rope.sum())
            return de, tol

        return fun, hess, change

    def expand(self, x: np.ndarray) -> tuple[np.ndarray, int]:
        """Full positions (N, dim) from reduced flat positions ``x``, and the number of chains
        not laid out: kept nodes at ``x``, each chain's inner nodes at its minimum (collinear
        at equal tension if taut, every bond at its rest length along an arc if slack, in the
        plane of the chain's present bend), each within half a box period of where it was
        reduced. A slack chain whose arc has no solution (below its reach d >= 2 max l0 - L,
        or unequal bonds near it) keeps its inner nodes where they were."""
        top, net = self.topology, self.network
        dim = net.dim
        out = self.positions.copy()
        out[top.kept] = x.reshape(-1, dim)
        if len(top.ends) == 0:
            return out, 0
        r, length = self.geometry(x)
        ropes = np.flatnonzero(self.rope)
        r, d, total = r[ropes], length[ropes], self.rest_lengths[ropes]
        l0 = net.rest_lengths[top.chain_bonds]
        counts = np.diff(top.starts)
        chain_of = np.repeat(np.arange(len(counts)), counts)
        before = _chain_cumsum(l0, top.starts) - l0  # rest length before each bond
        u = r / np.where(d > 0, d, 1.0)[:, None]
        # bond directions: along u if taut; at angle phi = theta (c - c0) from u in the plane
        # (u, v) if slack, with c = 1 - 2 (arc length at the bond's middle) / L
        slack = d < total
        phi, laid = np.zeros(len(l0)), np.ones(len(d), dtype=bool)
        if slack.any():
            c = 1.0 - 2.0 * (before + 0.5 * l0) / total[chain_of]
            phi, laid = _arc_angles(l0, c, d, total, slack, chain_of, top.starts)
        v = self._bend_planes(u, chain_of)
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        stretch = np.where(slack, 1.0, d / total)[chain_of]
        seg = (stretch * l0)[:, None] * (cos * u[chain_of] + sin * v[chain_of])
        # node after each bond: the chain start plus the segments so far (the last is the end)
        # (summed within each chain: a running sum over all chains grows with their number,
        # W = 100: inner-node force 2-norm 2.9e-12 from its round-off against 2.5e-13)
        start = out[top.ends[:, 0]][chain_of]
        offset = _chain_cumsum(seg, top.starts)
        mask = np.ones(len(l0), dtype=bool)
        mask[top.starts[1:] - 1] = False
        mask &= np.repeat(laid, counts)
        old = self.positions[top.inner[np.repeat(laid, counts - 1)]]
        new = start[mask] + offset[mask]
        out[top.inner[np.repeat(laid, counts - 1)]] = old + self.box.minimum_image(new - old)
        return out, int(np.sum(~laid))

    def _bend_planes(self, u: np.ndarray, chain_of: np.ndarray) -> np.ndarray:
        """A unit vector normal to each rope's direction u: towards the chain's present middle
        (in 2D the in-plane normal on that side)."""
        top = self.topology
        b = self.network.bond_vectors(self.positions, self.box)[top.chain_bonds]
        b = b * top.signs[:, None]
        counts = np.diff(top.starts)
        # the chain's mean offset from its start, minus its part along u
        mean = np.add.reduceat(_chain_cumsum(b, top.starts), top.starts[:-1],
                               axis=0) / counts[:, None]
        w = mean - np.einsum("ca,ca->c", mean, u)[:, None] * u
        if u.shape[1] == 2:
            normal = np.c_[-u[:, 1], u[:, 0]]
            side = np.where(np.einsum("ca,ca->c", w, normal) < 0, -1.0, 1.0)
            return side[:, None] * normal
        size = np.linalg.norm(w, axis=1)
        flat = size < 1e-12 * np.linalg.norm(mean, axis=1).clip(1.0)
        # any normal where the chain is straight: u x (the axis least along u)
        axis = np.eye(3)[np.argmin(np.abs(u), axis=1)]
        w[flat] = np.cross(u[flat], axis[flat])
        return w / np.linalg.norm(w, axis=1)[:, None]


def _chain_cumsum(values: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Running sums of ``values`` (rows, chain after chain) restarted at each chain's start."""
    out = np.array(values, dtype=float)
    counts = np.diff(starts)
    for k in range(1, int(counts.max(initial=0))):
        at = starts[:-1][counts > k] + k
        out[at] += out[at - 1]
    return out


def _arc_angles(l0: np.ndarray, c: np.ndarray, d: np.ndarray, total: np.ndarray,
                slack: np.ndarray, chain_of: np.ndarray, starts: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Bond angles phi = theta (c - c0) (radians) that close each slack chain at distance d
    with every bond at rest: sum l0 cos phi = d and sum l0 sin phi = 0, solved by Newton in
    (theta, c0) per chain to round-off; 0 on the taut chains. Also whether each chain was
    solved (False where the two-parameter arc does not reach: below the chain's reach, or
    with unequal bonds up to ~15 % of the way from it to L)."""
    def sums(w):
        return np.add.reduceat(w, starts[:-1])

    ratio = np.clip(d / total, 0.0, 1.0)
    theta = np.where(slack, np.minimum(np.sqrt(6.0 * (1.0 - ratio)), 0.99 * np.pi), 0.0)
    c0 = np.zeros(len(d))
    for _ in range(60):
        a = c - c0[chain_of]
        phi = theta[chain_of] * a
        lc, ls = l0 * np.cos(phi), l0 * np.sin(phi)
        f1, f2 = sums(lc) - d, sums(ls)
        j11, j12 = -sums(ls * a), theta * sums(ls)
        j21, j22 = sums(lc * a), -theta * sums(lc)
        det = j11 * j22 - j12 * j21
        ok = slack & (np.abs(det) > 0)
        dt = np.where(ok, (f1 * j22 - f2 * j12) / np.where(ok, det, 1.0), 0.0)
        dc = np.where(ok, (j11 * f2 - j21 * f1) / np.where(ok, det, 1.0), 0.0)
        theta, c0 = theta - dt, c0 - dc
        if np.all(np.abs(f1[slack]) + np.abs(f2[slack]) <= 4 * np.finfo(float).eps * total[slack]):
            break
    laid = ~slack | (np.abs(f1) + np.abs(f2) <= 1e-13 * total)
    return np.where(slack[chain_of], theta[chain_of] * (c - c0[chain_of]), 0.0), laid


def reduce_chains(network: Network, positions: np.ndarray, box: Box, *,
                  straight: float = 0.0) -> ChainReduction:
    """The network at ``box`` and full ``positions`` (N, dim) reduced to its kept nodes, with
    its direct bonds and one rope per chain of 2-coordinated nodes (kappa = 0 only). Chains
    whose end-to-end distance d is within ``straight`` x L of their contour L stay explicit:
    a rope there sits at its kink, where its Hessian jumps."""
    pos = np.array(positions, dtype=float)
    b = network.bond_vectors(pos, box)
    l0 = network.rest_lengths
    top = ChainTopology.of(network)
    if len(top.ends):
        vectors = np.add.reduceat(b[top.chain_bonds] * top.signs[:, None], top.starts[:-1],
                                  axis=0)
        contour = np.add.reduceat(l0[top.chain_bonds], top.starts[:-1])
        far = np.abs(np.linalg.norm(vectors, axis=1) - contour) >= straight * contour
        if not far.all():
            top = top.select(far)
            vectors, contour = vectors[far], contour[far]
    else:
        vectors, contour = np.zeros((0, network.dim)), np.zeros(0)
    index = np.full(network.n_nodes, -1, dtype=np.int64)
    index[top.kept] = np.arange(len(top.kept))
    pairs = np.r_[np.asarray(network.bonds)[top.direct], top.ends]
    vectors = np.r_[b[top.direct], vectors]
    # element vector = x_j - x_i + shift, shift a lattice vector (exact: whole periods)
    h = box.matrix
    periods = np.round(np.linalg.solve(h, (vectors - (pos[pairs[:, 1]] - pos[pairs[:, 0]])).T).T)
    return ChainReduction(network=network, box=box, topology=top, elements=index[pairs],
                          rest_lengths=np.r_[l0[top.direct], contour],
                          rope=np.r_[np.zeros(len(top.direct), bool), np.ones(len(top.ends), bool)],
                          shifts=periods @ h.T, positions=pos)
