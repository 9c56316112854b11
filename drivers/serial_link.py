"""Opening serial ports by path or URL, with pyserial's errors re-raised as graspio's.

Every serial driver opens its port here, through `serial.serial_for_url`, so a device path
(/dev/ttyUSB0), a pty daemon's link, or an in-process URL (graspio://...) are the same to it.

A graspio daemon's link (``--link``) is a plain symlink to ``/dev/pts/N`` with a record beside it,
``.NAME.graspio-link`` (written by `graspio.emulators.hosts.pty_link`; the two sides share only
that format). pts numbers are reused: a daemon killed with SIGKILL leaves a link that may point
at a stranger's terminal, so `open_serial` refuses a link whose record says it is stale (its
daemon is gone, or no longer holds that pts) before opening anything. A symlink with no record
(a user's ``/dev/serial/by-id`` shortcut) is followed as ever.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import termios
from collections.abc import Iterator
from contextlib import contextmanager

import serial
from graspio.drivers.errors import (
    DeviceNotFoundError,
    DisconnectedError,
    GraspioError,
    PortNotOpenError,
    TransportError,
)
from graspio.drivers.interfaces import Clock

_EPS_S = 1e-9
WRITE_TIMEOUT_S = 0.5
"""A write that cannot drain in this time means nobody reads the line (a full pty buffer)."""
_MAX_LINK_HOPS = 8


def _start_time(pid: int) -> int | None:
    """Process ``pid``'s start time in clock ticks (/proc/PID/stat field 22); None: no such."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return int(f.read().rpartition(b")")[2].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def _stale_reason(link: str) -> str | None:
    """Why graspio's record says ``link`` is stale; None if it is live or not graspio's."""
    folder, name = os.path.split(link)
    try:
        with open(os.path.join(folder, f".{name}.graspio-link"), encoding="utf-8") as f:
            record = json.load(f)
        pid, start, pts = int(record["pid"]), int(record["start"]), str(record["pts"])
        if record.get("graspio_link") != 1 or os.readlink(link) != pts:
            return None  # not a record of this link: a symlink graspio did not make
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None
    if _start_time(pid) != start:
        return f"the graspio daemon that made it (pid {pid}) is gone"
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except PermissionError:
        return None  # another user's daemon: its pid and start time agree
    except OSError:
        return f"the graspio daemon that made it (pid {pid}) is gone"
    for fd in fds:
        with contextlib.suppress(OSError):
            if os.readlink(f"/proc/{pid}/fd/{fd}") == pts:
                return None
    return f"the graspio daemon that made it (pid {pid}) no longer holds {pts}"


def refuse_stale_link(port: str) -> None:
    """Raise `DeviceNotFoundError` if ``port``, or a symlink it leads through, is a stale graspio
    link: the pts it names may now be another program's terminal. URLs are left alone."""
    if "://" in port:
        return
    path = port
    for _ in range(_MAX_LINK_HOPS):
        if not os.path.islink(path):
            return
        reason = _stale_reason(path)
        if reason is not None:
            raise DeviceNotFoundError(
                f"{port!r} is a stale graspio link ({path} -> {os.readlink(path)}): {reason};"
                " not opened, as that pts may now be another program's terminal"
            )
        path = os.path.join(os.path.dirname(path), os.readlink(path))


def open_serial(
    port: str,
    *,
    baudrate: int,
    timeout_s: float | None = 0.0,
    exclusive: bool = True,
) -> serial.SerialBase:
    """Open ``port`` (a device path or a pyserial URL) 8N1, exclusively where the OS allows it.

    A stale graspio link is refused with `DeviceNotFoundError` before anything is opened.
    """
    refuse_stale_link(port)
    try:
        return serial.serial_for_url(
            port,
            baudrate=baudrate,
            bytesize=serial.EIGHTBITS,
            parity=serial.PARITY_NONE,
            stopbits=serial.STOPBITS_ONE,
            timeout=timeout_s,
            write_timeout=WRITE_TIMEOUT_S,
            exclusive=exclusive,
        )
    except serial.SerialException as exc:
        code = getattr(exc, "errno", None)
        text = str(exc)
        if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO) or "No such file" in text:
            raise DeviceNotFoundError(f"no serial device at {port!r}: {exc}") from exc
        raise TransportError(f"cannot open {port!r}: {exc}") from exc
    except (OSError, ValueError) as exc:
        raise TransportError(f"cannot open {port!r}: {exc}") from exc


def read_until_deadline(
    port: serial.SerialBase,
    count: int,
    deadline: float,
    clock: Clock,
    timeout_s: float,
) -> bytes:
    """Up to ``count`` bytes from ``port``, reading until ``deadline`` on ``clock`` at most.

    The port's timeout is set to ``timeout_s`` and only shortened near the deadline:
    reconfiguring a real port costs syscalls. On an in-process port the reads themselves
    advance simulated time. Call inside `serial_errors`.
    """
    if port.timeout != timeout_s:
        port.timeout = timeout_s
    data = bytearray()
    while len(data) < count:
        remaining = deadline - clock.now()
        if remaining <= _EPS_S:
            break
        if port.timeout is None or remaining < port.timeout:
            port.timeout = remaining
        data += port.read(count - len(data))
    return bytes(data)


@contextmanager
def serial_errors(port: str) -> Iterator[None]:
    """Re-raise pyserial and OS errors from I/O on ``port`` as graspio transport errors."""
    try:
        yield
    except GraspioError as exc:
        if isinstance(exc, serial.SerialException):  # an in-process endpoint withdrawn under us
            raise DisconnectedError(f"{port!r} went away: {exc}") from exc
        raise
    except serial.PortNotOpenError as exc:
        raise PortNotOpenError(f"{port!r} is not open") from exc
    except serial.SerialTimeoutException as exc:
        raise TransportError(f"write to {port!r} timed out: nobody drains the line") from exc
    except serial.SerialException as exc:
        raise DisconnectedError(f"{port!r} went away: {exc}") from exc
    except (OSError, termios.error) as exc:
        # Once a pty's master is gone, pyserial's in_waiting raises a bare OSError (EIO) and
        # reset_input_buffer a termios.error, neither of them a SerialException.
        raise DisconnectedError(f"{port!r} went away: {exc}") from exc


def close_quietly(port: serial.SerialBase | None, name: str) -> None:
    """Close ``port`` if there is one; a link already gone has nothing more to close."""
    if port is None:
        return
    try:
        with serial_errors(name):
            port.close()
    except GraspioError:
        pass
