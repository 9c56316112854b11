"""``graspio emulate DEVICE``: serve an emulated device on a pseudo-terminal until signalled.

The port path is the first line of standard output; logs go to standard error. SIGINT or
SIGTERM stops the daemon, which removes its link (if ``--link`` made one) and exits 0. Every
option is checked before the device is built (exit 2 and argparse's one line); a ``--link`` that
cannot be made (its folder missing, a file or another daemon's live link in the way) is refused
the same way, naming the path and what stands there, before anything is served. Building the
parsers imports no firmware: `graspio.tools.emulate_devices` is loaded by the command itself.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
from typing import Any

from graspio.protocols.robotiq import DEFAULT_BAUD, DEFAULT_SLAVE_ID, MODELS
from graspio.tools import emulate_sensors, options
from graspio.tools.console import stop_on_signals

log = logging.getLogger("graspio.emulate")


def add_parser(commands: Any) -> None:
    parser = commands.add_parser("emulate", help="serve an emulated device on a pty")
    devices = parser.add_subparsers(dest="device", required=True, metavar="DEVICE")
    robotiq = devices.add_parser("robotiq", help="Robotiq 2F-85 / 2F-140 / Hand-E on Modbus RTU")
    robotiq.add_argument("--model", choices=sorted(MODELS), default="2F-85")
    robotiq.add_argument(
        "--slave-id",
        type=options.slave_id,
        action="append",
        metavar="N",
        help=f"a gripper at slave id N (1..247); repeat for several on one bus "
        f"(default {DEFAULT_SLAVE_ID})",
    )
    robotiq.add_argument(
        "--object-mm",
        type=options.distance_mm,
        metavar="W",
        help="an object W mm wide held between the jaws (analytic plant; at most the model's "
        "stroke); default: none",
    )
    robotiq.add_argument(
        "--baud",
        type=options.baud,
        default=DEFAULT_BAUD,
        metavar="B",
        help=f"line rate for wire timing (default {DEFAULT_BAUD})",
    )
    robotiq.add_argument(
        "--wire-timing",
        action="store_true",
        help="delay replies as an 8N1 line at --baud would",
    )
    robotiq.add_argument(
        "--exceptions",
        action="store_true",
        help="answer bad requests with Modbus exceptions (the gripper itself stays silent)",
    )
    add_common(robotiq)
    robotiq.set_defaults(run=run_robotiq, check=check_robotiq, usage_parser=robotiq)

    barrett = devices.add_parser(
        "barrett",
        help="Barrett BH8-280 hand, tactile pads and F/T sensor, as an SLCAN adapter on a pty",
    )
    barrett.add_argument(
        "--firmware", type=int, choices=(175, 142), default=175, help="hand pucks' VERS"
    )
    barrett.add_argument("--no-tactile", action="store_true", help="no tactile pads")
    barrett.add_argument("--no-ft", action="store_true", help="no F/T sensor on the bus")
    add_common(barrett)
    barrett.set_defaults(run=run_barrett, usage_parser=barrett)

    emulate_sensors.add_parsers(devices, add_common)


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--link", metavar="PATH", help="also make a symlink to the port at PATH")
    parser.add_argument(
        "--timing",
        choices=("reference", "fast"),
        default="reference",
        help="device durations as on the device (reference) or scaled down (fast)",
    )


def check_robotiq(args: argparse.Namespace) -> None:
    """What one option alone cannot say: distinct slave ids, an object the jaws can open on."""
    slave_ids = args.slave_id or [DEFAULT_SLAVE_ID]
    if len(set(slave_ids)) != len(slave_ids):
        raise argparse.ArgumentTypeError(
            f"--slave-id: each gripper needs its own id (given {', '.join(map(str, slave_ids))})"
        )
    stroke = MODELS[args.model].stroke_mm
    if args.object_mm is not None and args.object_mm > stroke:
        raise argparse.ArgumentTypeError(
            f"--object-mm {args.object_mm:g}: wider than the {args.model} opens ({stroke:g} mm)"
        )


def run_robotiq(args: argparse.Namespace) -> int:
    from graspio.tools.emulate_devices import robotiq  # noqa: PLC0415 (firmware: only to serve)

    slave_ids = args.slave_id or [DEFAULT_SLAVE_ID]
    device = robotiq(args, slave_ids)
    log.info(
        "Robotiq %s at slave id(s) %s, %s timing%s",
        args.model,
        ", ".join(map(str, slave_ids)),
        args.timing,
        f", wire timing at {args.baud} baud" if args.wire_timing else "",
    )
    # The firmware states its line rate (ModbusRtuServer.line_baud is --baud); passed here as
    # well so the pty starts at --baud whatever the device wrapper in front of it says.
    return serve(device, args.link, parser=args.usage_parser, baud=args.baud)


def run_barrett(args: argparse.Namespace) -> int:
    from graspio.tools.emulate_devices import barrett  # noqa: PLC0415 (firmware: only to serve)

    device = barrett(args)
    log.info(
        "Barrett BH8-280, firmware %d, tactile %s, F/T %s, %s timing; open it with "
        "can.Bus(interface='slcan', channel=PORT, bitrate=1_000_000, sleep_after_open=0)",
        args.firmware,
        "off" if args.no_tactile else "on",
        "off" if args.no_ft else "on",
        args.timing,
    )
    return serve(device, args.link, parser=args.usage_parser)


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
