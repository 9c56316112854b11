"""Starting ``graspio emulate`` daemons as child processes, and stopping them cleanly.

A daemon never outlives the process that started it: `stop` (SIGTERM, then SIGKILL) runs on
every way out of a ``with`` block, Ctrl-C and SIGTERM included, and on Linux the kernel sends
the daemon SIGTERM when its parent dies without cleaning up (SIGKILL, a crash):
``prctl(PR_SET_PDEATHSIG)``, set in the child before it runs graspio. The daemon stays in its
parent's process group, so a terminal's Ctrl-C reaches it too (it exits 0 on SIGINT).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import selectors
import signal
import subprocess
import sys
from collections.abc import Sequence
from types import TracebackType

from graspio.drivers.errors import DeviceTimeoutError, GraspioError

PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the parent goes (Linux; elsewhere a no-op)."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() == 1:  # the parent died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


class EmulatorDaemon:
    """A ``graspio emulate ...`` child process; ``port`` is the path it printed first."""

    def __init__(self, args: Sequence[str], *, start_timeout_s: float = 20.0) -> None:
        self.args = [sys.executable, "-m", "graspio.tools", "emulate", *args]
        self.start_timeout_s = start_timeout_s
        self.process: subprocess.Popen[str] | None = None
        self.port = ""

    def start(self) -> str:
        self.process = subprocess.Popen(
            self.args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=False,
            preexec_fn=die_with_parent,  # noqa: PLW1509 (only ctypes and a syscall in the child)
        )
        try:
            return self._await_port()
        except BaseException:  # Ctrl-C or SIGTERM while waiting: no daemon left behind
            self.stop()
            raise

    def _await_port(self) -> str:
        assert self.process is not None and self.process.stdout is not None
        with selectors.DefaultSelector() as selector:
            selector.register(self.process.stdout, selectors.EVENT_READ)
            if not selector.select(self.start_timeout_s):
                self.stop()
                raise DeviceTimeoutError(
                    f"emulator {' '.join(self.args[3:])} printed no port within "
                    f"{self.start_timeout_s} s"
                )
        line = self.process.stdout.readline().strip()
        if not line:
            err = self.process.stderr.read() if self.process.stderr else ""
            self.stop()
            raise GraspioError(f"emulator {' '.join(self.args[3:])} failed to start:\n{err}")
        self.port = line
        return line

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGTERM, wait (bounded), SIGKILL as the last resort; returns the exit code."""
        process = self.process
        if process is None:
            return 0
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        for stream in (process.stdout, process.stderr):
            if stream is not None:
                stream.close()
        self.process = None
        return process.returncode

    def __enter__(self) -> EmulatorDaemon:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
