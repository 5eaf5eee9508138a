"""One source of defaults: a command's options left out are the API's defaults (presets)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from lmpfiber.cli import build_parser
from lmpfiber.cli.options import minimizer, model_params, protocol
from lmpfiber.engines.lammps import Minimizer
from lmpfiber.jobs import SampleJob
from lmpfiber.protocol import PRESETS, Protocol, preset
from lmpfiber.solvers.ladder import NewtonLadder

SAMPLE = ["sample", "triangular", "--W", "8", "--seed", "1", "-o", "runs"]
CRITICAL = ["critical", "net.data"]


def parse(argv):
    return build_parser().parse_args(argv)


@pytest.mark.parametrize("argv", [SAMPLE, CRITICAL])
def test_protocol_commands_default_to_the_paper_preset(argv):
    args = parse(argv)
    paper = preset("paper")
    assert protocol(args) == paper.protocol == Protocol() == Protocol.paper()
    assert minimizer(args, preset(args.preset).minimizer) == paper.minimizer
    assert paper.minimizer == Minimizer(polish="newton")


def test_sample_command_builds_the_api_default_job():
    args = parse(SAMPLE)
    job = SampleJob(args.model, model_params(args))
    assert job == SampleJob("triangular", {"W": 8, "seed": 1, "z": None}, kappa=0.0, mu=1.0,
                            protocol=protocol(args),
                            minimizer=minimizer(args, preset(args.preset).minimizer))
    assert job == SampleJob.from_preset("triangular", W=8, seed=1)


def test_shear_command_defaults_to_the_engine_default():
    args = parse(["shear", "net.data", "--gamma-max", "0.1", "-o", "s.csv"])
    assert minimizer(args, Minimizer()) == Minimizer()


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_preset_option_and_overrides(name):
    args = parse(SAMPLE + ["--preset", name, "--bisections", "17", "--settle", "off",
                           "--newton-first", "5", "--min", "cg"])
    assert protocol(args) == replace(preset(name).protocol, bisections=17, settle=None)
    expected = replace(preset(name).minimizer, style="cg",
                       ladder=replace(NewtonLadder(), first_cap=5))
    assert minimizer(args, preset(name).minimizer) == expected
    assert protocol(parse(SAMPLE + ["--preset", "fast"])) == Protocol.fast()
