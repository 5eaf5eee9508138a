"""``lmpfiber generate``: every model option reaches its generator; the data file holds the
network the library call makes, and the option changes it."""

from __future__ import annotations

import pytest

from lmpfiber.cli import main
from lmpfiber.io import read_data
from lmpfiber.models import MODELS, generate

#: (command-line arguments, the generator call they stand for, the call without the option)
CASES = {
    "triangular z": (["triangular", "--W", "10", "--z", "3.5", "--seed", "2"],
                     ("triangular", {"W": 10, "z": 3.5, "seed": 2}), {"W": 10, "seed": 2}),
    "triangular no-cut": (["triangular", "--W", "10", "--seed", "2", "--no-cut"],
                          ("triangular", {"W": 10, "seed": 2, "cut": False}),
                          {"W": 10, "seed": 2}),
    "triangular phantom": (["triangular", "--W", "30", "--z", "3.2", "--seed", "2", "--phantom"],
                           ("triangular", {"W": 30, "z": 3.2, "seed": 2, "phantom": True}),
                           {"W": 30, "z": 3.2, "seed": 2}),
    "triangular prune-after": (["triangular", "--W", "10", "--z", "3.3", "--seed", "2",
                                "--prune-after"],
                               ("triangular", {"W": 10, "z": 3.3, "seed": 2,
                                               "prune_after": True}),
                               {"W": 10, "z": 3.3, "seed": 2}),
    "mikado density length": (
        ["mikado", "--W", "12", "--seed", "3", "--density", "5", "--length", "2.5"],
        ("mikado", {"W": 12, "seed": 3, "density": 5.0, "length": 2.5}), {"W": 12, "seed": 3}),
    "mikado min-segment": (["mikado", "--W", "12", "--seed", "3", "--min-segment", "0.05"],
                           ("mikado", {"W": 12, "seed": 3, "min_segment": 0.05}),
                           {"W": 12, "seed": 3}),
    "voronoi z": (["voronoi", "--W", "10", "--z", "2.8", "--seed", "4"],
                  ("voronoi", {"W": 10, "z": 2.8, "seed": 4}), {"W": 10, "seed": 4}),
    "packing dim": (["packing", "--W", "4", "--seed", "1", "--dim", "3"],
                    ("packing", {"W": 4, "seed": 1, "dim": 3}), {"W": 4, "seed": 1}),
}


def test_every_model_option_is_a_case():
    options = {o.cli_flag for m in MODELS.values() for o in m.options}
    used = {a for argv, _, _ in CASES.values() for a in argv if a.startswith("--")}
    assert options <= used


@pytest.mark.parametrize("case", sorted(CASES))
def test_generate_writes_the_generator_network(case, tmp_path):
    argv, (model, params), without = CASES[case]
    path = tmp_path / "net.data"
    assert main(["generate", *argv, "-o", str(path)]) == 0
    net = read_data(path)
    assert net == generate(model, **params)
    assert net != generate(model, **without)  # the option made a difference
    title = path.read_text().splitlines()[0]
    assert title.startswith(f"lmpfiber {model} W={params['W']} seed={params['seed']}")
