"""``graspio emulate`` for the sensor boards, the REMODEL fingers and the I2C bridges.

Each keeps the Robotiq command's contract (tools/emulate.py ``serve``): the port path first on
standard output, served until SIGINT/SIGTERM. With no world attached every plant shows nothing
(no surface in range, no contact, no ranging target) unless an option places a simple one.
Distances and pressures are non-negative; the firmware is imported only to serve
(`graspio.tools.emulate_devices`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from graspio.protocols.errors import CommandRangeError
from graspio.protocols.remodel import MAX_PROXIMITY_SENSORS
from graspio.tools import options


def add_parsers(devices: Any, add_common: Callable[[argparse.ArgumentParser], None]) -> None:
    proximity = devices.add_parser(
        "proximity", help="fingertip proximity board (PIC18F4550, paper 000), framed stream"
    )
    proximity.add_argument(
        "--surface-mm",
        type=options.distance_mm,
        metavar="D",
        help="a grey plane D mm before every fingertip",
    )
    _seed(proximity)
    add_common(proximity)
    proximity.set_defaults(run=_runner("proximity"), usage_parser=proximity)

    pads = devices.add_parser(
        "tactile-pads", help="11 x 11 tactile pad controller (paper 003), framed stream"
    )
    pads.add_argument("--pads", type=int, choices=(1, 2), default=2, help="pads fitted (2)")
    pads.add_argument(
        "--press-kpa",
        type=options.pressure_kpa,
        metavar="P",
        help="a 4 mm patch pressing P kPa on each pad",
    )
    _seed(pads)
    add_common(pads)
    pads.set_defaults(run=_runner("tactile_pads_device"), usage_parser=pads)

    tactile = devices.add_parser("remodel-tactile", help="REMODEL 5 x 5 tactile finger (paper 002)")
    tactile.add_argument(
        "--press-kpa",
        type=options.pressure_kpa,
        metavar="P",
        help="P kPa on every taxel (default: no contact)",
    )
    _seed(tactile)
    add_common(tactile)
    tactile.set_defaults(run=_runner("remodel_tactile_device"), usage_parser=tactile)

    remote = devices.add_parser(
        "remodel-proximity", help="REMODEL proximity finger: VL6180X sensors behind its PIC"
    )
    remote.add_argument(
        "--sensors",
        type=int,
        choices=range(1, MAX_PROXIMITY_SENSORS + 1),
        default=MAX_PROXIMITY_SENSORS,
        help=f"VL6180X sensors fitted (1..{MAX_PROXIMITY_SENSORS}, default 4)",
    )
    _target(remote)
    _seed(remote)
    add_common(remote)
    remote.set_defaults(run=_runner("remodel_proximity_device"), usage_parser=remote)

    for kind, text in (("buspirate", "Bus Pirate v3/v4"), ("usb-iss", "Devantech USB-ISS")):
        bridge = devices.add_parser(kind, help=f"{text} I2C bridge with VL6180X sensors behind it")
        bridge.add_argument(
            "--vl6180x",
            action="append",
            metavar="ADDR[,ce=PIN]",
            help="a VL6180X answering at ADDR after bring-up, its chip enable on PIN "
            "(repeatable; default one at 0x29)",
        )
        _target(bridge)
        _seed(bridge)
        add_common(bridge)
        bridge.set_defaults(
            run=_runner("bridge"), bridge=kind, check=check_bridge, usage_parser=bridge
        )


def _seed(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--seed", type=options.integer, default=0, help="noise seed (an integer; deterministic)"
    )


def _target(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--target-mm",
        type=options.distance_mm,
        metavar="D",
        help="a grey target D mm before every sensor",
    )


def check_bridge(args: argparse.Namespace) -> None:
    """The ``--vl6180x`` list as a whole: addresses, pins the bridge has, no two alike."""
    from graspio.emulators.firmware import i2c_bridges  # noqa: PLC0415 (its pins and rules)

    try:
        sensors = [i2c_bridges.parse_sensor_option(t) for t in args.vl6180x or ["0x29"]]
        i2c_bridges.check_sensors(args.bridge, sensors)
    except CommandRangeError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _runner(name: str) -> Callable[..., int]:
    def run(args: argparse.Namespace) -> int:
        import time  # noqa: PLC0415

        from graspio.tools import emulate_devices  # noqa: PLC0415 (firmware: only to serve)
        from graspio.tools.emulate import serve  # noqa: PLC0415 (emulate imports this module)

        build: Callable[[argparse.Namespace, float], Any] = getattr(emulate_devices, name)
        try:
            device = build(args, time.monotonic())
        except CommandRangeError as exc:
            raise SystemExit(f"graspio emulate {args.device}: {exc}") from exc
        return serve(device, args.link, parser=args.usage_parser)

    return run
