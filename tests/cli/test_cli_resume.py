"""``lmpfiber sample`` killed by SIGKILL part-way (a real kill of a separate process, at
whatever byte it was writing) and run again: the record of an uninterrupted run, and only
the states after the journal relaxed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from lmpfiber.cli import main
from lmpfiber.errors import DataFileError
from lmpfiber.records import journal as journal_module
from lmpfiber.records import read_journal, read_record

RUN = "import sys; from lmpfiber.cli import main; sys.exit(main(sys.argv[1:]))"
KILL_AT = 12  # complete journal entries (the header not counted)
STATES = 41  # relaxed states of the whole run


def complete_entries(path) -> int:
    """Whole entries of the journal at ``path`` (its header not counted; a torn last frame
    left out); 0 while there is no file or no whole header yet."""
    try:
        return len(read_journal(path)[1])
    except DataFileError:
        return 0


def untimed(entry: dict) -> dict:
    return {k: v for k, v in entry.items() if k not in ("seconds", "cpu_seconds")}


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["seconds", "cpu_seconds"])


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_sample_killed_by_sigkill_resumes_to_the_uninterrupted_record(
        tmp_path, monkeypatch, sample_args, sample_stem, default_sample):
    killed = tmp_path / "killed"
    child = subprocess.Popen([sys.executable, "-c", RUN, *sample_args, "-o", str(killed)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    journal = killed / f"{sample_stem}.journal"
    deadline = time.monotonic() + 300
    while complete_entries(journal) < KILL_AT and child.poll() is None:
        assert time.monotonic() < deadline, "the sample made no progress"
        time.sleep(0.005)
    os.kill(child.pid, signal.SIGKILL)
    _, err = child.communicate()
    assert child.returncode == -signal.SIGKILL, err.decode()[-2000:]
    assert not (killed / f"{sample_stem}.json").exists()
    journaled = complete_entries(journal)
    assert KILL_AT <= journaled < STATES

    appended = []
    real_append = journal_module.Journal.append
    monkeypatch.setattr(journal_module.Journal, "append",
                        lambda self, entry: (appended.append(entry), real_append(self, entry)))
    assert main(sample_args + ["-o", str(killed)]) == 0
    monkeypatch.undo()
    assert not journal.exists()  # removed once recorded
    assert len(appended) == STATES - journaled  # the journaled states were replayed, not relaxed

    resumed, whole = read_record(killed / f"{sample_stem}.json"), default_sample
    assert len(whole.table) == STATES
    pd.testing.assert_frame_equal(comparable(resumed.table), comparable(whole.table),
                                  check_exact=True)
    for d in ("+1", "-1"):
        assert untimed(resumed.metadata["critical"][d]) == untimed(whole.metadata["critical"][d])
    assert resumed.metadata["K_c_mean"] == whole.metadata["K_c_mean"]
