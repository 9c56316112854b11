"""``graspio bench demo``: how dependable the real-time demo is, quiet and beside CPU hogs.

Each run is a separate ``graspio demo`` process, as a user starts it, with its own report
folder; its summary.json says whether the grasp held, why not, and how far the world fell behind
real time. The loaded runs have ``--hogs`` busy-looping processes beside them (two by default,
one per core of a 2-core machine). The figure with a target is ``success_rate_loaded``
(`TARGET_LOADED`); the JSON says whether it was met, and the exit status is 3 when not
(`bench.judge_targets`). The options are checked in `tools.bench`.

Every child (demos and hogs) is ended in ``finally``: Ctrl-C or SIGTERM to this process leaves
no demo and no hog behind, and each gets SIGTERM from the kernel if this process is killed
outright (`daemons.die_with_parent`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from graspio.tools.daemons import die_with_parent

TARGET_LOADED = 0.99
RUN_TIMEOUT_S = 120.0
_HOG = "while True: pass"


def measure(args: argparse.Namespace) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="graspio-bench-demo-") as tmp:
        quiet = [_run_demo(Path(tmp), f"quiet-{i}") for i in _progress("quiet", args.runs)]
        loaded = []
        with _hogs(args.hogs if args.loaded_runs else 0):
            for i in _progress("loaded", args.loaded_runs):
                loaded.append(_run_demo(Path(tmp), f"loaded-{i}"))
    everything = quiet + loaded
    causes = Counter(r["cause"] for r in everything if not r["success"])
    rate_loaded = _rate(loaded)
    return {
        "runs": len(quiet),
        "successes": sum(r["success"] for r in quiet),
        "success_rate": _rate(quiet),
        "runs_loaded": len(loaded),
        "successes_loaded": sum(r["success"] for r in loaded),
        "success_rate_loaded": rate_loaded,
        "hogs": args.hogs,
        "worst_world_lag_ms": max((r["world_max_behind_ms"] for r in everything), default=0.0),
        "world_skipped_steps": sum(r["world_skipped_steps"] for r in everything),
        "stale_frames_refused": sum(r["stale_frames_refused"] for r in everything),
        "failure_causes": dict(causes),
        "failures": [
            {"run": r["run"], "cause": r["cause"], "said": r.get("said", [])[-2:]}
            for r in everything
            if not r["success"]
        ],
        "targets": {"success_rate_loaded": {"at_least": TARGET_LOADED}} if loaded else {},
    }


def _rate(runs: list[dict[str, Any]]) -> float | None:
    return round(sum(r["success"] for r in runs) / len(runs), 4) if runs else None


def _progress(label: str, n: int) -> Iterator[int]:
    for i in range(n):
        print(f"bench demo: {label} run {i + 1}/{n}", file=sys.stderr, flush=True)
        yield i


def _run_demo(folder: Path, run: str) -> dict[str, Any]:
    """One ``graspio demo`` in its own process; its summary, or a failure saying why."""
    report = folder / run
    cmd = [sys.executable, "-m", "graspio.tools", "demo", "--report", str(report)]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        preexec_fn=die_with_parent,  # noqa: PLW1509 (only ctypes and a syscall in the child)
    )
    try:
        _, err = proc.communicate(timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        _end(proc)
        return _failed(run, "timeout")
    finally:
        _end(proc)
    summary_path = report / "summary.json"
    if not summary_path.exists():
        tail = err.decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
        return _failed(run, f"exit {proc.returncode}: {tail[0][:200]}")
    summary: dict[str, Any] = json.loads(summary_path.read_text(encoding="utf-8"))
    summary["run"] = run
    return summary


def _failed(run: str, cause: str) -> dict[str, Any]:
    return {
        "run": run,
        "success": False,
        "cause": cause,
        "world_max_behind_ms": 0.0,
        "world_skipped_steps": 0,
        "stale_frames_refused": 0,
    }


def _end(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@contextlib.contextmanager
def _hogs(n: int) -> Iterator[None]:
    procs = [
        subprocess.Popen([sys.executable, "-c", _HOG], preexec_fn=die_with_parent)  # noqa: PLW1509
        for _ in range(n)
    ]
    try:
        time.sleep(0.2 if n else 0.0)
        yield
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait()
