"""`graspio demo`'s options, checked before any work starts, and what keeps two demos apart.

Every option is checked by argparse (a one-line usage error, exit 2) with the command line's
shared checks (`tools.options`): the object and the configuration by name (ASCII spellings of
the configurations accepted), the seed as an integer, the report folder as one this user can
create and write. `ReportLock` then holds the report folder for the run: a second demo writing
to the same folder is refused, naming the first, so two demos at once never write over each
other's report. Nothing here imports the world.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import os
from pathlib import Path
from types import TracebackType

from graspio.tools import options
from graspio.tools.regrasp_names import CONFIG_NAMES, OBJECTS

DEFAULT_REPORT = Path("graspio-reports") / "demo"
LOCK_NAME = ".graspio-demo.lock"


def add_demo_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--object",
        default="o0",
        type=options.choice_of(OBJECTS, "object"),
        help="paper 003 object o0..o9 (default o0)",
    )
    parser.add_argument(
        "--config",
        default="y 10 %",
        type=options.choice_of(CONFIG_NAMES, "configuration"),
        metavar="CONFIG",
        help="the initial pose error, a row of paper 003's tables such as 'z 20 %%', "
        "'beta 10' or 'y beta 20' (default 'y 10 %%': a direct grasp of the box fails there)",
    )
    parser.add_argument(
        "--seed", type=options.integer, default=0, help="which side the error goes to"
    )
    parser.add_argument(
        "--timing",
        choices=("reference", "fast"),
        default="reference",
        help="emulator timing profile (default reference)",
    )
    parser.add_argument(
        "--report",
        type=options.report_folder,
        default=str(DEFAULT_REPORT),  # a string, so argparse checks the default too
        metavar="DIR",
        help=f"report folder (default {DEFAULT_REPORT})",
    )


class ReportLock:
    """An exclusive lock on a report folder for one run (released when the process ends, even
    if it is killed). Raises `OSError` naming the holder when another run has it."""

    def __init__(self, folder: Path) -> None:
        self.path = folder / LOCK_NAME
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise OSError(
                f"another graspio demo (pid {holder}) is writing {folder}; "
                "give this one its own --report DIR"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._fd = fd

    def close(self) -> None:
        if self._fd >= 0:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, 0)
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> ReportLock:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
