"""``--link``: made only over nothing or a stale graspio link, never over anything graspio did not
make; a stale link is refused by the driver before any byte goes out (issues 10 and 11).

A "killed daemon" is simulated by writing the link and its record by hand for a pid that cannot
exist (above the kernel's pid_max), pointing at a pty another host holds: exactly what a
SIGKILLed daemon leaves once its pts number has been given to someone else. One test kills a
real daemon process too.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import serial
from graspio.drivers.errors import DeviceNotFoundError
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.serial_link import open_serial
from graspio.emulators.hosts.pty_host import PtyHost
from graspio.emulators.hosts.pty_link import LinkRefusedError, process_start, record_path
from graspio.protocols.errors import GraspioError

pytestmark = pytest.mark.slow

ANSWER_S = 5.0


class Recorder:
    """Echoes with ``OK:`` and keeps every byte it was sent (from any client)."""

    def __init__(self) -> None:
        self.received = bytearray()
        self._out = bytearray()
        self.lock = threading.Lock()

    def advance_to(self, now_s: float) -> None:
        pass

    def receive(self, data: bytes, now_s: float) -> None:
        with self.lock:
            self.received += data
        self._out += b"OK:" + data

    def read_output(self, now_s: float) -> bytes:
        out = bytes(self._out)
        self._out.clear()
        return out

    def next_event_s(self) -> float | None:
        return None


def _impossible_pid() -> int:
    return int(Path("/proc/sys/kernel/pid_max").read_text()) + 1


def _fake_record(link: Path, *, pid: int, start: int, pts: str) -> None:
    """What a daemon leaves beside its link when it is killed with SIGKILL."""
    record = {"graspio_link": 1, "pid": pid, "start": start, "pts": pts, "token": "dead"}
    record_path(link).write_text(json.dumps(record))


def _stale_link(link: Path, pts: str) -> None:
    link.symlink_to(pts)
    _fake_record(link, pid=_impossible_pid(), start=1, pts=pts)


def test_a_link_and_its_record_are_made_and_removed(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    with PtyHost(Recorder(), link=link).start() as host:
        assert os.readlink(link) == host.path
        record = json.loads(record_path(link).read_text())
        assert (record["pid"], record["pts"]) == (os.getpid(), host.path)
        assert record["start"] == process_start(os.getpid())
        with serial.Serial(str(link), timeout=ANSWER_S) as port:
            port.write(b"x")
            assert port.read(4) == b"OK:x"
    assert not link.is_symlink() and not record_path(link).exists()
    assert sorted(os.listdir(tmp_path)) == []  # no temporary names left behind


def test_a_live_link_of_another_daemon_is_refused_by_name(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    with PtyHost(Recorder(), link=link).start() as first:
        with pytest.raises(LinkRefusedError) as caught:
            PtyHost(Recorder(), link=link)
        message = str(caught.value)
        assert "\n" not in message
        assert str(link) in message and "live" in message
        assert f"pid {os.getpid()}" in message and first.path in message
        assert caught.value.errno == errno.EEXIST
        assert isinstance(caught.value, OSError) and isinstance(caught.value, GraspioError)
        # The first daemon's link and record are untouched and still serve.
        assert os.readlink(link) == first.path
        assert json.loads(record_path(link).read_text())["pts"] == first.path
        with serial.Serial(str(link), timeout=ANSWER_S) as port:
            port.write(b"y")
            assert port.read(4) == b"OK:y"


@pytest.mark.parametrize("kind", ["file", "directory"])
def test_a_file_or_directory_is_refused_and_kept(tmp_path: Path, kind: str) -> None:
    link = tmp_path / "gripper"
    if kind == "file":
        link.write_text("precious")
    else:
        link.mkdir()
    with pytest.raises(LinkRefusedError, match=str(link)) as caught:
        PtyHost(Recorder(), link=link)
    assert caught.value.errno == errno.EEXIST
    if kind == "file":
        assert link.read_text() == "precious"
    else:
        assert link.is_dir()
    assert not record_path(link).exists()


@pytest.mark.parametrize("target", ["/dev/null", "/dev/pts/987654", "elsewhere"])
def test_a_symlink_graspio_did_not_make_is_refused_and_kept(tmp_path: Path, target: str) -> None:
    link = tmp_path / "gripper"
    link.symlink_to(target)
    with pytest.raises(LinkRefusedError, match="graspio did not make") as caught:
        PtyHost(Recorder(), link=link)
    assert str(link) in str(caught.value) and target in str(caught.value)
    assert os.readlink(link) == target


def test_a_record_for_another_target_does_not_make_a_symlink_ours(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    link.symlink_to("/dev/null")  # the user re-pointed it after a daemon died
    _fake_record(link, pid=_impossible_pid(), start=1, pts="/dev/pts/987654")
    with pytest.raises(LinkRefusedError, match="graspio did not make"):
        PtyHost(Recorder(), link=link)
    assert os.readlink(link) == "/dev/null"


def test_a_missing_folder_is_one_line_naming_it(tmp_path: Path) -> None:
    folder = tmp_path / "no-such-folder"
    with pytest.raises(LinkRefusedError) as caught:
        PtyHost(Recorder(), link=folder / "gripper")
    message = str(caught.value)
    assert "\n" not in message and str(folder) in message and "does not exist" in message
    assert caught.value.errno == errno.ENOENT
    assert not folder.exists()


@pytest.mark.parametrize("why", ["process gone", "pid reused", "pts let go"])
def test_a_stale_graspio_link_is_replaced(tmp_path: Path, why: str) -> None:
    link = tmp_path / "gripper"
    link.symlink_to("/dev/pts/987654")
    if why == "process gone":
        _fake_record(link, pid=_impossible_pid(), start=1, pts="/dev/pts/987654")
    elif why == "pid reused":  # our pid, but started at another time: another process
        _fake_record(link, pid=os.getpid(), start=-1, pts="/dev/pts/987654")
    else:  # our very process, which does not hold that pts
        _fake_record(link, pid=os.getpid(), start=process_start(os.getpid()) or 0, pts="/x")
        link.unlink()
        link.symlink_to("/x")
    with PtyHost(Recorder(), link=link) as host:
        assert os.readlink(link) == host.path
        assert json.loads(record_path(link).read_text())["token"] != "dead"
    assert not link.is_symlink() and not record_path(link).exists()


def test_the_driver_refuses_a_stale_link_before_any_byte(tmp_path: Path) -> None:
    stranger = Recorder()
    with PtyHost(stranger).start() as other:  # the program now given the dead daemon's pts
        link = tmp_path / "gripper"
        _stale_link(link, other.path)
        hop = tmp_path / "my-gripper"  # a user's own shortcut to the link
        hop.symlink_to(link)
        for port in (str(link), str(hop)):
            with pytest.raises(DeviceNotFoundError, match="stale graspio link") as caught:
                open_serial(port, baudrate=115200)
            assert "is gone" in str(caught.value) and str(link) in str(caught.value)
            with pytest.raises(DeviceNotFoundError), RobotiqGripper(port) as gripper:
                gripper.activate()
        # Anything that was opened and written would have reached the stranger by now.
        with serial.Serial(other.path, timeout=ANSWER_S) as port:
            port.write(b"z")
            assert port.read(4) == b"OK:z"
        with stranger.lock:
            assert bytes(stranger.received) == b"z"


def test_a_live_link_and_a_plain_symlink_are_followed(tmp_path: Path) -> None:
    with PtyHost(Recorder(), link=tmp_path / "gripper").start() as host:
        plain = tmp_path / "by-id"
        plain.symlink_to(host.path)  # no record: a user's /dev/serial/by-id style shortcut
        for port in (str(tmp_path / "gripper"), str(plain)):
            with open_serial(port, baudrate=115200, timeout_s=ANSWER_S) as opened:
                opened.write(b"a")
                assert opened.read(4) == b"OK:a"


_DAEMON = """
import sys, time
from graspio.emulators.hosts.pty_host import PtyHost
class Quiet:
    def advance_to(self, now_s): pass
    def receive(self, data, now_s): pass
    def read_output(self, now_s): return b""
    def next_event_s(self): return None
host = PtyHost(Quiet(), link=sys.argv[1]).start()
print(host.path, flush=True)
time.sleep(60)
"""


def test_a_killed_daemons_link_is_refused_then_replaced(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    daemon = subprocess.Popen(
        [sys.executable, "-c", _DAEMON, str(link)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert daemon.stdout is not None
        pts = daemon.stdout.readline().strip()
        assert os.readlink(link) == pts
        with pytest.raises(LinkRefusedError, match="live"):
            PtyHost(Recorder(), link=link)
    finally:
        daemon.send_signal(signal.SIGKILL)
        daemon.wait(ANSWER_S)
        if daemon.stdout is not None:
            daemon.stdout.close()
    assert os.readlink(link) == pts  # SIGKILL: nobody removed it
    deadline = time.monotonic() + ANSWER_S
    while process_start(daemon.pid) is not None and time.monotonic() < deadline:
        time.sleep(0.01)
    with pytest.raises(DeviceNotFoundError, match="is gone"):
        open_serial(str(link), baudrate=115200)
    with PtyHost(Recorder(), link=link) as host:
        assert os.readlink(link) == host.path
