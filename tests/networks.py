"""Small networks built by hand for the tests (no generator involved), and a shear engine
with a known answer (:class:`ThresholdEngine`)."""

from __future__ import annotations

import numpy as np

from lmpfiber import Box, Network
from lmpfiber.engines.base import StepResult
from lmpfiber.physics.shear import strained_box

SQRT3 = np.sqrt(3.0)


def triangular_lattice(W: int) -> Network:
    """Full periodic triangular lattice, W x W nodes, spacing 1: x = i + (j%2)/2, y = j sqrt3/2."""
    i, j = (a.ravel() for a in np.meshgrid(np.arange(W), np.arange(W), indexing="ij"))
    odd = j % 2

    def node(a, b):
        return (a % W) * W + b % W

    pos = np.stack([i + odd / 2.0, j * SQRT3 / 2.0], axis=1)
    bonds = np.concatenate([np.stack([node(i, j), node(i + 1, j)], 1),
                            np.stack([node(i, j), node(i - 1 + odd, j + 1)], 1),
                            np.stack([node(i, j), node(i + odd, j + 1)], 1)])
    return Network(pos, Box((W, W * SQRT3 / 2.0)), bonds, np.ones(len(bonds)))


def random_network(dim: int, seed: int = 0) -> Network:
    """Random nodes in a tilted box, bonds between near neighbours, rest lengths off by +-20 %
    (so the network is prestressed, with bonds in tension and in compression)."""
    rng = np.random.default_rng(seed)
    if dim == 2:
        box, n, cutoff = Box((5.0, 4.5), (0.7, 0.0, 0.0)), 30, 1.5
    else:
        box, n, cutoff = Box((4.0, 3.8, 4.2), (0.3, 0.7, -0.4)), 40, 1.4
    pos = rng.random((n, dim)) @ box.matrix.T
    i, j = np.triu_indices(n, 1)
    length = np.linalg.norm(box.minimum_image(pos[j] - pos[i]), axis=1)
    keep = length < cutoff
    rest = length[keep] * rng.uniform(0.8, 1.2, keep.sum())
    return Network(pos, box, np.stack([i[keep], j[keep]], 1), rest)


def diluted_lattice(W: int, keep_fraction: float, seed: int) -> Network:
    net = triangular_lattice(W)
    keep = np.random.default_rng(seed).random(net.n_bonds) < keep_fraction
    return net.subset(keep)


def args_of(net: Network) -> tuple:
    return net.box, net.bonds, net.rest_lengths


def deformed(positions: np.ndarray, box: Box, a: int, b: int, eps: float) -> tuple[np.ndarray, Box]:
    """Affine deformation F = 1 + eps e_a e_b^T (a <= b) of positions and cell (origin 0)."""
    f = np.eye(box.dim)
    f[a, b] += eps
    h = f @ box.matrix
    tilts = (h[0, 1], 0.0, 0.0) if box.dim == 2 else (h[0, 1], h[0, 2], h[1, 2])
    return positions @ f.T, Box(tuple(np.diag(h)), tilts)


def zigzag_chain(n: int = 8, a: float = 0.15, side: float = 4.0) -> Network:
    """A periodic chain of n bonds through the box along y, zig-zag with amplitude a: floppy
    until shear pulls it straight at gamma_c = sqrt((L_c/L_y)^2 - 1) (0.6 for the defaults)."""
    y = np.arange(n) * side / n
    x = 1.0 + a * (-1.0) ** np.arange(n)
    bonds = [(k, (k + 1) % n) for k in range(n)]
    rest = np.full(n, np.hypot(side / n, 2 * a))
    return Network(np.c_[x, y], Box((side, side)), bonds, rest)


def chain_stress(gamma: np.ndarray, net: Network) -> np.ndarray:
    """Exact sigma_xy of the taut chain: f gamma / (Lx sqrt(1 + gamma^2)), f = L/L_c - 1."""
    lx, ly = net.box.lengths
    length = ly * np.sqrt(1 + gamma ** 2)
    f = np.maximum(length / net.rest_lengths.sum() - 1.0, 0.0)
    return np.sign(gamma) * f * np.abs(gamma) / (lx * np.sqrt(1 + gamma ** 2))


class ThresholdEngine:
    """A shear engine without a minimizer, for protocol tests with a known answer:
    sigma_xy = s K_c(s) (|gamma| - gamma_c(s))+ for s = sign(gamma), plus a floppy residue
    s ``residue`` (1 - |gamma|) below gamma_c (largest at the first strain step); every
    relaxation converged. ``gamma_c`` and ``K_c`` map each direction (+1, -1) to its value."""

    mu, kappa = 1.0, 0.0

    def __init__(self, network: Network, gamma_c: dict, K_c: dict, residue: float = 0.0):
        self.network, self.gamma_c, self.K_c, self.residue = network, gamma_c, K_c, residue
        self.gamma = 0.0

    @property
    def box(self) -> Box:
        return strained_box(self.network.box, self.gamma)

    def relax(self, loosen: float = 1.0) -> StepResult:
        s = 1 if self.gamma >= 0 else -1
        excess = abs(self.gamma) - self.gamma_c[s]
        sigma = s * (self.K_c[s] * excess if excess > 0 else self.residue * (1 - abs(self.gamma)))
        return StepResult(self.gamma, 0.5 * sigma ** 2, (0.0, 0.0, 0.0, sigma, 0.0, 0.0),
                          3, 4, 1e-13, 1e-14, "exact", True)

    def step_to(self, gamma: float, loosen: float = 1.0) -> StepResult:
        self.restore_state(gamma)
        return self.relax(loosen)

    def positions(self) -> np.ndarray:
        """The affinely sheared nodes, x += gamma y."""
        return self.network.positions @ np.array([[1.0, 0.0], [self.gamma, 1.0]])

    def save_state(self) -> float:
        return self.gamma

    def restore_state(self, gamma: float) -> None:
        self.gamma = gamma
