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


def test_several_tables_make_one_report_with_every_model_in_fig_7b(tmp_path, saved_figures):
    columns = ["W", "seed", "direction", "gamma_c", "K_c", "rho", "model", "dim", "z"]
    big = central_ensemble((16, 32), 3, seed=31)[columns]
    small = central_ensemble((16, 32), 2, seed=32, Kc_inf=0.02)[columns].assign(model="packing")
    big.to_csv(tmp_path / "a.csv", index=False)
    small.to_parquet(tmp_path / "b.parquet", index=False)
    args = _parse(["report", str(tmp_path / "a.csv"), str(tmp_path / "b.parquet"), "-o",
                   str(tmp_path / "out"), "--bootstrap", "5", "--formats", "png"])
    args.func(args)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["system"]["model"] == "triangular"  # the system with the most curves
    assert [x["model"] for x in s["systems"]] == ["triangular", "packing"]
    panel = saved_figures[-1].axes[2]
    assert sorted(t.get_text() for t in panel.get_legend().get_texts()) == [
        "packing, z = 3.3", "triangular, z = 3.3"]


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
