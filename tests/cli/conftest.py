"""The small sample the command-line tests share: triangular W = 8, z = 3.3, seed 5, a fast
protocol (gamma_c = 0.2809 and -0.2962, 41 relaxed states)."""

from __future__ import annotations

import pytest

from lmpfiber.cli import main
from lmpfiber.records import read_record

SAMPLE = ["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "5", "--dgamma", "0.05",
          "--bisections", "10", "--excess-min", "1e-4", "--excess-max", "1e-1",
          "--per-decade", "1", "-q"]


@pytest.fixture(scope="session")
def diluted_data(tmp_path_factory):
    """The shared sample's network as a data file (``lmpfiber generate``)."""
    path = tmp_path_factory.mktemp("diluted") / "net.data"
    assert main(["generate", "triangular", "--W", "8", "--z", "3.3", "--seed", "5",
                 "-o", str(path)]) == 0
    return path


@pytest.fixture(scope="session")
def sample_args() -> list[str]:
    """``lmpfiber sample`` arguments of the shared sample, without ``-o``."""
    return list(SAMPLE)


@pytest.fixture(scope="session")
def sample_stem() -> str:
    return "triangular_W8_z3.3_seed5"


@pytest.fixture(scope="session")
def default_sample(tmp_path_factory, sample_args, sample_stem):
    """The shared sample's record, run once with the command's defaults."""
    folder = tmp_path_factory.mktemp("default_sample")
    assert main(sample_args + ["-o", str(folder)]) == 0
    return read_record(folder / f"{sample_stem}.json")
