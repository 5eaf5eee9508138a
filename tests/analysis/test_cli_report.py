"""``lmpfiber report``: the subcommand registered on a parser, its output and its errors."""

from __future__ import annotations

import argparse
import json

import pytest
from synthetic import central_ensemble

from lmpfiber.cli.report import register
from lmpfiber.errors import DataFileError, ParameterError


def _parse(argv):
    parser = argparse.ArgumentParser(prog="lmpfiber")
    register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_report_command_writes_the_summary(tmp_path, capsys):
    table = central_ensemble((16, 32), 2, seed=31)[["W", "seed", "direction", "gamma_c", "K_c",
                                                     "rho", "model", "dim", "z"]]
    table.to_csv(tmp_path / "t.csv", index=False)
    args = _parse(["report", str(tmp_path / "t.csv"), "-o", str(tmp_path / "out"),
                   "--bootstrap", "5", "--seed", "3", "--formats", "png"])
    assert args.command == "report" and args.bootstrap == 5
    args.func(args)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["bootstrap"] == {"n_resamples": 5, "seed": 3}
    assert s["figures"] == ["fig4_inset_gamma_c_distribution", "fig7_Kc"]
    out = capsys.readouterr().out
    assert "report.md" in out and "Kc_over_rho_inf = " in out


@pytest.mark.parametrize("flags, name", [(["--bootstrap", "1"], "--bootstrap"),
                                         (["--nu", "-1"], "--nu"),
                                         (["--collapse-range", "1", "0.1"], "--collapse-range"),
                                         (["--formats", "svg"], "--formats")])
def test_bad_options_name_their_flag(tmp_path, flags, name):
    args = _parse(["report", str(tmp_path / "t.csv"), "-o", str(tmp_path)] + flags)
    with pytest.raises(ParameterError, match=f"^{name}: "):
        args.func(args)


def test_a_missing_source_names_it(tmp_path):
    args = _parse(["report", str(tmp_path / "absent.parquet"), "-o", str(tmp_path / "o")])
    with pytest.raises(DataFileError, match="source: no such file"):
        args.func(args)
