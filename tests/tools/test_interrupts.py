"""Ctrl-C and SIGTERM end `graspio experiment` (any number of workers) and `graspio bench` within
2 s, with no process left behind and no traceback, keeping the trials finished so far (issue 10,
"Interrupts"). The bound asserted is generous (machines are noisy); what is asserted exactly is
that nothing is left."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graspio.tools.runner_journal import load_records

pytestmark = pytest.mark.slow

GRASPIO = [sys.executable, "-m", "graspio.tools"]
STOP_BOUND_S = 2.0 + 8.0  # the 2 s, plus slack for a loaded 2-core machine


def descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (children, their children, ...), by /proc."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        parent = todo.pop()
        for task in _listdir(f"/proc/{parent}/task"):
            try:
                with open(f"/proc/{parent}/task/{task}/children") as f:
                    kids = {int(k) for k in f.read().split()}
            except OSError:
                continue
            todo.extend(kids - found)
            found |= kids
    return found


def _listdir(path: str) -> list[str]:
    try:
        return os.listdir(path)
    except OSError:
        return []


def exists(pid: int) -> bool:
    """Alive or a zombie: either way, left behind."""
    return os.path.exists(f"/proc/{pid}")


def _wait_gone(pids: set[int], bound_s: float) -> set[int]:
    end = time.monotonic() + bound_s
    while time.monotonic() < end:
        left = {pid for pid in pids if exists(pid)}
        if not left:
            return left
        time.sleep(0.05)
    return {pid for pid in pids if exists(pid)}


def _stop(process: subprocess.Popen[str], sig: int) -> tuple[int, float, str, str]:
    start = time.monotonic()
    process.send_signal(sig)
    try:
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    return process.returncode, time.monotonic() - start, out, err


@pytest.mark.parametrize(
    ("workers", "sig"), [(2, signal.SIGINT), (2, signal.SIGTERM), (1, signal.SIGINT)]
)
def test_an_interrupted_experiment_keeps_its_finished_trials(
    tmp_path: Path, workers: int, sig: int
) -> None:
    report = tmp_path / "report"
    process = subprocess.Popen(
        [
            *GRASPIO,
            "experiment",
            "reactive-regrasp",
            "--trials",
            "3",
            "--objects",
            "o0",
            "--configs",
            "y 10 %",
            "beta 10",
            "--workers",
            str(workers),
            "--report",
            str(report),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    journal = report / "trials.jsonl"
    deadline = time.monotonic() + 300
    while not (journal.exists() and load_records(journal)):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no trial finished in 300 s"
        time.sleep(0.05)
    below = descendants(process.pid)
    assert len(below) >= (workers if workers > 1 else 0)
    code, took, out, err = _stop(process, sig)
    assert code == 130, err
    assert took < STOP_BOUND_S
    assert "Traceback" not in err
    assert "interrupted" in err.splitlines()[-1]
    assert _wait_gone(below, 5.0) == set(), "workers left behind"
    summary = json.loads((report / "summary.json").read_text())
    assert summary["interrupted"] is True
    assert summary["planned_trials"] == 12
    kept = json.loads((report / "trials.json").read_text())
    journaled = [row["record"] for row in load_records(journal)]
    assert 1 <= len(kept) == summary["finished_trials"] < 12
    assert {(r["config"], r["index"], r["reactive"]) for r in kept} == {
        (r["config"], r["index"], r["reactive"]) for r in journaled
    }
    assert "--resume runs the rest" in err.splitlines()[-1]
    assert json.loads(out)["interrupted"] is True


def _start_bench() -> tuple[subprocess.Popen[str], set[int]]:
    """`graspio bench robotiq` with its three emulator daemons up and polled."""
    process = subprocess.Popen(
        [*GRASPIO, "bench", "robotiq", "--rounds", "50", "--seconds", "0.2"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # only the bench gets the signal, not its daemons
    )
    assert process.stderr is not None
    line = process.stderr.readline()
    assert "round 1/50" in line, line + process.communicate()[1]
    daemons = descendants(process.pid)
    assert len(daemons) >= 3
    return process, daemons


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_bench_leaves_no_daemon(sig: int) -> None:
    process, daemons = _start_bench()
    code, took, _out, err = _stop(process, sig)
    assert code == 130, err
    assert took < STOP_BOUND_S
    assert "Traceback" not in err
    assert _wait_gone(daemons, 5.0) == set(), "emulator daemons left behind"


def test_a_killed_bench_takes_its_daemons_with_it() -> None:
    process, daemons = _start_bench()
    process.kill()  # no finally runs: the kernel's parent-death signal must end the daemons
    process.communicate()
    assert _wait_gone(daemons, 10.0) == set(), "emulator daemons outlived their parent"
