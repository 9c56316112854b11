"""Operating-system work for the pty host: opening a raw pseudo-terminal, its line speed, and
timer slack (reliability.md §3 and §6 say why each step is there). The stable link is
`graspio.emulators.hosts.pty_link`."""

from __future__ import annotations

import array
import contextlib
import ctypes
import fcntl
import os
import stat
import struct
import termios
import tty
from pathlib import Path

from graspio.emulators.hosts.pty_link import OwnedLink

_TCGETS2 = 0x802C542A
_TCSETS2 = 0x402C542B
_BOTHER = 0o010000
_TERMIOS2_CFLAG, _TERMIOS2_ISPEED, _TERMIOS2_OSPEED = 2, 9, 10


def open_raw_pty(
    baud: int | None = None, link: Path | None = None
) -> tuple[int, int, str, OwnedLink | None]:
    """Open a pty, raw before anyone can open it; returns (master fd, slave fd, slave path,
    the link made to it if ``link`` was given).

    The master is non-blocking and in packet mode (TIOCPKT), so a client's input flush is seen.
    The slave keeps the mode devpts gave it (0600 here) or is narrowed to owner-only, never
    widened. With ``baud``, the line starts at that speed, so a client that never sets one (a
    raw ``open``) finds the device's rate, as it would on an adapter left at it. With ``link``,
    an `OwnedLink` to the slave is made (`LinkRefusedError` if it cannot be without harm).
    """
    master, slave = os.openpty()
    try:
        # cfmakeraw: no echo, ICANON, ISIG, ICRNL, IXON, OPOST; 8 bits; VMIN 1, VTIME 0.
        tty.setraw(slave, termios.TCSANOW)
        if baud is not None:
            set_speed(slave, baud)
        mode = os.fstat(slave).st_mode
        if mode & 0o077:  # a host mounted devpts wider than 0600: narrow it, never widen
            os.fchmod(slave, stat.S_IMODE(mode) & 0o700)
        os.set_blocking(master, False)
        fcntl.ioctl(master, termios.TIOCPKT, struct.pack("i", 1))
        path = os.ttyname(slave)
        owned = OwnedLink(link, path) if link is not None else None
    except BaseException:
        os.close(master)
        os.close(slave)
        raise
    return master, slave, path, owned


def set_speed(fd: int, baud: int) -> None:
    """Set both speeds of tty ``fd`` to ``baud``: its B-constant, or BOTHER through termios2
    (TCSETS2) as pyserial does for a rate without one."""
    constant = getattr(termios, f"B{baud}", None)
    if constant is not None:
        attrs = termios.tcgetattr(fd)
        attrs[4] = attrs[5] = constant
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        return
    buf = array.array("i", [0] * 64)
    fcntl.ioctl(fd, _TCGETS2, buf)
    buf[_TERMIOS2_CFLAG] = (buf[_TERMIOS2_CFLAG] & ~termios.CBAUD) | _BOTHER
    buf[_TERMIOS2_ISPEED] = buf[_TERMIOS2_OSPEED] = baud
    fcntl.ioctl(fd, _TCSETS2, buf)


_PR_SET_TIMERSLACK = 29


def tighten_timer_slack() -> None:
    """Ask Linux for 1 µs timer slack on this thread (default 50 µs), best effort.

    Wire-timed replies fall due about a millisecond apart; the default slack would add up to
    50 µs to every timed wake-up, a visible share of a 1.65 ms poll.
    """
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_TIMERSLACK, 1000, 0, 0, 0)
