"""`graspio emulate barrett` and `graspio bench barrett`: the Robotiq command's contract, on CAN."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import can
import pytest
from graspio.drivers.barrett_hand import BarrettHand

pytestmark = pytest.mark.slow

GRASPIO = [sys.executable, "-m", "graspio.tools"]


def test_emulate_barrett_serves_python_cans_slcan_and_exits_0(tmp_path: Path) -> None:
    link = tmp_path / "bhand"
    process = subprocess.Popen(
        [
            *GRASPIO,
            "emulate",
            "barrett",
            "--timing",
            "fast",
            "--firmware",
            "142",
            "--link",
            str(link),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    try:
        assert process.stdout.readline().strip() == str(link)
        bus = can.Bus(interface="slcan", channel=str(link), sleep_after_open=0, bitrate=1_000_000)
        with BarrettHand(bus, owns_bus=True) as hand:
            assert hand.firmware_version == 142
            assert hand.has_ft
            hand.activate()
            state = hand.update()
            assert len(state.tactile) == 4 and all(pad is not None for pad in state.tactile)
            assert state.wrench is not None
    finally:
        process.send_signal(signal.SIGTERM)
        code = process.wait(10)
        for stream in (process.stdout, process.stderr):
            if stream:
                stream.close()
    assert code == 0
    assert not link.is_symlink()


def test_emulate_barrett_without_tactile_or_ft() -> None:
    process = subprocess.Popen(
        [*GRASPIO, "emulate", "barrett", "--timing", "fast", "--no-tactile", "--no-ft"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    try:
        port = process.stdout.readline().strip()
        assert port.startswith("/dev/pts/")
        bus = can.Bus(interface="slcan", channel=port, sleep_after_open=0, bitrate=1_000_000)
        with BarrettHand(bus, owns_bus=True) as hand:
            assert not hand.has_ft
            assert not hand.has_tactile
    finally:
        process.send_signal(signal.SIGINT)
        code = process.wait(10)
        for stream in (process.stdout, process.stderr):
            if stream:
                stream.close()
    assert code == 0


def test_bench_barrett_json_is_one_object() -> None:
    done = subprocess.run(
        [*GRASPIO, "bench", "barrett", "--json", "--rounds", "1", "--seconds", "0.2"],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    result = json.loads(done.stdout)
    met = all(t["met"] for t in result["targets"].values())
    assert done.returncode == (0 if met else 3), done.stderr  # a missed target exits 3
    for key in (
        "positions_hz_in_process",
        "positions_hz_slcan",
        "all_sensors_hz_slcan",
        "codec_frames_per_s",
        "tactile_sets_per_s_per_pad_slcan",
    ):
        assert isinstance(result[key], float) and result[key] > 0, key
    assert result["tactile_pads_in_last_snapshot"] == 4
    assert "round 1/1" in done.stderr
