"""The reference engine's own relaxation: scipy L-BFGS-B, then a damped Newton method.

Independent of :mod:`lmpfiber.solvers` (the production trust-region Newton with qdldl): a
test that compares the LAMMPS engine with the reference compares two implementations of the
minimization as well as of the energy. The damped Newton (Levenberg-Marquardt) solves
(H + lambda I) p = -g with SuperLU (``scipy.sparse.linalg.splu``) and takes p when the energy
falls by more than its round-off, or, within round-off, when the force falls; otherwise
lambda grows tenfold. Units: lambda in energy / length^2, positions in length units.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.optimize as so
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Damping growth on a rejected step and decay on an accepted one.
_GROW, _SHRINK = 10.0, 0.1
#: Largest damping, in units of the floor, before the method gives up.
_DAMPING_CEILING = 1e30


def lbfgs(x: np.ndarray, fun: Callable, *, gtol: float, maxiter: int
          ) -> tuple[np.ndarray, int, int]:
    """scipy ``L-BFGS-B`` (unbounded) towards max |g| < gtol: (x, iterations, evaluations)."""
    res = so.minimize(fun, x, jac=True, method="L-BFGS-B",
                      options={"maxiter": maxiter, "maxfun": 2 * maxiter, "maxcor": 30,
                               "ftol": 0.0, "gtol": gtol})
    return res.x, int(res.nit), int(res.nfev)


def damped_newton(x: np.ndarray, fun: Callable, hess: Callable, change: Callable, *,
                  dim: int, gtol: float, maxiter: int, floor: float, max_move: float
                  ) -> tuple[np.ndarray, int, int, str]:
    """Levenberg-Marquardt on the exact sparse Hessian until max |g| < gtol; returns
    (x, iterations, evaluations, stop). ``floor`` is the smallest damping (it regularizes
    floppy modes), ``max_move`` the largest node displacement of a step (length)."""
    e, g = fun(x)
    evaluations, lam = 1, floor
    for iterations in range(maxiter + 1):
        if np.abs(g).max(initial=0.0) < gtol:
            return x, iterations, evaluations, "max force < gtol"
        if iterations == maxiter:
            break
        h = sp.csc_matrix(hess(x))
        eye = sp.identity(len(x), format="csc")
        while True:
            if lam > _DAMPING_CEILING * floor:
                return x, iterations, evaluations, "damping exhausted"
            step = _damped_step(h + lam * eye, g, dim)
            if step is None or np.abs(step).max() > max_move:
                lam *= _GROW
                continue
            de, tol = change(x, step)
            g_new = fun(x + step)[1]
            evaluations += 1
            if de < -tol or (abs(de) <= tol and np.linalg.norm(g_new) < np.linalg.norm(g)):
                x, g = x + step, g_new
                lam = max(floor, _SHRINK * lam)
                break
            lam *= _GROW
    return x, maxiter, evaluations, "max iterations"


def _damped_step(matrix: sp.csc_matrix, g: np.ndarray, dim: int) -> np.ndarray | None:
    """-(H + lambda I)^-1 g without its uniform translation, or None if singular."""
    try:
        step = -spla.splu(matrix).solve(g)
    except RuntimeError:  # exactly singular
        return None
    if not np.isfinite(step).all():
        return None
    step = step.reshape(-1, dim)
    return (step - step.mean(axis=0)).ravel()
