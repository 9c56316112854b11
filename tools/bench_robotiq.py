"""``graspio bench robotiq``: status polls per second through a pty against the emulator.

Three clients poll the 3-register status block (FC04 at 0x07D0), side by side in one run, in
interleaved rounds against emulator daemons in their own processes: graspio's driver and the
independent pymodbus client, both with no wire timing, and graspio's driver against a daemon
that emulates the wire time of 115200 baud, as a fraction of that line's ceiling
(115200 / 190 bits = 606 polls/s: an 8-byte request and an 11-byte reply of 10 bits a byte).
"""

from __future__ import annotations

import argparse
import importlib.metadata
from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.robotiq import RobotiqGripper
from graspio.protocols.robotiq import DEFAULT_BAUD, STATUS_ADDRESS
from graspio.tools.console import progress
from graspio.tools.daemons import EmulatorDaemon

POLL_BITS = (8 + 11) * 10


def _rate(poll: Callable[[], object], seconds: float) -> tuple[int, float]:
    clock = REAL_CLOCK
    for _ in range(20):  # warm-up
        poll()
    count = 0
    start = clock.now()
    end = start + seconds
    now = start
    while now < end:
        for _ in range(10):
            poll()
        count += 10
        now = clock.now()
    return count, now - start


def measure(args: argparse.Namespace) -> dict[str, Any]:
    try:
        # Optional: only the benchmark and the tests need the independent client.
        from pymodbus.client import ModbusSerialClient  # noqa: PLC0415
    except ImportError as exc:
        raise SystemExit(
            "graspio bench robotiq compares against pymodbus: pip install 'graspio[bench]'"
        ) from exc

    # One daemon per client, each in its own process, so no client waits on another's port.
    daemons = {
        "ours": EmulatorDaemon(["robotiq", "--timing", "fast"]),
        "pymodbus": EmulatorDaemon(["robotiq", "--timing", "fast"]),
        "wire": EmulatorDaemon(["robotiq", "--timing", "fast", "--wire-timing"]),
    }
    totals = {name: [0, 0.0] for name in daemons}
    with ExitStack() as stack:
        for daemon in daemons.values():
            stack.enter_context(daemon)
        ours = stack.enter_context(RobotiqGripper(daemons["ours"].port))
        wired = stack.enter_context(RobotiqGripper(daemons["wire"].port))
        reference = ModbusSerialClient(
            port=daemons["pymodbus"].port, baudrate=DEFAULT_BAUD, timeout=0.2, retries=0
        )
        if not reference.connect():
            raise SystemExit(f"pymodbus could not open {daemons['pymodbus'].port}")
        stack.callback(reference.close)

        def reference_poll() -> object:
            result = reference.read_input_registers(STATUS_ADDRESS, count=3, device_id=9)
            if result.isError():
                raise RuntimeError(f"pymodbus poll failed: {result}")
            return result

        polls: dict[str, Callable[[], object]] = {
            "ours": ours.update,
            "pymodbus": reference_poll,
            "wire": wired.update,
        }
        for round_index in range(args.rounds):
            for name, poll in polls.items():
                count, elapsed = _rate(poll, args.seconds)
                totals[name][0] += count
                totals[name][1] += elapsed
            progress(
                f"round {round_index + 1}/{args.rounds}: "
                + ", ".join(f"{k} {v[0] / v[1]:.0f}/s" for k, v in totals.items())
            )

    rates = {name: count / elapsed for name, (count, elapsed) in totals.items()}
    ceiling = DEFAULT_BAUD / POLL_BITS
    return {
        "polls_per_s": rates["ours"],
        "reference_client": "pymodbus " + importlib.metadata.version("pymodbus"),
        "reference_client_polls_per_s": rates["pymodbus"],
        "ratio_to_reference_client": rates["ours"] / rates["pymodbus"],
        "wire_timed_polls_per_s": rates["wire"],
        "wire_ceiling_polls_per_s": ceiling,
        "fraction_of_wire_ceiling": rates["wire"] / ceiling,
        "baud": DEFAULT_BAUD,
        "rounds": args.rounds,
        "seconds_per_client_per_round": args.seconds,
    }
