"""Faults of real processes: a writer killed by SIGKILL mid-write leaves the old file or the new
one; a journal killed mid-append resumes from its whole entries; Ctrl-C on ``lmpfiber sample``
says how to resume and the rerun gives the uninterrupted record; no exit path leaves MPICH's
shared-memory segment behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from lmpfiber.cli import main
from lmpfiber.io import write_data
from lmpfiber.models import triangular
from lmpfiber.records import Journal, read_journal, read_record

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")

CLI = "import sys; from lmpfiber.cli import main; sys.exit(main(sys.argv[1:]))"
SHM = Path("/dev/shm")


def _child(code: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(condition, child: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert child.poll() is None, child.communicate()[1][-2000:]
        assert time.monotonic() < deadline, "the child made no progress"
        time.sleep(0.01)


def _segments(pid: int) -> list[str]:
    """MPICH's shared-memory segments of process ``pid`` (named by its pid in hex)."""
    return sorted(p.name for p in SHM.glob(f"mpich_shm_{pid:x}_*")) if SHM.is_dir() else []


WRITER = """
    import sys
    from lmpfiber.io.atomic import write_text_atomic
    path, size = sys.argv[1], int(sys.argv[2])
    texts = ["A" * size, "B" * size]
    print("ready", flush=True)
    k = 0
    while True:
        write_text_atomic(path, texts[k % 2])
        k += 1
"""


def test_a_killed_writer_leaves_the_old_file_or_the_new_one(tmp_path):
    """Killed at four moments of a loop that rewrites the file: the file is always whole; the
    hidden temporary files left behind show that kills did land in the middle of writes."""
    target, size, torn = tmp_path / "out.txt", 20_000_000, 0
    target.write_text("old")
    for delay in (0.02, 0.09, 0.17, 0.31):
        child = _child(WRITER, str(target), str(size))
        assert child.stdout.readline() == "ready\n"
        time.sleep(delay)
        child.send_signal(signal.SIGKILL)
        child.communicate()
        assert target.read_text() in ("old", "A" * size, "B" * size)
        others = [p for p in tmp_path.iterdir() if p != target]
        assert all(p.name.startswith(".out.txt.") and ".tmp" in p.name for p in others)
        torn += len(others)
        for p in others:
            p.unlink()
    assert torn > 0


APPENDER = """
    import sys
    import numpy as np
    from lmpfiber.records import Journal
    journal = Journal(sys.argv[1], {"run": "faults"})
    k = 0
    while True:
        journal.append({"k": k, "x": np.full(200_000, float(k))})
        k += 1
"""


def test_a_journal_killed_mid_append_resumes_from_its_whole_entries(tmp_path):
    path = tmp_path / "run.journal"
    child = _child(APPENDER, str(path))
    _wait_for(lambda: path.exists() and path.stat().st_size > 8_000_000, child)
    child.send_signal(signal.SIGKILL)
    child.communicate()
    entries = list(Journal(path, {"run": "faults"}).replay)
    assert len(entries) >= 4
    for k, entry in enumerate(entries):
        assert entry["k"] == k and (entry["x"] == k).all() and entry["x"].size == 200_000
    assert len(read_journal(path)[1]) == len(entries)  # the torn tail is gone from the file


SAMPLE = ["sample", "triangular", "--W", "8", "--z", "3.3", "--seed", "1", "--preset", "fast",
          "-q"]


def _comparable(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["seconds", "cpu_seconds"])


def test_ctrl_c_says_how_to_resume_and_the_rerun_gives_the_uninterrupted_record(tmp_path,
                                                                                  capsys):
    whole, folder = tmp_path / "whole", tmp_path / "interrupted"
    assert main(SAMPLE + ["-o", str(whole)]) == 0
    record = next(whole.glob("*.json"))
    journal = folder / record.name.replace(".json", ".journal")
    child = _child(CLI, *SAMPLE, "-o", str(folder))
    _wait_for(lambda: journal.exists() and len(read_journal(journal)[1]) >= 5, child)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate()
    assert child.returncode == 130
    assert err.strip().splitlines()[-1] == ("lmpfiber sample: interrupted; rerun the same "
                                            "command to resume")
    assert not _segments(child.pid) and journal.exists() and not (folder / record.name).exists()
    capsys.readouterr()
    assert main(SAMPLE + ["-o", str(folder)]) == 0
    assert "relaxed states journaled are replayed" in capsys.readouterr().err
    pd.testing.assert_frame_equal(_comparable(read_record(folder / record.name).table),
                                  _comparable(read_record(record).table), check_exact=True)
    assert not journal.exists()


EXIT_PATHS = {
    "normal exit": ("from lmpfiber.engines.lammps import LammpsShear\n"
                    "LammpsShear(net).relax()\n", 0),
    "uncaught exception, engine left open": ("from lmpfiber.engines.lammps import LammpsShear\n"
                                             "sim = LammpsShear(net)\nraise RuntimeError('x')\n",
                                             1),
}


@pytest.mark.skipif(not SHM.is_dir(), reason="MPICH's segments live in /dev/shm")
@pytest.mark.parametrize("case", sorted(EXIT_PATHS))
def test_no_exit_path_leaks_the_mpich_segment(case, tmp_path):
    data = tmp_path / "net.data"
    write_data(triangular(W=6, z=3.3, seed=1), data)
    code, status = EXIT_PATHS[case]
    child = _child(f"from lmpfiber.io import read_data\nnet = read_data({str(data)!r})\n{code}")
    child.communicate()
    assert child.returncode == status
    assert _segments(child.pid) == []


STALE = """
    import os, pathlib
    from lmpfiber.engines.lammps.library import new_instance
    # a dead process of this pid left its segment (a 1-byte stand-in: MPI_Init cannot map it)
    stale = pathlib.Path(f"/dev/shm/mpich_shm_{os.getpid():x}_0")
    stale.write_bytes(b"x")
    lmp = new_instance()
    lmp.command("units lj")
    print(stale.stat().st_size > 1)  # MPI's own segment, in place of the stale one
"""


@pytest.mark.skipif(not SHM.is_dir(), reason="MPICH's segments live in /dev/shm")
def test_a_segment_left_by_a_dead_process_of_the_same_pid_does_not_stop_mpi():
    child = _child(STALE)
    out, err = child.communicate()
    assert child.returncode == 0, err
    assert out.split() == ["True"]
    assert _segments(child.pid) == []


@pytest.mark.skipif(not SHM.is_dir(), reason="MPICH's segments live in /dev/shm")
@pytest.mark.parametrize("how", ["lmpfiber error", "SIGINT", "SIGTERM"])
def test_no_command_exit_leaks_the_mpich_segment(how, tmp_path):
    data = tmp_path / "net.data"
    write_data(triangular(W=12, z=3.3, seed=1), data)
    if how == "lmpfiber error":  # the relaxation at gamma = 0 cannot converge in 1 iteration
        child = _child(CLI, "critical", str(data), "--min", "fire", "--polish", "none",
                       "--maxiter", "1", "--retries", "0", "-q")
        _, err = child.communicate()
        assert child.returncode == 2 and "not converged" in err
    else:
        journal = tmp_path / "c.journal"
        child = _child(CLI, "critical", str(data), "--journal", str(journal), "-q")
        _wait_for(lambda: journal.exists() and len(read_journal(journal)[1]) >= 2, child)
        child.send_signal(getattr(signal, how))
        _, err = child.communicate()
        assert child.returncode == (130 if how == "SIGINT" else 143)
        word = "interrupted" if how == "SIGINT" else "terminated"
        assert f"lmpfiber critical: {word}; rerun the same command to resume" in err
    assert _segments(child.pid) == []
