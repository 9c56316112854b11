"""A pty host's stable link (``--link PATH``): made only where nothing but a stale graspio link
stands, and known as graspio's, live or stale, by the record beside it.

pts numbers are reused: a daemon killed with SIGKILL leaves its link pointing at ``/dev/pts/N``,
and the next program given N (a shell, another daemon) would receive whatever a client opening
the link writes. So a link stays a plain symlink to ``/dev/pts/N`` (every serial client opens
it), and beside it, in the same folder, a record ``.NAME.graspio-link`` says who made it::

    {"graspio_link": 1, "pid": 4242, "start": 81237, "pts": "/dev/pts/7", "token": "9f..."}

``start`` is the process's start time in clock ticks (/proc/PID/stat field 22), so a reused pid
is not mistaken for the owner. A link is **live** while its record's process still runs and
still holds that pts open (the host keeps its slave fd for its whole life); it is **stale**
when the process is gone, is another process, or no longer holds the pts. The driver side
(`graspio.drivers.serial_link.open_serial`) reads the same record and refuses a stale link
before opening it; the two sides meet only at this file format (drivers never import
emulators), so the check is written on each side.

Nothing graspio did not make is deleted or replaced: a regular file, a directory, a symlink
without a matching record, and a live link of another daemon are refused with
`LinkRefusedError`. Making, replacing and removing happen under an exclusive flock of the
folder, so two hosts starting on one path cannot both win.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import secrets
import stat
import threading
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

from graspio.protocols.errors import GraspioError

__all__ = ["LinkRecord", "LinkRefusedError", "OwnedLink", "link_state", "record_path"]

_FORMAT = 1


class LinkRefusedError(GraspioError, OSError):
    """``--link PATH`` cannot be made without touching something graspio did not make, or its
    folder is missing. The message is one line naming the path and why; ``errno`` is EEXIST
    (something stands there) or ENOENT/ENOTDIR (the folder)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.errno = code


@dataclass(frozen=True, slots=True)
class LinkRecord:
    pid: int
    start: int
    pts: str
    token: str


def record_path(link: Path) -> Path:
    """Where the record of ``link`` lives: ``.NAME.graspio-link`` in the link's folder."""
    return link.with_name(f".{link.name}.graspio-link")


def read_record(link: Path) -> LinkRecord | None:
    """The record beside ``link``, or None if there is none or it is not one of ours."""
    try:
        raw = json.loads(record_path(link).read_text(encoding="utf-8"))
        if raw.get("graspio_link") != _FORMAT:
            return None
        return LinkRecord(int(raw["pid"]), int(raw["start"]), str(raw["pts"]), str(raw["token"]))
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None


def process_start(pid: int) -> int | None:
    """The start time of process ``pid`` (clock ticks since boot), or None if there is none."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rpartition(b")")[2].split()
        return int(fields[19])  # field 22; the split starts at field 3 (state)
    except (OSError, ValueError, IndexError):
        return None


def stale_reason(record: LinkRecord) -> str | None:
    """Why ``record``'s link is stale, or None while its process runs and holds the pts."""
    start = process_start(record.pid)
    if start is None:
        return f"the graspio daemon that made it (pid {record.pid}) is gone"
    if start != record.start:
        return f"pid {record.pid} that made it has exited and the number now names another process"
    try:
        fds = os.listdir(f"/proc/{record.pid}/fd")
    except PermissionError:
        return None  # another user's process: pid and start time agree, trust them
    except OSError:
        return f"the graspio daemon that made it (pid {record.pid}) is gone"
    for fd in fds:
        with contextlib.suppress(OSError):
            if os.readlink(f"/proc/{record.pid}/fd/{fd}") == record.pts:
                return None
    return f"pid {record.pid} that made it no longer holds {record.pts}"


def link_state(link: Path) -> tuple[str, LinkRecord | None, str]:
    """("absent" | "stale" | "live" | "foreign", record, a phrase saying what stands there)."""
    try:
        info = os.lstat(link)
    except FileNotFoundError:
        return "absent", None, "nothing"
    if not stat.S_ISLNK(info.st_mode):
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "a file that is not a link"
        return "foreign", None, kind
    target = os.readlink(link)
    record = read_record(link)
    if record is None or record.pts != target:
        return "foreign", None, f"a symlink to {target} that graspio did not make"
    reason = stale_reason(record)
    if reason is None:
        return "live", record, f"the live link of graspio daemon pid {record.pid} ({target})"
    return "stale", record, f"a stale graspio link to {target}: {reason}"


@contextlib.contextmanager
def _folder_locked(link: Path) -> Iterator[None]:
    folder = link.parent
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except FileNotFoundError:
        raise LinkRefusedError(
            f"cannot make link {link}: the folder {folder} does not exist", errno.ENOENT
        ) from None
    except NotADirectoryError:
        raise LinkRefusedError(
            f"cannot make link {link}: {folder} is not a folder", errno.ENOTDIR
        ) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the flock


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")


class OwnedLink:
    """A link to ``target`` this process made at ``link``, with its record; `remove` undoes it
    if both are still ours."""

    def __init__(self, link: Path, target: str) -> None:
        start = process_start(os.getpid())
        if start is None:
            raise OSError(errno.ENOSYS, "graspio links need /proc to record their owner")
        self.link = link
        self.record = LinkRecord(os.getpid(), start, target, secrets.token_hex(8))
        with _folder_locked(link):
            state, _, what = link_state(link)
            if state in ("foreign", "live"):
                raise LinkRefusedError(
                    f"refusing to make link {link}: {what} stands there", errno.EEXIST
                )
            if state == "absent":
                os.symlink(target, link)  # fails, never replaces, if something appeared
            else:
                # A stale graspio link: swap it atomically so no client sees the path missing.
                tmp = _temp_name(link)
                os.symlink(target, tmp)
                try:
                    os.replace(tmp, link)
                except BaseException:
                    tmp.unlink(missing_ok=True)
                    raise
            try:
                self._write_record()
            except BaseException:
                link.unlink(missing_ok=True)
                raise

    def _write_record(self) -> None:
        path = record_path(self.link)
        tmp = _temp_name(path)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                json.dump({"graspio_link": _FORMAT, **asdict(self.record)}, f)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise

    def remove(self) -> None:
        """Remove the link if it still points at our pts, and the record if it is still ours.

        Call while the pts is still held: then no other program can have been given its number.
        """
        with contextlib.suppress(LinkRefusedError), _folder_locked(self.link):
            with contextlib.suppress(OSError):
                if os.readlink(self.link) == self.record.pts:
                    self.link.unlink()
            record = read_record(self.link)
            if record is not None and record.token == self.record.token:
                record_path(self.link).unlink(missing_ok=True)
