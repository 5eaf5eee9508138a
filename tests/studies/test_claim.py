"""Atomic claims: one owner at a time, stale claims recognized and taken over once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import asdict, replace

import psutil

from lmpfiber.studies import Owner, claim, is_stale
from lmpfiber.studies import claims as claim_module


def test_a_claim_is_exclusive_until_released(tmp_path):
    lock = tmp_path / "s.lock"
    held, owner = claim(lock)
    assert owner is None and held is not None
    assert json.loads(lock.read_text())["pid"] == os.getpid()
    again, holder = claim(lock)
    assert again is None and holder == held.owner  # this live process holds it
    held.release()
    assert not lock.exists()
    after, _ = claim(lock)
    assert after is not None
    after.release()


def test_release_leaves_a_lock_that_another_claim_took(tmp_path):
    lock = tmp_path / "s.lock"
    held, _ = claim(lock)
    other = replace(held.owner, token="f" * 32)
    lock.write_text(json.dumps(asdict(other)))
    held.release()
    assert json.loads(lock.read_text())["token"] == "f" * 32


def _dead_owner() -> Owner:
    """The owner of a process of this host that has exited."""
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.2)"])
    started = psutil.Process(proc.pid).create_time()
    proc.wait()
    return Owner(os.uname().nodename, proc.pid, started, "0" * 32, time.time())


def test_a_claim_of_an_exited_process_is_stale_and_taken_over(tmp_path):
    lock = tmp_path / "s.lock"
    dead = _dead_owner()
    lock.write_text(json.dumps(asdict(dead)))
    assert is_stale(dead, time.time())
    held, owner = claim(lock)
    assert held is not None and owner is None
    assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.with_name("s.lock.break").exists()
    held.release()


def test_a_reused_pid_does_not_keep_a_claim_alive():
    me = Owner.me()
    assert not is_stale(me, time.time())
    assert is_stale(replace(me, started=me.started - 3600), time.time())


def test_another_hosts_claim_is_stale_only_without_heartbeat(tmp_path):
    remote = replace(Owner.me(), host="elsewhere.invalid")
    now = time.time()
    assert not is_stale(remote, now - 30, stale_after=60)
    assert is_stale(remote, now - 90, stale_after=60)
    assert not is_stale(None, now - 30, stale_after=60)  # an owner not yet written
    assert is_stale(None, now - 90, stale_after=60)


def test_the_heartbeat_touches_the_lock(tmp_path):
    lock = tmp_path / "s.lock"
    held, _ = claim(lock, stale_after=0.5)
    os.utime(lock, (1.0, 1.0))
    with held:
        deadline = time.time() + 10
        while lock.stat().st_mtime < 2 and time.time() < deadline:
            time.sleep(0.02)
        assert lock.stat().st_mtime > time.time() - 5
    assert not lock.exists()


#: A process that claims the lock argv[1] at the time argv[3], prints 1 if it won, and holds
#: the claim a while. It loads the claim module from its file argv[2] alone (it imports only
#: the standard library and psutil), so that the processes start fast and race.
_RACE = """
import importlib.util, sys, time
spec = importlib.util.spec_from_file_location("claim", sys.argv[2])
claim = sys.modules["claim"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(claim)
time.sleep(max(0.0, float(sys.argv[3]) - time.time()))
held, _ = claim.claim(sys.argv[1])
print(int(held is not None), flush=True)
time.sleep(0.5)
"""


def test_of_many_racing_processes_exactly_one_claims(tmp_path):
    """Eight processes claim one lock at the same instant; so do eight more on a stale lock
    of an exited process: in each race exactly one wins."""
    for stale in (False, True):
        lock = tmp_path / f"race{stale}.lock"
        if stale:
            lock.write_text(json.dumps(asdict(_dead_owner())))
        start = time.time() + 3.0  # after every interpreter has started
        procs = [subprocess.Popen([sys.executable, "-c", _RACE, str(lock),
                                   claim_module.__file__, str(start)],
                                  stdout=subprocess.PIPE, text=True) for _ in range(8)]
        wins = [int(p.communicate(timeout=120)[0]) for p in procs]
        assert sum(wins) == 1, (stale, wins)
