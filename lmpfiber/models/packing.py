"""Jammed-packing-derived networks in 2D and 3D: contact networks of soft particles at jamming.

Lengths are in the units of the box side W. N = W^d frictionless particles, half small and
half large (diameter ratio 1.4), are placed uniformly at random in the periodic box of side W
and interact by the harmonic repulsion E = k (d_ij - r)^2 for r < d_ij (LAMMPS ``pair_style
harmonic/cut``, k = 1, d_ij the sum of the radii). The box is fixed; the particles are inflated
or deflated, i.e. the packing fraction phi is changed, and the energy is minimized by LAMMPS
(FIRE) at each phi (decks ``packing.lmp`` and ``packing_step.lmp``).

Jamming criterion: a state is *jammed* when its minimized energy per particle exceeds
:data:`E_JAMMED` and the contact network after rattler removal has non-zero linear bulk and
shear moduli (:func:`linear_moduli`; shear in x-y in 2D, x-z in 3D). phi is searched between an
unjammed and a jammed state until their difference is below :data:`PHI_TOL`; the network is the
contact network of the jammed end. Contacts are pairs with r < d_ij; rattlers, particles with
fewer than d + 1 contacts, are removed iteratively. The bonds are the contacts with rest length
= centre distance (stress free), so z ~ 2d (isostatic) plus a few contacts per system.

Search (see :func:`jam`): every trial deflates the current jammed end, and its minimization
stops as soon as the state is classified: unjammed once E/N < E_JAMMED, relaxed once the net
force is below :data:`F_REL` of the contact forces. Near jamming sqrt(E/N) is linear in phi,
so the next trial is aimed just above the jamming point extrapolated from the last two jammed
states (bisection when that fails). The final jammed state is relaxed to the force 2-norm
round-off floor before its contact network is taken.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import lsmr
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from ..physics.conventions import SHEAR_TILT
from ..errors import ConvergenceError, LammpsError, ParameterError
from ..engines.lammps.library import new_instance
from ..engines.lammps.decks import run_deck, set_variables
from ..physics.network import Box, Network
from .dilution import dilute, prune_dangling
from .registry import PRUNE_AFTER, Option, register

#: Large-to-small diameter ratio of the 50/50 bidisperse mixture.
RATIO = 1.4
#: Energy per particle (units of k l^2, l = 1 the mean particle spacing) above which a
#: minimized state counts as jammed; a minimization stops as soon as E/N falls below it.
E_JAMMED = 1e-16
#: The search stops when the jammed and unjammed packing fractions differ by less than this.
PHI_TOL = 1e-5
#: A modulus counts as non-zero above this fraction of its affine value.
MODULUS_TOL = 1e-8
#: A trial minimization stops as relaxed when the net-force 2-norm is below this fraction of
#: the contact-force 2-norm 2 sqrt(k E), E the total energy (dimensionless). Re-relaxing such
#: final states to the round-off floor kept their contact networks (3D W = 10, 4 seeds) or
#: changed a few contacts (2D W = 50: 6 of 4700 in 1 of 3 seeds), so the final state is relaxed
#: to the floor (the tolerance of every minimization before).
F_REL = 1e-6
#: Initial bracket of the packing fraction per dimension (random close packing ~0.84, ~0.64).
_PHI_BRACKET = {2: (0.70, 0.95), 3: (0.50, 0.80)}
#: FIRE (velocity Verlet) start timestep in units sqrt(m / k) and its cap as a multiple of it:
#: dt_max = 0.45, below the Verlet stability limit 2 / sqrt(lambda_max) of the contact Hessian,
#: 0.51-0.54 in 3D and 0.59-0.60 in 2D (lambda_max = 13.3-15.4 k/m and 11.0-11.6 k/m, measured
#: from phi_J to the top of the bracket). FIRE stalls at dt_max >= 0.54 with Verlet and
#: already at 0.40 with its default semi-implicit Euler (3D W = 10 near jamming).
_DT, _TMAX = 0.03, 15.0
#: Iteration and force-evaluation caps of one minimization.
_MAXITER, _MAXEVAL = 1_000_000, 2_000_000
#: Force 2-norm tolerance per sqrt(degree of freedom): about 10x the round-off floor.
_FTOL_PER_DOF = 2e-14
#: LAMMPS checks the stopping criteria of ``packing_step.lmp`` every this many iterations.
_HALT_EVERY = 10
#: A trial aims this fraction of the way from the extrapolated jamming point to the jammed end
#: (at least PHI_TOL / 4 above the extrapolation).
_APPROACH = 0.1


def _ball_volume(dim: int) -> float:
    """Volume of a ball of unit diameter: pi/4 (2D) or pi/6 (3D)."""
    return np.pi / 4 if dim == 2 else np.pi / 6


def small_diameter(phi: float, n_small: int, n_large: int, volume: float, dim: int) -> float:
    """Small-particle diameter that gives packing fraction ``phi`` in a box of ``volume``."""
    return (phi * volume / (_ball_volume(dim) * (n_small + n_large * RATIO ** dim))) ** (1 / dim)


def contacts(positions: np.ndarray, diameters: np.ndarray, W: float) -> np.ndarray:
    """Pairs (i < j) of overlapping particles, r_ij < (d_i + d_j)/2, in a periodic cube of side W."""
    pos = np.mod(positions, W)
    pos[pos >= W] = 0.0
    tree = cKDTree(pos, boxsize=W)
    pairs = tree.query_pairs(float(diameters.max()), output_type="ndarray")
    d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    d -= W * np.round(d / W)
    touch = np.linalg.norm(d, axis=1) < 0.5 * (diameters[pairs[:, 0]] + diameters[pairs[:, 1]])
    return pairs[touch]


def remove_rattlers(pairs: np.ndarray, n: int, dim: int) -> np.ndarray:
    """Mask of the contacts kept after iteratively removing particles with < dim + 1 contacts."""
    keep = np.ones(len(pairs), dtype=bool)
    while True:
        deg = np.bincount(pairs[keep].ravel(), minlength=n)
        rattler = (deg > 0) & (deg < dim + 1)
        if not rattler.any():
            return keep
        keep &= ~rattler[pairs].any(axis=1)


def linear_moduli(network: Network, mu: float = 1.0) -> tuple[float, float, float, float]:
    """Linear bulk and shear moduli of an unstressed spring network and their affine values.

    Returns (B, G, B_affine, G_affine) (energy / length^dim). The non-affine relaxation u
    minimizes the energy 1/2 sum (mu / l0) (n . (u_j - u_i + eps r))^2 at the strain eps, a
    sparse linear least-squares problem (scipy ``lsmr``); shear is the simple-shear component
    of the dimension (xy in 2D, xz in 3D), B = 2 e / (d eps)^2 and G = 2 e / gamma^2.
    """
    dim, n_nodes = network.dim, network.n_nodes
    r = network.bond_vectors()
    unit = r / np.linalg.norm(r, axis=1, keepdims=True)
    w = np.sqrt(mu / network.rest_lengths)
    rows = np.repeat(np.arange(network.n_bonds), 2 * dim)
    cols = (network.bonds[:, :, None] * dim + np.arange(dim)).reshape(len(r), -1)
    vals = np.concatenate([-unit, unit], axis=1) * w[:, None]
    A = sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(len(r), n_nodes * dim))
    _, moved, grad = SHEAR_TILT[dim]
    shear = np.zeros((dim, dim))
    shear[moved, grad] = 1.0
    out = []
    for eps, norm in ((np.eye(dim), dim * dim), (shear, 1.0)):
        c = w * np.einsum("ba,ac,bc->b", unit, eps, r)
        # single-threaded BLAS: lsmr's many small vector operations are up to 25x slower
        # with a thread pool on shared cores (3D W = 20: 110 s against 4.5 s CPU)
        with threadpool_limits(limits=1, user_api="blas"):
            u = lsmr(A, -c, atol=1e-14, btol=1e-14, maxiter=20 * n_nodes * dim)[0]
        res = A @ u + c
        out.append((res @ res / (network.box.volume * norm), c @ c / (network.box.volume * norm)))
    (b, b_aff), (g, g_aff) = out
    return b, g, b_aff, g_aff


@dataclass(frozen=True)
class JamState:
    """A minimized packing: packing fraction, energy per particle, force 2-norm, whether the
    minimization reached a stopping criterion, its iterations, particle positions, network."""

    phi: float
    energy: float
    fnorm: float
    relaxed: bool
    iterations: int
    positions: np.ndarray
    network: Network

    @property
    def resolved(self) -> bool:
        """Classified: unjammed (E/N <= E_JAMMED) or relaxed."""
        return self.energy <= E_JAMMED or self.relaxed

    @cached_property
    def jammed(self) -> bool:
        """Relaxed, E/N > E_JAMMED and the contact network has non-zero bulk and shear moduli."""
        if self.energy <= E_JAMMED or not self.relaxed or self.network.n_bonds == 0:
            return False
        b, g, b_aff, g_aff = linear_moduli(self.network)
        return b > MODULUS_TOL * b_aff and g > MODULUS_TOL * g_aff


class Packer:
    """W^dim particles held by LAMMPS in a periodic box of side W (decks packing, packing_step)."""

    def __init__(self, W: int, dim: int, rng: np.random.Generator):
        self.W, self.dim = W, dim
        n = W ** dim
        self.types = np.ones(n, dtype=np.int64)
        self.types[rng.permutation(n)[: n // 2]] = 2
        x = np.zeros((n, 3))
        x[:, :dim] = rng.random((n, dim)) * W
        self.ftol = _FTOL_PER_DOF * np.sqrt(dim * n)
        self.lmp = new_instance()
        try:
            self._set(dim=dim, L=float(W), skin=0.3, dt=_DT, tmax=_TMAX, ratio=RATIO,
                      ftol=self.ftol, maxiter=_MAXITER, maxeval=_MAXEVAL, e_jammed=E_JAMMED,
                      halt_every=_HALT_EVERY)
            self._run("packing")
            if self.lmp.create_atoms(n, None, self.types.tolist(), x.ravel().tolist()) != n:
                raise LammpsError("LAMMPS did not create every particle")
        except BaseException:
            self.close()
            raise

    def _set(self, **variables) -> None:
        set_variables(self.lmp, **variables)

    def _run(self, name: str) -> None:
        run_deck(self.lmp, name)

    def minimize(self, phi: float, start: JamState | None = None, f_rel: float = F_REL) -> JamState:
        """Set the diameters for packing fraction phi and relax, from the positions of
        ``start`` if given, else from the current ones. The minimization stops once E/N <
        E_JAMMED, the force 2-norm is below ``f_rel`` of the contact forces (0: off) or below
        the round-off tolerance ``ftol``; it is *relaxed* in the latter two cases."""
        n = len(self.types)
        if start is not None:
            x = np.zeros((n, 3))
            x[:, :self.dim] = start.positions
            self.lmp.scatter_atoms("x", 1, 3, np.ctypeslib.as_ctypes(x.ravel()))
        n_small = int((self.types == 1).sum())
        d = small_diameter(phi, n_small, n - n_small, float(self.W) ** self.dim, self.dim)
        step0 = int(self.lmp.get_thermo("step"))
        self._set(d_small=d, f_rel=float(f_rel))
        self._run("packing_step")
        x = np.ctypeslib.as_array(self.lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)
        x = x[:, :self.dim].copy()
        diameters = np.where(self.types == 1, d, d * RATIO)
        pe, fnorm = float(self.lmp.get_thermo("pe")), float(self.lmp.get_thermo("fnorm"))
        relaxed = fnorm <= max(f_rel * 2.0 * np.sqrt(pe), self.ftol)
        return JamState(phi, pe / n, fnorm, bool(relaxed), int(self.lmp.get_thermo("step")) - step0,
                      x, contact_network(x, diameters, self.W))

    def close(self) -> None:
        self.lmp.close()


def contact_network(positions: np.ndarray, diameters: np.ndarray, W: float) -> Network:
    """Contact network of a packing in a periodic cube of side W, rattlers removed; rest
    lengths are the centre distances (stress free), bonds belong to no fiber."""
    dim = positions.shape[1]
    pairs = contacts(positions, diameters, W)
    pairs = pairs[remove_rattlers(pairs, len(positions), dim)]
    box = Box((float(W),) * dim)
    pos = box.wrap(positions)
    rest = np.linalg.norm(box.minimum_image(pos[pairs[:, 1]] - pos[pairs[:, 0]]), axis=1)
    return Network(pos, box, pairs, rest).subset(np.ones(len(pairs), dtype=bool))


def next_phi(lo: JamState, path: list[JamState]) -> float:
    """Next packing fraction to try between the unjammed ``lo`` and the jammed end ``path[-1]``.

    ``path`` holds the jammed states of the deflation, each the start of the next. Near jamming
    E/N ~ (phi - phi_J)^2, so sqrt(E/N) of the last two is extrapolated linearly to zero; the
    trial aims a fraction :data:`_APPROACH` of the way from that estimate to the jammed end, at
    least PHI_TOL / 4 above it. Bisection if there is no estimate inside the bracket; once the
    jammed end is within PHI_TOL / 2 of the aim, the trial is 0.9 PHI_TOL below the jammed end
    (it certifies the bracket if unjammed).
    """
    hi = path[-1]
    phi = 0.5 * (lo.phi + hi.phi)
    if len(path) >= 2:
        prev = path[-2]
        a, b = np.sqrt(prev.energy), np.sqrt(hi.energy)
        if a > b:
            estimate = hi.phi - b * (prev.phi - hi.phi) / (a - b)
            aim = estimate + max(_APPROACH * (hi.phi - estimate), 0.25 * PHI_TOL)
            if lo.phi < aim < hi.phi:
                phi = aim
    if hi.phi - phi < 0.5 * PHI_TOL:
        phi = hi.phi - 0.9 * PHI_TOL
    return float(phi)


def jam(*, W: int, seed: int, dim: int = 2) -> tuple[float, Network]:
    """Jammed packing of W^dim particles: its packing fraction and contact network.

    From random positions, the initial bracket's ends are minimized (the upper from the lower's
    positions); then each trial deflates the jammed end (minimization from its positions) at
    :func:`next_phi`, until the bracket is narrower than :data:`PHI_TOL`. The jammed end is
    then relaxed to the round-off tolerance and tested again (if that unjams it, the search
    resumes from the previous jammed state). Raises :class:`ConvergenceError` if the initial
    bracket does not hold the jamming point or a minimization ends unclassified (iteration cap
    with E/N > E_JAMMED and the force above both tolerances).
    """
    if isinstance(W, bool) or not isinstance(W, (int, np.integer)) or W < 4:
        raise ParameterError("W", f"must be an integer >= 4, got {W!r}")
    if dim not in (2, 3):
        raise ParameterError("dim", f"must be 2 or 3, got {dim!r}")
    W = int(W)
    where = f"(W = {W}, dim = {dim}, seed = {seed})"
    packer = Packer(W, dim, np.random.default_rng(seed))

    def relax(phi: float, start: JamState | None, f_rel: float = F_REL) -> JamState:
        state = packer.minimize(phi, start, f_rel)
        if not state.resolved:
            raise ConvergenceError(
                f"packing not relaxed at phi = {phi:.8f} {where}: E/N = {state.energy:.3g}, force "
                f"2-norm {state.fnorm:.3g} after {state.iterations} FIRE iterations (tolerances "
                f"{f_rel:g} x contact forces, {packer.ftol:.3g})")
        return state

    try:
        lo, hi = (relax(phi, None) for phi in _PHI_BRACKET[dim])
        if lo.jammed or not hi.jammed:
            raise ConvergenceError(f"jamming point not in phi = {_PHI_BRACKET[dim]} {where}")
        path, final = [hi], False
        while True:
            if hi.phi - lo.phi > PHI_TOL:
                trial = relax(next_phi(lo, path), hi)
            elif not final:
                trial = relax(hi.phi, hi, f_rel=0.0)
                final = trial.jammed
            else:
                break
            if trial.jammed:
                if trial.phi == hi.phi:  # the jammed end, relaxed to the round-off tolerance
                    path[-1] = trial
                else:
                    path.append(trial)
                hi = trial
            else:
                lo = trial
                if lo.phi >= hi.phi:  # the final relaxation unjammed it: back up one state
                    path.pop()
                    if not path:
                        raise ConvergenceError(f"jammed end unjammed when relaxed {where}")
                    hi = path[-1]
    finally:
        packer.close()
    return hi.phi, hi.network


@register("packing", Option("dim", "packing: dimension (default 2)", int, choices=(2, 3)),
          PRUNE_AFTER,
          summary="contact network of a jammed bidisperse packing (2D or 3D)",
          memory=lambda p: 40e6 + 20e3 * p["W"] ** p["dim"])  # LAMMPS + per particle, bytes
def packing(*, W: int, seed: int, dim: int = 2, z: float | None = None,
            prune_after: bool = False) -> Network:
    """Jammed-packing-derived network of W^dim bidisperse particles (module docstring).

    W     integer >= 4: box side (length units), W^dim particles (mean spacing 1)
    seed  seed of ``np.random.default_rng``; the same arguments give an identical network
    dim   2 (disks) or 3 (spheres)
    z     target connectivity in (0, z_max] (z_max ~ 2 dim: the contact network at jamming);
          None keeps the undiluted contact network
    prune_after  cut bonds until z, then prune dangling bonds (the paper's order, the final
          z lies above the target); default: each cut's dangling cascade is removed at once,
          so that the final z is the target

    The nodes are the non-rattler particle centres, the bonds their contacts (fiber id -1).
    Dilution to ``z`` uses :func:`dilute` with its own random stream (seeded from ``seed``).
    """
    _, network = jam(W=W, seed=seed, dim=dim)
    if z is not None:
        network = dilute(network, z=z, rng=np.random.default_rng([seed, 1]),
                         prune_after=prune_after)
    return prune_dangling(network)
