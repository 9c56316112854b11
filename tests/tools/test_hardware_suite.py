"""The opt-in hardware suite runs: pointed at an emulated Robotiq on a pty, as a user points it
at a gripper on the bench; and a plain run skips it, saying why."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
PYTEST = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "-rs"]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*PYTEST, *args], cwd=ROOT, capture_output=True, text=True, timeout=300, check=False
    )


def test_the_hardware_suite_passes_against_an_emulated_robotiq(tmp_path: Path) -> None:
    link = tmp_path / "ttyUSB0"
    daemon = subprocess.Popen(
        [sys.executable, "-m", "graspio.tools", "emulate", "robotiq", "--link", str(link)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert daemon.stdout is not None
        assert daemon.stdout.readline().strip(), daemon.stderr.read() if daemon.stderr else ""
        ran = _run("-m", "hardware", "--port", str(link), "--device", "robotiq", "tests/hardware")
    finally:
        daemon.send_signal(signal.SIGTERM)
        daemon.communicate(timeout=10)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "1 passed" in ran.stdout  # the Robotiq check ran; every other kind skipped
    assert "hardware test for --device proximity; --device is robotiq" in ran.stdout


def test_without_a_port_the_suite_is_skipped_with_the_reason() -> None:
    ran = _run("-m", "hardware", "tests/hardware/test_robotiq_hw.py")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "1 skipped" in ran.stdout and "--port PORT is missing" in ran.stdout
