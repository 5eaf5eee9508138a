"""docs/studies.md: its study file is valid, its SLURM cluster writes the job script it shows."""

from __future__ import annotations

import re
import tomllib

import pytest

from pages import ROOT, run_block

from lmpfiber.studies import study_from_dict


def test_the_documented_study_file_is_valid():
    text = (ROOT / "docs" / "studies.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    study = study_from_dict(tomllib.loads(block), "docs/studies.md")
    assert [sp.W for sp in study.statepoints] == [12, 16, 20]
    assert study.statepoints[0].protocol == {"bisections": 16}
    assert study.statepoints[0].minimizer == {"ftol": 1e-12}  # first_cap 20 is the default
    assert study.n_samples == 30


@pytest.mark.filterwarnings("ignore:Port 8787 is already in use")
def test_the_slurm_cluster_writes_single_threaded_workers(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = run_block("docs/studies.md", "## On SLURM")
    try:
        script = namespace["script"]
        assert "#SBATCH -p compute" in script and "#SBATCH -A myproject" in script
        assert "#SBATCH --cpus-per-task=32" in script and "#SBATCH -t 24:00:00" in script
        assert re.search(r"dask_worker tcp://\S+ .*--nthreads 1 .*--nworkers 32 --nanny", script)
        assert "--lifetime 23h" in script
        assert (tmp_path / "scheduler.json").is_file()  # what study run --scheduler takes
    finally:
        namespace["cluster"].close()
