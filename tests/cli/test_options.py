"""Every minimizer and protocol option lands in its settings field (each given a value
unlike its default), and a few are followed into the engine."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
import pytest

from lmpfiber.cli import build_parser, main
from lmpfiber.cli.options import minimizer, protocol
from lmpfiber.engines.lammps import Minimizer
from lmpfiber.protocol import preset

MINIMIZER_ARGS = ["--min", "sd", "--ftol", "3e-11", "--etol", "1e-9", "--maxiter", "777",
                  "--dt", "0.02", "--polish", "none", "--newton-ftol", "2e-6",
                  "--newton-first", "7", "--newton-maxiter", "99", "--newton-after", "33"]
PROTOCOL_ARGS = ["--dgamma", "0.02", "--threshold", "3e-8", "--bisections", "9",
                 "--gamma-max", "1.5", "--retries", "4", "--excess-min", "1e-3",
                 "--excess-max", "0.5", "--per-decade", "3", "--settle", "0.4",
                 "--search", "interpolated"]


@pytest.mark.parametrize("base", ["paper", "fast"])
def test_every_option_reaches_its_field(base):
    args = build_parser().parse_args(["sample", "triangular", "--W", "8", "--seed", "1",
                                      "-o", "runs", "--preset", base, "--mu", "2.5",
                                      *MINIMIZER_ARGS, *PROTOCOL_ARGS])
    chosen = preset(base)
    given_minimizer = {"style": "sd", "ftol": 3e-11, "etol": 1e-9, "maxiter": 777, "dt": 0.02,
                       "polish": None}
    given_ladder = {"handover_ftol": 2e-6, "first_cap": 7, "max_cap": 99, "style_budget": 33}
    given_protocol = {"dgamma": 0.02, "threshold": 3e-8, "bisections": 9, "gamma_max": 1.5,
                      "retries": 4, "excess_min": 1e-3, "excess_max": 0.5, "per_decade": 3,
                      "settle": 0.4, "search": "interpolated"}
    for settings, given in ((chosen.minimizer, given_minimizer),
                            (chosen.minimizer.ladder, given_ladder),
                            (chosen.protocol, given_protocol)):
        assert all(getattr(settings, k) != v for k, v in given.items())  # each one shows
    assert minimizer(args, chosen.minimizer) == replace(
        chosen.minimizer, **given_minimizer, ladder=replace(chosen.minimizer.ladder,
                                                            **given_ladder))
    assert protocol(args) == replace(chosen.protocol, **given_protocol)
    assert args.mu == 2.5


def test_polish_choices_pass_through():
    for choice, expected in (("fire", "fire"), ("cg", "cg"), ("newton", "newton"),
                             ("none", None)):
        args = build_parser().parse_args(["shear", "x.data", "--gamma-max", "0.1", "-o", "s.csv",
                                          "--polish", choice])
        assert minimizer(args, Minimizer()).polish == expected


def test_maxiter_caps_the_engine(diluted_data, tmp_path):
    out = tmp_path / "s.csv"
    assert main(["shear", str(diluted_data), "--gamma-max", "0.1", "--dgamma", "0.05",
                 "--maxiter", "3", "--polish", "none", "-q", "-o", str(out)]) == 0
    t = pd.read_csv(out)
    assert (t["iterations"][1:] <= 3).all() and not t["converged"][1:].any()
    assert (t["stop"][1:] == "max iterations").all()


def test_kappa_reaches_the_shear_engine(diluted_data, tmp_path):
    """Below gamma_c (~0.28) the central-force network is floppy; bending holds a stress."""
    tables = {}
    for kappa in ("0", "1e-3"):
        out = tmp_path / f"s{kappa}.csv"
        assert main(["shear", str(diluted_data), "--gamma-max", "0.1", "--dgamma", "0.05",
                     "--kappa", kappa, "-q", "-o", str(out)]) == 0
        tables[kappa] = pd.read_csv(out)
    assert tables["0"]["sigma_xy"].abs().max() < 1e-11
    assert (tables["1e-3"]["sigma_xy"][1:] > 1e-6).all()
    assert (tables["1e-3"]["K"] > 0).all()
