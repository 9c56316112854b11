"""`graspio bench demo`: real-time demos counted quiet and beside CPU hogs (tools/bench_demo.py)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


@pytest.mark.slow
def test_one_loaded_demo_is_counted_with_its_lag_and_judged() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "graspio.tools", "bench", "demo", "--runs", "0",
         "--loaded-runs", "1", "--hogs", "1", "--json"],
        capture_output=True,
        text=True,
        timeout=240,
        check=False,
    )  # fmt: skip
    assert result.returncode in (0, 3), result.stderr
    figures = json.loads(result.stdout)
    assert figures["runs"] == 0 and figures["runs_loaded"] == 1 and figures["hogs"] == 1
    assert figures["successes_loaded"] in (0, 1)
    assert figures["success_rate_loaded"] == figures["successes_loaded"]
    target = figures["targets"]["success_rate_loaded"]
    assert target["target"] == 0.99 and target["met"] is (figures["successes_loaded"] == 1)
    assert result.returncode == (0 if target["met"] else 3)
    assert figures["worst_world_lag_ms"] >= 0.0
    assert sum(figures["failure_causes"].values()) == 1 - figures["successes_loaded"]
    assert len(figures["failures"]) == 1 - figures["successes_loaded"]
    for failure in figures["failures"]:  # each says which run and how it ended
        assert failure["run"] == "loaded-0" and failure["cause"] and failure["said"]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_bench_ended_alone_leaves_no_demo_or_hog(sig: int) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspio.tools", "bench", "demo", "--runs", "0",
         "--loaded-runs", "3", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(_descendants(proc.pid)) < 3:
            time.sleep(0.2)  # two hogs and the first demo
        time.sleep(2.0)
        started = _descendants(proc.pid)
        assert len(started) >= 3
        proc.send_signal(sig)  # the parent only, as a service manager or the OOM killer may
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if sig == signal.SIGTERM:
        assert proc.returncode == 130, err
        assert "Traceback" not in err
    # Every process it had started is gone (an orphan would have been re-parented, so look
    # the pids up rather than the bench's children); after SIGKILL the kernel ends them.
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_running(pid) for pid in started):
        time.sleep(0.1)
    assert not [pid for pid in started if _running(pid)]


def _running(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"
