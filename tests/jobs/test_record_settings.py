"""A record is reused only for the settings it was made with: the same settings skip the
sample, other settings are refused with the differences named, a damaged record is redone."""

from __future__ import annotations

import logging
from dataclasses import asdict, replace

import pandas as pd
import pytest

from lmpfiber.engines.lammps import Minimizer
from lmpfiber.errors import SettingsMismatchError
from lmpfiber.jobs import SampleJob
from lmpfiber.jobs.settings import differences, job_settings, recorded_settings
from lmpfiber.protocol import preset
from lmpfiber.records import write_record


def _job(**changes) -> SampleJob:
    fast = preset("fast")
    fields = dict(model="triangular", params={"W": 8, "z": 3.3, "seed": 1},
                  protocol=fast.protocol, minimizer=fast.minimizer)
    return SampleJob(**{**fields, **changes})


def _record_of(job: SampleJob, folder):
    """A record whose metadata is what SampleJob.run writes for ``job`` (no run needed)."""
    meta = {"network": {"model": job.model, **job.params, "n_nodes": 10}, "protocol":
            asdict(job.protocol), "engine": {"name": "lammps", "mu": job.mu,
                                             "minimizer": asdict(job.minimizer)},
            "critical": {f"{d:+d}": {} for d in job.directions}}
    if job.kappa:
        meta["bending"] = {"kappa": job.kappa}
    return write_record(folder / f"{job.stem}.json", pd.DataFrame({"gamma": [0.0]}), meta)


def test_the_same_settings_are_recorded(tmp_path):
    job = _job()
    path = _record_of(job, tmp_path)
    assert job.recorded(path)
    journal = tmp_path / f"{job.stem}.journal"
    journal.write_bytes(b"left by a kill between the record and its clean-up")
    data = path.read_bytes()
    assert job.write(tmp_path) == (path, None)  # skipped: nothing computed
    assert not journal.exists() and path.read_bytes() == data  # the record kept as it was
    # a record that names an option at its default matches a job that leaves it out
    named = _record_of(_job(params={"W": 8, "z": 3.3, "seed": 1, "phantom": False}), tmp_path)
    assert job.recorded(named)


@pytest.mark.parametrize("change, named", [
    (dict(protocol=replace(preset("fast").protocol, dgamma=0.005)), "protocol.dgamma: "
                                                                     "recorded 0.01, asked 0.005"),
    (dict(minimizer=Minimizer(style="cg")), "minimizer.style: recorded 'fire', asked 'cg'"),
    (dict(mu=2.0), "mu: recorded 1.0, asked 2.0"),
    (dict(directions=(1,)), "directions: recorded ['+1', '-1'], asked ['+1']"),
])
def test_other_settings_are_refused_by_name(tmp_path, change, named):
    _record_of(_job(), tmp_path)
    other = _job(**change)
    assert other.stem == _job().stem  # the same record name
    with pytest.raises(SettingsMismatchError, match="^output: .* is a record of other "
                                                    "settings") as info:
        other.write(tmp_path)
    assert named in str(info.value)


def test_a_damaged_record_is_redone_with_a_notice(tmp_path, caplog):
    job = _job()
    path = _record_of(job, tmp_path)
    path.write_text("{ torn")
    with caplog.at_level(logging.WARNING, logger="lmpfiber"):
        assert not job.recorded(path)
    assert "not a readable lmpfiber record" in caplog.text and "running the sample again" \
        in caplog.text


def test_differences_name_every_leaf():
    asked = job_settings(_job())
    recorded = recorded_settings({"network": {"model": "triangular", "W": 8, "z": 3.3,
                                              "seed": 2}}, asked)
    lines = differences(recorded, asked)
    assert "network.seed: recorded 2, asked 1" in lines
    assert any(line.startswith("protocol: recorded None") for line in lines)
