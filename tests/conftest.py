"""Suite-wide fixtures: every test is checked for leaks (ARCHITECTURE.md "Testing shape").

A test fails at teardown if it leaves behind a new thread, a new pty, pipe, socket or eventfd
(compared by /proc/self/fd), a child process, an in-process serial endpoint or factory, or an
in-process CAN endpoint or a `GraspioCanBus` not shut down (the registries are process-global).
Threads and children get a short grace to finish. Leaked endpoints, factories and buses are
withdrawn so one leak does not fail every test after it. Resources set up by
module- or session-scoped fixtures exist before the snapshot and are not counted.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator

import pytest
from graspio.emulators.hosts import can_interface, inprocess

_GRACE_S = 2.0
# Kinds of fd a host or bus opens; regular files are left out (libraries cache them lazily).
_WATCHED = ("/dev/pts/", "/dev/ptmx", "pipe:", "socket:", "anon_inode:")


def _watched_fds() -> dict[int, str]:
    fds: dict[int, str] = {}
    for entry in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{entry}")
        except OSError:
            continue  # the directory fd listdir used, closed by now
        if target.startswith(_WATCHED):
            fds[int(entry)] = target
    return fds


def _children() -> set[int]:
    pids: set[int] = set()
    for task in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{task}/children") as f:
                pids.update(int(pid) for pid in f.read().split())
        except OSError:
            continue  # the task ended, or the kernel lacks CONFIG_PROC_CHILDREN
    return pids


@pytest.fixture(autouse=True)
def leak_check() -> Iterator[None]:
    threads = set(threading.enumerate())
    fds = _watched_fds()
    children = _children()
    names = set(inprocess.published_names())
    kinds = set(inprocess.factory_kinds())
    can_names = set(can_interface.published_can())
    can_buses = set(can_interface.open_can_buses())
    yield

    deadline = time.monotonic() + _GRACE_S
    while True:
        new_threads = [t for t in threading.enumerate() if t not in threads and t.is_alive()]
        new_fds = {fd: t for fd, t in _watched_fds().items() if fds.get(fd) != t}
        new_children = _children() - children
        if not (new_threads or new_fds or new_children) or time.monotonic() >= deadline:
            break
        time.sleep(0.02)
    leaked_names = sorted(set(inprocess.published_names()) - names)
    leaked_kinds = sorted(set(inprocess.factory_kinds()) - kinds)
    for name in leaked_names:
        inprocess.unpublish(name)
    for kind in leaked_kinds:
        inprocess.unregister_factory(kind)
    leaked_buses = [bus for bus in can_interface.open_can_buses() if bus not in can_buses]
    for bus in leaked_buses:
        bus.shutdown()
    leaked_can = sorted(set(can_interface.published_can()) - can_names)
    for name in leaked_can:
        can_interface.unpublish_can(name)

    problems = []
    if new_threads:
        problems.append(f"threads still alive: {[t.name for t in new_threads]}")
    if new_fds:
        problems.append(f"fds still open: {new_fds}")
    if new_children:
        problems.append(f"child processes left: {sorted(new_children)}")
    if leaked_names:
        problems.append(f"in-process endpoints still published: {leaked_names}")
    if leaked_kinds:
        problems.append(f"in-process factories still registered: {leaked_kinds}")
    if leaked_can:
        problems.append(f"in-process CAN endpoints still published: {leaked_can}")
    if leaked_buses:
        problems.append(f"in-process CAN buses not shut down: {[str(b) for b in leaked_buses]}")
    if problems:
        pytest.fail("leak check: " + "; ".join(problems), pytrace=False)


# -- the opt-in hardware suite (tests/hardware, README "Checking real hardware") ---------------

HARDWARE_KINDS = (
    "robotiq",
    "proximity",
    "tactile-pads",
    "remodel-tactile",
    "remodel-proximity",
    "buspirate",
    "usb-iss",
    "barrett",
)


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("hardware", "the opt-in hardware suite (pytest -m hardware)")
    group.addoption("--port", help="the device's serial port, or the Barrett's CAN channel")
    group.addoption("--device", choices=HARDWARE_KINDS, help="which kind of device is on --port")
    group.addoption(
        "--can-interface",
        default="socketcan",
        help="python-can interface for --device barrett (socketcan, slcan, ...)",
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """A hardware test runs only with -m hardware, --port and its own --device: it moves real
    jaws, so it is never picked up by a plain run."""
    port, device = config.getoption("--port"), config.getoption("--device")
    chosen = "hardware" in (config.getoption("-m") or "")
    for item in items:
        marker = item.get_closest_marker("hardware")
        if marker is None:
            continue
        kind = marker.args[0] if marker.args else None
        if not chosen:
            reason = "hardware test: run with -m hardware --port PORT --device KIND"
        elif port is None:
            reason = "hardware test: --port PORT is missing (and --device KIND)"
        elif device != kind:
            reason = f"hardware test for --device {kind}; --device is {device}"
        else:
            continue
        item.add_marker(pytest.mark.skip(reason=reason))
