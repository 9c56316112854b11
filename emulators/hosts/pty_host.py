"""Serve a `ByteDevice` on a pseudo-terminal, so any serial client (pyserial, minimalmodbus,
python-can's slcan) can open its slave path as if it were ``/dev/ttyUSB0``.

What the pty does that a UART does not (reliability.md §3, measured on this machine) decides the
design:

- a fresh pty is cooked (echo, ICRNL, OPOST, IXON): the slave is set raw before anyone can open it;
- when every slave fd closes, the master reads EIO and ``select`` spins, and bytes written meanwhile
  are discarded: the host keeps its own slave fd open for its whole life, so a client that closes
  leaves a quiet, writable line and a client that reopens is served again;
- nobody reading means the ~14-20 kB kernel buffer fills and a blocking write hangs: the master is
  non-blocking, unsent output waits in a bounded buffer and the oldest bytes are dropped past it;
- pts numbers are reused, so a ``link`` carries a record of its owner beside it, is made only
  over nothing or a stale graspio link, and is removed on close while the pts is still held
  (`graspio.emulators.hosts.pty_link`); a driver refuses a stale one before following it;
- a pty carries bytes at any termios speed, a UART does not: the host reads the rate the client
  set back from the pair's termios and, when it differs from the device's line rate, hands both
  sides what a UART at the wrong rate reads (`graspio.emulators.hosts.uart_line`);
- a client's input flush (pyserial does one on every open and in ``reset_input_buffer``) is seen
  on the master in packet mode (TIOCPKT_FLUSHREAD), and unsent output is dropped with it, so a
  client that reopens never receives replies queued for its predecessor.

The slave node keeps the mode devpts gave it (0600 here, owner only); the host only ever narrows
it. Nothing listens on a network. All device calls happen on the one thread that serves the loop,
and `PtyGroup` serves several hosts on one thread (firmware that reads a pybullet world must not be
called from two threads).
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import select
import termios
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from types import TracebackType
from typing import Self

from graspio.emulators.device import ByteDevice
from graspio.emulators.hosts.pty_os import open_raw_pty, tighten_timer_slack
from graspio.emulators.hosts.uart_line import PtyLine, line_baud_of

__all__ = ["IDLE_WAIT_S", "PtyGroup", "PtyHost"]

_log = logging.getLogger(__name__)

IDLE_WAIT_S = 0.5
"""Longest select() wait (s): bounds how late an external ``stop`` event is noticed."""

_EIO_BACKOFF_S = 0.05  # a master that reads EIO is left alone this long (never spin on it)
_STUCK_RETRY_S = 0.001  # a device whose next event does not move past now is retried this late
_READ_CHUNK = 65536
_DETACH_WAIT_S = 5.0


class _Closable:
    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class PtyHost(_Closable):
    """One device on one pseudo-terminal.

    The pty is opened at construction; `path` is the slave (``/dev/pts/N``) and ``link``, if
    given, a symlink to it. Serve it with `start` (a background thread) or `serve_forever` (the
    caller's thread), or hand several hosts to a `PtyGroup`. ``clock`` is the host's time source
    in seconds (monotonic wall time by default); select() timeouts are computed from its
    differences, so it must tick at wall-clock rate. ``max_pending_bytes`` bounds output that no
    client is reading; past it the oldest bytes are dropped (counted in `dropped_bytes`).

    ``baud`` is the line rate of the device's UART, by default the ``line_baud`` the device
    states; with neither (a USB CDC device) the rate a client sets is ignored, as such hardware
    ignores it. The line starts at that rate. A link that cannot be made raises
    `graspio.emulators.hosts.pty_link.LinkRefusedError` (an `OSError`) naming the path and why.
    """

    def __init__(
        self,
        device: ByteDevice,
        *,
        link: str | os.PathLike[str] | None = None,
        clock: Callable[[], float] = time.monotonic,
        max_pending_bytes: int = 65536,
        baud: int | None = None,
    ) -> None:
        if max_pending_bytes <= 0:
            raise ValueError(f"max_pending_bytes {max_pending_bytes} must be positive")
        self.device = device
        self._clock = clock
        self._max_pending = max_pending_bytes
        self._pending = bytearray()
        self._last_now = float("-inf")
        self._backoff_until = float("-inf")
        self._lock = threading.Lock()
        self._closed = False
        self._released = False
        self._loop: PtyGroup | None = None  # the group whose thread serves this host now
        self._detached = threading.Event()
        self._own: PtyGroup | None = None  # the group of one that `start` made
        self.dropped_bytes = 0
        self.error: BaseException | None = None
        """The exception the device raised on the host thread, if any (the host then closes)."""

        if baud is None:
            baud = line_baud_of(device)
        elif baud <= 0:
            raise ValueError(f"baud {baud} must be positive")
        self._link = Path(link) if link is not None else None
        self._master, self._slave, self._path, self._owned_link = open_raw_pty(baud, self._link)
        self.line = PtyLine(self._slave, baud) if baud is not None else None
        """The UART between client and device (its rate, its framing errors); None: no UART."""

    @property
    def path(self) -> str:
        """The slave's path, ``/dev/pts/N``."""
        return self._path

    @property
    def link(self) -> Path | None:
        return self._link

    @property
    def closed(self) -> bool:
        return self._closed

    def start(self) -> Self:
        """Serve on a background thread (named ``graspio-pty-host:<path>``) until `close`."""
        if self._closed or self._own is not None:
            raise RuntimeError(f"{self._path} is closed or already being served")
        self._own = PtyGroup([self], name=f"graspio-pty-host:{self._path}").start()
        return self

    def serve_forever(self, stop: threading.Event) -> None:
        """Serve on the calling thread until ``stop`` is set (noticed within `IDLE_WAIT_S`) or
        the host is closed (noticed at once)."""
        PtyGroup([self]).serve_forever(stop)

    def close(self) -> None:
        """Stop serving, remove the link, close the pty (the client sees a disconnect).

        Idempotent, and safe from any thread; it waits for the serving loop to let go of the fds.
        """
        with self._lock:
            self._closed = True
            loop = self._loop
        if loop is not None:
            if loop.on_loop_thread():
                return  # called from the device: the loop releases the pty on its next turn
            loop.wake()
            if not self._detached.wait(_DETACH_WAIT_S):
                _log.error("pty host %s: serving loop did not let go; closing anyway", self._path)
        self._release()
        own, self._own = self._own, None
        if own is not None:
            own.close()  # joins the thread `start` made

    # The loop's side, called only on the serving thread.
    def _attach(self, loop: PtyGroup) -> bool:
        with self._lock:
            if self._closed:
                return False
            if self._loop is not None:
                raise RuntimeError(f"{self._path} is already being served")
            self._loop = loop
            self._detached.clear()
            return True

    def _detach(self) -> None:
        with self._lock:
            self._loop = None
        self._detached.set()

    def _release(self) -> None:
        with self._lock:
            if self._released:
                return
            self._released = True
            self._closed = True
        # The link goes first: while we still hold the pts, nobody else can be given its number.
        if self._owned_link is not None:
            self._owned_link.remove()
        os.close(self._master)
        os.close(self._slave)

    def _wait_s(self, now: float) -> float | None:
        """Seconds until this host needs the loop without input; None = only on input."""
        if now < self._backoff_until:
            return self._backoff_until - now
        event = self.device.next_event_s()
        if event is None:
            return None
        if event <= self._last_now:  # advance_to() did not move it: do not spin on it
            return max(event - now, _STUCK_RETRY_S)
        return max(event - now, 0.0)

    def _service(self, readable: bool, writable: bool) -> None:
        data = b""
        # Room on a full line usually means a client opened and flushed its input: take the
        # TIOCPKT flush notice (non-blocking) before writing, so output queued for nobody is
        # dropped rather than handed to the new client.
        if readable or (writable and self._pending):
            data = self._read_master()
            if data and self.line is not None:
                data = self.line.from_client(data)
        now = self._clock()
        device = self.device
        if data:
            device.advance_to(now)
            device.receive(data, now)
        else:
            event = device.next_event_s()
            if event is None or event > now:
                if writable:
                    self._flush()
                return
            device.advance_to(now)
        self._last_now = now
        out = device.read_output(now)
        if out and self.line is not None:
            out = self.line.to_client(out)
        if out:
            self._pending += out
            self._flush()
            excess = len(self._pending) - self._max_pending
            if excess > 0:
                del self._pending[:excess]
                self.dropped_bytes += excess
        elif writable:
            self._flush()

    def _read_master(self) -> bytes:
        try:
            packet = os.read(self._master, _READ_CHUNK)
        except BlockingIOError:
            return b""
        except OSError as err:
            if err.errno != errno.EIO:
                raise
            packet = b""  # every slave closed: cannot happen while we hold ours
        if not packet:
            # EIO or EOF on a readable master: back off so the loop never spins on it.
            self._backoff_until = self._clock() + _EIO_BACKOFF_S
            return b""
        # Packet mode: a read is TIOCPKT_DATA (0) + data, or one byte of control flags.
        if packet[0] == termios.TIOCPKT_DATA:
            return packet[1:]
        if packet[0] & termios.TIOCPKT_FLUSHREAD:
            self.dropped_bytes += len(self._pending)
            self._pending.clear()
        return b""

    def _flush(self) -> None:
        pending = self._pending
        while pending:
            try:
                written = os.write(self._master, pending)
            except BlockingIOError:
                return  # the client is not reading; select() says when there is room again
            except OSError as err:
                if err.errno != errno.EIO:
                    raise
                pending.clear()  # no slave open: the kernel would discard it anyway
                return
            del pending[:written]


class PtyGroup(_Closable):
    """Several `PtyHost` served by one select() loop on one thread, so every device call happens
    on that thread. A self-pipe wakes the loop at once when a host closes.

    Closing the group closes its hosts; closing one host only takes it out of the loop, which
    ends when no host is left. ``tick`` (optional) runs on the loop thread before the hosts are
    served, each time round, and returns the seconds until it wants to run again: a pybullet
    world stepped in real time beside its devices, so every world call stays on one thread.
    """

    def __init__(
        self,
        hosts: Iterable[PtyHost],
        *,
        name: str | None = None,
        tick: Callable[[], float] | None = None,
    ) -> None:
        self.hosts = tuple(hosts)
        self._tick = tick
        self._name = name or "graspio-pty-group:" + ",".join(h.path for h in self.hosts)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._thread_id: int | None = None
        self._wake_lock = threading.Lock()  # the pipe's fds must not be reused under wake()
        self._wake_r = self._wake_w = -1

    def start(self) -> Self:
        """Serve on a background thread until `close`."""
        if self._thread is not None:
            raise RuntimeError(f"{self._name} is already being served")
        self._thread = threading.Thread(
            target=self.serve_forever, args=(self._stop,), name=self._name, daemon=True
        )
        self._thread.start()
        return self

    def close(self) -> None:
        """Close every host and stop the thread. Idempotent."""
        self._stop.set()
        for host in self.hosts:
            host.close()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(_DETACH_WAIT_S)

    def on_loop_thread(self) -> bool:
        return self._thread_id == threading.get_ident()

    def wake(self) -> None:
        with self._wake_lock:
            if self._wake_w >= 0:
                with contextlib.suppress(BlockingIOError):  # a full pipe: already awake
                    os.write(self._wake_w, b"\0")

    def serve_forever(self, stop: threading.Event) -> None:
        """Serve on the calling thread until ``stop`` is set (noticed within `IDLE_WAIT_S`) or
        every host has closed."""
        self._thread_id = threading.get_ident()
        tighten_timer_slack()
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)
        attached: list[PtyHost] = []
        try:
            attached = [host for host in self.hosts if host._attach(self)]
            self._serve(list(attached), stop)
        finally:
            for host in attached:
                host._detach()
            with self._wake_lock:
                os.close(self._wake_r)
                os.close(self._wake_w)
                self._wake_r = self._wake_w = -1
            self._thread_id = None

    def _serve(self, hosts: list[PtyHost], stop: threading.Event) -> None:
        wake_r = self._wake_r
        while hosts and not stop.is_set():
            timeout = IDLE_WAIT_S
            if self._tick is not None:
                timeout = min(timeout, max(self._tick(), 0.0))
            rlist = [wake_r]
            wlist = []
            for host in hosts:
                now = host._clock()
                wait = host._wait_s(now)
                if wait is not None and wait < timeout:
                    timeout = wait
                if now >= host._backoff_until:
                    rlist.append(host._master)
                if host._pending:
                    wlist.append(host._master)
            readable, writable, _ = select.select(rlist, wlist, [], timeout)
            if wake_r in readable:
                with contextlib.suppress(BlockingIOError):
                    while os.read(wake_r, 512):
                        pass
            for host in list(hosts):
                if host._closed:
                    hosts.remove(host)
                    host._detach()
                    host._release()  # idempotent: close() on another thread may race us to it
                    continue
                try:
                    host._service(host._master in readable, host._master in writable)
                except Exception as err:
                    # One faulty device must not hang its client or stop the others: record,
                    # log, and hang up its pty so the client sees a disconnect.
                    _log.exception("pty host %s: device failed; closing", host.path)
                    host.error = err
                    hosts.remove(host)
                    host._detach()
                    host._release()
