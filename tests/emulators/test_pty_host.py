"""`PtyHost` through a real pseudo-terminal, with pyserial (or raw fds) as the client.

The devices are tiny scripted `ByteDevice`s defined here. No assertion depends on speed: time
bounds are generous limits for "it answered at all", and the busy-loop checks measure the host
thread's CPU time (a resource), not how fast anything ran.
"""

from __future__ import annotations

import os
import select
import stat
import termios
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial
from graspio.emulators.device import OutputQueue
from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost

ANSWER_S = 5.0  # "it answered at all"
CONTROL_BYTES = bytes([0x03, 0x0D, 0x11, 0x13, 0x7F, 0x0A, 0x0D, 0x0A, 0x1A, 0x04, 0x00, 0xFF])


class EchoDevice:
    """Answers every chunk with ``prefix + data`` at once; records the thread it ran on."""

    def __init__(self, prefix: bytes = b"OK:") -> None:
        self.prefix = prefix
        self._out = bytearray()
        self.threads: set[int] = set()

    def advance_to(self, now_s: float) -> None:
        self.threads.add(threading.get_ident())

    def receive(self, data: bytes, now_s: float) -> None:
        self._out += self.prefix + data

    def read_output(self, now_s: float) -> bytes:
        out = bytes(self._out)
        self._out.clear()
        return out

    def next_event_s(self) -> float | None:
        return None


class DelayedEcho:
    """Answers ``b"OK:" + data`` released ``delay_s`` after the request arrived."""

    def __init__(self, delay_s: float) -> None:
        self.delay_s = delay_s
        self.queue = OutputQueue()

    def advance_to(self, now_s: float) -> None:
        pass

    def receive(self, data: bytes, now_s: float) -> None:
        self.queue.put(now_s + self.delay_s, b"OK:" + data)

    def read_output(self, now_s: float) -> bytes:
        return self.queue.pop_due(now_s)

    def next_event_s(self) -> float | None:
        return self.queue.next_ready_s()


class Streamer:
    """Emits a 4 KiB chunk every ``period_s``, each filled with its sequence number."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._next = time.monotonic()
        self._out = bytearray()
        self.produced_at: list[float] = []

    def advance_to(self, now_s: float) -> None:
        while self._next <= now_s:
            self._out += bytes([len(self.produced_at) % 256]) * 4096
            self.produced_at.append(self._next)
            self._next += self.period_s

    def receive(self, data: bytes, now_s: float) -> None:
        pass

    def read_output(self, now_s: float) -> bytes:
        out = bytes(self._out)
        self._out.clear()
        return out

    def next_event_s(self) -> float | None:
        return self._next


class FailingDevice(EchoDevice):
    def receive(self, data: bytes, now_s: float) -> None:
        raise RuntimeError("firmware bug")


@pytest.fixture
def echo_host() -> Iterator[PtyHost]:
    with PtyHost(EchoDevice()).start() as host:
        yield host


def _host_thread(host: PtyHost) -> threading.Thread:
    (thread,) = [t for t in threading.enumerate() if t.name == f"graspio-pty-host:{host.path}"]
    return thread


def _cpu_s(thread: threading.Thread) -> float:
    assert thread.ident is not None
    return time.clock_gettime(time.pthread_getcpuclockid(thread.ident))


def _host_cpu_over(host: PtyHost, seconds: float) -> float:
    thread = _host_thread(host)
    before = _cpu_s(thread)
    time.sleep(seconds)
    return _cpu_s(thread) - before


def _read_fd(fd: int, size: int) -> bytes:
    out = b""
    deadline = time.monotonic() + ANSWER_S
    while len(out) < size and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            out += os.read(fd, size - len(out))
    return out


def test_round_trips(echo_host: PtyHost) -> None:
    with serial.Serial(echo_host.path, timeout=ANSWER_S) as port:
        for i in range(200):
            request = b"ping %d" % i
            port.write(request)
            assert port.read(3 + len(request)) == b"OK:" + request


def test_the_slave_is_raw_before_any_client_sets_it() -> None:
    with PtyHost(EchoDevice(prefix=b"")).start() as host:
        fd = os.open(host.path, os.O_RDWR | os.O_NOCTTY)
        try:
            iflag, oflag, _, lflag, _, _, _ = termios.tcgetattr(fd)
            assert not iflag & (termios.ICRNL | termios.IXON | termios.INLCR | termios.IGNCR)
            assert not oflag & termios.OPOST
            assert not lflag & (termios.ECHO | termios.ICANON | termios.ISIG | termios.IEXTEN)
            # A client that never touches termios: every byte passes unchanged both ways.
            os.write(fd, CONTROL_BYTES)
            assert _read_fd(fd, len(CONTROL_BYTES)) == CONTROL_BYTES
        finally:
            os.close(fd)


def test_control_bytes_pass_through_pyserial_unchanged(echo_host: PtyHost) -> None:
    with serial.Serial(echo_host.path, timeout=ANSWER_S) as port:
        port.write(CONTROL_BYTES)
        assert port.read(3 + len(CONTROL_BYTES)) == b"OK:" + CONTROL_BYTES


def test_the_slave_node_is_owner_only(echo_host: PtyHost) -> None:
    info = os.stat(echo_host.path)
    assert stat.S_ISCHR(info.st_mode)
    assert stat.S_IMODE(info.st_mode) == 0o600
    assert info.st_uid == os.getuid()


def test_a_link_is_created_and_removed(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    with PtyHost(EchoDevice(), link=link).start() as host:
        assert os.readlink(link) == host.path
        with serial.Serial(str(link), timeout=ANSWER_S) as port:
            port.write(b"x")
            assert port.read(4) == b"OK:x"
    assert not link.is_symlink() and not link.exists()


def test_a_link_taken_over_by_another_daemon_is_left_alone(tmp_path: Path) -> None:
    link = tmp_path / "gripper"
    with PtyHost(EchoDevice(), link=link):
        link.unlink()
        link.symlink_to("/dev/pts/987654")
    assert os.readlink(link) == "/dev/pts/987654"


def test_a_client_that_closes_and_reopens_is_served_again(echo_host: PtyHost) -> None:
    for i in range(3):
        with serial.Serial(echo_host.path, timeout=ANSWER_S) as port:
            port.write(b"%d" % i)
            assert port.read(4) == b"OK:%d" % i


def test_closing_the_host_is_a_disconnect_for_the_client() -> None:
    host = PtyHost(EchoDevice()).start()
    with serial.Serial(host.path, timeout=ANSWER_S) as port:
        port.write(b"a")
        assert port.read(4) == b"OK:a"
        host.close()
        with pytest.raises(serial.SerialException):
            port.read(1)
    host.close()  # idempotent


@pytest.mark.parametrize("history", ["never attached", "after a client left"])
def test_no_busy_loop_without_a_client(echo_host: PtyHost, history: str) -> None:
    if history == "after a client left":
        with serial.Serial(echo_host.path, timeout=ANSWER_S) as port:
            port.write(b"a")
            assert port.read(4) == b"OK:a"
    assert _host_cpu_over(echo_host, 0.3) < 0.05  # a spinning loop burns ~0.3 s


def test_output_nobody_reads_is_bounded_and_never_spins() -> None:
    device = Streamer(period_s=0.005)  # 800 kB/s, far more than the pty buffers
    with PtyHost(device, max_pending_bytes=16384).start() as host:
        assert _host_cpu_over(host, 0.3) < 0.1
        assert host.dropped_bytes > 0
        opened_at = time.monotonic()
        with serial.Serial(host.path, timeout=ANSWER_S) as port:
            first = port.read(1)
            assert len(first) == 1
            seq = max(i for i in range(len(device.produced_at)) if i % 256 == first[0])
            # Output queued before the client opened was dropped with its input flush.
            assert device.produced_at[seq] >= opened_at - device.period_s


def test_time_released_output_is_not_delivered_before_its_time() -> None:
    delay_s = 0.05
    with (
        PtyHost(DelayedEcho(delay_s)).start() as host,
        serial.Serial(host.path, timeout=ANSWER_S) as port,
    ):
        for i in range(3):
            sent_at = time.monotonic()
            port.write(b"%d" % i)
            assert port.read(4) == b"OK:%d" % i
            assert time.monotonic() - sent_at >= delay_s


def test_a_group_serves_several_devices_on_one_thread() -> None:
    devices = [EchoDevice(prefix=b"A:"), EchoDevice(prefix=b"B:")]
    before = set(threading.enumerate())
    with PtyGroup([PtyHost(d) for d in devices]).start() as group:
        assert len(set(threading.enumerate()) - before) == 1
        for host, prefix in zip(group.hosts, (b"A:", b"B:"), strict=True):
            with serial.Serial(host.path, timeout=ANSWER_S) as port:
                port.write(b"x")
                assert port.read(3) == prefix + b"x"
    (first,), (second,) = devices[0].threads, devices[1].threads
    assert first == second != threading.get_ident()


def test_serve_forever_on_the_callers_thread_stops_on_the_event() -> None:
    stop = threading.Event()
    with PtyHost(EchoDevice()) as host:
        server = threading.Thread(target=host.serve_forever, args=(stop,))
        server.start()
        with serial.Serial(host.path, timeout=ANSWER_S) as port:
            port.write(b"a")
            assert port.read(4) == b"OK:a"
        stop.set()
        server.join(ANSWER_S)
        assert not server.is_alive()


def test_a_failing_device_hangs_up_its_pty(caplog: pytest.LogCaptureFixture) -> None:
    with (
        PtyHost(FailingDevice()).start() as host,
        serial.Serial(host.path, timeout=ANSWER_S) as port,
    ):
        port.write(b"a")
        with pytest.raises(serial.SerialException):
            port.read(1)
        assert isinstance(host.error, RuntimeError)
    assert "device failed" in caplog.text


def test_the_device_runs_on_the_injected_clock() -> None:
    seen: list[float] = []

    class Recording(EchoDevice):
        def receive(self, data: bytes, now_s: float) -> None:
            seen.append(now_s)
            super().receive(data, now_s)

    with (
        PtyHost(Recording(), clock=lambda: time.monotonic() + 1000.0).start() as host,
        serial.Serial(host.path, timeout=ANSWER_S) as port,
    ):
        port.write(b"a")
        assert port.read(4) == b"OK:a"
    assert len(seen) == 1 and seen[0] >= 1000.0
