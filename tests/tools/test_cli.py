"""The `graspio` command's contracts: emulate, demo, bench."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from graspio.drivers.robotiq import RobotiqGripper

pytestmark = pytest.mark.slow

GRASPIO = [sys.executable, "-m", "graspio.tools"]


def _start(*args: str) -> tuple[subprocess.Popen[str], str]:
    process = subprocess.Popen(
        [*GRASPIO, "emulate", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    first = process.stdout.readline().strip()
    return process, first


def _finish(process: subprocess.Popen[str], sig: int) -> int:
    process.send_signal(sig)
    try:
        code = process.wait(10)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        for stream in (process.stdout, process.stderr):
            if stream:
                stream.close()
    return code


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_emulate_prints_the_port_first_and_exits_0_on_signal(sig: int) -> None:
    process, port = _start("robotiq", "--timing", "fast")
    try:
        assert port.startswith("/dev/pts/"), port
        mode = os.stat(port).st_mode
        assert stat.S_ISCHR(mode)
        assert stat.S_IMODE(mode) & 0o077 == 0  # readable by its owner only
        with RobotiqGripper(port) as gripper:
            assert gripper.update().position_count >= 0
    finally:
        code = _finish(process, sig)
    assert code == 0


def test_emulate_link_is_made_and_removed(tmp_path: Path) -> None:
    link = tmp_path / "robotiq"
    process, first = _start("robotiq", "--link", str(link), "--model", "Hand-E")
    try:
        assert first == str(link)
        assert link.is_symlink()
        assert os.readlink(link).startswith("/dev/pts/")
        with RobotiqGripper(str(link), model="Hand-E") as gripper:
            gripper.update()
    finally:
        code = _finish(process, signal.SIGTERM)
    assert code == 0
    assert not link.exists() and not link.is_symlink()


def test_emulate_without_link_makes_none(tmp_path: Path) -> None:
    process = subprocess.Popen(
        [*GRASPIO, "emulate", "robotiq"],
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    process.stdout.readline()
    try:
        assert list(tmp_path.iterdir()) == []
    finally:
        assert _finish(process, signal.SIGTERM) == 0


def test_bench_robotiq_json_is_one_object() -> None:
    done = subprocess.run(
        [*GRASPIO, "bench", "robotiq", "--json", "--rounds", "1", "--seconds", "0.2"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    result = json.loads(done.stdout)
    for key in (
        "polls_per_s",
        "reference_client_polls_per_s",
        "ratio_to_reference_client",
        "wire_timed_polls_per_s",
        "fraction_of_wire_ceiling",
    ):
        assert isinstance(result[key], float) and result[key] > 0, key
    assert "round 1/1" in done.stderr  # progress goes to standard error
