"""The values the paper publishes, with their uncertainty and where they stand.

Arzash, Shivers & MacKintosh, "Finite size effects in critical fiber networks" (2020). Only
numbers stated in its text are listed; ``derived`` marks a value the text implies through a
relation it uses (hyperscaling nu = (f + 2)/d, lambda = phi - f), its error propagated from
the stated ones; ``error`` is None where the paper gives none (then the difference to a fit
is in units of the fit's error alone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Published:
    """One published value: the summary key it compares with, the system it belongs to."""

    key: str
    value: float
    error: float | None
    source: str
    model: str = "triangular"
    dim: int = 2
    z: float | None = 3.3
    derived: bool = False


_TRI_F, _TRI_PHI = (0.79, 0.07), (2.64, 0.12)
PUBLISHED: tuple[Published, ...] = (
    Published("f", *_TRI_F, "Sec. III, Figs. 8b and 9a (W = 140; the error is the standard "
                            "deviation of the samples)"),
    Published("nu", (_TRI_F[0] + 2) / 2, _TRI_F[1] / 2,
              "Sec. III, Fig. 4: nu from hyperscaling f = d nu - 2 with f = 0.79 +- 0.07",
              derived=True),
    Published("f_hyperscaling", *_TRI_F, "Sec. III, Figs. 8b and 9a, nu from hyperscaling"),
    Published("nu_hyperscaling", (_TRI_F[0] + 2) / 2, _TRI_F[1] / 2,
              "Sec. III: hyperscaling nu = (f + 2)/2 with f = 0.79 +- 0.07", derived=True),
    Published("phi", *_TRI_PHI, "Sec. III, Fig. A13b inset (W = 100, kappa~ = 1e-5)"),
    Published("lambda", _TRI_PHI[0] - _TRI_F[0], math.hypot(_TRI_PHI[1], _TRI_F[1]),
              "Sec. III: lambda = phi - f with phi = 2.64 +- 0.12, f = 0.79 +- 0.07",
              derived=True),
    Published("q1", 1.3, 0.1, "Sec. III, Fig. A4"),
    Published("q2", 2.5, 0.1, "Sec. III, Fig. A4"),
    Published("q3", 3.7, 0.1, "Sec. III, Fig. A4"),
    Published("var_gamma_c_exponent", 2.0, None, "Sec. III, Fig. 5a inset: V(gamma_c) ~ W^-2"),
    Published("RV_energy_off", 2.0, None, "Sec. III, Fig. 5b: R_V ~ W^-d off criticality"),
    Published("RV_sigma_off", 2.0, None, "Sec. III, Fig. 5b: R_V ~ W^-d off criticality"),
    Published("RV_K_off", 2.0, None, "Sec. III, Fig. 5b: R_V ~ W^-d off criticality"),
    *(Published(f"RV_{x}_critical", _TRI_F[0] / ((_TRI_F[0] + 2) / 2), None,
                "Sec. III, Fig. 5a: weak self-averaging at gamma_c, exponent close to "
                "f/nu = 0.79/1.395", derived=True) for x in ("energy", "sigma", "K")),
    Published("backbone_dimension", 2.0, None,
              "Sec. III, Fig. A8: psi_c N_b ~ W^2, backbone of euclidean dimension"),
    Published("Kc_over_rho_inf", 0.01, None,
              "Sec. III, Fig. 7b: 'of order 0.01' as 1/W -> 0 (all 2D models)", model="*",
              z=None),
    Published("f", 0.85, 0.05, "Sec. III, Fig. 9b (2D packing-derived, z = 3.3)",
              model="packing"),
    Published("nu", 1.425, 0.025, "Sec. III: hyperscaling nu = (f + 2)/2 with f = 0.85 +- 0.05",
              model="packing", derived=True),
    Published("f_hyperscaling", 0.85, 0.05, "Sec. III, Fig. 9b (2D packing-derived, z = 3.3), "
              "nu from hyperscaling", model="packing"),
    Published("nu_hyperscaling", 1.425, 0.025, "Sec. III: hyperscaling nu = (f + 2)/2 with "
              "f = 0.85 +- 0.05", model="packing", derived=True),
    Published("f", 0.84, 0.13, "Appendix, Fig. A10 (3D packing-derived, W = 20, 40 samples)",
              model="packing", dim=3),
    Published("nu", (0.84 + 2) / 3, 0.13 / 3,
              "Appendix, Fig. A10: nu = (f + 2)/3 ~ 0.95 assumed", model="packing", dim=3,
              derived=True),
    Published("gamma_c_mean_W20", 0.57, 0.03, "Appendix, 3D packing-derived, W = 20",
              model="packing", dim=3),
    Published("K_c_mean_W20", 0.006, 0.004, "Appendix, 3D packing-derived, W = 20",
              model="packing", dim=3),
)


def published_for(model: str | None, dim: int | None, z: float | None,
                  tolerance: float = 0.05) -> dict[str, Published]:
    """The published values of a system: model name, dimension, and z within ``tolerance``.

    Returns
    -------
    dict
        Summary key -> :class:`Published` (empty for a system the paper does not report).
    """
    out = {}
    for p in PUBLISHED:
        if p.model not in ("*", model) or p.dim != dim:
            continue
        if p.z is not None and (z is None or not abs(float(z) - p.z) <= tolerance):
            continue
        out[p.key] = p
    return out


def difference(value: float, error: float, published: Published) -> float:
    """(value - published) / combined error, the errors added in quadrature (the published
    error counts 0 where the paper gives none); NaN without a finite error."""
    combined = math.hypot(error if math.isfinite(error) else math.nan, published.error or 0.0)
    if not math.isfinite(value) or not combined > 0:
        return math.nan
    return (value - published.value) / combined
