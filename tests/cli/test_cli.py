"""Command line: real runs and one-line errors naming the parameter (exit code 2)."""

from __future__ import annotations

import pandas as pd
import pytest

from lmpfiber.cli import main
from lmpfiber.io import read_data


def test_generate_and_shear(tmp_path):
    data = tmp_path / "net.data"
    assert main(["generate", "triangular", "--W", "12", "--z", "3.3", "--seed", "1",
                 "-o", str(data)]) == 0
    net = read_data(data)
    assert abs(net.z - 3.3) <= 2 / net.n_nodes
    csv = tmp_path / "sweep.csv"
    assert main(["shear", str(data), "--gamma-max", "0.3", "--dgamma", "0.1", "--min", "cg",
                 "-q", "-o", str(csv)]) == 0
    table = pd.read_csv(csv)
    for col in ["gamma", "energy", "sigma_xx", "sigma_yy", "sigma_xy", "K", "iterations",
                "fnorm", "converged"]:
        assert col in table
    assert table["gamma"].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert table["converged"].all()


def test_generate_options(tmp_path):
    full = tmp_path / "full.data"
    assert main(["generate", "triangular", "--W", "8", "--seed", "0", "--no-cut",
                 "-o", str(full)]) == 0
    assert read_data(full).z == 6.0
    ph = tmp_path / "ph.data"
    assert main(["generate", "triangular", "--W", "30", "--seed", "0", "--phantom",
                 "-o", str(ph)]) == 0
    assert read_data(ph).degree().max() <= 4


def test_shear_infers_and_overrides_dim(tmp_path):
    data = tmp_path / "net.data"
    main(["generate", "triangular", "--W", "8", "--seed", "0", "-o", str(data)])
    csv = tmp_path / "s.csv"
    assert main(["shear", str(data), "--gamma-max", "0.01", "--dgamma", "0.01", "--dim", "2",
                 "-q", "-o", str(csv)]) == 0
    assert len(pd.read_csv(csv)) == 2


def exit_code(argv: list[str]) -> int:
    """main()'s return value, or the code of the SystemExit argparse raises."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize("argv, name", [
    (["generate", "triangular", "--W", "2", "--seed", "1"], "W"),
    (["generate", "triangular", "--W", "12", "--z", "0", "--seed", "1"], "z"),
    (["generate", "triangular", "--W", "12", "--z", "7", "--seed", "1"], "z"),
    (["generate", "nosuchmodel", "--W", "12", "--seed", "1"], "model"),
    (["shear", "{missing}", "--gamma-max", "0.1"], "missing.data"),
    (["shear", "{malformed}", "--gamma-max", "0.1"], "malformed.data"),
    (["shear", "{good}", "--gamma-max", "0.1", "--ftol", "-1e-3"], "--ftol"),
    (["shear", "{good}", "--gamma-max", "0.1", "--dgamma", "0"], "--dgamma"),
    (["sample", "triangular", "--W", "8", "--seed", "1", "--newton-first", "0"], "--newton-first"),
    (["sample", "triangular", "--W", "8", "--seed", "1", "--newton-after", "2.5"], "--newton-after"),
])
def test_bad_input_is_one_line_error(argv, name, tmp_path, capsys):
    good = tmp_path / "good.data"
    main(["generate", "triangular", "--W", "8", "--seed", "0", "-o", str(good)])
    malformed = tmp_path / "malformed.data"
    malformed.write_text("title\n\n3 atoms\n\nAtoms\n\n1 1 1 0.0\n")
    capsys.readouterr()
    argv = [a.format(good=good, malformed=malformed, missing=tmp_path / "missing.data")
            for a in argv]
    out = tmp_path / "out"
    assert exit_code(argv + ["-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert name in err and "error" in err
    assert not out.exists()
