"""Model-agnostic random dilution, dangling-bond pruning and fiber-chain merging of a
:class:`Network`.

Connectivity is z = 2 Nb / N over nodes that carry at least one bond (:attr:`Network.z`).
A *dangling* bond is one with an end node of degree 1; pruning removes it, which can leave a
new degree-1 node, so pruning runs as a cascade until no node has degree 1.

A *chain node* has degree 2 and its two bonds are collinear consecutive bonds of one fiber: it
sits inside a straight fiber and crosslinks nothing. :func:`merge_collinear` replaces each
chain of such bonds by one bond with the summed rest length, which is exact for central forces
(springs mu/l1 and mu/l2 in series are the spring mu/(l1 + l2)). Only models whose bonds are
"fiber segments between consecutive crosslinks" (Mikado) merge; the lattices count every node.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..physics.conventions import connectivity, crosslink_connectivity
from ..errors import ParameterError
from ..physics.network import Network

#: Connectivity below which no network without dangling bonds exists (z = 2: closed loops).
Z_FLOOR = 2.0
#: Largest relative shortfall (l1 + l2 - chord) / (l1 + l2) of two bonds counted as collinear.
COLLINEAR_TOL = 1e-12


def _collinear_pairs(network: Network) -> np.ndarray:
    """Rows (node, bond, bond) of consecutive fiber bonds that are collinear at their shared
    node (the merged bond would be stress free to :data:`COLLINEAR_TOL`), shape (M, 3)."""
    pairs, triplets = network.angle_bonds(), network.angles()
    pos = network.positions
    a = network.box.minimum_image(pos[triplets[:, 0]] - pos[triplets[:, 1]])
    b = network.box.minimum_image(pos[triplets[:, 2]] - pos[triplets[:, 1]])
    total = np.linalg.norm(a, axis=1) + np.linalg.norm(b, axis=1)
    straight = total - np.linalg.norm(b - a, axis=1) <= COLLINEAR_TOL * total
    return np.column_stack([triplets[straight, 1], pairs[straight]])


def merge_collinear(network: Network) -> Network:
    """Replace every chain of collinear fiber bonds through degree-2 nodes by one bond.

    The merged bond joins the chain's end nodes (crosslinks of degree != 2, or degree-2 nodes
    where two fibers meet at an angle), keeps the fiber id, and has the summed rest length;
    the chain nodes are dropped (indices renumbered). Total rest length is conserved.
    Raises :class:`ParameterError` (name ``"fibers"``) for a closed ring of chain nodes.
    """
    rows = _collinear_pairs(network)
    rows = rows[network.degree()[rows[:, 0]] == 2]
    if not len(rows):
        return network
    nb = network.n_bonds
    link = coo_matrix((np.ones(len(rows)), (rows[:, 1], rows[:, 2])), shape=(nb, nb))
    n_chains, chain = connected_components(link, directed=False)
    inner = np.zeros(network.n_nodes, dtype=bool)
    inner[rows[:, 0]] = True
    ends, of = network.bonds.ravel(), np.repeat(chain, 2)
    outer = ~inner[ends]
    ends, of = ends[outer], of[outer]
    if (np.bincount(of, minlength=n_chains) != 2).any():
        raise ParameterError("fibers", "a closed ring of collinear fiber bonds through degree-2 "
                                       "nodes cannot be merged into one bond")
    bonds = ends[np.argsort(of, kind="stable")].reshape(-1, 2)
    fibers = np.empty(n_chains, dtype=np.int64)
    fibers[chain] = network.fibers
    rest = np.bincount(chain, weights=network.rest_lengths, minlength=n_chains)
    index = np.cumsum(~inner) - 1
    return Network(network.positions[~inner], network.box, index[bonds], rest, fibers)


class _Graph:
    """Incremental degree/adjacency bookkeeping for removing bonds with their dangling cascade.

    With ``crosslinks``, ``z`` and ``size`` count crosslinks only: degree-2 nodes are contracted
    (:func:`~lmpfiber.physics.conventions.crosslink_connectivity`).
    """

    def __init__(self, network: Network, crosslinks: bool = False):
        bonds = network.bonds
        deg = network.degree()
        bond_of_end = np.argsort(bonds.ravel(), kind="stable") // 2
        self.adj = [a.tolist() for a in np.split(bond_of_end, np.cumsum(deg)[:-1])]
        self.ends = bonds.tolist()
        self.deg = deg.tolist()
        self.alive = [True] * len(bonds)
        self.n_bonds = len(bonds)
        self.n_nodes = int((deg > 0).sum())
        self.crosslinks = crosslinks
        self.n_degree2 = int((deg == 2).sum())

    @property
    def size(self) -> int:
        """Number of bonded nodes (crosslinks only, with ``crosslinks``)."""
        return self.n_nodes - self.n_degree2 if self.crosslinks else self.n_nodes

    @property
    def z(self) -> float:
        if self.crosslinks:
            return crosslink_connectivity(self.n_bonds, self.n_nodes, self.n_degree2)
        return connectivity(self.n_bonds, self.n_nodes)

    def _set_degree(self, v: int, d: int) -> None:
        self.n_degree2 += (d == 2) - (self.deg[v] == 2)
        self.n_nodes += (d > 0) - (self.deg[v] > 0)
        self.deg[v] = d

    def remove(self, bonds: list[int], cascade: bool = True) -> list[int]:
        """Remove ``bonds`` and (``cascade``) the dangling cascade they create; return every
        removed bond."""
        removed = []
        stack = list(bonds)
        while stack:
            b = stack.pop()
            if not self.alive[b]:
                continue
            self.alive[b] = False
            self.n_bonds -= 1
            removed.append(b)
            for v in self.ends[b]:
                self._set_degree(v, self.deg[v] - 1)
                if cascade and self.deg[v] == 1:
                    stack.extend(c for c in self.adj[v] if self.alive[c])
        return removed

    def restore(self, removed: list[int]) -> None:
        """Undo :meth:`remove`."""
        for b in removed:
            self.alive[b] = True
            self.n_bonds += 1
            for v in self.ends[b]:
                self._set_degree(v, self.deg[v] + 1)

    def prune(self) -> None:
        """Remove every dangling bond (full cascade)."""
        self.remove([b for v, d in enumerate(self.deg) if d == 1 for b in self.adj[v]])


def prune_dangling(network: Network) -> Network:
    """Remove dangling bonds iteratively (full cascade), then drop unbonded nodes.

    The result has no node of degree 1; node indices are renumbered (see :meth:`Network.subset`).
    """
    graph = _Graph(network)
    graph.prune()
    return network.subset(np.array(graph.alive, dtype=bool))


def dilute(network: Network, *, z: float, rng: np.random.Generator,
           crosslinks: bool = False, prune_after: bool = False) -> Network:
    """Randomly remove bonds until the connectivity reaches ``z``; the result has no dangling bonds.

    z is :attr:`Network.z` (2 Nb / N over bonded nodes), or with ``crosslinks`` the
    connectivity over crosslinks, :attr:`Network.z_crosslinks` (degree-2 nodes contracted;
    N below is then the number of crosslinks). With ``prune_after`` the bonds are cut in the
    paper's order (:func:`_cut_then_prune`): z is reached before the dangling bonds are
    pruned, and the final connectivity lies above it.

    Existing dangling bonds are pruned first. Then, one at a time, a random bond is removed
    together with the dangling cascade it creates (rather than diluting first and pruning
    afterwards, which overshoots the target). The final connectivity is within one bond of the
    target, |z_final - z| <= 2 / N_final: a candidate whose cascade would overshoot by more is
    skipped, and of the two states bracketing the target the nearer one is returned.

    Raises :class:`ParameterError` (name ``"z"``) if z is outside (2, z_current], with z_current
    the connectivity after pruning (a network without dangling bonds has z >= 2, and z = 2 is
    closed loops, which carry no stress), if no sequence of removals reaches it, or if the
    dilution leaves no bond.
    """
    target = float(z)
    graph = _Graph(network, crosslinks)
    graph.prune()
    z_cur = graph.z
    if not Z_FLOOR < target <= z_cur:
        over = " over crosslinks" if crosslinks else ""
        raise ParameterError("z", f"target connectivity{over} must be in ({Z_FLOOR:g}, "
                                  f"{z_cur:.6g}] (a network without dangling bonds has z >= 2, "
                                  "z = 2 being closed loops; the top is the connectivity after "
                                  f"pruning dangling bonds), got {z!r}", value=z,
                             allowed=f"({Z_FLOOR:g}, {z_cur:.6g}]")
    diluted = (_cut_then_prune if prune_after else _cut_with_cascades)(network, graph, target,
                                                                         rng)
    if diluted.n_bonds == 0:
        raise ParameterError("z", f"dilution to z = {target:g} with dangling-bond pruning left "
                                  "no bond: ask for a higher z", value=z)
    return diluted


def _cut_then_prune(network: Network, graph: _Graph, target: float,
                    rng: np.random.Generator) -> Network:
    """The paper's order (Models: "we randomly cut bonds until the desired average
    connectivity z < z_c is reached. Any remaining dangling bonds are removed"): bonds are cut
    one at a time in random order (the order :func:`dilute` tries them in), without their
    dangling cascade, until z reaches ``target`` (of the two states around it, the nearer),
    then the dangling bonds are pruned; the final z lies above the target (triangular
    z = 3.3: ~3.43)."""
    for b in rng.permutation(len(graph.alive)):
        if not graph.alive[b]:
            continue
        before = graph.z
        removed = graph.remove([int(b)], cascade=False)
        if graph.z <= target:
            if target - graph.z > before - target:
                graph.restore(removed)
            break
    graph.prune()
    return network.subset(np.array(graph.alive, dtype=bool))

def _cut_with_cascades(network: Network, graph: _Graph, target: float,
                       rng: np.random.Generator) -> Network:
    """:func:`dilute` by removals with their dangling cascades, to within one bond of
    ``target`` (the docstring there)."""
    z_cur = graph.z

    def within(zz: float, n_nodes: int) -> bool:
        return n_nodes > 0 and abs(zz - target) <= 2.0 / n_nodes

    # random order of candidates; skipped ones are retried after later removals succeeded
    queue = [int(b) for b in rng.permutation(len(graph.alive))[::-1] if graph.alive[b]]
    skipped: list[int] = []
    progress = False
    while z_cur > target:
        if not queue:
            if not (progress and skipped):
                break
            queue, skipped, progress = skipped[::-1], [], False
        b = queue.pop()
        if not graph.alive[b]:
            continue
        n_cur = graph.size
        removed = graph.remove([b])
        z_new = graph.z
        if z_new > target:
            z_cur, progress = z_new, True
        elif within(z_new, graph.size) and (target - z_new <= z_cur - target
                                               or not within(z_cur, n_cur)):
            z_cur = z_new  # crossed the target onto the nearer admissible state
        else:
            graph.restore(removed)
            if within(z_cur, n_cur):
                break  # the current state is the nearer admissible one
            skipped.append(b)
    if not within(z_cur, graph.size):
        raise ParameterError("z", f"target connectivity {target:g} cannot be reached by random "
                                  f"dilution with dangling-bond pruning (stuck at "
                                  f"z = {z_cur:.6g} with {graph.size} nodes)")
    return network.subset(np.array(graph.alive, dtype=bool))
