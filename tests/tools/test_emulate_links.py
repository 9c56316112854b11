"""``graspio emulate DEVICE --link PATH``: a link that cannot be made without harm is a one-line
usage error (exit 2, no traceback) naming the path and what stands there; a stale graspio link
is replaced (issue 10, "Links")."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import serial
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.tools import cli

pytestmark = pytest.mark.slow

GRASPIO = [sys.executable, "-m", "graspio.tools"]
ANSWER_S = 5.0


def _fc03() -> bytes:
    raw = bytes((9, 3, 0x07, 0xD0, 0, 3))  # the gripper's three status registers
    return raw + crc16_modbus_bytes(raw)


def _answers(port_path: str | Path) -> bool:
    """One Modbus exchange at the Robotiq's 115200 baud: a whole, valid reply."""
    with serial.Serial(str(port_path), 115200, timeout=ANSWER_S) as port:
        port.write(_fc03())
        reply: bytes = port.read(11)
    return reply[:3] == b"\x09\x03\x06" and crc16_modbus_bytes(reply[:-2]) == reply[-2:]


def _start(link: Path) -> tuple[subprocess.Popen[str], str]:
    process = subprocess.Popen(
        [*GRASPIO, "emulate", "robotiq", "--timing", "fast", "--link", str(link)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    return process, process.stdout.readline().strip()


def _end(process: subprocess.Popen[str], sig: int = signal.SIGTERM) -> tuple[int, str]:
    if process.poll() is None:
        process.send_signal(sig)
    try:
        _, err = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    return process.returncode, err


def _refusal(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.count("error:") == 1
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"graspio emulate {argv[1]}: error: --link: ")
    return last


@pytest.mark.parametrize("device", ["robotiq", "proximity", "barrett"])
def test_a_missing_folder_is_refused_naming_it(
    device: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "missing"
    last = _refusal(["emulate", device, "--link", str(folder / "x")], capsys)
    assert f"the folder {folder} does not exist" in last
    assert not folder.exists()


def test_a_regular_file_in_the_way_is_refused_and_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "gripper"
    blocker.write_text("keep me")
    last = _refusal(["emulate", "robotiq", "--link", str(blocker)], capsys)
    assert f"refusing to make link {blocker}: a file that is not a link stands there" in last
    assert blocker.read_text() == "keep me"


def test_a_live_link_of_another_daemon_is_refused_and_that_daemon_still_serves(
    tmp_path: Path,
) -> None:
    link = tmp_path / "gripper"
    first, printed = _start(link)
    try:
        assert printed == str(link)
        target = os.readlink(link)
        second = subprocess.run(
            [*GRASPIO, "emulate", "robotiq", "--link", str(link)],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            check=False,
            text=True,
            timeout=30,
        )
        assert second.returncode == 2
        assert second.stdout == ""
        assert "Traceback" not in second.stderr
        last = second.stderr.strip().splitlines()[-1]
        assert last.startswith("graspio emulate robotiq: error: --link: ")
        assert f"the live link of graspio daemon pid {first.pid} ({target})" in last
        assert os.readlink(link) == target  # untouched
        assert first.poll() is None
        assert _answers(link)
    finally:
        code, err = _end(first)
    assert code == 0, err
    assert not link.exists() and not os.path.lexists(link)  # the first removed its own link


def test_a_stale_graspio_link_is_replaced(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    killed, _ = _start(link)
    code, _ = _end(killed, signal.SIGKILL)  # no cleanup: its link and record stay behind
    assert code == -signal.SIGKILL
    assert os.path.lexists(link)
    fresh, printed = _start(link)
    try:
        assert printed == str(link)
        assert os.readlink(link).startswith("/dev/pts/")
        assert _answers(link)
    finally:
        code, err = _end(fresh)
    assert code == 0, err
    assert not os.path.lexists(link)
    assert not (tmp_path / ".gripper.graspio-link").exists()
