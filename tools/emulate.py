"""``graspio emulate DEVICE``: serve an emulated device on a pseudo-terminal until signalled.

The port path is the first line of standard output; logs go to standard error. SIGINT or
SIGTERM stops the daemon, which removes its link (if ``--link`` made one) and exits 0. Every
option is checked before the device is built (exit 2 and argparse's one line); a ``--link`` that
cannot be made (its folder missing, a file or another daemon's live link in the way) is refused
the same way, naming the path and what stands there, before anything is served. Building the
parsers imports no firmware: `graspio.tools.emulate_devices` is loaded by the command itself.
Devices and their options are the device registry's (`graspio.emulators.registry`).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
from typing import Any

from graspio.tools import emulate_sensors
from graspio.tools.console import stop_on_signals

log = logging.getLogger("graspio.emulate")


def add_parser(commands: Any) -> None:
    parser = commands.add_parser("emulate", help="serve an emulated device on a pty")
    devices = parser.add_subparsers(dest="device", required=True, metavar="DEVICE")
    # One subcommand per kind in the device registry, its options the kind's schema.
    emulate_sensors.add_parsers(devices, add_common)


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--link", metavar="PATH", help="also make a symlink to the port at PATH")


def serve(
    device: Any,
    link: str | None,
    *,
    parser: argparse.ArgumentParser | None = None,
    baud: int | None = None,
) -> int:
    """Serve ``device`` on a pty until SIGINT/SIGTERM; print the port path first. With graspio's
    debug log on (``-v``), every request and reply is logged. ``baud``: the line rate, by
    default the ``line_baud`` the firmware states.

    A pty or link that cannot be made is a usage error, refused before anything is served:
    ``parser.error`` (argparse's usage and one error line, exit 2), or without a parser
    ``graspio emulate: error: ...`` on standard error and 2 returned.
    """
    from graspio.emulators.hosts.pty_host import PtyHost  # noqa: PLC0415
    from graspio.emulators.hosts.pty_link import LinkRefusedError  # noqa: PLC0415
    from graspio.tools.emulate_devices import logged  # noqa: PLC0415

    with contextlib.ExitStack() as stack:
        stop = stack.enter_context(stop_on_signals())
        try:
            host = stack.enter_context(PtyHost(logged(device), link=link, baud=baud))
        except LinkRefusedError as err:  # names the link and what stands there
            return _refused(parser, f"--link: {err}")
        except OSError as err:  # no pty to be had, or a link that failed half made
            return _refused(parser, f"cannot serve on a pty: {err}")
        host.start()
        print(host.path if link is None else link, flush=True)
        log.info("serving on %s%s", host.path, f" (link {link})" if link else "")
        while not stop.wait(0.5):
            pass
    return 0


def _refused(parser: argparse.ArgumentParser | None, message: str) -> int:
    if parser is not None:
        parser.error(message)  # exits 2
    print(f"graspio emulate: error: {message}", file=sys.stderr)
    return 2
